"""Seeded random force-closure grasps on a sphere, and random external wrenches.

Geometry. ``m`` contact points are drawn uniformly on a sphere of radius ``radius``
centred at the object origin (for ``m = 2`` the second point is the antipode of the
first, tilted slightly, since two random points almost never give force closure). Each
normal is the inward radial direction tilted by a random angle up to
``tilt * atan(mu_i)`` (a fraction of the friction angle), about a random axis; each
tangent ``o`` is a random direction of the tangent plane. Friction coefficients are drawn
uniformly: ``mu`` from ``mu_range`` and ``mu_s`` from ``mu_s_range`` (times ``radius``,
since ``mu_s`` is a length).

Force closure. A draw is kept only when the grasp is force-closure under the
*linearized* test at a coarse resolution (``closure_J``, ``K = 1``) for every contact
model asked for; since the polyhedral cones are inscribed in the exact ones, this implies
exact force closure, and it also holds at every nested refinement ``J -> 2 J``. With
``closure="exact"`` the exact conic test decides instead, so that some kept grasps are
refused by the linearized test (the disagreement the benchmark counts).

Contact models. ``"linear"`` and ``"elliptical"`` put the same soft finger model on every
contact; ``"hard"`` drops the spin moment; ``"mixed"`` draws each contact's type among
hard, soft-linear and soft-elliptical (the draw is part of the geometry, so it is the
same for every resolution).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gripbench.analysis.closure import force_closure
from gripbench.errors import InputError, UnknownNameError
from gripbench.model.contact_models import ContactModel, model_from_dict
from gripbench.model.grasp import Grasp

__all__ = [
    "MODELS",
    "RandomGeometry",
    "random_geometry",
    "random_grasp",
    "random_wrenches",
]

MODELS = ("linear", "elliptical", "hard", "mixed")
"""Contact-model names a random geometry can build a grasp for."""

_MIXED_KINDS = ("hard", "linear", "elliptical")


@dataclass(frozen=True, eq=False)
class RandomGeometry:
    """Contact points, frames and coefficients of one random grasp, model-independent.

    Attributes
    ----------
    positions, normals, tangents : ndarray, shape (m, 3)
    mu, mu_s : ndarray, shape (m,)
    mixed_kinds : tuple of str
        Per contact, the type used by the ``"mixed"`` model.
    """

    positions: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    mu: np.ndarray
    mu_s: np.ndarray
    mixed_kinds: tuple[str, ...]

    @property
    def m(self) -> int:
        """Number of contacts."""
        return len(self.positions)

    def contact_models(self, model: str) -> list[ContactModel]:
        """Return the contact model of each contact under the model name ``model``."""
        if model not in MODELS:
            raise UnknownNameError(f"unknown random-grasp model {model!r}; known: {MODELS}")
        kinds = self.mixed_kinds if model == "mixed" else (model,) * self.m
        return [_make_model(k, mu, mu_s) for k, mu, mu_s in zip(kinds, self.mu, self.mu_s)]

    def grasp(self, model: str = "linear") -> Grasp:
        """Return the grasp with contact model ``model`` (one of :data:`MODELS`)."""
        return Grasp.from_arrays(
            self.positions, self.normals, self.contact_models(model), list(self.tangents)
        )


_FILE_TYPE = {"hard": "hard", "linear": "soft-linear", "elliptical": "soft-elliptical"}
"""The contact-model file type of each per-contact random-grasp model name."""


def _make_model(kind: str, mu: float, mu_s: float) -> ContactModel:
    return model_from_dict({"type": _FILE_TYPE[kind], "mu": float(mu), "mu_s": float(mu_s)})


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _perpendicular(rng: np.random.Generator, n: np.ndarray) -> np.ndarray:
    """Draw a random unit vector orthogonal to each row of ``n`` (m, 3)."""
    while True:
        v = rng.standard_normal(n.shape)
        v = v - np.sum(v * n, axis=1, keepdims=True) * n
        norms = np.linalg.norm(v, axis=1)
        if np.all(norms > 1e-6):
            return v / norms[:, None]


def _tilt(rng: np.random.Generator, n: np.ndarray, max_angle: np.ndarray) -> np.ndarray:
    """Rotate each unit row of ``n`` by a random angle in ``[0, max_angle]``."""
    axis_dir = _perpendicular(rng, n)
    angle = rng.uniform(0.0, 1.0, len(n)) * max_angle
    out = np.cos(angle)[:, None] * n + np.sin(angle)[:, None] * axis_dir
    return _unit(out)


def _check_range(name: str, bounds: Sequence[float], low: float) -> tuple[float, float]:
    lo, hi = (float(b) for b in bounds)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < low or hi < lo:
        raise InputError(f"{name} must be (low, high) with {low} <= low <= high, got {bounds}")
    return lo, hi


def _draw_geometry(
    m: int,
    rng: np.random.Generator,
    radius: float,
    mu_range: tuple[float, float],
    mu_s_range: tuple[float, float],
    tilt: float,
) -> RandomGeometry:
    if m == 2:
        first = _unit(rng.standard_normal(3))
        second = _tilt(rng, -first[None, :], np.array([0.15]))[0]
        points = np.vstack([first, second])
    else:
        points = _unit(rng.standard_normal((m, 3)))
    mu = rng.uniform(*mu_range, m)
    mu_s = rng.uniform(*mu_s_range, m) * radius
    normals = _tilt(rng, -points, tilt * np.arctan(mu))
    tangents = _perpendicular(rng, normals)
    kinds = tuple(_MIXED_KINDS[i] for i in rng.integers(0, len(_MIXED_KINDS), m))
    return RandomGeometry(points * radius, normals, tangents, mu, mu_s, kinds)


def random_geometry(
    m: int,
    rng: np.random.Generator,
    *,
    models: tuple[str, ...] = ("linear",),
    radius: float = 1.0,
    mu_range: Sequence[float] = (0.2, 0.8),
    mu_s_range: Sequence[float] = (0.01, 0.1),
    tilt: float = 0.5,
    closure_J: int = 4,
    closure: str = "linearized",
    max_tries: int = 500,
) -> RandomGeometry:
    """Draw a random grasp geometry that is force-closure under every model in ``models``.

    Parameters
    ----------
    m : int
        Number of contacts, ``>= 2``.
    rng : numpy.random.Generator
        The only source of randomness.
    models : tuple of str
        Model names (:data:`MODELS`) whose grasp must pass the linearized force-closure
        test at ``(closure_J, 1)``.
    radius : float
        Sphere radius (length unit of positions and ``mu_s``).
    mu_range, mu_s_range : (float, float)
        Uniform ranges of ``mu`` and of ``mu_s / radius``.
    tilt : float
        Largest normal tilt as a fraction of the friction angle ``atan(mu)``, in [0, 1).
    closure_J : int
        Resolution of the rejection test.
    closure : {"linearized", "exact"}
        Which force-closure test a draw must pass: the linearized one at
        ``(closure_J, 1)`` (then every nested refinement passes it too), or the exact conic
        one (then the linearized test may still refuse the grasp at coarse resolutions:
        the draws for studying that disagreement).
    max_tries : int
        Draws before giving up.

    Raises
    ------
    InputError
        Bad parameters, or no force-closure draw within ``max_tries``.
    """
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 2:
        raise InputError(f"m must be an integer >= 2, got {m!r}")
    mu_range = _check_range("mu_range", mu_range, 1e-6)
    mu_s_range = _check_range("mu_s_range", mu_s_range, 0.0)
    if not 0.0 <= float(tilt) < 1.0:
        raise InputError(f"tilt must be in [0, 1), got {tilt}")
    if not float(radius) > 0:
        raise InputError(f"radius must be > 0, got {radius}")
    for model in models:
        if model not in MODELS:
            raise UnknownNameError(f"unknown random-grasp model {model!r}; known: {MODELS}")
    if closure not in ("linearized", "exact"):
        raise InputError(f"closure must be 'linearized' or 'exact', got {closure!r}")
    exact = closure == "exact"
    for _ in range(int(max_tries)):
        geometry = _draw_geometry(int(m), rng, float(radius), mu_range, mu_s_range, tilt)
        if all(force_closure(geometry.grasp(model), J=closure_J, K=1, exact=exact)
               for model in models):
            return geometry
    raise InputError(
        f"no force-closure grasp of {m} contacts under {models} in {max_tries} draws "
        "(two hard fingers can never be force-closure)"
    )


def random_grasp(
    m: int, rng: np.random.Generator, model: str = "linear", **options: Any
) -> Grasp:
    """Draw a random force-closure grasp of ``m`` contacts (see :func:`random_geometry`).

    Parameters
    ----------
    m : int
    rng : numpy.random.Generator
    model : {"linear", "elliptical", "hard", "mixed"}
    **options
        Passed to :func:`random_geometry` (``radius``, ``mu_range``, ``tilt``...).
    """
    return random_geometry(m, rng, models=(model,), **options).grasp(model)


def random_wrenches(
    n: int,
    rng: np.random.Generator,
    *,
    radius: float = 1.0,
    force_scale: float = 1.0,
    torque_fraction: float = 0.25,
) -> tuple[np.ndarray, np.ndarray]:
    """Random external wrenches, a fraction of them torque-dominated.

    A regular wrench has a force with i.i.d. normal components of scale ``force_scale``
    and a torque of scale ``force_scale * radius``. A torque-dominated wrench keeps the
    torque and shrinks the force twentyfold, so the fingers must resist mostly a twist
    (the case where the spin moment and the linearization of the soft-finger cone matter
    most).

    Returns
    -------
    wrenches : ndarray, shape (n, 6)
    torque_dominated : ndarray of bool, shape (n,)
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"n must be an integer >= 1, got {n!r}")
    if not 0.0 <= torque_fraction <= 1.0:
        raise InputError(f"torque_fraction must be in [0, 1], got {torque_fraction}")
    force = rng.standard_normal((n, 3)) * force_scale
    torque = rng.standard_normal((n, 3)) * force_scale * radius
    dominated = rng.uniform(size=n) < torque_fraction
    force[dominated] *= 0.05
    return np.hstack([force, torque]), dominated
