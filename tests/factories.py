"""Small grasp factories shared by the foundation tests (deterministic, seeded)."""

from __future__ import annotations

import numpy as np

import gripbench as gb

SQRT3 = np.sqrt(3.0)


def flask_like(model: gb.ContactModel) -> gb.Grasp:
    """The paper's three contacts (mm) with any contact model."""
    positions = [(16, 0, 105), (-8, -8 * SQRT3, 105), (-8, 8 * SQRT3, 105)]
    normals = [(-1, 0, 0), (0.5, SQRT3 / 2, 0), (0.5, -SQRT3 / 2, 0)]
    return gb.Grasp.from_arrays(positions, normals, model, tangents=[(0, 0, 1)] * 3)


def square_grasp(model: gb.ContactModel, radius: float = 1.0) -> gb.Grasp:
    """Four contacts at 90 degrees on a circle in the z = 0 plane, normals inward, o = z."""
    ang = np.arange(4) * np.pi / 2
    pos = radius * np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    normals = -pos / radius
    return gb.Grasp.from_arrays(pos, normals, model, tangents=[(0, 0, 1)] * 4)


def random_unit(rng: np.random.Generator, size: int | None = None) -> np.ndarray:
    """Uniform random unit vectors in 3-D, shape (3,) or (size, 3)."""
    v = rng.normal(size=(size or 1, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v[0] if size is None else v


def random_sphere_grasp(
    rng: np.random.Generator, m: int, model: gb.ContactModel, J: int = 6, K: int = 1
) -> gb.Grasp:
    """A random force-closure grasp of ``m`` contacts on the unit sphere (rejection sampled).

    Normals point to the centre, tilted by up to ~20 degrees so that grasps are not all
    perfectly central; contacts with random tangents.
    """
    for _ in range(200):
        pos = random_unit(rng, m)
        normals = -pos + 0.35 * rng.uniform(-1, 1, size=(m, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        grasp = gb.Grasp.from_arrays(pos, normals, model)
        if gb.force_closure(grasp, J=J, K=K):
            return grasp
    raise RuntimeError("could not sample a force-closure grasp")


def random_wrenches(rng: np.random.Generator, n: int, torque_scale: float = 1.0) -> np.ndarray:
    """Random external wrenches (n, 6), force and torque parts of comparable size."""
    w = rng.normal(size=(n, 6))
    w[:, 3:] *= torque_scale
    return w
