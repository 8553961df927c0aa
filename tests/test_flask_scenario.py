"""Tests of the whirling-flask scenario (paper section 4) and of the Fig. 3 reproduction."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import linprog

from gripbench import SoftFinger
from gripbench.errors import InputError
from gripbench.scenarios import WhirlingFlask, whirling_flask
from gripbench.study_commands import reproduce_fig3

# The paper's printed contact matrices (section 4).
G1 = [[-1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, -105, -1], [-105, -16, 0, 0],
      [0, 0, 16, 0]]
G2 = [[0.50, 0, 0.87, 0], [0.87, 0, -0.50, 0], [0, 1, 0, 0], [-90.93, -13.86, 52.50, 0.50],
      [52.50, 8.0, 90.93, 0.87], [0, 0, 16.0, 0]]
G3 = [[0.50, 0, -0.87, 0], [-0.87, 0, -0.50, 0], [0, 1, 0, 0], [90.93, 13.86, 52.50, 0.50],
      [52.50, 8.0, -90.93, -0.87], [0, 0, 16.0, 0]]

TIMES = np.array([0.0, 0.11, 0.5, 1.37, 2.2, 2.95])
PHI, A, OMEGA, SPIN, MASS, G = np.pi / 12, 0.12, 2 * np.pi, 2 * np.pi / 3, 0.1, 9.8


@pytest.fixture(scope="module")
def flask() -> WhirlingFlask:
    return whirling_flask()


def _rz(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _ry(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def test_contact_matrices_are_the_printed_ones(flask):
    for got, printed in zip(flask.grasp.contact_matrices(), (G1, G2, G3)):
        np.testing.assert_allclose(got, printed, rtol=0, atol=0.006)


def test_36_primitive_wrenches_at_j10_k1(flask):
    assert flask.grasp.primitive_wrenches(J=10, K=1).shape == (6, 36)


@pytest.mark.parametrize("model", ["linear", "elliptical"])
def test_contacts_are_soft_fingers(model):
    grasp = whirling_flask(model=model).grasp
    assert grasp.m == 3
    assert all(c.model == SoftFinger(0.2, 0.4, model) for c in grasp.contacts)


def test_rotation_is_the_documented_product(flask):
    for t in TIMES:
        expected = _rz(OMEGA * t) @ _ry(-PHI) @ _rz(-SPIN * t)
        np.testing.assert_allclose(flask.rotation(t), expected, atol=1e-14)


def test_axis_is_minus_the_papers_w2_and_mass_centre_circles(flask):
    q1 = OMEGA * TIMES
    w2 = np.column_stack([np.sin(PHI) * np.cos(q1), np.sin(PHI) * np.sin(q1),
                          np.full_like(q1, -np.cos(PHI))])
    np.testing.assert_allclose(flask.axis(TIMES), -w2, atol=1e-14)
    p = flask.mass_centre(TIMES)
    np.testing.assert_allclose(p[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), A * np.sin(PHI), rtol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(p - flask.pivot, axis=1), A, rtol=1e-13)


def _fd(f, t, h=1e-5):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("t", TIMES)
def test_twist_matches_finite_differences(flask, t):
    R = flask.rotation(t)
    omega_b, v_b = flask.body_velocity(t)
    np.testing.assert_allclose(omega_b, _vee(R.T @ _fd(flask.rotation, t)), atol=1e-8)
    np.testing.assert_allclose(v_b, R.T @ _fd(flask.mass_centre, t), atol=1e-9)


@pytest.mark.parametrize("t", TIMES)
def test_accelerations_match_finite_differences(flask, t):
    domega_b, dv_b = flask.body_acceleration(t)
    np.testing.assert_allclose(domega_b, _fd(lambda s: flask.body_velocity(s)[0], t), atol=1e-7)
    np.testing.assert_allclose(dv_b, _fd(lambda s: flask.body_velocity(s)[1], t), atol=1e-8)


@pytest.mark.parametrize("t", TIMES)
def test_required_force_is_mass_times_world_acceleration_plus_weight(flask, t):
    h = 1e-4
    p = flask.mass_centre
    p_ddot = (p(t + h) - 2 * p(t) + p(t - h)) / h**2
    expected = MASS * flask.rotation(t).T @ (p_ddot + np.array([0.0, 0.0, G]))
    np.testing.assert_allclose(flask.required_wrench(t)[:3], expected, atol=1e-7)


@pytest.mark.parametrize("t", TIMES)
def test_required_torque_is_rate_of_angular_momentum(flask, t):
    def momentum(s):  # world-frame angular momentum about the mass centre, kg m^2/s
        R = flask.rotation(s)
        return R @ flask.inertia @ flask.body_velocity(s)[0]

    expected_nmm = 1000.0 * flask.rotation(t).T @ _fd(momentum, t)
    np.testing.assert_allclose(flask.required_wrench(t)[3:], expected_nmm, atol=1e-6)


def test_force_magnitude_is_weight_and_centripetal_force(flask):
    times, w = flask.trajectory(50)
    centripetal = MASS * A * np.sin(PHI) * OMEGA**2
    expected = np.hypot(MASS * G, centripetal)
    np.testing.assert_allclose(np.linalg.norm(w[:, :3], axis=1), expected, rtol=1e-12)
    np.testing.assert_allclose(w, -flask.required_wrench(times))


def test_without_whirl_only_the_weight_remains():
    still = whirling_flask(whirl_rate=0.0)
    for t in TIMES:
        up = still.rotation(t).T @ [0.0, 0.0, 1.0]
        np.testing.assert_allclose(still.external_wrench(t), [*(-MASS * G * up), 0, 0, 0],
                                   atol=1e-12)


def test_period_is_three_seconds(flask):
    assert flask.period == pytest.approx(3.0)
    np.testing.assert_allclose(flask.external_wrench(TIMES + 3.0), flask.external_wrench(TIMES),
                               atol=1e-12)
    # ... and not shorter: one or one and a half seconds later the wrench differs.
    for shift in (1.0, 1.5):
        gap = np.abs(flask.external_wrench(TIMES + shift) - flask.external_wrench(TIMES)).max()
        assert gap > 0.05


def test_trajectory_spans_one_period(flask):
    times, wrenches = flask.trajectory(31)
    assert times.shape == (31,) and wrenches.shape == (31, 6)
    assert times[0] == 0.0 and times[-1] == pytest.approx(3.0)
    np.testing.assert_allclose(wrenches[0], wrenches[-1], atol=1e-12)


def test_time_shapes(flask):
    assert flask.external_wrench(0.5).shape == (6,)
    assert flask.external_wrench([0.1, 0.2]).shape == (2, 6)
    assert flask.external_wrench(np.zeros((2, 3))).shape == (2, 3, 6)
    assert flask.rotation(0.5).shape == (3, 3)


def test_default_inertia_is_the_solid_cone(flask):
    np.testing.assert_allclose(flask.inertia, np.diag([9.75e-5, 9.75e-5, 4.8e-5]), rtol=1e-12)


def test_custom_inertia_is_used():
    inertia = np.array([[2e-4, 1e-5, 0.0], [1e-5, 1e-4, 0.0], [0.0, 0.0, 5e-5]])
    custom = whirling_flask(inertia=inertia)
    t = 0.7
    omega, _ = custom.body_velocity(t)
    domega, _ = custom.body_acceleration(t)
    expected = 1000.0 * (inertia @ domega + np.cross(omega, inertia @ omega))
    np.testing.assert_allclose(custom.required_wrench(t)[3:], expected, rtol=1e-12)
    assert not np.allclose(custom.required_wrench(t)[3:], whirling_flask().required_wrench(t)[3:])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"model": "quadratic"},
        {"mu": -0.2},
        {"mu_s": np.nan},
        {"inertia": np.diag([97.5, 97.5, 48.0])},  # kg mm^2 passed as kg m^2
        {"inertia": np.eye(2)},
        {"inertia": [[1e-4, 1e-5, 0], [0, 1e-4, 0], [0, 0, 1e-4]]},
        {"mass": 0.0},
        {"a": -0.1},
        {"spin_rate": 0.0},
        {"phi": np.inf},
    ],
)
def test_bad_scenario_parameters_raise(kwargs):
    with pytest.raises(InputError):
        whirling_flask(**kwargs)


@pytest.mark.parametrize("n_points", [1, 2.5, True])
def test_bad_trajectory_length_raises(flask, n_points):
    with pytest.raises(InputError):
        flask.trajectory(n_points)


def test_non_finite_time_raises(flask):
    with pytest.raises(InputError):
        flask.external_wrench([0.0, np.nan])


def _friction_lower_bound(w_ext: np.ndarray, mu: float = 0.2, radius_mm: float = 16.0):
    """Compute a lower bound on the sum of normal forces that balance ``w_ext``.

    With o_i = z_b and horizontal n_i, t_i, the fingers' z_b force is sum f_o,i and their
    torque about z_b is radius * sum f_t,i (no other column reaches it). Both come from the
    tangential vectors (f_o, f_t) with ||(f_o, f_t)|| <= mu f_n, so
    sum f_n >= ||(F_z, tau_z / radius)|| / mu for the exact cones and the inscribed
    linearizations alike.
    """
    return np.hypot(w_ext[:, 2], w_ext[:, 5] / radius_mm) / mu


@pytest.mark.slow
def test_reproduce_fig3_writes_a_plausible_table_and_a_png(flask, tmp_path):
    n = 20
    every = reproduce_fig3(tmp_path / "out", ("linear",), n_points=n)
    assert set(every) == {"linear"}
    paths = every["linear"]
    assert set(paths) == {"csv", "png"}
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "fig3" in json.loads((tmp_path / "out" / "manifest.json").read_text())["studies"]

    both = pd.read_csv(paths["csv"])
    assert list(both.columns) == ["model", "formulation", "J", "K", "t", "contact", "f_n",
                                  "f_o", "f_t", "f_s", "total_normal_force", "found"]
    assert set(both["model"]) == {"linear"}
    assert set(both["formulation"]) == {"polar_lp", "socp"}  # the LP and the exact overlay
    exact = both[both["formulation"] == "socp"]
    frame = both[both["formulation"] == "polar_lp"]
    assert len(frame) == 3 * n and frame["found"].all()
    # the exact SOCP optimum is never above the LP's (inscribed cones)
    lp_total = frame.groupby("t")["total_normal_force"].first().to_numpy()
    ex_total = exact.groupby("t")["total_normal_force"].first().to_numpy()
    assert np.all(ex_total <= lp_total * (1 + 1e-7))
    assert sorted(frame["contact"].unique()) == [1, 2, 3]

    times, w_ext = flask.trajectory(n)
    by_time = frame.groupby("t", sort=True)
    np.testing.assert_allclose(by_time["t"].first().to_numpy(), times)
    total = by_time["total_normal_force"].first().to_numpy()
    np.testing.assert_allclose(total, by_time["f_n"].sum().to_numpy(), rtol=1e-9)
    assert np.all(total >= _friction_lower_bound(w_ext) * (1 - 1e-9))
    assert total.min() > 0.98 / 0.2  # the bound is ~4.9 N here: mostly the weight along z_b

    forces = frame[["f_n", "f_o", "f_t", "f_s"]].to_numpy().reshape(n, 3, 4)
    for f, w in zip(forces, w_ext):
        np.testing.assert_allclose(flask.grasp.wrench(f), -w, atol=1e-6)

    # Independent optimum: min sum(lambda) s.t. W lambda = -w_ext, lambda >= 0 (sum f_n).
    W = flask.grasp.primitive_wrenches(J=10, K=1)
    for k in (0, 7, 13):
        ref = linprog(np.ones(W.shape[1]), A_eq=W, b_eq=-w_ext[k], bounds=(0, None),
                      method="highs")
        assert ref.status == 0
        assert total[k] == pytest.approx(ref.fun, rel=1e-6)


def test_smoothness_measures_steps_and_total_variation():
    from gripbench.studies.fig3 import smoothness

    t = np.repeat([0.0, 1.0, 2.0], 2)
    frame = pd.DataFrame({
        "model": "linear", "formulation": "polar_lp", "t": t, "contact": [1, 2] * 3,
        # contact 1 steps (3, 4, 0) then nothing; contact 2 moves 1 N along f_o twice
        "f_n": [0.0, 1.0, 3.0, 1.0, 3.0, 1.0], "f_o": [0.0, 0.0, 4.0, 1.0, 4.0, 2.0],
        "f_t": 0.0, "f_s": [0.0, 0.0, 2.0, 0.0, 2.0, 0.0],
        "total_normal_force": np.repeat([1.0, 4.0, 4.0], 2),
    })
    row = smoothness(frame).iloc[0]
    assert row.largest_step_N == pytest.approx(5.0)
    assert row.total_variation_N == pytest.approx(5.0 + 2.0)
    assert row.largest_spin_step_Nmm == pytest.approx(2.0)
    assert row.largest_total_step_N == pytest.approx(3.0)
    assert row.points == 3
