"""The conformance kit: reference cases and ``check_backend`` for your own backends.

>>> import gripbench as gb
>>> from gripbench.testing import cases, check_backend
>>> [c.name for c in cases()][:2]
['flask-linear', 'flask-elliptical']
>>> check_backend("polar_lp", "highs").passed     # doctest: +SKIP
True

``check_backend`` raises :class:`AssertionError` with a table of every check (case, rule,
result, detail) when a rule fails, so it is a one-line test in a researcher's CI. The
pytest plugin (installed with gripbench, :mod:`.pytest_plugin`) gives
tests a ``gripbench_case`` argument parametrized over :func:`cases`::

    def test_my_backend_speed(benchmark, gripbench_case):
        problem = gb.compile(gripbench_case.grasp, "polar_lp", "mine",
                             J=gripbench_case.J, K=gripbench_case.K)
        benchmark(problem.solve_many, gripbench_case.wrenches)
"""

from gripbench.testing.cases import REFERENCE_SETTINGS, ReferenceCase, case, cases
from gripbench.testing.conformance import RTOL, ConformanceReport, check_backend, formulation_kind

__all__ = [
    "REFERENCE_SETTINGS",
    "RTOL",
    "ConformanceReport",
    "ReferenceCase",
    "case",
    "cases",
    "check_backend",
    "formulation_kind",
]
