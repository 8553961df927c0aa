"""The solution type shared by every formulation and backend."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

__all__ = ["Solution", "Status"]


class Status(str, Enum):
    """gripbench's solution statuses; only ``OPTIMAL`` means ``found``."""

    OPTIMAL = "optimal"
    """Solved, and the forces passed verification."""
    UNBALANCEABLE = "unbalanceable"
    """The grasp cannot resist this wrench (infeasible primal, unbounded polar LP)."""
    INACCURATE = "inaccurate"
    """The backend stopped short of its tolerances ("almost solved")."""
    SOLVER_FAILED = "solver_failed"
    """The backend failed: iteration limit, numerical trouble, an exception."""
    VERIFICATION_FAILED = "verification_failed"
    """The backend claims success but the forces failed gripbench's verification."""

    def __str__(self) -> str:
        """Return the status's value (``"optimal"``, ``"unbalanceable"``, ...)."""
        return self.value


@dataclass
class Solution:
    """The result of one force-distribution solve.

    Solutions are built by :class:`~.CompiledProblem` only, which sets
    ``status`` ``optimal`` exactly when the backend succeeded and the forces passed
    verification; :attr:`found` is derived from it.

    Attributes
    ----------
    formulation, backend, solver : str
        What produced it (``solver`` is the underlying solver, e.g. ``highs``, ``osqp``).
    status : Status
    backend_status : str
        The backend's own status string, kept verbatim.
    forces : ndarray (m, 4) or None
        ``[f_n, f_o, f_t, f_s]`` per contact; None unless found.
    coefficients : ndarray (N,) or None
        Edge coefficients ``lambda`` for the linearized formulations; None otherwise.
    total_normal_force : float
        Sum of normal forces (the DFD objective); ``nan`` unless found.
    residual : float
        Largest row-relative equilibrium residual (``inf`` unless verified).
    cone_violation : float
        Largest exact-cone violation relative to the total normal force.
    build_time, solve_time : float
        Seconds (``time.perf_counter``): the per-grasp compile time, and this wrench's
        whole time (input validation, backend, verification, this object). For
        ``solve_many`` the shared part of a batch is divided evenly among its wrenches.
    solver_time : float or None
        Seconds the numerical solver itself took for this wrench, as the solver reports
        it (HiGHS's run time, OSQP's solve and polish times, cvxpy's
        ``solver_stats.solve_time``) or as a clock around exactly the solver's call (the
        kept Clarabel solver, gripbench's compiled kernels); for ``solve_many`` on a
        batch kernel, its time over ``n``. None where the backend has no such time (a
        backend of outside code that does not set it); 0.0 for the zero wrench, which no
        solver sees. Never more than ``solve_time``: ``solve_time - solver_time`` is what
        the modelling layer and gripbench's verification add. What each built-in backend
        measures is listed in ``docs/solver_time.md``.
    backend_time, verification_time : float
        The parts of ``solve_time`` spent in the backend and in gripbench's verification
        (per wrench; amortized over the batch where the backend or the verification works
        on the whole batch at once).
    iterations : int or None
        The backend's iteration count where it reports one.
    message : str
        Why a solution was not found (verification reasons, backend message).
    extras : dict
        Backend details: its solver's own time, recovery used, rejected attempts...
        ``batch_size`` is the number of wrenches of the call that produced it.
    objective : float
        The value of the objective the problem was compiled with (``sum_normal``,
        ``max_normal`` or ``norm2``, see :mod:`.objectives`), computed from the
        verified forces; ``nan`` unless found.
    """

    formulation: str
    backend: str
    solver: str
    status: Status
    backend_status: str = ""
    forces: np.ndarray | None = None
    coefficients: np.ndarray | None = None
    total_normal_force: float = float("nan")
    residual: float = float("inf")
    cone_violation: float = float("inf")
    build_time: float = 0.0
    solve_time: float = 0.0
    backend_time: float = 0.0
    verification_time: float = 0.0
    iterations: int | None = None
    message: str = ""
    extras: dict[str, Any] = field(default_factory=dict)
    objective: float = float("nan")
    solver_time: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Return the solution as plain Python values (JSON-able), for export.

        Arrays become nested lists (``forces`` ``[[f_n, f_o, f_t, f_s], ...]`` per contact,
        None unless found), the status its value, NumPy scalars Python numbers; ``found``
        is included. ``extras`` is converted the same way.
        """
        out: dict[str, Any] = {"formulation": self.formulation, "backend": self.backend,
                               "solver": self.solver, "status": self.status.value,
                               "found": self.found}
        for name in ("backend_status", "forces", "coefficients", "total_normal_force",
                     "objective", "residual", "cone_violation", "build_time", "solve_time",
                     "solver_time", "backend_time", "verification_time", "iterations", "message"):
            out[name] = _plain(getattr(self, name))
        out["extras"] = _plain(self.extras)
        return out

    @property
    def found(self) -> bool:
        """True only when the status is ``optimal`` (solved and verified)."""
        return self.status is Status.OPTIMAL

    def __repr__(self) -> str:
        """Show the method, status and, when found, the total normal force."""
        core = f"{self.formulation}/{self.backend}"
        if self.found:
            return (
                f"Solution({core}, optimal, total_normal_force={self.total_normal_force:.6g}, "
                f"residual={self.residual:.2g})"
            )
        return f"Solution({core}, {self.status.value}, found=False, message={self.message!r})"


def _plain(value: Any) -> Any:
    """``value`` with arrays as lists and NumPy scalars as Python ones (recursively)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
