"""Linearized force closure: known verdicts, unit invariance, margin."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb

SOFT = gb.SoftFinger(mu=0.2, mu_s=0.4)


def test_flask_is_force_closure(flask_grasp):
    assert gb.force_closure(flask_grasp(SOFT), J=10, K=1)


def test_two_antipodal_hard_fingers_cannot_resist_torque_about_their_axis(antipodal):
    # the torque about the line through both contacts needs a spin moment
    assert not gb.force_closure(antipodal(gb.HardFinger(0.5)), J=10, K=1)
    assert gb.force_closure(antipodal(gb.SoftFinger(0.5, 0.1)), J=10, K=1)


def test_frictionless_grasps_of_few_contacts_are_not_force_closure(square_grasp):
    # force closure with frictionless contacts needs at least 7 contacts
    assert not gb.force_closure(square_grasp(gb.Frictionless()), J=4, K=1)
    assert gb.force_closure_margin(square_grasp(gb.Frictionless()), J=4, K=1) <= 0


def test_all_contacts_pushing_one_way_is_infeasible():
    grasp = gb.Grasp.from_arrays(
        [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 0, 1)] * 3, gb.SoftFinger(0.3, 0.1)
    )
    assert gb.wrench_rank(grasp.primitive_wrenches(6, 1)) == 6
    assert gb.force_closure_margin(grasp, J=6, K=1) == -np.inf
    assert not gb.force_closure(grasp, J=6, K=1)


def test_verdict_and_margin_do_not_depend_on_units(flask_grasp):
    # the same grasp in metres (positions / 1000, mu_s / 1000) and in millimetres
    grasp_mm = flask_grasp(SOFT)
    contacts = grasp_mm.contacts
    grasp_m = gb.Grasp.from_arrays(
        [c.position / 1000 for c in contacts], [c.normal for c in contacts],
        gb.SoftFinger(0.2, 0.4 / 1000), [c.tangent for c in contacts],
    )
    for J in (3, 10):
        assert gb.force_closure_margin(grasp_m, J, 1) == pytest.approx(
            gb.force_closure_margin(grasp_mm, J, 1), rel=1e-9
        )


def test_margin_is_in_unit_interval_for_force_closure_grasps(flask_grasp):
    margin = gb.force_closure_margin(flask_grasp(gb.SoftFinger(0.3, 0.4, "elliptical")), J=8, K=3)
    assert 0 < margin <= 1 + 1e-12


def test_finer_nested_linearization_never_loses_force_closure(flask_grasp):
    # a hard-finger triangle with small friction: closure appears once the cones are fine enough
    grasp = flask_grasp(gb.HardFinger(0.2))
    verdicts = [gb.force_closure(grasp, J=J, K=1) for J in (3, 6, 12, 24)]
    assert verdicts == sorted(verdicts)  # False... then True..., never back
