"""gripbench's exception and warning types.

Every error that gripbench raises on purpose is a :class:`GripbenchError`. Bad input is an
:class:`InputError` (also a :class:`ValueError`, so ``except ValueError`` keeps working);
backend exceptions are re-raised as :class:`SolverError` with the original as ``__cause__``.
A solver that merely fails to converge is *not* an exception: the solution comes back with
``found=False`` and its status.
"""

from __future__ import annotations

__all__ = [
    "GripbenchError",
    "GripbenchWarning",
    "InputError",
    "NameTakenError",
    "NotForceClosureError",
    "PluginError",
    "SolverError",
    "SolverNotFoundError",
    "UnknownNameError",
]


class GripbenchError(Exception):
    """Base class of every error gripbench raises on purpose."""


class InputError(GripbenchError, ValueError):
    """An argument is malformed: wrong shape, non-finite, out of range or inconsistent."""


class NameTakenError(InputError):
    """A backend or scenario registered under a name another one already has.

    From code, ``replace=True`` replaces it; an installed entry point that collides is
    refused alone with a :class:`GripbenchWarning` (see :mod:`.plugins.loading`).
    """


class UnknownNameError(InputError, KeyError):
    """A formulation, backend, scenario or solver name that gripbench does not know."""

    def __str__(self) -> str:
        """Return the message as it is (``KeyError`` would quote it)."""
        return str(self.args[0]) if self.args else ""


class SolverNotFoundError(UnknownNameError):
    """A solver was requested by name but is not installed."""


class NotForceClosureError(GripbenchError):
    """An operation that needs a force-closure grasp was given one that is not."""


class PluginError(GripbenchError):
    """A plugin (a module, a ``.py`` file or an entry point) could not be loaded."""


class SolverError(GripbenchError):
    """A backend raised an exception; the original is chained as ``__cause__``."""


class GripbenchWarning(UserWarning):
    """Warnings of gripbench's own (for example a fallback recovery was used)."""
