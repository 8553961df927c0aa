"""Tests of gripbench.model.dynamics: closed forms, numeric integration, finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate
from scipy.spatial.transform import Rotation

from gripbench.errors import InputError
from gripbench.model.dynamics import RigidBody, solid_cone_inertia

G_DOWN = np.array([0.0, 0.0, -9.81])
ZERO = np.zeros(3)


def _cone_moments(mass: float, radius: float, height: float) -> tuple[float, float, float]:
    """Mass, I_xx and I_zz of a homogeneous cone about its mass centre, by quadrature.

    Cylindrical coordinates ``(s, theta, z)`` with the base at ``z = 0``; the mass centre at
    ``z = h/4`` is itself taken from the integration, not from the formula under test.
    """
    density = mass / (np.pi * radius**2 * height / 3.0)

    def integral(f) -> float:
        return integrate.tplquad(
            lambda s, th, z: density * f(s, th, z) * s,
            0.0, height, 0.0, 2 * np.pi, 0.0, lambda z, th: radius * (1.0 - z / height),
        )[0]

    m = integral(lambda s, th, z: 1.0)
    zc = integral(lambda s, th, z: z) / m
    i_xx = integral(lambda s, th, z: (s * np.sin(th)) ** 2 + (z - zc) ** 2)
    i_zz = integral(lambda s, th, z: s**2)
    return m, i_xx, i_zz


def test_cone_inertia_matches_numeric_integration():
    mass, radius, height = 2.0, 0.5, 1.5
    m, i_xx, i_zz = _cone_moments(mass, radius, height)
    assert m == pytest.approx(mass, rel=1e-8)
    expected = np.diag([i_xx, i_xx, i_zz])
    np.testing.assert_allclose(solid_cone_inertia(mass, radius, height), expected, rtol=1e-7)


def test_cone_inertia_about_apex_is_the_textbook_value():
    # Parallel axis to the apex (3 h / 4 away): I = 3/20 M r^2 + 3/5 M h^2, I_zz = 3/10 M r^2.
    mass, radius, height = 0.1, 0.04, 0.14
    inertia = solid_cone_inertia(mass, radius, height)
    apex = inertia[0, 0] + mass * (0.75 * height) ** 2
    assert apex == pytest.approx(3 / 20 * mass * radius**2 + 3 / 5 * mass * height**2)
    assert inertia[2, 2] == pytest.approx(3 / 10 * mass * radius**2)
    assert np.count_nonzero(inertia - np.diag(np.diag(inertia))) == 0


@pytest.mark.parametrize(
    "args", [(0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, np.nan), (True, 1.0, 1.0), ("x", 1, 1)]
)
def test_cone_inertia_rejects_bad_dimensions(args):
    with pytest.raises(InputError):
        solid_cone_inertia(*args)


@pytest.mark.parametrize(
    ("mass", "inertia"),
    [
        (0.0, np.eye(3)),
        (-1.0, np.eye(3)),
        (np.inf, np.eye(3)),
        (1.0, np.eye(2)),
        (1.0, [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]),  # not symmetric
        (1.0, np.diag([1.0, 1.0, -1.0])),  # not positive definite
        (1.0, np.zeros((3, 3))),
        (1.0, np.diag([1.0, np.nan, 1.0])),
    ],
)
def test_rigid_body_rejects_bad_mass_properties(mass, inertia):
    with pytest.raises(InputError):
        RigidBody(mass, inertia)


def test_at_rest_only_weight_is_supported():
    body = RigidBody(0.7, np.diag([1.0, 2.0, 3.0]))
    R = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    w = body.required_wrench(R, ZERO, ZERO, ZERO, ZERO, gravity=G_DOWN)
    np.testing.assert_allclose(w[:3], 0.7 * R.T @ [0.0, 0.0, 9.81], atol=1e-12)
    np.testing.assert_allclose(w[3:], 0.0, atol=1e-12)
    assert np.linalg.norm(w[:3]) == pytest.approx(0.7 * 9.81)


def test_steady_spin_about_a_principal_axis_needs_no_torque():
    Q = Rotation.from_rotvec([0.4, 0.2, -0.7]).as_matrix()
    inertia = Q @ np.diag([1.0, 2.0, 3.0]) @ Q.T  # principal axes are the columns of Q
    body = RigidBody(1.0, inertia)
    for k in range(3):
        w = body.required_wrench(np.eye(3), 5.0 * Q[:, k], ZERO, ZERO, ZERO, gravity=ZERO)
        np.testing.assert_allclose(w, 0.0, atol=1e-12)
    # Off a principal axis the gyroscopic torque omega x I omega does not vanish.
    omega = 5.0 * (Q[:, 0] + Q[:, 2]) / np.sqrt(2)
    w = body.required_wrench(np.eye(3), omega, ZERO, ZERO, ZERO, gravity=ZERO)
    np.testing.assert_allclose(w[3:], np.cross(omega, inertia @ omega), atol=1e-12)
    assert np.linalg.norm(w[3:]) > 1.0


def test_uniform_circular_motion_needs_centripetal_force():
    # Body frame turning with the circle: x_b radial outwards, y_b along the velocity.
    mass, radius, rate = 0.3, 0.5, 4.0
    body = RigidBody(mass, np.eye(3))
    for t in (0.0, 0.37, 1.2):
        R = Rotation.from_rotvec([0.0, 0.0, rate * t]).as_matrix()
        w = body.required_wrench(
            R, [0.0, 0.0, rate], ZERO, [0.0, radius * rate, 0.0], ZERO, gravity=ZERO
        )
        np.testing.assert_allclose(w, [-mass * radius * rate**2, 0, 0, 0, 0, 0], atol=1e-12)


def _motion(t):
    """Return an arbitrary smooth motion: orientation and mass-centre position at time(s) t."""
    t = np.asarray(t, dtype=float)
    rotvec = np.stack([np.sin(1.3 * t), 0.5 * t**2, np.cos(0.7 * t) - 1.0], axis=-1)
    R = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix().reshape(*t.shape, 3, 3)
    p = np.stack([np.cos(2 * t), t**3, np.sin(t)], axis=-1)
    return R, p


def _vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def _body_twist_fd(t, h=1e-5):
    (R, _), (Rp, pp), (Rm, pm) = _motion(t), _motion(t + h), _motion(t - h)
    omega_b = _vee(R.T @ (Rp - Rm) / (2 * h))
    v_b = R.T @ (pp - pm) / (2 * h)
    return omega_b, v_b


def test_newton_euler_matches_world_frame_momentum_rates():
    """F = R^T d(M p')/dt - M R^T g and tau = R^T dL/dt, L = R I R^T omega_world."""
    mass = 0.4
    inertia = np.array([[2.0, 0.3, -0.1], [0.3, 1.5, 0.2], [-0.1, 0.2, 1.0]])
    body = RigidBody(mass, inertia)
    t, h = 0.8, 1e-4

    omega_b, v_b = _body_twist_fd(t)
    (wp, vp), (wm, vm) = _body_twist_fd(t + h), _body_twist_fd(t - h)
    R, _ = _motion(t)
    wrench = body.required_wrench(
        R, omega_b, (wp - wm) / (2 * h), v_b, (vp - vm) / (2 * h), gravity=G_DOWN
    )

    p_ddot = (_motion(t + h)[1] - 2 * _motion(t)[1] + _motion(t - h)[1]) / h**2
    np.testing.assert_allclose(wrench[:3], mass * R.T @ (p_ddot - G_DOWN), rtol=1e-5, atol=1e-6)

    def momentum(s):
        Rs, _ = _motion(s)
        return Rs @ inertia @ _body_twist_fd(s)[0]

    dL = (momentum(t + h) - momentum(t - h)) / (2 * h)
    np.testing.assert_allclose(wrench[3:], R.T @ dL, rtol=1e-5, atol=1e-6)


def test_batched_inputs_match_one_at_a_time():
    rng = np.random.default_rng(3)
    body = RigidBody(1.5, np.diag([1.0, 2.0, 2.5]))
    R = Rotation.random(5, random_state=4).as_matrix()
    w, dw, v, dv = rng.normal(size=(4, 5, 3))
    batched = body.required_wrench(R, w, dw, v, dv)
    assert batched.shape == (5, 6)
    for k in range(5):
        np.testing.assert_allclose(batched[k], body.required_wrench(R[k], w[k], dw[k], v[k], dv[k]))
    # A single vector broadcasts against a batch of rotations.
    np.testing.assert_allclose(body.required_wrench(R, w[0], dw[0], v[0], dv[0])[2],
                               body.required_wrench(R[2], w[0], dw[0], v[0], dv[0]))


@pytest.mark.parametrize(
    "override",
    [
        {"rotation": np.diag([1.0, 1.0, -1.0])},  # improper
        {"rotation": 1.01 * np.eye(3)},  # not orthogonal
        {"rotation": np.eye(2)},
        {"omega_b": [1.0, 2.0]},
        {"v_b": [np.nan, 0.0, 0.0]},
        {"dv_b": np.zeros((4, 3)), "rotation": np.stack([np.eye(3)] * 5)},  # no broadcast
        {"gravity": [0.0, -9.81]},
        {"domega_b": "fast"},
    ],
)
def test_required_wrench_rejects_bad_inputs(override):
    body = RigidBody(1.0, np.eye(3))
    args = {"rotation": np.eye(3), "omega_b": ZERO, "domega_b": ZERO, "v_b": ZERO, "dv_b": ZERO}
    args.update(override)
    with pytest.raises(InputError):
        body.required_wrench(**args)


def test_required_wrench_errors_name_the_batch_shape():
    body = RigidBody(1.0, np.eye(3))
    shape = r"rotation must have shape \(\.\.\., 3, 3\), got shape \(2, 2\)"
    with pytest.raises(InputError, match=shape):
        body.required_wrench(np.eye(2), ZERO, ZERO, ZERO, ZERO)
    with pytest.raises(InputError, match=r"v_b must be finite"):
        body.required_wrench(np.eye(3), ZERO, ZERO, [np.nan, 0.0, 0.0], ZERO)


def test_rigid_body_is_immutable():
    body = RigidBody(1.0, np.eye(3))
    with pytest.raises(ValueError, match="read-only"):
        body.inertia[0, 0] = 2.0
