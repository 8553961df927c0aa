"""``check_backend``: the rules every built-in backend obeys, run on any backend.

For each reference case (:func:`~.cases`) the backend is compiled at the
case's ``(J, K)`` and solves the case's wrenches; then five rules are checked:

``verified``
    Every wrench the backend should balance comes back ``found``, and each found
    solution's forces pass :func:`gripbench.verify_forces` again here (a backend that
    overrides ``solve`` cannot skip verification).
``optimum``
    Against the exact optimum (Clarabel SOCP at tight tolerances): *equal* within ``rtol``
    for an exact formulation; *never below* it (by more than ``rtol``) for an inscribed
    linearization; and for the linearized LPs (``polar_lp``, ``primal_lp``) also equal to
    the LP optimum at the same ``(J, K)`` (HiGHS primal LP) within ``rtol``.
``unbalanceable``
    A wrench the problem cannot balance (the exact cones for an exact formulation, the
    linearized cones at ``(J, K)`` otherwise) comes back with status ``unbalanceable``, or
    the backend refuses the grasp at compile time with
    :class:`~gripbench.NotForceClosureError` when the grasp is not force-closure.
``rigid_motion``
    The grasp moved by a fixed rotation and translation, with the wrenches expressed in the
    new frame, gives the same verdicts and optima within ``rtol``.
``force_unit``
    Wrenches in kN and in mN (scaled by 1e-3 and 1e3) give the same verdicts and optima
    scaled alike within ``rtol``.

The balanceable wrenches of a linearized formulation are those the linearized LP at the
same ``(J, K)`` balances (what an inscribed linearization can do at that resolution).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from gripbench.analysis.closure import force_closure
from gripbench.errors import InputError, NotForceClosureError
from gripbench.programs.solution import Solution, Status
from gripbench.testing.cases import ReferenceCase, cases
from gripbench.testing.checks import Check, ConformanceReport
from gripbench.testing.sensitivity_rules import run_sensitivity_check
from gripbench.verify import verify_forces

__all__ = ["KINDS", "RTOL", "ConformanceReport", "check_backend", "check_sensitivity",
           "formulation_kind"]

RTOL = 1e-6
"""Default relative tolerance of the equality and never-below rules."""

KINDS = ("exact", "lp", "inscribed")
"""What a formulation's optimum is: the exact one, the linearized LP's, or any inscribed
linearization's (never below the exact one)."""

RULES = ("verified", "optimum", "unbalanceable", "rigid_motion", "force_unit")

_ROTATION = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
_SHIFT = np.array([0.7, -1.2, 0.4])  # times the grasp's size
_UNITS = (1e-3, 1e3)


def formulation_kind(formulation: str, backend: str | None = None) -> str:
    """``exact`` for an exact backend, ``lp`` for ``polar_lp`` / ``primal_lp``, else ``inscribed``.

    Exact is what the backend's class says (:func:`gripbench.programs.is_exact`; the
    formulation's default backend when ``backend`` is None), not the formulation's name.
    """
    from gripbench.programs import is_exact

    if is_exact(formulation, backend):
        return "exact"
    if formulation in ("polar_lp", "primal_lp"):
        return "lp"
    return "inscribed"


def _close(a: np.ndarray, b: np.ndarray, rtol: float) -> np.ndarray:
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.abs(a - b) <= rtol * np.maximum(scale, np.finfo(float).tiny)


def _worst(a: np.ndarray, b: np.ndarray) -> str:
    rel = np.abs(a - b) / np.maximum(np.abs(b), np.finfo(float).tiny)
    i = int(np.nanargmax(rel))
    return f"wrench {i}: {a[i]:.9g} vs {b[i]:.9g} (rel {rel[i]:.2g})"


def _optima(sols: Sequence[Solution]) -> np.ndarray:
    """Return the optimized objective's value per solution (NaN where none was found)."""
    return np.array([s.objective if s.found else np.nan for s in sols])


def _solve(problem: Any, wrenches: np.ndarray) -> list[Solution]:
    sols = list(problem.solve_many(wrenches))
    if len(sols) != len(wrenches) or not all(isinstance(s, Solution) for s in sols):
        raise InputError(f"solve_many returned {len(sols)} items for {len(wrenches)} wrenches, "
                         "not one Solution per wrench")
    return sols


def _statuses(sols: Sequence[Solution], idx: np.ndarray) -> str:
    return ", ".join(f"{int(i)}: {sols[i].status.value}" for i in idx[:4])


