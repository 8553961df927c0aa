"""The soft finger: friction force plus a spin moment, with the linear or elliptical model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models.base import (
    AUXILIARY,
    F_N,
    F_O,
    F_S,
    F_T,
    ContactModel,
    SOCLayout,
    as_directions,
    coulomb_layout,
    radial_unit,
    ring_vertices,
    tangential_norm,
)
from gripbench.model.contact_models.compiled_cone import (
    SOFT_ELLIPTICAL,
    SOFT_LINEAR,
    CompiledCone,
)
from gripbench.validation import MAX_FRICTION, as_scalar, check_edge_count, check_resolution

__all__ = ["SoftFinger"]

_FRICTIONS = ("linear", "elliptical")


@dataclass(frozen=True, init=False)
class SoftFinger(ContactModel):
    """Soft finger contact: friction force plus a spin moment about the normal.

    Parameters
    ----------
    mu : float
        Coulomb coefficient for the tangential force, ``> 0``.
    mu_s : float
        Spin-moment coefficient (a length, in the caller's units), ``>= 0``: the paper's
        ``mu_s`` for the linear model and ``mu_s'`` for the elliptical model.
    model : {"linear", "elliptical"}
        Which soft-finger friction model (eq. 5 or 6); ``"linear"`` by default.
    friction : {"linear", "elliptical"}, optional
        The same choice under a clearer name (keyword only); give one of ``model`` and
        ``friction``, or both equal.
    """

    mu: float
    mu_s: float
    model: Literal["linear", "elliptical"]
    kind: ClassVar[str] = "soft"
    transmits: ClassVar[tuple[bool, bool, bool, bool]] = (True, True, True, True)

    def __init__(
        self,
        mu: float,
        mu_s: float,
        model: str | None = None,
        *,
        friction: str | None = None,
    ) -> None:
        if model is not None and friction is not None and model != friction:
            raise InputError(f"SoftFinger got model={model!r} and friction={friction!r}")
        choice = model if model is not None else friction
        choice = "linear" if choice is None else choice
        if choice not in _FRICTIONS:
            raise InputError(f"SoftFinger model must be 'linear' or 'elliptical', got {choice!r}")
        object.__setattr__(self, "mu", as_scalar(mu, "mu", lower=0.0, upper=MAX_FRICTION))
        object.__setattr__(self, "mu_s", as_scalar(mu_s, "mu_s", lower=0.0, strict=False,
                                                   upper=MAX_FRICTION))
        object.__setattr__(self, "model", choice)

    @property
    def friction(self) -> str:
        """The soft-finger friction model, ``"linear"`` or ``"elliptical"`` (= ``model``)."""
        return self.model

    @property
    def label(self) -> str:
        """Short name used in tables: ``soft-linear`` or ``soft-elliptical``."""
        return f"soft-{self.model}"

    @property
    def refines_K(self) -> bool:
        """True for the elliptical model; the linear one always uses ``K = 1``."""
        return self.model == "elliptical"

    def rings(self, K: int) -> int:
        """Return the number of rings actually used: 1 for the linear model, ``K`` otherwise."""
        return K if self.refines_K else 1

    def n_edges(self, J: int, K: int) -> int:
        """Return the number of linearization edges, ``2 J K' - J + 2`` with ``K' = rings(K)``."""
        J, K = check_resolution(J, K)
        k_used = self.rings(K)
        return 2 * J * k_used - J + 2

    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, t3]`` of eq. (9)-(10), shape (n_edges, 4).

        Order: ring ``k = -K`` (the lower pole) up to ``k = K`` (the upper pole), each ring
        in increasing ``j``.
        """
        J, K = check_resolution(J, K)
        check_edge_count(self.n_edges(J, K), "a soft contact", J, K)
        k_used = self.rings(K)
        verts = np.vstack(
            [ring_vertices(J, self.mu, self.mu_s, k, k_used) for k in range(-k_used, k_used + 1)]
        )
        return np.column_stack([np.ones(len(verts)), verts])

    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in normal-force units."""
        f = np.asarray(forces, dtype=float)
        tang = tangential_norm(f) / self.mu
        spin = np.abs(f[..., 3])
        if self.mu_s > 0:
            spin_term = spin / self.mu_s
        else:  # no spin moment allowed: any spin is an outright violation
            spin_term = np.where(spin > 0, np.inf, 0.0)
        need = tang + spin_term if self.model == "linear" else np.hypot(tang, spin_term)
        return np.maximum(need - f[..., 0], 0.0)

    def compiled_cone(self) -> CompiledCone:
        """Return the soft-linear or soft-elliptical family (:meth:`ContactModel.compiled_cone`)."""
        family = SOFT_LINEAR if self.model == "linear" else SOFT_ELLIPTICAL
        return CompiledCone(family, self.mu, self.mu_s)

    def soc_layout(self) -> SOCLayout:
        """Describe the soft-finger cone as SOC blocks, with ``g = f_s / mu_s`` as spin variable.

        Linear: variables ``f_n, f_o, f_t, g, a`` with ``||(f_o, f_t)|| <= mu a`` and
        ``|g| <= f_n - a`` (the bicone is the projection of these two blocks onto ``f``).
        Elliptical: ``f_n, f_o, f_t, g`` with ``||(f_o / mu, f_t / mu, g)|| <= f_n``.
        ``mu_s = 0``: the hard finger's block (no spin moment).
        """
        mu, mu_s = self.mu, self.mu_s
        if mu_s == 0:
            return coulomb_layout(mu)
        friction_vars = ((F_N, 1.0), (F_O, 1.0), (F_T, 1.0), (F_S, mu_s))
        if self.model == "linear":
            # local variables: 0 f_n, 1 f_o, 2 f_t, 3 g = f_s / mu_s, 4 a
            return SOCLayout(
                (*friction_vars, (AUXILIARY, 0.0)),
                (
                    ("soc", ({4: mu}, {1: 1.0}, {2: 1.0})),
                    ("nonneg", ({0: 1.0, 4: -1.0, 3: -1.0}, {0: 1.0, 4: -1.0, 3: 1.0})),
                ),
            )
        return SOCLayout(
            friction_vars, (("soc", ({0: 1.0}, {1: 1.0 / mu}, {2: 1.0 / mu}, {3: 1.0})),)
        )

    def support(self, directions: Any) -> np.ndarray:
        """``max(mu r, mu_s |c_3|)`` (linear) or ``hypot(mu r, mu_s c_3)`` (elliptical).

        ``r = |(c_1, c_2)|``; see :meth:`ContactModel.support`.
        """
        a = as_directions(directions)
        radial = self.mu * np.hypot(a[..., 0], a[..., 1])
        spin = self.mu_s * np.abs(a[..., 2])
        return np.maximum(radial, spin) if self.model == "linear" else np.hypot(radial, spin)

    def support_point(self, directions: Any) -> np.ndarray:
        """Rim point or pole (linear), ``D^2 c / |D c|`` (elliptical).

        See :meth:`ContactModel.support_point`.
        """
        a = as_directions(directions)
        if self.model == "elliptical":
            d2 = np.array([self.mu**2, self.mu**2, self.mu_s**2])
            scaled = a * d2
            norm = np.sqrt(np.sum(a * scaled, axis=-1))
            safe = np.where(norm > 0, norm, 1.0)
            return np.where(norm[..., None] > 0, scaled / safe[..., None], 0.0)
        r, unit = radial_unit(a)
        pole = self.mu_s * np.abs(a[..., 2]) > self.mu * r
        t = np.zeros(a.shape)
        t[..., :2] = np.where(pole[..., None], 0.0, self.mu * unit)
        t[..., 2] = np.where(pole, self.mu_s * np.sign(a[..., 2]), 0.0)
        return t

    def section_dim(self) -> int:
        """3 (a bicone or an ellipsoid); 2 when ``mu_s = 0`` (a flat disk)."""
        return 3 if self.mu_s > 0 else 2

    def _require_section(self) -> None:
        if self.mu_s <= 0:
            raise InputError("a soft finger's section is flat when mu_s = 0 (use HardFinger)")

    def _section_volume(self) -> float:
        factor = 4.0 / 3.0 if self.model == "elliptical" else 2.0 / 3.0
        return float(factor * np.pi * self.mu**2 * self.mu_s)

    def to_dict(self) -> dict[str, Any]:
        """``{"type": "soft", "mu": mu, "mu_s": mu_s, "friction": model}``."""
        return {"type": self.kind, "mu": self.mu, "mu_s": self.mu_s, "friction": self.model}

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], variant: str | None) -> SoftFinger:
        friction = variant or spec.get("friction", "linear")
        return cls(spec["mu"], spec["mu_s"], friction=friction)
