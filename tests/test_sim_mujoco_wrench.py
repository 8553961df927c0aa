"""MuJoCo imports: the external wrench, against MuJoCo's own dynamics (real MuJoCo, no mocks)."""

from __future__ import annotations

import numpy as np
import pytest

from gripbench.sim import from_mujoco

mujoco = pytest.importorskip("mujoco")

SIM_ACCURACY = 1e-6
"""Relative residual a MuJoCo scene meets (its solver stops at opt.tolerance 1e-8)."""


@pytest.mark.parametrize(
    ("case", "option", "ball", "ctrl", "stiffness"),
    [
        ("site-actuator", "", "", 0.5, 0.0),
        ("tendon-spring", "", "", 0.0, 5.0),
        ("damping-armature", "", 'damping="2" armature="0.01"', 0.0, 0.0),
        ("fluid", 'density="1000" viscosity="0.1"', "", 0.0, 0.0),
    ],
)
def test_forces_mujoco_applies_through_the_free_joint_are_in_w_ext(case, option, ball, ctrl,
                                                                   stiffness):
    """Forces MuJoCo applies through the object's free joint are in w_ext.

    Actuators on the object's sites, tendons, damping, armature and fluid forces: with them
    in w_ext a rolling, spinning ball balances.
    """
    xml = f"""<mujoco><option cone="elliptic" {option}/><worldbody>
      <geom name="floor" type="plane" size="1 1 0.1" condim="4"/>
      <site name="anchor" pos="0.2 0 0.1"/>
      <body name="ball" pos="0 0 0.03"><joint type="free" {ball}/>
        <geom type="sphere" size="0.03" mass="0.1" condim="4"/><site name="s" pos="0.01 0 0"/>
      </body></worldbody>
      <tendon><spatial stiffness="{stiffness}" springlength="0.05">
        <site site="anchor"/><site site="s"/></spatial></tendon>
      <actuator><motor site="s" gear="0.3 0.2 1 0 0.01 0"/></actuator></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.ctrl[:] = ctrl
    data.qvel[:6] = [0.3, -0.2, 0.0, 4.0, 6.0, 1.0]  # rolling and spinning
    for _ in range(300):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "ball")
    check = sim.check()
    assert check.force_residual_rel < SIM_ACCURACY and check.torque_residual_rel < SIM_ACCURACY
    assert check.ok
    assert any("free joint included in w_ext" in note for note in sim.notes), sim.notes
    assert not any("not included" in note for note in sim.notes), sim.notes


def test_an_excluded_table_with_rolling_friction_moves_its_whole_wrench_into_w_ext():
    """The table's contact (condim 6) is not a grasp contact: its rolling moments too."""
    xml = """<mujoco><option cone="elliptic" timestep="0.001"/><worldbody>
      <geom name="table" type="plane" size="1 1 0.1" condim="6" friction="0.8 0.02 0.01"/>
      <body name="ball" pos="0 0 0.03"><freejoint/>
        <geom type="sphere" size="0.03" mass="0.1" condim="4" friction="0.8 0.02"/></body>
      <body name="finger" pos="0.0399 0 0.03"><geom name="tip" type="sphere" size="0.01"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[3:5] = [3.0, 1.0]  # rolling on the table
    for _ in range(3):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "ball", exclude="table")
    assert sim.partners == ("tip",)
    check = sim.check()
    assert check.force_residual_rel < SIM_ACCURACY and check.torque_residual_rel < SIM_ACCURACY


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast", "RK4"])
def test_w_ext_is_newton_euler_from_mujocos_own_body_acceleration(integrator):
    """w_ext agrees with an independent route through MuJoCo's own body acceleration.

    mj_objectAcceleration (after mj_rnePostConstraint) at the COM of a rotated, offset,
    spinning two-geom body, with Newton-Euler written here.
    """
    xml = f"""<mujoco><option timestep="0.001" cone="elliptic" integrator="{integrator}"/>
      <worldbody><geom name="floor" type="plane" size="1 1 0.1" condim="4"/>
      <body name="box" pos="0 0 0.035" euler="0 0 30"><freejoint/>
        <geom type="box" size="0.06 0.04 0.03" pos="0.01 0.005 0" mass="0.5" condim="4"/>
        <geom type="sphere" size="0.03" pos="-0.05 0.02 -0.005" mass="0.2" condim="3"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[:6] = [0.3, 0.0, 0.0, 0.0, 0.0, 2.0]
    for _ in range(200):
        data.xfrc_applied[1] = [3.0, 1.0, 0.0, 0.01, 0.0, 0.1]
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "box")
    mujoco.mj_rnePostConstraint(model, data)
    acc, vel = np.zeros(6), np.zeros(6)
    mujoco.mj_objectAcceleration(model, data, mujoco.mjtObj.mjOBJ_BODY, 1, acc, 0)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, 1, vel, 0)
    alpha, a_com = acc[:3], acc[3:] + model.opt.gravity  # MuJoCo's cacc starts from -gravity
    Ri = data.ximat[1].reshape(3, 3)
    inertia = Ri @ np.diag(model.body_inertia[1]) @ Ri.T
    mass, omega, push = model.body_mass[1], vel[:3], data.xfrc_applied[1]
    theirs = np.concatenate([mass * (model.opt.gravity - a_com) + push[:3],
                             push[3:] - inertia @ alpha - np.cross(omega, inertia @ omega)])
    R = sim.rotation
    mine = np.concatenate([R @ sim.w_ext[:3], R @ sim.w_ext[3:]])
    np.testing.assert_allclose(mine, theirs, atol=1e-10 * np.abs(theirs).max())
    assert sim.check().ok
