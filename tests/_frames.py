"""Rigid motions of a grasp for the frame tests: the grasp and its wrench moved together."""

from __future__ import annotations

import numpy as np

import gripbench as gb


def rigidly_moved(grasp: gb.Grasp, w: np.ndarray, R: np.ndarray,
          t: np.ndarray) -> tuple[gb.Grasp, np.ndarray]:
    """Return the grasp moved by ``x -> R x + t`` and the wrench ``w`` moved with it."""
    force, torque = R @ w[:3], R @ w[3:]
    return grasp.moved(R, t), np.r_[force, torque + np.cross(t, force)]


def solved_flask() -> tuple[gb.Grasp, np.ndarray, np.ndarray]:
    """Return the elliptical flask, 12 wrenches of its trajectory and Clarabel's forces."""
    flask = gb.scenarios.whirling_flask("elliptical")
    grasp = flask.grasp
    _, wrenches = flask.trajectory(12)
    sols = gb.compile(grasp, "socp", "clarabel").solve_many(wrenches)
    assert all(s.found for s in sols)
    return grasp, wrenches, np.array([s.forces for s in sols])
