"""pytest plugin of gripbench (entry point ``pytest11``): the ``gripbench_case`` argument.

A test that takes an argument named ``gripbench_case`` runs once per reference case of
:func:`gripbench.testing.cases`, with the case's name as its id
(``test_x[flask-linear]``...). Each case has ``grasp``, ``wrenches``, ``J``, ``K``,
``exact_optima`` and ``lp_optima()``.
"""

from __future__ import annotations

from typing import Any

FIXTURE = "gripbench_case"


def pytest_generate_tests(metafunc: Any) -> None:
    """Parametrize every test asking for ``gripbench_case`` over the reference cases."""
    if FIXTURE in metafunc.fixturenames:
        from .cases import cases

        selected = cases()
        metafunc.parametrize(FIXTURE, selected, ids=[c.name for c in selected])
