"""Importing a simulator package on first use, with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from gripbench.errors import InputError

__all__ = ["SimulatorNotInstalledError", "require_simulator"]


class SimulatorNotInstalledError(InputError):
    """A simulator package that an import function needs is not installed."""


def require_simulator(package: str, extra: str) -> ModuleType:
    """Import ``package`` or raise :class:`SimulatorNotInstalledError` naming ``extra``.

    Parameters
    ----------
    package : str
        ``"mujoco"`` or ``"pybullet"``.
    extra : str
        The gripbench extra that installs it.

    Returns
    -------
    module
    """
    try:
        return importlib.import_module(package)
    except ImportError as exc:
        raise SimulatorNotInstalledError(
            f"{package} is not installed (or does not import: {exc}); install it with "
            f'pip install "gripbench[{extra}]"'
        ) from exc
