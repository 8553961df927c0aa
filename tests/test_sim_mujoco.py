"""MuJoCo contacts imported as gripbench grasps (real MuJoCo, no mocks)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import gripbench as gb
from gripbench.sim import SimGrasp, SimulatorNotInstalledError, from_mujoco

mujoco = pytest.importorskip("mujoco")

SIM_ACCURACY = 1e-6
"""Relative residual a settled MuJoCo scene meets (its solver stops at opt.tolerance 1e-8)."""
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "mujoco_hold.py"


def _example():
    spec = importlib.util.spec_from_file_location("mujoco_hold_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _pair_scene(obj: str = "", tip: str = "", pair: str = "", cone: str = "elliptic",
                extra: str = "") -> str:
    """Return a free ball touched by one fixed fingertip (no gravity): the mapping tests."""
    return f"""<mujoco><option gravity="0 0 0" cone="{cone}"/><worldbody>
      <body name="ball"><freejoint/>
        <geom name="ball" type="sphere" size="0.03" mass="0.1" {obj}/></body>
      <body name="finger" pos="0.039 0 0"><geom name="tip" type="sphere" size="0.01" {tip}/></body>
      {extra}
    </worldbody><contact>{pair}</contact></mujoco>"""


def _forward(xml: str):
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _world_contact_wrench(model, data, body: int) -> np.ndarray:
    """Return MuJoCo's contact wrench on ``body``, ``[force; torque about the COM]``."""
    mujoco.mj_rnePostConstraint(model, data)
    torque_force = np.array(data.cfrc_ext[body])  # about subtree_com (= the COM of a leaf body)
    # cfrc_ext holds the contacts' wrench and xfrc_applied: take the latter away
    return np.concatenate([torque_force[3:], torque_force[:3]]) - np.array(data.xfrc_applied[body])


@pytest.fixture(scope="module")
def holds() -> dict[float, SimGrasp]:
    example = _example()
    return {grip: example.settled_hold(grip) for grip in (2.0, 5.0, 10.0)}


@pytest.mark.parametrize("grip", [2.0, 5.0, 10.0])
def test_a_settled_hold_balances_lies_in_its_cones_and_is_never_below_the_optima(holds, grip):
    sim = holds[grip]
    assert sim.m == 3 and sim.partners == ("tip0", "tip1", "tip2")
    assert all(c.model == gb.SoftFinger(1.0, 0.005, "elliptical") for c in sim.grasp.contacts)
    check = sim.check(objectives=("sum_normal", "max_normal", "norm2"))
    # MuJoCo's accelerations satisfy Newton's law with its contact forces up to its solver
    # tolerance (opt.tolerance 1e-8)
    assert check.force_residual_rel < SIM_ACCURACY and check.torque_residual_rel < SIM_ACCURACY
    assert np.all(check.cone_violation <= 1e-9 * check.total_normal_force)
    assert check.ok and check.violating == ()
    for name in ("sum_normal", "max_normal", "norm2"):
        assert check.given[name] >= check.optimal[name] * (1 - 1e-7), name
    # the squeeze is what the motors add: each finger pushes with about `grip`
    assert check.total_normal_force == pytest.approx(3 * grip, rel=0.1)
    assert check.squeeze == pytest.approx(check.total_normal_force / check.optimal["sum_normal"])
    assert check.squeeze > 1.5


def test_the_imported_contact_wrench_is_mujocos_own(holds):
    """G f in the object frame, rotated to the world, equals MuJoCo's cfrc_ext of the ball."""
    example = _example()
    model = mujoco.MjModel.from_xml_string(example.scene_xml())
    data = mujoco.MjData(model)
    data.ctrl[:] = 4.0
    for _ in range(500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "ball")
    G_f = sim.grasp.wrench(sim.forces)
    R = sim.rotation
    mine = np.concatenate([R @ G_f[:3], R @ G_f[3:]])
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "ball")
    theirs = _world_contact_wrench(model, data, b)
    np.testing.assert_allclose(mine, theirs, atol=1e-9 * np.abs(theirs).max())
    assert np.allclose(sim.origin, data.xipos[b]) and np.allclose(R, data.xmat[b].reshape(3, 3))


