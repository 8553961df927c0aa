"""gripbench's pytest plugin, run by pytest itself (pytester) on small test files."""

from __future__ import annotations

import pytest

pytest_plugins = ["pytester"]

OWN_VALUES = '''
import pytest
from gripbench.testing import case


@pytest.mark.parametrize("gripbench_case", [case("pure-force-square")], ids=["mine"])
def test_one(gripbench_case):
    assert gripbench_case.name == "pure-force-square"


@pytest.mark.parametrize(("gripbench_case", "n"), [(case("flask-linear"), 8)])
def test_two(gripbench_case, n):
    assert len(gripbench_case.wrenches) == n


@pytest.mark.parametrize("x, gripbench_case", [(1, case("flask-elliptical"))])
def test_three(x, gripbench_case):
    assert gripbench_case.name == "flask-elliptical"


@pytest.mark.parametrize(argnames="gripbench_case", argvalues=[case("random-hard")])
def test_keywords(gripbench_case):
    assert gripbench_case.name == "random-hard"


def test_every(gripbench_case):
    assert gripbench_case.grasp.m >= 3
'''


@pytest.mark.slow
def test_a_test_parametrizing_the_case_itself_keeps_its_values(pytester):
    pytester.makepyfile(test_own=OWN_VALUES)
    result = pytester.runpytest_subprocess("-q", "-p", "no:cacheprovider")
    from gripbench.testing import cases

    result.assert_outcomes(passed=4 + len(cases()))
    assert result.ret == 0


def test_every_case_is_an_id_of_a_test_asking_for_it(pytester):
    pytester.makepyfile(test_ids="def test_x(gripbench_case):\n    pass\n")
    result = pytester.runpytest_subprocess("--collect-only", "-q", "-p", "no:cacheprovider")
    result.stdout.fnmatch_lines(["*test_x?flask-linear?*", "*test_x?unbalanceable-square?*"])
