"""Input validation: resolutions bounded before allocation, booleans refused, limits shown."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.scenarios import whirling_flask
from gripbench.validation import MAX_EDGES, show_beside


@pytest.fixture(scope="module")
def flask():
    return whirling_flask(model="elliptical").grasp


@pytest.mark.parametrize(("J", "K"), [(2**40, 1), (3, 2**40), (MAX_EDGES + 1, 1)])
def test_a_resolution_beyond_the_bound_is_an_input_error_not_a_memory_error(flask, J, K):
    with pytest.raises(gb.InputError, match=rf"must be <= {MAX_EDGES}, got {max(J, K)}"):
        gb.compile(flask, "primal_lp", J=J, K=K)


def test_the_edges_of_the_whole_grasp_are_bounded_before_they_are_built(flask):
    # each of J and K is within its bound, their product times m is not (6e6 edges)
    with pytest.raises(gb.InputError, match=r"3 contacts at J=400000, K=3 has 6000006 "
                                            r"linearization edges, more than 2000000"):
        gb.compile(flask, "primal_lp", J=400_000, K=3)
    with pytest.raises(gb.InputError, match="has 11999993 linearization edges"):
        gb.SoftFinger(0.5, 0.2, model="elliptical").edges(3, 1_999_999)


def test_a_resolution_within_the_bound_still_compiles(flask):
    assert flask.n_primitives(J=64, K=8) <= MAX_EDGES
    sol = gb.compile(flask, "primal_lp", J=64, K=8).solve([0.1, 0, -0.98, 0, -0.65, 0])
    assert sol.found


def test_a_friction_coefficient_just_above_the_limit_is_not_printed_as_the_limit():
    mu = float(np.nextafter(1e12, 2e12))
    with pytest.raises(gb.InputError) as info:
        gb.HardFinger(mu)
    text = str(info.value)
    assert text.startswith("mu must be <= 1e+12, got ")
    assert not text.endswith("got 1e+12")
    assert float(text.rsplit("got ", 1)[1]) == mu  # the number shown is the one refused


def test_show_beside_keeps_short_text_unless_it_reads_as_the_limit():
    assert show_beside(2e12, 1e12) == "2e+12"
    assert show_beside(1e12, 1e12) == "1e+12"
    assert show_beside(float(np.nextafter(0.0, 1.0)), 0.0) == "4.94066e-324"
    assert show_beside(float(np.nextafter(1e12, 2e12)), 1e12) == "1000000000000.0001"


def test_the_spin_scale_message_prints_the_floor_it_is_below(flask):
    with pytest.raises(gb.InputError) as info:
        gb.compile(flask, "socp", objective="norm2", spin_scale=1e-6)
    assert str(info.value).startswith(
        "spin_scale 1e-06 is below 1.6e-05 (1e-06 times the grasp's length scale 16)")


@pytest.mark.parametrize("mu", [np.True_, np.bool_(False), True, np.array(True)])
def test_a_boolean_friction_coefficient_is_an_input_error(mu):
    with pytest.raises(gb.InputError, match="mu must be a number"):
        gb.HardFinger(mu)
    with pytest.raises(gb.InputError, match="must be a number"):
        gb.SoftFinger(0.5, mu)


@pytest.mark.parametrize("normal", [np.array([True, False, False]), [True, False, False],
                                    [np.True_, 0.0, 0.0]])
def test_a_boolean_normal_is_an_input_error(normal):
    with pytest.raises(gb.InputError, match="not booleans"):
        gb.Contact((0, 0, 0), normal, model=gb.Frictionless())


def test_boolean_wrenches_are_input_errors(flask):
    problem = gb.compile(flask, "primal_lp", J=6, K=1)
    with pytest.raises(gb.InputError, match="not booleans"):
        problem.solve(np.array([True, False, True, False, False, False]))
    with pytest.raises(gb.InputError, match="not booleans"):
        problem.solve_many(np.ones((2, 6), dtype=bool))
