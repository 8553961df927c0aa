"""Small seeded grasp builders for the formulation tests (closed-form cases and random grasps)."""

from __future__ import annotations

import numpy as np

import gripbench as gb

SQRT3 = float(np.sqrt(3.0))
KINDS = ("frictionless", "hard", "linear", "elliptical")


def flask_grasp(model: str = "linear") -> gb.Grasp:
    """The paper's flask contacts (mm), inward horizontal normals, o = z, SoftFinger(0.2, 0.4)."""
    positions = [(16, 0, 105), (-8, -8 * SQRT3, 105), (-8, 8 * SQRT3, 105)]
    normals = [(-1, 0, 0), (0.5, SQRT3 / 2, 0), (0.5, -SQRT3 / 2, 0)]
    finger = gb.SoftFinger(0.2, 0.4, model)
    return gb.Grasp.from_arrays(positions, normals, finger, tangents=[(0, 0, 1)] * 3)


def antipodal(model: gb.ContactModel, half_width: float = 1.0) -> gb.Grasp:
    """Two contacts at ``(-d, 0, 0)`` and ``(d, 0, 0)`` squeezing along x, tangent o = z."""
    d = half_width
    return gb.Grasp.from_arrays(
        [(-d, 0, 0), (d, 0, 0)], [(1, 0, 0), (-1, 0, 0)], model, tangents=[(0, 0, 1)] * 2
    )


def tilted_tripod(model: gb.ContactModel, tilt: float, radius: float = 1.0) -> gb.Grasp:
    """Three contacts at 120 degrees in z = 0, normals inward and tilted up by ``tilt``.

    ``o`` is the tilted "up" tangent, so ``t = n x o`` is horizontal.
    """
    ang = 2 * np.pi * np.arange(3) / 3
    radial = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(3)])
    up = np.array([0.0, 0.0, 1.0])
    normals = -np.cos(tilt) * radial + np.sin(tilt) * up
    tangents = np.sin(tilt) * radial + np.cos(tilt) * up
    return gb.Grasp.from_arrays(radius * radial, normals, model, tangents=tangents)


def random_model(rng: np.random.Generator, kind: str, radius: float) -> gb.ContactModel:
    """A contact model of ``kind`` with random coefficients (``mu_s`` scales with radius)."""
    mu = float(rng.uniform(0.3, 0.9))
    mu_s = float(rng.uniform(0.02, 0.2)) * radius
    if kind == "frictionless":
        return gb.Frictionless()
    if kind == "hard":
        return gb.HardFinger(mu)
    return gb.SoftFinger(mu, mu_s, kind)


def random_grasp(
    rng: np.random.Generator, m: int, kinds: tuple[str, ...], radius: float = 50.0
) -> gb.Grasp:
    """``m`` contacts on a sphere, normals inward tilted up to ~20 degrees, random types."""
    pos = rng.normal(size=(m, 3))
    pos /= np.linalg.norm(pos, axis=1, keepdims=True)
    normals = -pos + 0.35 * rng.uniform(-1, 1, size=(m, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    models = [random_model(rng, str(rng.choice(kinds)), radius) for _ in range(m)]
    return gb.Grasp.from_arrays(radius * pos, normals, models)


def random_fc_grasp(
    seed: int, m: int = 4, kinds: tuple[str, ...] = KINDS, radius: float = 50.0, J: int = 6
) -> gb.Grasp:
    """A seeded random grasp that is force-closure under the (J, K=1) linearization."""
    rng = np.random.default_rng(seed)
    for _ in range(500):
        grasp = random_grasp(rng, m, kinds, radius)
        if gb.force_closure(grasp, J=J, K=1):
            return grasp
    raise RuntimeError(f"no force-closure grasp for seed {seed}")


def random_wrenches(seed: int, n: int, radius: float = 50.0) -> np.ndarray:
    """Seeded random wrenches (n, 6): forces ~ N(0, 1), torques ~ N(0, radius)."""
    w = np.random.default_rng(seed).normal(size=(n, 6))
    w[:, 3:] *= radius
    return w
