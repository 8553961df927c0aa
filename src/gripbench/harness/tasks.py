"""The sweep's unit of work: one grasp case under one contact model, over its part of the grid.

A :class:`Task` is frozen and picklable (it carries the grasp as plain arrays and models,
not a :class:`~gripbench.Grasp`), so any executor can run it: :func:`run_task` rebuilds
the grasp, compiles it once per method and resolution, solves every wrench and returns
its rows (one per wrench, method and resolution; see :data:`COLUMNS`).

Order of work. The exact reference (the SOCP optimum of the same grasp and wrench) is
computed once per wrench, not once per ``(J, K)``. The solves are *interleaved*: for each
wrench, every compiled problem solves it in turn, so that slow drifts of a noisy machine
hit all methods alike and their time ratios stay meaningful.

Determinism. Nothing in a task depends on the process that runs it: the accuracy columns
are the same on every executor (timing columns of course are not).
"""

from __future__ import annotations

import hashlib
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.analysis.closure import force_closure
from gripbench.errors import GripbenchError, InputError, NotForceClosureError
from gripbench.harness.columns import COLUMNS
from gripbench.harness.timing import TimedPath, measure
from gripbench.model.grasp import Grasp
from gripbench.programs import backend_class as _backend_class
from gripbench.programs import backends as _backends
from gripbench.programs import compile as _compile
from gripbench.programs import default_backend as _default_backend
from gripbench.programs import is_exact as _is_exact_backend
from gripbench.programs.solution import Solution

__all__ = [
    "COLUMNS",
    "Method",
    "Task",
    "failed_rows",
    "grasp_digest",
    "run_task",
    "run_task_safe",
    "uses_K",
]

def uses_K(grasp: Grasp) -> bool:
    """Whether ``K`` changes the linearization of ``grasp`` (some soft-elliptical contact)."""
    return any(m.refines_K for m in grasp.models)


@dataclass(frozen=True)
class Method:
    """One formulation / backend (/ solver) combination: what to run.

    The one value type for it: a sweep's grid, the speed studies' paths (a method and a
    mode, :mod:`gripbench.harness.path_timing`) and the solver matrix's entries (the
    objective among the options) are methods.

    Attributes
    ----------
    formulation, backend : str
    solver : str
        Solver name passed as ``solver=`` (the QP formulation); empty when not applicable.
    options : tuple of (str, value)
        Further keyword options of :func:`gripbench.compile`, as sorted pairs.
    """

    formulation: str
    backend: str
    solver: str = ""
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def label(self) -> str:
        """``formulation/backend`` or ``formulation/backend/solver``."""
        parts = [self.formulation, self.backend] + ([self.solver] if self.solver else [])
        return "/".join(parts)

    @property
    def objective(self) -> str | None:
        """The ``objective=`` option, None when the method uses its backend's default."""
        value = dict(self.options).get("objective")
        return None if value is None else str(value)

    @property
    def objectives(self) -> tuple[str, ...]:
        """The objectives the method's backend class optimizes (its first is the default)."""
        return tuple(_backend_class(self.formulation, self.backend).objectives)

    @property
    def exact(self) -> bool:
        """Whether the method is on the exact cones (so ignores ``J`` and ``K``): its class says."""
        return _is_exact_backend(self.formulation, self.backend)

    @classmethod
    def parse(cls, text: str, **options: Any) -> Method:
        """``"polar_lp"``, ``"socp/clarabel"`` or ``"qp/qpsolvers/osqp"`` as a method."""
        parts = [p for p in str(text).split("/") if p]
        if not 1 <= len(parts) <= 3:
            raise InputError(f"a method is formulation[/backend[/solver]], got {text!r}")
        formulation = parts[0]
        backend = parts[1] if len(parts) > 1 else _default_backend(formulation)
        if backend not in _backends(formulation):
            raise InputError(
                f"unknown backend {backend!r} for {formulation!r}; known: "
                f"{', '.join(_backends(formulation))}"
            )
        solver = parts[2] if len(parts) > 2 else ""
        _check_objective(formulation, backend, options.get("objective"))
        return cls(formulation, backend, solver, tuple(sorted(options.items())))

    def compile(self, grasp: Grasp, J: int, K: int):
        """``gripbench.compile`` of this method at ``(J, K)`` (an exact method takes none)."""
        opts = dict(self.options)
        if self.solver:
            opts["solver"] = self.solver
        if not self.exact:
            opts.update(J=J, K=K)
        return _compile(grasp, self.formulation, self.backend, **opts)


