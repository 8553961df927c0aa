"""Shared grasp builders of the test suite, as session fixtures (deterministic, seeded).

Each fixture returns a builder function, so a test names what it needs in its signature
and calls it with its own parameters::

    def test_squeeze(antipodal):
        grasp = antipodal(gb.HardFinger(0.5))

Builders: :func:`flask_grasp` (the paper's three contacts), :func:`antipodal`,
:func:`square_grasp`, :func:`tilted_tripod` (closed-form cases), :func:`random_sphere_grasp`
(force-closure draws with given models), :func:`random_mixed_grasp` and
:func:`random_fc_grasp` (draws with random model kinds and coefficients, the latter
force-closure) and :func:`random_wrenches`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest

import gripbench as gb
from gripbench.model.contact_models import model_from_dict

SQRT3 = float(np.sqrt(3.0))
KINDS = ("frictionless", "hard", "linear", "elliptical")
"""Contact-model kinds :func:`random_fc_grasp` draws from."""


def flask_grasp(model: gb.ContactModel | str = "linear") -> gb.Grasp:
    """Build the paper's flask contacts (mm): inward horizontal normals, ``o = z``.

    ``model`` is a contact model, or a soft-finger friction name for ``SoftFinger(0.2, 0.4)``.
    """
    if isinstance(model, str):
        model = gb.SoftFinger(0.2, 0.4, friction=model)
    positions = [(16, 0, 105), (-8, -8 * SQRT3, 105), (-8, 8 * SQRT3, 105)]
    normals = [(-1, 0, 0), (0.5, SQRT3 / 2, 0), (0.5, -SQRT3 / 2, 0)]
    return gb.Grasp.from_arrays(positions, normals, model, tangents=[(0, 0, 1)] * 3)


def antipodal(model: gb.ContactModel, half_width: float = 1.0) -> gb.Grasp:
    """Two contacts at ``(-d, 0, 0)`` and ``(d, 0, 0)`` squeezing along x, tangent ``o = z``."""
    d = half_width
    return gb.Grasp.from_arrays(
        [(-d, 0, 0), (d, 0, 0)], [(1, 0, 0), (-1, 0, 0)], model, tangents=[(0, 0, 1)] * 2
    )


def square_grasp(model: gb.ContactModel, radius: float = 1.0) -> gb.Grasp:
    """Four contacts at 90 degrees on a circle in the z = 0 plane, normals inward, ``o = z``."""
    ang = np.arange(4) * np.pi / 2
    pos = radius * np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    normals = -pos / radius
    return gb.Grasp.from_arrays(pos, normals, model, tangents=[(0, 0, 1)] * 4)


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


def _unit_rows(rng: np.random.Generator, m: int) -> np.ndarray:
    v = rng.normal(size=(m, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _tilted_inward(rng: np.random.Generator, pos: np.ndarray) -> np.ndarray:
    """Draw normals towards the centre, tilted by up to ~20 degrees."""
    normals = -pos + 0.35 * rng.uniform(-1, 1, size=pos.shape)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def random_sphere_grasp(
    rng: np.random.Generator,
    m: int,
    model: gb.ContactModel | Sequence[gb.ContactModel],
    J: int = 6,
    K: int = 1,
) -> gb.Grasp:
    """Draw a random grasp of ``m`` contacts on the unit sphere, force-closure at ``(J, K)``.

    Rejection sampled; random tangents; ``model`` is one model for all or one per contact.
    """
    for _ in range(200):
        pos = _unit_rows(rng, m)
        grasp = gb.Grasp.from_arrays(pos, _tilted_inward(rng, pos), model)
        if gb.force_closure(grasp, J=J, K=K):
            return grasp
    raise RuntimeError("could not sample a force-closure grasp")


def _random_model(rng: np.random.Generator, kind: str, radius: float) -> gb.ContactModel:
    """Draw a contact model of ``kind`` with random coefficients (``mu_s`` scales with radius)."""
    mu = float(rng.uniform(0.3, 0.9))
    mu_s = float(rng.uniform(0.02, 0.2)) * radius
    spec = {"type": kind if kind in ("frictionless", "hard") else f"soft-{kind}",
            "mu": mu, "mu_s": mu_s}
    return model_from_dict(spec)


def random_mixed_grasp(
    rng: np.random.Generator, m: int, kinds: tuple[str, ...] = KINDS, radius: float = 50.0
) -> gb.Grasp:
    """``m`` contacts on a sphere of ``radius``, normals inward tilted up to ~20 degrees.

    Each contact's model kind is drawn from ``kinds``, with random coefficients.
    """
    pos = _unit_rows(rng, m)
    normals = _tilted_inward(rng, pos)
    models = [_random_model(rng, str(rng.choice(kinds)), radius) for _ in range(m)]
    return gb.Grasp.from_arrays(radius * pos, normals, models)


def random_fc_grasp(
    seed: int, m: int = 4, kinds: tuple[str, ...] = KINDS, radius: float = 50.0, J: int = 6
) -> gb.Grasp:
    """Draw a seeded :func:`random_mixed_grasp` that is force-closure at ``(J, K = 1)``."""
    rng = np.random.default_rng(seed)
    for _ in range(500):
        grasp = random_mixed_grasp(rng, m, kinds, radius)
        if gb.force_closure(grasp, J=J, K=1):
            return grasp
    raise RuntimeError(f"no force-closure grasp for seed {seed}")


def random_wrenches(
    rng: np.random.Generator | int, n: int, torque_scale: float = 1.0
) -> np.ndarray:
    """Random external wrenches (n, 6): forces ~ N(0, 1), torques ~ N(0, torque_scale)."""
    w = np.random.default_rng(rng).normal(size=(n, 6))
    w[:, 3:] *= torque_scale
    return w


def _builder(fn: Callable) -> Callable:
    """Make a session fixture returning ``fn`` under its own name."""
    return pytest.fixture(scope="session", name=fn.__name__)(lambda: fn)


flask_grasp_fixture = _builder(flask_grasp)
antipodal_fixture = _builder(antipodal)
square_grasp_fixture = _builder(square_grasp)
tilted_tripod_fixture = _builder(tilted_tripod)
random_sphere_grasp_fixture = _builder(random_sphere_grasp)
random_mixed_grasp_fixture = _builder(random_mixed_grasp)
random_fc_grasp_fixture = _builder(random_fc_grasp)
random_wrenches_fixture = _builder(random_wrenches)
