"""pytest plugin of gripbench (entry point ``pytest11``): the ``gripbench_case`` argument.

A test that takes an argument named ``gripbench_case`` runs once per reference case of
:func:`.cases`, with the case's name as its id
(``test_x[flask-linear]``...). Each case has ``grasp``, ``wrenches``, ``J``, ``K``,
``exact_optima`` and ``lp_optima()``. A test that parametrizes ``gripbench_case`` itself
(``@pytest.mark.parametrize("gripbench_case", [case("flask-linear")])``) keeps its own
values.
"""

from __future__ import annotations

from typing import Any

FIXTURE = "gripbench_case"


def pytest_generate_tests(metafunc: Any) -> None:
    """Parametrize every test asking for ``gripbench_case`` over the reference cases.

    Not a test that parametrizes ``gripbench_case`` with its own mark: pytest refuses a
    second parametrization of one argument, which aborted the collection.
    """
    if FIXTURE in metafunc.fixturenames and not _parametrized_by_the_test(metafunc):
        from gripbench.testing.cases import cases

        selected = cases()
        metafunc.parametrize(FIXTURE, selected, ids=[c.name for c in selected])


def _parametrized_by_the_test(metafunc: Any) -> bool:
    """Tell whether a ``parametrize`` mark of the test (or its class, module) names the case."""
    for mark in metafunc.definition.iter_markers("parametrize"):
        names = mark.args[0] if mark.args else mark.kwargs.get("argnames", ())
        if isinstance(names, str):
            names = [name.strip() for name in names.split(",")]
        if FIXTURE in names:
            return True
    return False
