"""Contact models: the exact friction cones and their polyhedral linearizations.

Every model works on the 4-vector ``f = [f_n, f_o, f_t, f_s]`` of eq. (1): normal force,
the two tangential forces along ``o`` and ``t``, and the spin moment about the normal.
Components a model cannot transmit must be zero.

* :class:`Frictionless`: ``f_n >= 0`` only. One edge, the normal.
* :class:`HardFinger`: point contact with Coulomb friction, ``||(f_o, f_t)|| <= mu f_n``;
  linearized by the ``J`` edges of the ``k = 0`` ring of eq. (9).
* :class:`SoftFinger` with ``model="linear"``:
  ``f_n >= ||(f_o, f_t)|| / mu + |f_s| / mu_s``, a bicone section (eq. 5, 7); linearized
  by the ring ``k = 0`` and the two poles (``K = 1`` whatever ``K`` a call passes, as in the
  paper), ``J + 2`` edges.
* :class:`SoftFinger` with ``model="elliptical"``:
  ``f_n >= sqrt((f_o^2 + f_t^2) / mu^2 + f_s^2 / mu_s^2)`` (eq. 6, 8, with ``mu_s`` playing
  the paper's ``mu_s'``); linearized by the rings ``k = -K..K`` of eq. (9),
  ``l = 2 J K - J + 2`` edges.

Edges are rows ``s = [1, t_1, t_2, t_3]`` (eq. 10) whose vertices ``t`` lie on the boundary
of the exact section, so the polyhedral cone is inscribed in the exact one. Angles are
computed as ``2 pi (j / J)`` so that nested grids (``J -> 2 J``, ``K -> 2 K``) produce
bit-identical shared edges, and values within 1e-15 of zero (cos(pi/2) in floating point)
are snapped to exactly zero so that the poles are exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from .errors import InputError
from .validation import as_scalar, check_resolution

__all__ = [
    "ContactModel",
    "Frictionless",
    "HardFinger",
    "SoftFinger",
    "ring_vertices",
]

_SNAP = 1e-15


def _snap(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    values[np.abs(values) < _SNAP] = 0.0
    return values


def ring_vertices(J: int, mu: float, mu_spin: float, k: int, K: int) -> np.ndarray:
    """Vertices ``t_jk`` of eq. (9) for one ring ``k`` (``-K <= k <= K``), shape (J or 1, 3).

    The ring ``k = +-K`` is the single pole ``(0, 0, +-mu_spin)``.
    """
    if abs(k) == K:
        return np.array([[0.0, 0.0, float(np.sign(k)) * mu_spin]])
    frac = np.arange(J) / J
    angle = 2.0 * np.pi * frac
    elev = np.pi * (k / (2 * K))
    c_el, s_el = np.cos(elev), np.sin(elev)
    ring = np.column_stack(
        [
            mu * _snap(np.cos(angle)) * c_el,
            mu * _snap(np.sin(angle)) * c_el,
            np.full(J, mu_spin * s_el),
        ]
    )
    return _snap(ring)


def _tangential_norm(f: np.ndarray) -> np.ndarray:
    return np.hypot(f[..., 1], f[..., 2])


@dataclass(frozen=True)
class Frictionless:
    """Frictionless point contact: only a compressive normal force."""

    kind: ClassVar[str] = "frictionless"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, False, False, False)

    def n_edges(self, J: int, K: int) -> int:
        """Number of linearization edges (always 1)."""
        check_resolution(J, K)
        return 1

    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, t3]``, shape (1, 4): the normal."""
        check_resolution(J, K)
        return np.array([[1.0, 0.0, 0.0, 0.0]])

    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in force units (>= 0)."""
        f = np.asarray(forces, dtype=float)
        return np.maximum.reduce(
            [-f[..., 0], np.abs(f[..., 1]), np.abs(f[..., 2]), np.abs(f[..., 3]),
             np.zeros(f.shape[:-1])]
        )

    def contains(self, forces: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each force lies in the exact cone, within ``tol`` force units."""
        return self.cone_violation(forces) <= tol