def _check_objective(formulation: str, backend: str, objective: Any) -> None:
    """Refuse an objective other than the backend's default in a sweep method.

    Rows carry the total normal force against the exact sum_normal optimum, and the label
    does not name options: another objective would give rows indistinguishable from the
    default's, with a meaningless linearization error.
    """
    if objective is None:
        return
    from gripbench.programs import backend_facts

    default = backend_facts(formulation, backend)["default_objective"]
    if objective != default:
        raise InputError(
            f"sweep methods use each backend's default objective ({formulation}/{backend}: "
            f"{default!r}), got objective={objective!r}; `gripbench matrix` compares "
            "objectives"
        )


def grasp_digest(grasp: Grasp) -> bytes:
    """Bytes identifying a grasp exactly: its contact frames and models (for task keys)."""
    h = hashlib.sha1()
    cs = grasp.contacts
    for arr in ([c.position for c in cs], [c.normal for c in cs], [c.tangent for c in cs]):
        h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    h.update(repr(grasp.models).encode())
    return h.digest()


@dataclass(frozen=True, eq=False)
class Task:
    """One grasp case under one contact model, with its part of the sweep grid.

    Attributes
    ----------
    scenario, case, model : str
        Names recorded in the rows.
    grasp : Grasp
        Pickled to the workers as it is (a grasp pickles without its caches).
    wrenches : ndarray, shape (n, 6)
    J, K : tuple of int
        Resolutions for the methods that depend on them; ``K`` collapses to ``(1,)`` for a
        grasp without soft-elliptical contacts (the only model that ``K`` refines).
    methods : tuple of Method
        What to run and record.
    reference : Method or None
        The method whose optimum the relative errors are taken against, normally the exact
        SOCP (solved once per wrench); a resolution-dependent reference is compared at the
        same ``(J, K)``. It runs even if it is not among ``methods`` (then its rows are not
        recorded).
    timing : bool
        Whether the rows are meant for timing (recorded in every row; executors other
        than the serial one must not run timing tasks).
    modes : tuple of str
        How each method is fed the wrenches, one row set per mode: ``single`` (one
        ``solve`` call per wrench) and/or ``batch`` (one ``solve_many`` call over the
        task's wrenches); see :mod:`.timing`.
    key : str
        Identifies the task and its whole content (set automatically).
    """

    scenario: str
    case: str
    model: str
    grasp: Grasp
    wrenches: np.ndarray
    J: tuple[int, ...]
    K: tuple[int, ...]
    methods: tuple[Method, ...]
    reference: Method | None = None
    timing: bool = True
    modes: tuple[str, ...] = ("single",)
    key: str = field(default="", init=False)

    def __post_init__(self) -> None:
        """Freeze the wrenches and derive the task's key from its grasp, wrenches and settings."""
        W = np.array(self.wrenches, dtype=float)
        W.setflags(write=False)
        object.__setattr__(self, "wrenches", W)
        h = hashlib.sha1()
        h.update(grasp_digest(self.grasp))
        h.update(np.ascontiguousarray(W).tobytes())
        extra = () if self.modes == ("single",) else (self.modes,)
        h.update(repr((self.J, self.K, self.methods, self.reference, self.timing, *extra))
                 .encode())
        key = f"{self.scenario}|{self.case}|{self.model}|{h.hexdigest()[:12]}"
        object.__setattr__(self, "key", key)

    @property
    def n_wrenches(self) -> int:
        """Number of wrenches."""
        return len(self.wrenches)

    def resolutions(self, grasp: Grasp | None = None) -> list[tuple[int, int]]:
        """Return the ``(J, K)`` pairs this task runs for resolution-dependent methods."""
        grasp = grasp or self.grasp
        Ks = self.K if uses_K(grasp) else (1,)
        return [(J, K) for K in sorted(set(Ks)) for J in sorted(set(self.J))]


