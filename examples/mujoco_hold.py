"""A MuJoCo hold: three sphere fingertips on slide joints hold a ball against gravity.

Elliptic cones, condim 4 (gripbench's elliptical soft finger). The scene settles, the ball's
contacts are imported with :func:`gripbench.sim.from_mujoco`, and their forces are checked
against equilibrium, the cones and the least squeeze (``gb.check_forces``)::

    python examples/mujoco_hold.py            # grip force 5 N per finger
    python examples/mujoco_hold.py 2 5 10     # several grip forces: the squeeze ratio
"""

from __future__ import annotations

import sys

import numpy as np

import gripbench as gb
from gripbench.sim import SimGrasp, from_mujoco

SCENE = """
<mujoco model="three-finger hold">
  <option timestep="0.001" cone="elliptic" gravity="0 0 -9.81" impratio="10"/>
  <default>
    <geom condim="4" friction="1.0 0.005 0.0001" solref="0.004 1"/>
    <joint damping="5"/>
  </default>
  <worldbody>
    <body name="ball" pos="0 0 0.1">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.03" mass="0.1"/>
    </body>
    {fingers}
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>
"""

FINGER = """
    <body name="finger{k}" pos="{x:.6f} {y:.6f} 0.1">
      <joint name="slide{k}" type="slide" axis="{ax:.6f} {ay:.6f} 0" range="-0.05 0.05"/>
      <geom name="tip{k}" type="sphere" size="0.01" mass="0.02"/>
    </body>"""


def scene_xml(radius: float = 0.045) -> str:
    """Return the MJCF of the scene: fingertips at ``radius`` from the ball's axis."""
    fingers, motors = [], []
    for k in range(3):
        a = 2 * np.pi * k / 3
        c, s = np.cos(a), np.sin(a)
        fingers.append(FINGER.format(k=k, x=radius * c, y=radius * s, ax=-c, ay=-s))
        motors.append(f'<motor joint="slide{k}" gear="1"/>')
    return SCENE.format(fingers="".join(fingers), motors="".join(motors))


def settled_hold(grip: float = 5.0, seconds: float = 2.0) -> SimGrasp:
    """Simulate the hold with ``grip`` newtons per finger for ``seconds``; import the ball."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(scene_xml())
    data = mujoco.MjData(model)
    data.ctrl[:] = grip
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    return from_mujoco(model, data, "ball")


def main(grips: list[float]) -> None:
    """Print the ForceCheck of each settled hold and its squeeze ratio."""
    for grip in grips:
        sim = settled_hold(grip)
        check = sim.check(objectives=("sum_normal", "max_normal"))
        print(f"--- grip {grip:g} N per finger: {sim.m} contacts, notes: {list(sim.notes)}")
        print(check)
    assert isinstance(check, gb.ForceCheck)


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or [5.0])