def _check_case(
    case: ReferenceCase, formulation: str, backend: str | None, kind: str, rtol: float,
    options: dict[str, Any],
) -> list[Check]:
    """Run one case: the references for the objective, then the backend's checks."""
    J, K = options.pop("J", case.J), options.pop("K", case.K)
    name = case.name
    goal = (options.get("objective") or _default_objective(formulation, backend),
            options.get("spin_scale", 1.0))
    exact = case.exact_optima_of(*goal)
    target = exact if kind == "exact" else case.lp_optima(J, K, *goal)
    degree = 2 if goal[0] == "norm2" else 1  # of the objective in the wrench
    try:
        return _check_solved(case, formulation, backend, kind, rtol, options, J, K,
                             exact, target, degree)
    except Exception as exc:  # the backend broke the contract: a failing check, not a crash
        return [Check(name, "solve", False, f"{type(exc).__name__}: {exc}")]


def _default_objective(formulation: str, backend: str | None) -> str:
    """Return the objective a backend optimizes when none is given (its class's first)."""
    from gripbench.programs import backend_class

    return backend_class(formulation, backend).objectives[0]


def _check_solved(
    case: ReferenceCase, formulation: str, backend: str | None, kind: str, rtol: float,
    options: dict[str, Any], J: int, K: int, exact: np.ndarray, target: np.ndarray,
    degree: int,
) -> list[Check]:
    """Compile the backend for one case and check every rule against the references."""
    from gripbench.programs import compile  # noqa: A004

    name = case.name
    expected = np.isfinite(target)
    try:
        problem = compile(case.grasp, formulation, backend, J=J, K=K, **options)
    except NotForceClosureError as exc:
        closed = force_closure(case.grasp, exact=True) if kind == "exact" else force_closure(
            case.grasp, J=J, K=K)
        if closed:
            return [Check(name, "compile", False, f"refused a force-closure grasp: {exc}")]
        return [Check(name, "unbalanceable", True, "refused at compile: not force-closure")] + [
            Check(name, rule, None, "grasp refused") for rule in RULES if rule != "unbalanceable"]
    except Exception as exc:  # any error of the backend's compile fails it
        return [Check(name, "compile", False, f"{type(exc).__name__}: {exc}")]
    sols = _solve(problem, case.wrenches)
    found = np.array([s.found for s in sols])
    opt = _optima(sols)
    out = []

    # verified
    missing = np.flatnonzero(expected & ~found)
    bad = []
    for i in np.flatnonzero(found):
        forces = sols[i].forces
        assert forces is not None  # found
        check = verify_forces(case.grasp, case.wrenches[i], forces,
                              sols[i].coefficients, problem.tolerances)
        if not check.ok:
            bad.append(f"{i}: {'; '.join(check.reasons)}")
    if missing.size:
        out.append(Check(name, "verified", False, f"{missing.size} balanceable wrench(es) "
                         f"not found ({_statuses(sols, missing)})"))
    elif bad:
        out.append(Check(name, "verified", False, f"forces fail verification: {bad[0]}"))
    else:
        out.append(Check(name, "verified", True, f"{int(found.sum())} found and re-verified"))

    # optimum
    both = found & np.isfinite(exact)
    if not both.any():
        out.append(Check(name, "optimum", None, "nothing to compare"))
    elif kind == "exact":
        ok = _close(opt[both], exact[both], rtol)
        detail = "equal to the exact optimum" if ok.all() else "differs from exact, " + _worst(
            opt[both], exact[both])
        out.append(Check(name, "optimum", bool(ok.all()), detail))
    else:
        below = opt[both] < exact[both] * (1 - rtol)
        if below.any():
            out.append(Check(name, "optimum", False,
                             "below the exact optimum, " + _worst(opt[both], exact[both])))
        elif kind == "lp":
            lp = found & expected
            ok = _close(opt[lp], target[lp], rtol)
            detail = ("equal to the LP optimum, never below exact" if ok.all()
                      else "differs from the LP optimum, " + _worst(opt[lp], target[lp]))
            out.append(Check(name, "optimum", bool(ok.all()), detail))
        else:
            out.append(Check(name, "optimum", True, "never below the exact optimum"))

    # unbalanceable
    idx = np.flatnonzero(~expected)
    if not idx.size:
        out.append(Check(name, "unbalanceable", None, "every wrench balanceable"))
    else:
        wrong = [i for i in idx if sols[i].status is not Status.UNBALANCEABLE]
        detail = (f"{idx.size} reported unbalanceable" if not wrong
                  else f"reported {_statuses(sols, np.array(wrong))}")
        out.append(Check(name, "unbalanceable", not wrong, detail))

    # rigid motion
    size = float(np.max(np.linalg.norm([c.position for c in case.grasp.contacts], axis=1)))
    p = _SHIFT * max(size, 1.0)
    force = case.wrenches[:, :3] @ _ROTATION.T
    torque = case.wrenches[:, 3:] @ _ROTATION.T + np.cross(p, force)
    try:
        moved = compile(case.grasp.moved(_ROTATION, p), formulation, backend, J=J, K=K,
                        **options)
        out.append(_same(name, "rigid_motion", opt, found,
                         _solve(moved, np.hstack([force, torque])), 1.0, rtol))
    except Exception as exc:  # a failing check naming the error
        out.append(Check(name, "rigid_motion", False, f"moved grasp: {type(exc).__name__}: {exc}"))

    # force unit
    checks = [_same(name, "force_unit", opt, found, _solve(problem, s * case.wrenches),
                    s, rtol, degree) for s in _UNITS]
    failed = [c for c in checks if not c.ok]
    out.append(failed[0] if failed else Check(name, "force_unit", True,
                                              "same under x1e-3 and x1e3"))
    return out


