"""Point contacts: :class:`Frictionless` and :class:`HardFinger` (Coulomb friction)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models.base import (
    F_N,
    ContactModel,
    SOCLayout,
    as_directions,
    coulomb_layout,
    radial_unit,
    ring_vertices,
    tangential_norm,
)
from gripbench.model.contact_models.compiled_cone import COULOMB, FRICTIONLESS, CompiledCone
from gripbench.validation import MAX_FRICTION, as_scalar, check_resolution

__all__ = ["Frictionless", "HardFinger"]


@dataclass(frozen=True)
class Frictionless(ContactModel):
    """Frictionless point contact: only a compressive normal force."""

    kind: ClassVar[str] = "frictionless"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, False, False, False)

    def n_edges(self, J: int, K: int) -> int:
        """Return the number of linearization edges (always 1)."""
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

    def compiled_cone(self) -> CompiledCone:
        """Return the frictionless family (see :meth:`ContactModel.compiled_cone`)."""
        return CompiledCone(FRICTIONLESS, 0.0, 0.0)

    def soc_layout(self) -> SOCLayout:
        """One variable ``f_n`` with ``f_n >= 0``."""
        return SOCLayout(((F_N, 1.0),), (("nonneg", ({0: 1.0},)),))

    def support(self, directions: Any) -> np.ndarray:
        """Support function of the section ``{0}``: zero (see :meth:`ContactModel.support`)."""
        return np.zeros(as_directions(directions).shape[:-1])

    def support_point(self, directions: Any) -> np.ndarray:
        """Return the origin (see :meth:`ContactModel.support_point`)."""
        return np.zeros(as_directions(directions).shape)

    def section_dim(self) -> int:
        """0: the section is the origin."""
        return 0

    def to_dict(self) -> dict[str, Any]:
        """``{"type": "frictionless"}``."""
        return {"type": self.kind}

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], variant: str | None) -> Frictionless:
        if variant:
            raise InputError(f"unknown contact model type {spec['type']!r}")
        return cls()


@dataclass(frozen=True)
class HardFinger(ContactModel):
    """Point contact with Coulomb friction coefficient ``mu`` (no spin moment)."""

    mu: float
    kind: ClassVar[str] = "hard"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, True, True, False)

    def __post_init__(self) -> None:
        """Check ``mu`` (positive, finite, at most ``MAX_FRICTION``) and store it as a float."""
        object.__setattr__(self, "mu", as_scalar(self.mu, "mu", lower=0.0, upper=MAX_FRICTION))

    def n_edges(self, J: int, K: int) -> int:
        """Return the number of linearization edges, ``J``."""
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
        friction = tangential_norm(f) / self.mu - f[..., 0]
        return np.maximum.reduce([friction, np.abs(f[..., 3]), np.zeros(f.shape[:-1])])

    def compiled_cone(self) -> CompiledCone:
        """Return the Coulomb family with ``mu`` (see :meth:`ContactModel.compiled_cone`)."""
        return CompiledCone(COULOMB, self.mu, 0.0)

    def soc_layout(self) -> SOCLayout:
        """Variables ``f_n, f_o, f_t`` with ``||(f_o, f_t)|| <= mu f_n``."""
        return coulomb_layout(self.mu)

    def support(self, directions: Any) -> np.ndarray:
        """``mu |(c_1, c_2)|``, the disk's support function (see :meth:`ContactModel.support`)."""
        a = as_directions(directions)
        return self.mu * np.hypot(a[..., 0], a[..., 1])

    def support_point(self, directions: Any) -> np.ndarray:
        """Return the rim point ``mu (c_1, c_2, 0) / r``; see :meth:`ContactModel.support_point`."""
        a = as_directions(directions)
        t = np.zeros(a.shape)
        t[..., :2] = self.mu * radial_unit(a)[1]
        return t

    def section_dim(self) -> int:
        """2: the section is a disk of radius ``mu`` in the ``(t_1, t_2)`` plane."""
        return 2

    def _section_volume(self) -> float:
        return float(np.pi * self.mu**2)

    def to_dict(self) -> dict[str, Any]:
        """``{"type": "hard", "mu": mu}``."""
        return {"type": self.kind, "mu": self.mu}

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], variant: str | None) -> HardFinger:
        if variant:
            raise InputError(f"unknown contact model type {spec['type']!r}")
        return cls(spec["mu"])