def test_a_moving_pushed_spinning_object_balances_with_its_inertial_term():
    xml = """<mujoco><option timestep="0.001" cone="elliptic"/><worldbody>
      <geom name="floor" type="plane" size="1 1 0.1" condim="4" friction="0.6 0.01"/>
      <body name="box" pos="0 0 0.05" euler="0 0 20"><freejoint/>
        <geom type="box" size="0.06 0.04 0.03" pos="0.01 0.005 0" mass="0.5" condim="4"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[3:6] = [0.5, -0.3, 2.0]  # spinning: a gyroscopic term too
    push = np.array([8.0, 3.0, 0.0, 0.0, 0.0, 0.3])
    for _ in range(400):
        data.xfrc_applied[1] = push
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "box")
    R = sim.rotation
    gravity_and_push = np.concatenate([R.T @ (0.5 * model.opt.gravity + push[:3]),
                                       R.T @ push[3:]])
    inertial = sim.w_ext - gravity_and_push
    assert np.linalg.norm(inertial[:3]) > 0.1 * np.linalg.norm(gravity_and_push[:3])
    check = sim.check()
    assert check.force_residual_rel < SIM_ACCURACY and check.torque_residual_rel < SIM_ACCURACY
    assert check.ok


@pytest.mark.parametrize(
    ("obj", "tip", "pair", "expected"),
    [
        ('condim="1"', 'condim="1"', "", gb.Frictionless()),
        ('condim="1"', 'condim="3" friction="0.4 0.01 0.001"', "", gb.HardFinger(1.0)),
        ('condim="4" friction="0.7 0.02"', 'condim="3" friction="0.4 0.03"', "",
         gb.SoftFinger(0.7, 0.03, "elliptical")),
        ('condim="4" friction="0.7 0.02" priority="1"', 'condim="3" friction="0.9 0.03"', "",
         gb.SoftFinger(0.7, 0.02, "elliptical")),
        ('condim="3"', 'condim="3"',
         '<pair geom1="ball" geom2="tip" condim="4" friction="0.3 0.3 0.006 0 0"/>',
         gb.SoftFinger(0.3, 0.006, "elliptical")),
    ],
    ids=["condim1", "condim3-max-rule", "condim4-max-rule", "priority", "pair"],
)
def test_condim_and_friction_map_to_the_contact_model(obj, tip, pair, expected):
    sim = from_mujoco(*_forward(_pair_scene(obj, tip, pair)), "ball")
    assert sim.m == 1 and sim.partners == ("tip",)
    assert sim.grasp.contacts[0].model == expected
    if isinstance(expected, gb.Frictionless):
        assert np.all(sim.forces[0, 1:] == 0)


@pytest.mark.parametrize("object_is_geom2", [False, True])
def test_the_frame_is_inward_and_right_handed_whichever_geom_the_object_is(object_is_geom2):
    tip_body = ('<body name="finger" pos="0.039 0 0"><geom name="tip" type="sphere" '
                'size="0.01"/></body>')
    ball_body = ('<body name="ball"><freejoint/><geom name="ball" type="sphere" size="0.03" '
                 'mass="0.1" condim="4"/></body>')
    bodies = tip_body + ball_body if object_is_geom2 else ball_body + tip_body
    xml = (f'<mujoco><option gravity="0 0 0" cone="elliptic"/><worldbody>{bodies}'
           '</worldbody></mujoco>')
    model, data = _forward(xml)
    con = data.contact[0]
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "ball")
    assert (int(model.geom_bodyid[con.geom2]) == b) == object_is_geom2
    sim = from_mujoco(model, data, "ball")
    c = sim.grasp.contacts[0]
    np.testing.assert_allclose(c.normal, [-1.0, 0.0, 0.0], atol=1e-9)  # into the ball
    assert np.linalg.det(c.frame) == pytest.approx(1.0)
    assert sim.forces[0, 0] > 0  # the overlap pushes the ball away from the tip
    # MuJoCo puts the point midway through the overlap (ball surface 0.03, tip 0.029)
    np.testing.assert_allclose(c.position, [0.0295, 0, 0], atol=1e-9)
    # a push along the tangent plane and a twist about the normal: friction and spin respond
    data.xfrc_applied[b] = [0.0, 0.3, -0.2, 0.004, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "ball")
    assert abs(sim.forces[0, 3]) > 1e-4 and np.hypot(*sim.forces[0, 1:3]) > 0.1
    G_f = sim.grasp.wrench(sim.forces)
    mine = np.concatenate([sim.rotation @ G_f[:3], sim.rotation @ G_f[3:]])
    theirs = _world_contact_wrench(model, data, b)
    np.testing.assert_allclose(mine, theirs, atol=1e-12)


def test_condim_6_is_refused_unless_approximate():
    xml = _pair_scene('condim="6"', 'condim="3"')
    with pytest.raises(gb.InputError, match="rolling"):
        from_mujoco(*_forward(xml), "ball")
    sim = from_mujoco(*_forward(xml), "ball", approximate=True)
    assert sim.grasp.contacts[0].model == gb.SoftFinger(1.0, 0.005, "elliptical")
    assert any("rolling" in note for note in sim.notes)


def test_pyramidal_cones_are_refused_unless_approximate():
    xml = _pair_scene('condim="4"', "", cone="pyramidal")
    with pytest.raises(gb.InputError, match=r"pyramidal.*elliptic"):
        from_mujoco(*_forward(xml), "ball")
    sim = from_mujoco(*_forward(xml), "ball", approximate=True)
    assert any("pyramid" in note for note in sim.notes)
    # a frictionless contact has no cone to be pyramidal: accepted as it is
    assert from_mujoco(*_forward(_pair_scene('condim="1"', 'condim="1"', cone="pyramidal")),
                       "ball").m == 1


def test_a_pyramidal_hold_lies_inside_the_elliptic_cone():
    example = _example()
    model = mujoco.MjModel.from_xml_string(example.scene_xml().replace('cone="elliptic"', ""))
    data = mujoco.MjData(model)
    data.ctrl[:] = 3.0
    for _ in range(1500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    check = from_mujoco(model, data, "ball", approximate=True).check()
    assert check.ok and check.force_residual_rel < SIM_ACCURACY


def test_a_body_that_does_not_exist_is_an_input_error_naming_the_bodies():
    model, data = _forward(_pair_scene())
    with pytest.raises(gb.InputError, match=r"no body named 'cup'.*ball"):
        from_mujoco(model, data, "cup")
    with pytest.raises(gb.InputError, match="out of range"):
        from_mujoco(model, data, 17)
    with pytest.raises(gb.InputError, match="free joint"):
        from_mujoco(model, data, "finger")
    with pytest.raises(gb.InputError, match="MjModel"):
        from_mujoco("model", data, "ball")


def test_a_weld_on_the_object_is_noted():
    xml = _pair_scene().replace("</contact>", '</contact><equality><weld body1="ball"/>'
                                              "</equality>")
    sim = from_mujoco(*_forward(xml), "ball")
    assert any("equality constraint" in note for note in sim.notes)


def test_a_body_without_contacts_is_an_input_error_that_says_so():
    xml = _pair_scene().replace('pos="0.039 0 0"', 'pos="0.5 0 0"')
    with pytest.raises(gb.InputError, match="no active contacts"):
        from_mujoco(*_forward(xml), "ball")


def test_contacts_between_two_other_bodies_are_ignored():
    other = ('<body name="other" pos="0 0.2 0"><freejoint/><geom type="sphere" size="0.03"/>'
             '</body><body name="wall" pos="0 0.235 0">'
             '<geom type="box" size="0.1 0.01 0.1"/></body>')
    model, data = _forward(_pair_scene(extra=other))
    assert data.ncon == 2
    sim = from_mujoco(model, data, "ball")
    assert sim.m == 1 and sim.partners == ("tip",)


def test_excluded_contacts_move_into_the_external_wrench():
    example = _example()
    xml = example.scene_xml().replace(
        "<worldbody>", '<worldbody><geom name="table" type="box" size="0.2 0.2 0.01" '
        'pos="0 0 0.06"/>')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.ctrl[:] = 0.5
    for _ in range(1500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    full = from_mujoco(model, data, "ball")
    assert "table" in full.partners
    sim = from_mujoco(model, data, "ball", exclude=("table",))
    assert "table" not in sim.partners and sim.m == full.m - 1
    assert any("excluded" in note for note in sim.notes)
    check = sim.check()
    # the fingers' squeeze dwarfs the wrench the table leaves them (squeeze ~2e3): MuJoCo's
    # accuracy is relative to the contact forces it solved for, not to that small wrench
    assert check.ok
    assert check.force_residual < SIM_ACCURACY * check.total_normal_force
    size = max(float(np.linalg.norm(c.position - sim.grasp.centroid)) for c in sim.grasp.contacts)
    assert check.torque_residual < SIM_ACCURACY * check.total_normal_force * size
    with pytest.raises(gb.InputError, match="names"):
        from_mujoco(model, data, "ball", exclude=(3,))


def test_merge_by_geom_keeps_one_contact_per_finger_and_the_total_force():
    xml = """<mujoco><option gravity="0 0 -9.81" cone="elliptic" timestep="0.001"/>
      <default><geom condim="4" friction="1 0.01"/></default><worldbody>
      <body name="block" pos="0 0 0.1"><freejoint/>
        <geom type="box" size="0.03 0.03 0.03" mass="0.2"/></body>
      <body name="left" pos="-0.04 0 0.1"><joint name="l" type="slide" axis="1 0 0" damping="5"/>
        <geom name="pad_l" type="box" size="0.01 0.02 0.02" mass="0.05"/></body>
      <body name="right" pos="0.04 0 0.1"><joint name="r" type="slide" axis="-1 0 0" damping="5"/>
        <geom name="pad_r" type="box" size="0.01 0.02 0.02" mass="0.05"/></body>
    </worldbody><actuator><motor joint="l"/><motor joint="r"/></actuator></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.ctrl[:] = 5.0
    for _ in range(1500):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sim = from_mujoco(model, data, "block")
    assert sim.m > 2 and set(sim.partners) == {"pad_l", "pad_r"}
    merged = sim.merge_by_geom()
    assert merged.m == 2 and merged.partners == tuple(dict.fromkeys(sim.partners))
    np.testing.assert_allclose(merged.grasp.wrench(merged.forces)[:3],
                               sim.grasp.wrench(sim.forces)[:3], atol=1e-9)
    assert any("merge_by_geom" in note and "dropped" in note for note in merged.notes)
    assert sim.check().ok


