"""PyBullet contacts imported as gripbench grasps (real PyBullet, no mocks)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import gripbench as gb
from gripbench.sim import from_pybullet

pb = pytest.importorskip("pybullet")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pybullet_hold.py"
BULLET_ACCURACY = 1e-5
"""Relative residual a settled PyBullet hold meets (200 solver iterations)."""


def _example():
    spec = importlib.util.spec_from_file_location("pybullet_hold_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def client():
    cid = pb.connect(pb.DIRECT)
    yield cid
    pb.disconnect(cid)


@pytest.mark.parametrize("grip", [2.0, 5.0, 10.0])
def test_a_settled_cone_friction_hold_balances_in_its_cones_above_the_optimum(grip):
    sim = _example().run_hold(grip)
    assert sim.m == 3 and sim.source == "pybullet"
    assert all(c.model == gb.HardFinger(1.0) for c in sim.grasp.contacts)
    assert np.all(sim.forces[:, 3] == 0)
    assert any("no torsional moment" in note for note in sim.notes)
    check = sim.check(objectives=("sum_normal", "max_normal"))
    assert check.force_residual_rel < BULLET_ACCURACY
    assert check.torque_residual_rel < BULLET_ACCURACY
    assert np.all(check.cone_violation <= 1e-9 * check.total_normal_force)
    assert check.ok
    for name in ("sum_normal", "max_normal"):
        assert check.given[name] >= check.optimal[name] * (1 - 1e-7), name
    assert check.total_normal_force == pytest.approx(3 * grip, rel=0.05)
    # the weight of the ball (0.1 kg) in the object frame
    np.testing.assert_allclose(sim.rotation @ sim.w_ext[:3], [0, 0, -0.981], atol=1e-6)


def test_the_pair_friction_is_bullets_product_of_the_two_bodies():
    sim = _example().run_hold(5.0, mu=0.4)
    assert all(c.model == gb.HardFinger(0.4) for c in sim.grasp.contacts)  # 1.0 x 0.4


def test_on_bullets_pyramid_a_slipping_hold_violates_the_cone_and_check_forces_says_so():
    sim = _example().run_hold(1.0, cone_friction=False, twist=0.2)
    assert any("enableConeFriction off" in note for note in sim.notes)
    check = sim.check()
    assert not check.ok and check.violating == (0, 1, 2)
    assert np.all(check.friction_margin < 0)
    ratio = np.hypot(sim.forces[:, 1], sim.forces[:, 2]) / sim.forces[:, 0]
    assert np.all(ratio > 1.0 + 1e-3) and np.all(ratio <= np.sqrt(2) * (1 + 1e-9))
    assert "outside its cone" in str(check)
    # the same twist with cone friction stays inside the cone
    cone = _example().run_hold(1.0, cone_friction=True, twist=0.2).check()
    assert np.all(cone.cone_violation <= 1e-6 * cone.total_normal_force)


def test_a_pushed_object_balances_with_its_measured_acceleration(client):
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setPhysicsEngineParameter(enableConeFriction=1, numSolverIterations=200,
                                 physicsClientId=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    box = pb.createMultiBody(
        1.0, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.05, 0.04, 0.03],
                                     physicsClientId=client),
        basePosition=[0, 0, 0.03], physicsClientId=client)
    pb.changeDynamics(box, -1, lateralFriction=0.3, linearDamping=0, angularDamping=0,
                      physicsClientId=client)
    push = [6.0, 2.0, 0.0]
    for _ in range(60):
        pos, _orn = pb.getBasePositionAndOrientation(box, physicsClientId=client)
        pb.applyExternalForce(box, -1, push, pos, pb.WORLD_FRAME, physicsClientId=client)
        before = pb.getBaseVelocity(box, physicsClientId=client)
        pb.stepSimulation(physicsClientId=client)
    sim = from_pybullet(box, client=client, velocity_before=before, applied=(push, [0, 0, 0]),
                        cone_friction=True)
    assert {p.split(":")[0] for p in sim.partners} == {str(plane)}
    inertial = sim.rotation @ sim.w_ext[:3] - (np.array([0, 0, -9.81]) + push)
    assert np.linalg.norm(inertial) > 1.0  # it accelerates: friction 0.3 g < the push
    check = sim.check()
    assert check.force_residual_rel < BULLET_ACCURACY
    static = from_pybullet(box, client=client, applied=(push, [0, 0, 0]))
    assert static.check().force_residual_rel > 0.1  # without the acceleration it does not
    assert any("acceleration is taken as zero" in note for note in static.notes)


def test_unknown_bodies_bodies_without_contacts_and_jointed_bodies_are_input_errors(client):
    ball = pb.createMultiBody(0.1, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.03,
                                                            physicsClientId=client),
                              basePosition=[0, 0, 1], physicsClientId=client)
    with pytest.raises(gb.InputError, match="no body 99"):
        from_pybullet(99, client=client)
    with pytest.raises(gb.InputError, match="body unique id"):
        from_pybullet("ball", client=client)
    pb.stepSimulation(physicsClientId=client)
    with pytest.raises(gb.InputError, match="no active contacts"):
        from_pybullet(ball, client=client)
    finger = pb.createMultiBody(
        0, -1, -1, linkMasses=[0.1], linkCollisionShapeIndices=[-1],
        linkVisualShapeIndices=[-1], linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
        linkParentIndices=[0], linkJointTypes=[pb.JOINT_PRISMATIC], linkJointAxis=[[1, 0, 0]],
        physicsClientId=client)
    with pytest.raises(gb.InputError, match="has joints"):
        from_pybullet(finger, client=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    with pytest.raises(gb.InputError, match="static"):
        from_pybullet(plane, client=client)
    with pytest.raises(gb.InputError, match="not connected"):
        from_pybullet(ball, client=client + 1000)


def test_contacts_between_two_other_bodies_are_ignored_and_excluded_ones_join_w_ext(client):
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setPhysicsEngineParameter(enableConeFriction=1, numSolverIterations=200,
                                 physicsClientId=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05],
                                    physicsClientId=client)
    lower = pb.createMultiBody(1.0, shape, basePosition=[0, 0, 0.05], physicsClientId=client)
    upper = pb.createMultiBody(1.0, shape, basePosition=[0, 0, 0.15], physicsClientId=client)
    other = pb.createMultiBody(1.0, shape, basePosition=[1, 0, 0.05], physicsClientId=client)
    for _ in range(240):
        before = {b: pb.getBaseVelocity(b, physicsClientId=client) for b in (lower, upper)}
        pb.stepSimulation(physicsClientId=client)
    sim = from_pybullet(upper, client=client, velocity_before=before[upper])
    assert {p.split(":")[0] for p in sim.partners} == {str(lower)}  # not the plane, not `other`
    # a box on a box: Bullet's four contact points report lateral friction that cancels to
    # about 1e-4 of the weight only (the spheres of the holds above balance to 1e-8)
    assert sim.check().force_residual_rel < 1e-3
    both = from_pybullet(lower, client=client, exclude=(plane,), velocity_before=before[lower])
    assert {p.split(":")[0] for p in both.partners} == {str(upper)}
    assert both.check().force_residual_rel < 1e-3
    assert any("excluded" in note for note in both.notes)
    alone = from_pybullet(other, client=client)
    assert {p.split(":")[0] for p in alone.partners} == {str(plane)}


def test_bad_options_are_input_errors_and_arrays_are_accepted_as_pairs(client):
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    ball = pb.createMultiBody(0.1, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.03,
                                                            physicsClientId=client),
                              basePosition=[0, 0, 0.03], physicsClientId=client)
    before = pb.getBaseVelocity(ball, physicsClientId=client)
    pb.stepSimulation(physicsClientId=client)
    for options, match in (
        ({"exclude": ("plane",)}, "body ids"),
        ({"exclude": 5}, "exclude"),
        ({"exclude": (plane + 50,)}, "no body"),
        ({"dt": "a", "velocity_before": before}, "dt"),
        ({"dt": -1.0, "velocity_before": before}, "dt"),
        ({"client": "x"}, "client"),
        ({"velocity_before": np.zeros((3, 3))}, "pair"),
    ):
        with pytest.raises(gb.InputError, match=match):
            from_pybullet(ball, **({"client": client} | options))
    # a (2, 3) array is a pair (linear, angular), like the tuple getBaseVelocity returns
    as_tuple = from_pybullet(ball, client=client, velocity_before=before, applied=([0, 0, 0],
                                                                                   [0, 0, 0]))
    as_array = from_pybullet(ball, client=client, velocity_before=np.array(before),
                             applied=np.zeros((2, 3)))
    np.testing.assert_array_equal(as_array.w_ext, as_tuple.w_ext)
    # exclude takes one id as well as several
    with pytest.raises(gb.InputError, match="no active contacts"):
        from_pybullet(ball, client=client, exclude=plane)


@pytest.mark.parametrize("on_object", [True, False])
@pytest.mark.parametrize("kind", ["spinningFriction", "rollingFriction"])
def test_spinning_or_rolling_friction_of_either_body_is_noted(client, kind, on_object):
    """Bullet combines them as ``s_a mu_b + s_b mu_a``: one body having it is enough."""
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    ball = pb.createMultiBody(0.1, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.03,
                                                            physicsClientId=client),
                              basePosition=[0, 0, 0.03], physicsClientId=client)
    pb.stepSimulation(physicsClientId=client)
    plain = from_pybullet(ball, client=client)
    word = kind.removesuffix("Friction")
    assert not any(f"{word} friction is on" in note for note in plain.notes)
    pb.changeDynamics(ball if on_object else plane, -1, **{kind: 0.01}, physicsClientId=client)
    pb.stepSimulation(physicsClientId=client)
    sim = from_pybullet(ball, client=client)
    assert any(f"{word} friction is on" in note for note in sim.notes), sim.notes


def test_a_sliding_spinning_ball_balances_about_the_pose_its_contacts_were_found_at(client):
    """The lever arms are those of the pose where Bullet found the contacts.

    Bullet finds the contacts, solves, then moves the body: taking the pose after the step
    put the torque off by 0.18 of its scale.
    """
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setPhysicsEngineParameter(enableConeFriction=1, numSolverIterations=300,
                                 physicsClientId=client)
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    pb.changeDynamics(plane, -1, lateralFriction=0.3, physicsClientId=client)
    ball = pb.createMultiBody(0.7, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.03,
                                                            physicsClientId=client),
                              basePosition=[0, 0, 0.03], physicsClientId=client)
    pb.changeDynamics(ball, -1, linearDamping=0, angularDamping=0, physicsClientId=client)
    pb.resetBaseVelocity(ball, [0.5, 0.2, 0], [0, 0, 3.0], physicsClientId=client)
    for _ in range(30):
        before = pb.getBaseVelocity(ball, physicsClientId=client)
        pb.stepSimulation(physicsClientId=client)
    speed = np.linalg.norm(pb.getBaseVelocity(ball, physicsClientId=client)[0])
    assert speed > 0.1  # still sliding
    check = from_pybullet(ball, client=client, velocity_before=before, cone_friction=True).check()
    assert check.force_residual_rel < BULLET_ACCURACY
    assert check.torque_residual_rel < BULLET_ACCURACY
    assert check.ok