def _same(name: str, rule: str, opt: np.ndarray, found: np.ndarray, sols: list[Solution],
          scale: float, rtol: float, degree: int = 1) -> Check:
    found2 = np.array([s.found for s in sols])
    label = "moved" if rule == "rigid_motion" else f"x{scale:g}"
    if not np.array_equal(found, found2):
        i = int(np.flatnonzero(found != found2)[0])
        return Check(name, rule, False,
                     f"{label}: wrench {i} found={found[i]} before, {sols[i].status.value} "
                     f"after ({sols[i].message[:80]})")
    opt2 = _optima(sols) / scale**degree  # the objective is homogeneous of this degree
    ok = _close(opt2[found], opt[found], rtol)
    if ok.all():
        return Check(name, rule, True, "same verdicts and optima")
    return Check(name, rule, False, f"{label}: " + _worst(opt2[found], opt[found]))


def check_backend(
    formulation: str,
    backend: str | None = None,
    *,
    kind: str | None = None,
    rtol: float = RTOL,
    cases: Sequence[ReferenceCase] | None = None,
    **options: Any,
) -> ConformanceReport:
    """Run a registered backend over the reference cases and check the rules.

    Parameters
    ----------
    formulation, backend : str
        As in :func:`gripbench.compile` (the formulation's default backend when omitted).
    kind : {"exact", "lp", "inscribed"}, optional
        Which optimum rule applies; by default from the backend class
        (:func:`formulation_kind`).
    rtol : float
        Relative tolerance of the equality and never-below rules.
    cases : sequence of ReferenceCase, optional
        The cases to run (all of :func:`~.cases` by default).
    **options
        Passed to :func:`gripbench.compile` (``J`` and ``K`` override the cases' own).

    Returns
    -------
    ConformanceReport
        When every rule holds.

    Raises
    ------
    AssertionError
        With the table of every check when one fails.
    """
    from gripbench.programs import backends, default_backend

    if kind is not None and kind not in KINDS:
        raise InputError(f"kind must be one of {KINDS}, got {kind!r}")
    if not (isinstance(rtol, float) and 0 < rtol < 1):
        raise InputError(f"rtol must be a float in (0, 1), got {rtol!r}")
    backend = backend or default_backend(formulation)
    if backend not in backends(formulation):
        raise InputError(f"unknown backend {backend!r} for {formulation!r}; known: "
                         f"{', '.join(backends(formulation))}")
    kind = kind or formulation_kind(formulation, backend)
    selected = list(cases) if cases is not None else _all_cases()
    if not selected or not all(isinstance(c, ReferenceCase) for c in selected):
        raise InputError("check_backend needs at least one ReferenceCase (cases=None runs all "
                         f"of gripbench.testing.cases()), got {cases!r}")
    checks: list[Check] = []
    for case in selected:
        checks.extend(_check_case(case, formulation, backend, kind, rtol, dict(options)))
    report = ConformanceReport(f"{formulation}/{backend}", kind, rtol, tuple(checks))
    if not report.passed:
        raise AssertionError(str(report))
    return report


def _all_cases() -> list[ReferenceCase]:
    return cases()


def check_sensitivity(
    formulation: str,
    backend: str | None = None,
    *,
    rtol: float = 1e-4,
    cases: Sequence[ReferenceCase] | None = None,
    **options: Any,
) -> ConformanceReport:
    """Opt-in: check that a backend's answers can be differentiated (``problem.sensitivity``).

    Separate from :func:`check_backend` (a backend need not support it); the rules are in
    :mod:`.sensitivity_rules`: its answers agree with the tight re-solve
    the multipliers come from, and the gradient of its optimum in the wrench matches central
    differences of its own optima within ``rtol``. Raises ``AssertionError`` with the table
    when a rule fails, :class:`~gripbench.InputError` for a formulation or objective
    without sensitivities.
    """
    return run_sensitivity_check(formulation, backend, rtol=rtol, cases_=cases, **options)