@pytest.mark.slow
def test_import_gripbench_sim_loads_no_simulator_and_a_missing_one_names_the_extra():
    code = textwrap.dedent(
        """
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("mujoco", "pybullet"):
                    raise ImportError("blocked: " + name)
        sys.meta_path.insert(0, Block())
        import gripbench, gripbench.sim
        assert "mujoco" not in sys.modules and "pybullet" not in sys.modules
        for call in (lambda: gripbench.sim.from_mujoco(None, None, "ball"),
                     lambda: gripbench.sim.from_pybullet(0)):
            try:
                call()
            except gripbench.sim.SimulatorNotInstalledError as exc:
                print(exc)
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert 'pip install "gripbench[mujoco]"' in proc.stdout
    assert 'pip install "gripbench[pybullet]"' in proc.stdout
    assert issubclass(SimulatorNotInstalledError, gb.InputError)


def _box_on_floor_with_finger():
    xml = """<mujoco><option cone="elliptic"/><worldbody>
      <geom name="floor" type="plane" size="1 1 0.1" condim="4"/>
      <body name="box" pos="0 0 0.029"><freejoint/>
        <geom type="box" size="0.03 0.03 0.03" mass="0.5" condim="4"/></body>
      <body name="finger" pos="0.059 0 0.03"><geom name="tip" type="sphere" size="0.03"/></body>
    </worldbody></mujoco>"""
    return _forward(xml)


def test_exclude_takes_one_name_or_several_and_refuses_names_the_model_does_not_have():
    model, data = _box_on_floor_with_finger()
    assert set(from_mujoco(model, data, "box").partners) == {"floor", "tip"}
    # a single name is one name, not its letters
    assert from_mujoco(model, data, "box", exclude="floor").partners == ("tip",)
    assert from_mujoco(model, data, "box", exclude=["world"]).partners == ("tip",)
    with pytest.raises(gb.InputError, match=r"no geom or body.*'flor'"):
        from_mujoco(model, data, "box", exclude=("flor",))
    for bad in (None, 5):
        with pytest.raises(gb.InputError, match="exclude"):
            from_mujoco(model, data, "box", exclude=bad)
    with pytest.raises(gb.InputError, match=r"no active contacts.*exclude"):
        from_mujoco(model, data, "box", exclude=("floor", "tip"))


def test_data_of_another_model_is_an_input_error():
    model, data = _box_on_floor_with_finger()
    bigger, bigger_data = _forward(_pair_scene())
    for args in ((model, bigger_data), (bigger, data)):
        with pytest.raises(gb.InputError, match="another model"):
            from_mujoco(*args, "ball" if args[0] is bigger else "box")


def test_merging_contacts_that_push_from_opposite_sides_is_refused_clearly():
    model = gb.SoftFinger(1.0, 0.01, "elliptical")
    grasp = gb.Grasp([gb.Contact((0, 0, 0.01), (0, 0, -1), model=model),
                      gb.Contact((0, 0, -0.01), (0, 0, 1), model=model)])
    for forces in (np.zeros((2, 4)), np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])):
        sim = SimGrasp(grasp, forces, np.zeros(6), ("tip", "tip"))
        with pytest.raises(gb.InputError, match=r"'tip'.*opposite sides"):
            sim.merge_by_geom()

