"""The exact reference of a sweep: which method it is, and the check that it is exact.

The relative errors of a sweep (``rel_error``, ``exact_optimum``) are taken against its
reference's optimum, so the reference must be on the exact cones. Exact is what the backend
class says (:attr:`gripbench.programs.CompiledProblem.exact`, asked through
:func:`gripbench.programs.is_exact`), not its formulation's name.
"""

from __future__ import annotations

from gripbench.errors import InputError
from gripbench.harness.tasks import Method
from gripbench.programs import backends as _backends
from gripbench.programs import default_backend as _default_backend
from gripbench.programs import exact_backends as _exact_backends
from gripbench.programs import formulations as _formulation_names
from gripbench.programs import is_exact as _is_exact

__all__ = ["check_reference", "default_reference"]


def default_reference() -> Method | None:
    """Return the exact reference: ``socp`` with its default backend, when that is exact.

    Exact is what the backend class says (:func:`gripbench.programs.is_exact`): a
    linearization registered as ``socp``'s default is passed over for ``socp/clarabel``, or
    else the first exact backend registered. None when there is none.
    """
    if "socp" in _formulation_names():  # asked first: the rest imports every backend
        for backend in (_default_backend("socp"), "clarabel"):
            if backend in _backends("socp") and _is_exact("socp", backend):
                return Method("socp", backend)
    exact = _exact_backends()
    return Method(*exact[0]) if exact else None


def check_reference(reference: Method | None) -> Method | None:
    """Return ``reference`` if it is exact (or None); else an :class:`InputError`.

    The relative errors of a sweep are taken against the reference's optimum: a
    linearization (``primal_lp``, ``qp``, a linearized plugin) would make them meaningless.
    """
    if reference is not None and not reference.exact:
        known = ", ".join(f"{f}/{b}" for f, b in _exact_backends()) or "none registered"
        raise InputError(
            f"the reference {reference.label} is not exact (its backend class says "
            f"exact = False): the relative errors are taken against the exact optimum; "
            f"exact backends: {known}"
        )
    return reference