@dataclass(frozen=True)
class HardFinger:
    """Point contact with Coulomb friction coefficient ``mu`` (no spin moment)."""

    mu: float
    kind: ClassVar[str] = "hard"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, True, True, False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", as_scalar(self.mu, "mu", lower=0.0))

    def n_edges(self, J: int, K: int) -> int:
        """Number of linearization edges, ``J``."""
        J, K = check_resolution(J, K)
        return J

    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, 0]`` of the ``k = 0`` ring, shape (J, 4)."""
        J, K = check_resolution(J, K)
        ring = ring_vertices(J, self.mu, 0.0, 0, 1)
        return np.column_stack([np.ones(J), ring])

    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in normal-force units."""
        f = np.asarray(forces, dtype=float)
        friction = _tangential_norm(f) / self.mu - f[..., 0]
        return np.maximum.reduce([friction, np.abs(f[..., 3]), np.zeros(f.shape[:-1])])

    def contains(self, forces: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each force lies in the exact cone, within ``tol`` force units."""
        return self.cone_violation(forces) <= tol


@dataclass(frozen=True)
class SoftFinger:
    """Soft finger contact: friction force plus a spin moment about the normal.

    Parameters
    ----------
    mu : float
        Coulomb coefficient for the tangential force, ``> 0``.
    mu_s : float
        Spin-moment coefficient (a length, in the caller's units), ``>= 0``: the paper's
        ``mu_s`` for the linear model and ``mu_s'`` for the elliptical model.
    model : {"linear", "elliptical"}
        Which soft-finger friction model (eq. 5 or 6).
    """

    mu: float
    mu_s: float
    model: Literal["linear", "elliptical"] = "linear"
    kind: ClassVar[str] = "soft"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, True, True, True)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", as_scalar(self.mu, "mu", lower=0.0))
        object.__setattr__(self, "mu_s", as_scalar(self.mu_s, "mu_s", lower=0.0, strict=False))
        if self.model not in ("linear", "elliptical"):
            raise InputError(
                f"SoftFinger model must be 'linear' or 'elliptical', got {self.model!r}"
            )

    @property
    def label(self) -> str:
        """Short name used in tables: ``soft-linear`` or ``soft-elliptical``."""
        return f"soft-{self.model}"

    def rings(self, K: int) -> int:
        """The number of rings actually used: 1 for the linear model, ``K`` otherwise."""
        return 1 if self.model == "linear" else K

    def n_edges(self, J: int, K: int) -> int:
        """Number of linearization edges, ``2 J K' - J + 2`` with ``K' = rings(K)``."""
        J, K = check_resolution(J, K)
        k_used = self.rings(K)
        return 2 * J * k_used - J + 2

    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, t3]`` of eq. (9)-(10), shape (n_edges, 4).

        Order: ring ``k = -K`` (the lower pole) up to ``k = K`` (the upper pole), each ring
        in increasing ``j``.
        """
        J, K = check_resolution(J, K)
        k_used = self.rings(K)
        verts = np.vstack(
            [ring_vertices(J, self.mu, self.mu_s, k, k_used) for k in range(-k_used, k_used + 1)]
        )
        return np.column_stack([np.ones(len(verts)), verts])

    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in normal-force units."""
        f = np.asarray(forces, dtype=float)
        tang = _tangential_norm(f) / self.mu
        spin = np.abs(f[..., 3])
        if self.mu_s > 0:
            spin_term = spin / self.mu_s
        else:  # no spin moment allowed: any spin is an outright violation
            spin_term = np.where(spin > 0, np.inf, 0.0)
        need = tang + spin_term if self.model == "linear" else np.hypot(tang, spin_term)
        return np.maximum(need - f[..., 0], 0.0)

    def contains(self, forces: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each force lies in the exact cone, within ``tol`` force units."""
        return self.cone_violation(forces) <= tol


ContactModel = Frictionless | HardFinger | SoftFinger
"""Any of the contact model types."""


def model_label(model: ContactModel) -> str:
    """Short name of a contact model for tables (``frictionless``, ``hard``, ``soft-linear``...)."""
    return model.label if isinstance(model, SoftFinger) else model.kind
