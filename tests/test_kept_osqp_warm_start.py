"""The kept OSQP model's warm start: extrapolated along the trajectory of wrenches."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.programs.qp.osqp_backend import (
    REACH,
    SPREAD,
    accuracy_settings,
    cold_settings,
    extrapolated_start,
)


@pytest.fixture(scope="module")
def flask():
    return gb.scenarios.whirling_flask("elliptical")


def _answer(w, x, y):
    return (np.asarray(w, dtype=float), np.asarray(x, dtype=float), np.asarray(y, dtype=float))


def test_extrapolation_is_the_optimum_while_the_active_set_stays(flask):
    # For a fixed active set the QP's (x, y) is linear in the equality's right-hand side, so
    # three wrenches on a line give the third answer from the first two. The step changes
    # a component that is not the wrench's largest, so the force unit (and so the
    # normalized line) stays the same.
    kept = gb.compile(flask.grasp, "qp", "osqp", J=16, K=4)  # OSQP at 1e-10
    w0 = flask.external_wrench(0.3)
    step = np.zeros(6)
    step[np.argsort(np.abs(w0[:3]))[0]] = 1e-4 * np.abs(w0[:3]).max()
    answers = []
    for k in range(3):
        assert kept.solve(w0 + k * step).found
        answers.append(kept._answers[-1])
    x, y = extrapolated_start(answers[0], answers[1], answers[2][0], kept.qp.n_equilibrium)
    np.testing.assert_allclose(x, answers[2][1], atol=1e-7 * np.abs(x).max())
    np.testing.assert_allclose(y, answers[2][2], atol=1e-6 * np.abs(y).max())
    # ...and a step twice as long extrapolates as far
    assert extrapolated_start(answers[0], answers[1], answers[1][0] + 2 * (answers[1][0]
                                                                           - answers[0][0]),
                              kept.qp.n_equilibrium) is not None


def test_along_a_line_the_extrapolated_start_is_solved_at_the_first_check(flask):
    # On the line of the test above every wrench from the third on starts at its optimum:
    # OSQP stops at its first termination check, where its own warm start (the last
    # answer) needs more.
    w0 = flask.external_wrench(0.3)
    step = np.zeros(6)
    step[np.argsort(np.abs(w0[:3]))[0]] = 1e-4 * np.abs(w0[:3]).max()
    line = w0 + np.arange(7)[:, None] * step
    iterations = {}
    for extrapolate in (True, False):
        kept = gb.compile(flask.grasp, "qp", "osqp", J=16, K=4, extrapolate=extrapolate)
        sols = kept.solve_many(line)
        assert all(s.found for s in sols)
        iterations[extrapolate] = [s.iterations for s in sols]
    check = kept._osqp.settings.check_termination
    assert all(i == check for i in iterations[True][2:]), iterations
    assert all(i > check for i in iterations[False][2:]), iterations


def test_extrapolation_only_when_the_wrench_continues_the_last_step():
    x0, x1 = np.array([1.0, 0.0]), np.array([2.0, 1.0])
    y0, y1 = np.array([5.0, 1.0, 4.0]), np.array([4.0, 2.0, 1.0])
    w0, w1 = np.zeros(6), np.r_[1.0, np.zeros(5)]
    before, last = _answer(w0, x0, y0), _answer(w1, x1, y1)
    x, y = extrapolated_start(before, last, np.r_[1.5, 0.1, np.zeros(4)], equalities=1)
    np.testing.assert_allclose(x, x1 + 0.5 * (x1 - x0))
    # the equality's multiplier keeps its sign (any), the facet rows' stay >= 0
    np.testing.assert_allclose(y, [3.5, 2.5, 0.0])
    for w, why in [(w1, "a repeat"), (np.r_[0.5, np.zeros(5)], "a turn back"),
                   (np.r_[1 + REACH + 0.1, np.zeros(5)], "beyond the reach"),
                   (np.r_[1.1, 0.1 * (SPREAD + 0.1) / np.sqrt(1 - SPREAD**2), 0, 0, 0, 0],
                    "off the line")]:
        assert extrapolated_start(before, last, w, equalities=1) is None, why
    assert extrapolated_start(before, _answer(w0, x1, y1), w1, equalities=1) is None


def test_extrapolated_warm_start_keeps_the_answers(flask):
    # Along consecutive wrenches the kept model starts from the extrapolation; the answers
    # are the same optimum as with OSQP's own warm start, within OSQP's accuracy, and a
    # jump (the first wrench again) starts from OSQP's last iterate.
    _, wrenches = flask.trajectory(n_points=300)
    run = np.vstack([wrenches[:12], wrenches[:1]])
    loose = accuracy_settings()
    sols = gb.compile(flask.grasp, "qp", "osqp", J=16, K=4, settings=loose).solve_many(run)
    plain = gb.compile(flask.grasp, "qp", "osqp", J=16, K=4, settings=loose,
                       extrapolate=False).solve_many(run)
    tight = gb.compile(flask.grasp, "qp", "qpsolvers", J=16, K=4,
                       solver="clarabel").solve_many(run)
    used = [s.extras["extrapolated"] for s in sols]
    # not the first two, not after a wrench that OSQP's own start solved (and polished) at
    # its first termination check, and not for the jump
    check = gb.compile(flask.grasp, "qp", "osqp")._osqp.settings.check_termination
    once = [s.iterations <= check and not s.extras["resolves"] and not s.extras["repaired"]
            for s in sols]
    expected = [False, False] + [not (once[i - 1] and not used[i - 1])
                                 for i in range(2, len(run) - 1)] + [False]
    assert used == expected, (used, once)
    assert any(used[2:-1]) and used[-2]  # the jump follows an extrapolated wrench
    assert not any(s.extras["extrapolated"] for s in plain)
    for a, b, c in zip(tight, sols, plain):
        assert a.found and b.found and c.found, (b.message, c.message)
        assert b.objective == pytest.approx(a.objective, rel=1e-3)
        assert c.objective == pytest.approx(a.objective, rel=1e-3)


def test_extrapolate_is_a_flag_and_needs_the_warm_start(flask):
    with pytest.raises(gb.InputError, match="extrapolate"):
        gb.compile(flask.grasp, "qp", "osqp", extrapolate="yes")
    assert gb.compile(flask.grasp, "qp", "osqp").extrapolate
    cold = gb.compile(flask.grasp, "qp", "osqp", settings=cold_settings())
    assert not cold.extrapolate
    _, wrenches = flask.trajectory(n_points=300)
    assert not any(s.extras["extrapolated"] for s in cold.solve_many(wrenches[:4]))