def _verdict(fn, *args: Any, **kwargs: Any) -> float:
    try:
        return 1.0 if fn(*args, **kwargs) else 0.0
    except GripbenchError:
        return float("nan")


@dataclass
class _Slot:
    """One compiled problem (or its compile failure) at one resolution."""

    method: Method
    J: int
    K: int
    n_primitives: int
    fc_linearized: float
    problem: Any = None
    status: str = ""
    message: str = ""
    build_time: float = float("nan")


def _compile_slot(method: Method, grasp: Grasp, J: int, K: int, fc: float) -> _Slot:
    n_prim = 0 if method.exact else grasp.n_primitives(J, K)
    slot = _Slot(method, 0 if method.exact else J, 0 if method.exact else K, n_prim, fc)
    try:
        slot.problem = method.compile(grasp, J, K)
        slot.build_time = slot.problem.build_time
    except NotForceClosureError as exc:
        slot.status, slot.message = "not_force_closure", str(exc)
    except GripbenchError as exc:
        slot.status, slot.message = "build_error", f"{type(exc).__name__}: {exc}"
    return slot


def _one_line(text: str) -> str:
    return " ".join(str(text).split())[:500]


def run_task(task: Task) -> list[dict[str, Any]]:
    """Run one task and return its rows (see :data:`COLUMNS`), all with ``task_key``.

    Compile failures (a grasp not force-closure under a coarse linearization, a missing
    solver) become rows with that status for every wrench; solver failures are rows with
    ``found = False``. Anything else raises (see :func:`run_task_safe`).
    """
    grasp = task.grasp
    fc_exact = _verdict(force_closure, grasp, exact=True)
    resolutions = task.resolutions(grasp)
    fc_lin = {jk: _verdict(force_closure, grasp, J=jk[0], K=jk[1]) for jk in resolutions}
    slots: list[_Slot] = []
    for method in task.methods:
        if method.exact:
            slots.append(_compile_slot(method, grasp, *resolutions[0], fc_exact))
    for J, K in resolutions:
        for method in task.methods:
            if not method.exact:
                slots.append(_compile_slot(method, grasp, J, K, fc_lin[(J, K)]))
    # the reference: one slot for an exact method, else one per resolution (same J, K)
    refs: dict[tuple[int, int], _Slot] = {}
    if task.reference is not None:
        ref = task.reference
        for J, K in [(0, 0)] if ref.exact else resolutions:
            found = [s for s in slots if s.method == ref and (s.J, s.K) == (J, K)]
            refs[(J, K)] = found[0] if found else _compile_slot(
                ref, grasp, *(resolutions[0] if ref.exact else (J, K)), fc_exact)

    # every compiled problem (references included) is a timed path in each mode; the
    # paths take turns block by block (harness.timing), the exact reference solved once
    unique = list({id(s): s for s in [*slots, *refs.values()] if s.problem is not None}
                  .values())
    paths = [TimedPath(f"{k}:{mode}", mode, (lambda p=slot.problem: p))  # type: ignore[misc]
             for k, slot in enumerate(unique) for mode in task.modes]
    blocks = measure(paths, task.wrenches, rounds=1, warmup=1, chunk=TIMING_CHUNK)
    sols: dict[tuple[int, str], list] = {}
    times: dict[tuple[int, str], list] = {}
    for block in blocks:
        key = (int(block.path.name.split(":")[0]), block.path.mode)
        sols.setdefault(key, []).extend(block.solutions)
        times.setdefault(key, []).extend(block.times)
    index = {id(slot): k for k, slot in enumerate(unique)}
    ref_mode = "single" if "single" in task.modes else task.modes[0]
    exact_ref = task.reference is not None and task.reference.exact

    rows: list[dict[str, Any]] = []
    for mode in task.modes:
        for slot in slots:
            k = index.get(id(slot))
            for i in range(task.n_wrenches):
                sol = None if k is None else sols[(k, mode)][i]
                seconds = float("nan") if k is None else float(times[(k, mode)][i])
                ref_slot = refs.get((0, 0) if exact_ref else (slot.J, slot.K))
                ref_k = None if ref_slot is None else index.get(id(ref_slot))
                ref_sol = None if ref_k is None else sols[(ref_k, ref_mode)][i]
                row = _row(task, grasp.m, i, slot, sol, ref_sol, fc_exact)
                row.update(mode=mode, solve_time=seconds)
                rows.append(row)
    run = f"{time.time_ns():x}"
    for row in rows:
        row.update(task_key=task.key, task_rows=len(rows), task_run=run)
    return rows


