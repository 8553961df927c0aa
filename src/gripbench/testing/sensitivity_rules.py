"""The opt-in sensitivity rule of the conformance kit: a backend's optimum is differentiable.

:func:`~gripbench.testing.conformance.check_sensitivity` runs ``problem.sensitivity``
(:mod:`gripbench.analysis.sensitivity`) on a backend's verified answers to the reference
cases and checks, per case:

``sensitivity_agrees``
    The backend's optimum and forces agree with the tight re-solve the multipliers come
    from (no note that they differ), for every wrench tried whose derivative exists.
``sensitivity_value``
    The gradient of the optimum in the wrench matches central differences of the backend's
    own optima along a random direction, within ``rtol`` of ``|grad| |direction|``.

Cases whose grasp is not force-closure, or whose wrenches are not smooth points, are
``n/a``. A backend of a formulation without sensitivities fails with the
:class:`~gripbench.InputError` that names those with them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gripbench.errors import GripbenchError, InputError
from gripbench.testing.cases import ReferenceCase, cases
from gripbench.testing.checks import Check, ConformanceReport

__all__ = ["run_sensitivity_check"]


def _case_checks(case: ReferenceCase, formulation: str, backend: str, rtol: float,
                 n_wrenches: int, options: dict[str, Any]) -> list[Check]:
    from gripbench.programs import compile as compile_problem

    name = case.name
    J, K = options.pop("J", case.J), options.pop("K", case.K)
    try:
        problem = compile_problem(case.grasp, formulation, backend, J=J, K=K, **options)
    except GripbenchError as exc:
        return [Check(name, "sensitivity_agrees", None, f"not compiled: {exc}")]
    rng = np.random.default_rng(7)
    tried, disagree, errors = 0, [], []
    for i, w in enumerate(case.wrenches[: 4 * n_wrenches]):
        if tried >= n_wrenches:
            break
        sol = problem.solve(w)
        if not sol.found:
            continue
        sens = problem.sensitivity(w, wrt="wrench", solution=sol)
        if not sens.found:
            continue
        tried += 1
        if any("differ" in note for note in sens.notes):
            disagree.append(f"{i}: {sens.notes[0][:90]}")
            continue
        if not sens.smooth:
            continue
        d = rng.normal(size=6)
        d *= 1e-4 * np.linalg.norm(w) / np.linalg.norm(d)
        plus, minus = problem.solve(w + d), problem.solve(w - d)
        if not (plus.found and minus.found):
            continue
        fd = (plus.objective - minus.objective) / 2.0
        ours = float(sens.d_value["wrench"] @ d)
        bound = rtol * float(np.linalg.norm(sens.d_value["wrench"]) * np.linalg.norm(d))
        if abs(fd - ours) > bound:
            errors.append(f"{i}: {ours:.9g} vs differences {fd:.9g}")
    if not tried:
        return [Check(name, rule, None, "no smooth point among the wrenches")
                for rule in ("sensitivity_agrees", "sensitivity_value")]
    return [
        Check(name, "sensitivity_agrees", not disagree,
              disagree[0] if disagree else f"{tried} answer(s) agree with the re-solve"),
        Check(name, "sensitivity_value", not errors,
              errors[0] if errors else "gradient matches central differences"),
    ]


def run_sensitivity_check(formulation: str, backend: str | None = None, *, rtol: float = 1e-4,
                          cases_: Sequence[ReferenceCase] | None = None, n_wrenches: int = 2,
                          **options: Any) -> ConformanceReport:
    """Run the sensitivity rules (see the module docstring); AssertionError on a failure."""
    from gripbench.analysis.sensitivity_model import form_of
    from gripbench.programs import backend_class, default_backend

    backend = backend or default_backend(formulation)
    cls = backend_class(formulation, backend)
    objective = options.get("objective") or cls.objectives[0]
    form_of(formulation, objective)  # an InputError naming those with sensitivities
    if not (isinstance(rtol, float) and 0 < rtol < 1):
        raise InputError(f"rtol must be a float in (0, 1), got {rtol!r}")
    checks: list[Check] = []
    for case in (list(cases_) if cases_ is not None else cases()):
        checks.extend(_case_checks(case, formulation, backend, rtol, n_wrenches, dict(options)))
    report = ConformanceReport(f"{formulation}/{backend} sensitivity", "sensitivity", rtol,
                               tuple(checks))
    if not report.passed:
        raise AssertionError(str(report))
    return report
