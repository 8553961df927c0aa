"""A PyBullet hold: three sphere fingertips on prismatic joints hold a ball against gravity.

Run with ``enableConeFriction`` (Bullet's circular friction cone), the ball's contacts are
imported with :func:`gripbench.sim.from_pybullet` and checked (``gb.check_forces``). A second
run without cone friction (Bullet's default pyramid, each lateral direction clamped apart)
twists the ball until it slips: ``check_forces`` reports the contacts whose friction lies
outside the circular cone, by up to sqrt(2) (``docs/simulators.md``)::

    python examples/pybullet_hold.py            # grip force 5 N per finger
    python examples/pybullet_hold.py 2 5 10     # several grip forces: the squeeze ratio
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

import gripbench as gb
from gripbench.sim import SimGrasp, from_pybullet


def build_scene(pb: Any, client: int, *, cone_friction: bool,
                mu: float = 1.0) -> tuple[int, list[int]]:
    """Create the ball and three fingers in ``client``; return their body ids."""
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setPhysicsEngineParameter(enableConeFriction=int(cone_friction), fixedTimeStep=1 / 240,
                                 numSolverIterations=200, physicsClientId=client)
    ball_shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.03, physicsClientId=client)
    ball = pb.createMultiBody(0.1, ball_shape, basePosition=[0, 0, 0.1], physicsClientId=client)
    # no velocity damping (Bullet's default is 0.04, which PyBullet does not report): the
    # imported w_ext then holds every force on the ball, also while it moves
    pb.changeDynamics(ball, -1, lateralFriction=1.0, linearDamping=0, angularDamping=0,
                      physicsClientId=client)
    fingers = []
    for k in range(3):
        a = 2 * np.pi * k / 3
        tip = pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.01, physicsClientId=client)
        finger = pb.createMultiBody(
            0, -1, -1, basePosition=[0.045 * np.cos(a), 0.045 * np.sin(a), 0.1],
            linkMasses=[0.02], linkCollisionShapeIndices=[tip], linkVisualShapeIndices=[-1],
            linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[pb.JOINT_PRISMATIC], linkJointAxis=[[-np.cos(a), -np.sin(a), 0]],
            physicsClientId=client)
        pb.setJointMotorControl2(finger, 0, pb.VELOCITY_CONTROL, force=0, physicsClientId=client)
        pb.changeDynamics(finger, 0, lateralFriction=mu, physicsClientId=client)
        fingers.append(finger)
    return ball, fingers


def run_hold(grip: float = 5.0, *, cone_friction: bool = True, twist: float = 0.0,
             steps: int = 600, twist_steps: int = 3, mu: float = 1.0) -> SimGrasp:
    """Simulate the hold (``grip`` N per finger) and import it.

    With ``twist``, a torque (N m) about the vertical turns the ball in the last
    ``twist_steps`` steps (few: Bullet caps a body's speed at 100 rad/s).
    """
    import pybullet as pb

    client = pb.connect(pb.DIRECT)
    try:
        ball, fingers = build_scene(pb, client, cone_friction=cone_friction, mu=mu)
        torque = [0.0, 0.0, 0.0]
        for step in range(steps):
            if step == steps - twist_steps:
                torque = [0.0, 0.0, twist]
            for finger in fingers:
                pb.setJointMotorControl2(finger, 0, pb.TORQUE_CONTROL, force=grip,
                                         physicsClientId=client)
            if torque[2]:
                pb.applyExternalTorque(ball, -1, torque, pb.WORLD_FRAME, physicsClientId=client)
            before = pb.getBaseVelocity(ball, physicsClientId=client)
            pb.stepSimulation(physicsClientId=client)
        return from_pybullet(ball, client=client, velocity_before=before,
                             applied=([0.0, 0.0, 0.0], torque), cone_friction=cone_friction)
    finally:
        pb.disconnect(client)


def main(grips: list[float]) -> None:
    """Print the ForceCheck of each settled hold, then of a twisted one on Bullet's pyramid."""
    for grip in grips:
        sim = run_hold(grip)
        print(f"--- grip {grip:g} N per finger, cone friction: {sim.m} contacts")
        print(sim.check())
        print("notes:", *sim.notes, sep="\n  ")
    slipping = run_hold(1.0, cone_friction=False, twist=0.2)
    check = slipping.check()
    print("--- grip 1 N, twisted by 0.2 N m until it slips, Bullet's default friction pyramid")
    print(check)
    print("notes:", *slipping.notes, sep="\n  ")
    assert isinstance(check, gb.ForceCheck)


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or [5.0])