TIMING_CHUNK = 50
"""Wrenches per timed block in a sweep task: the compiled problems take turns every
``TIMING_CHUNK`` wrenches (rotating order), with the collector paused inside a block."""


def _row(
    task: Task,
    m: int,
    wrench: int,
    slot: _Slot,
    sol: Solution | None,
    ref: Solution | None,
    fc_exact: float,
) -> dict[str, Any]:
    nan = float("nan")
    row: dict[str, Any] = {
        "scenario": task.scenario,
        "case": task.case,
        "model": task.model,
        "m": m,
        "wrench": wrench,
        "J": slot.J,
        "K": slot.K,
        "n_primitives": slot.n_primitives,
        "method": slot.method.label,
        "formulation": slot.method.formulation,
        "backend": slot.method.backend,
        "solver": slot.method.solver,
        "fc_linearized": slot.fc_linearized if not slot.method.exact else nan,
        "fc_exact": fc_exact,
        "timing": task.timing,
        "build_time": slot.build_time,
        "exact_optimum": nan,
        "rel_error": nan,
        "force_diff": nan,
    }
    if sol is None:
        row.update(
            found=False, status=slot.status, optimum=nan, residual=nan, cone_violation=nan,
            solve_time=nan, iterations=nan, message=_one_line(slot.message),
        )
    else:
        row.update(
            solver=slot.method.solver or sol.solver,
            found=bool(sol.found),
            status=sol.status.value,
            optimum=float(sol.total_normal_force),
            residual=float(sol.residual),
            cone_violation=float(sol.cone_violation),
            iterations=nan if sol.iterations is None else float(sol.iterations),
            message=_one_line(sol.message),
        )
    if ref is not None and ref.found:
        exact = float(ref.total_normal_force)
        row["exact_optimum"] = exact
        if sol is not None and sol.found and exact > 0:
            assert sol.forces is not None and ref.forces is not None  # found: forces kept
            row["rel_error"] = (float(sol.total_normal_force) - exact) / exact
            diff = np.linalg.norm(sol.forces - ref.forces, axis=1).max()
            row["force_diff"] = float(diff) / exact
    return row


def failed_rows(task: Task, exc: BaseException) -> list[dict[str, Any]]:
    """Return the single row standing for a task that raised ``exc`` (status ``"error"``)."""
    text = "".join(traceback.format_exception_only(type(exc), exc))
    nan = float("nan")
    row = {name: nan if kind == "float" else "" for name, kind in COLUMNS.items()}
    row.update(
        task_key=task.key, task_rows=1, task_run=f"{time.time_ns():x}",
        scenario=task.scenario, case=task.case, model=task.model, m=len(task.grasp.models),
        wrench=-1, J=0, K=0, n_primitives=0, found=False, status="error", timing=task.timing,
        mode=",".join(task.modes),
        message=_one_line(text),
    )
    return [row]


def run_task_safe(task: Task) -> list[dict[str, Any]]:
    """:func:`run_task`, with any exception turned into :func:`failed_rows`."""
    try:
        return run_task(task)
    except Exception as exc:
        return failed_rows(task, exc)
