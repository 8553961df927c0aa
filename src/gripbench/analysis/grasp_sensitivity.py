"""``gb.sensitivity``: compile a grasp's problem, then differentiate its optimum, in one call.

The derivatives themselves are :func:`~gripbench.analysis.sensitivity.compute_sensitivity`'s
(what ``CompiledProblem.sensitivity`` calls); this one-shot form compiles first, so it sits
above the backends.
"""

from __future__ import annotations

from typing import Any

from gripbench.analysis.sensitivity import DEFAULT_WRT, Sensitivity, compute_sensitivity

__all__ = ["sensitivity"]


def sensitivity(grasp: Any, w_ext: Any, formulation: str = "socp", backend: str | None = None,
                wrt: Any = DEFAULT_WRT, **options: Any) -> Sensitivity:
    """One-shot: ``compile(grasp, formulation, backend, **options).sensitivity(w_ext, wrt)``.

    Parameters
    ----------
    grasp : Grasp
    w_ext : array_like (6,)
    formulation : str
        ``"socp"`` (the exact cones, every objective; the default), ``"polar_lp"`` or
        ``"primal_lp"`` (the linearized LP), ``"qp"`` (the linearized ``norm2``).
    backend : str, optional
    wrt : str or sequence of str
        See :func:`compute_sensitivity`.
    **options
        Passed to :func:`gripbench.compile` (``objective``, ``J``, ``K``, ...).

    Returns
    -------
    Sensitivity
    """
    from gripbench.programs import compile as compile_problem

    return compute_sensitivity(compile_problem(grasp, formulation, backend, **options), w_ext,
                               wrt)
