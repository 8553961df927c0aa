"""Contact models: the exact friction cones and their polyhedral linearizations.

Every model works on the 4-vector ``f = [f_n, f_o, f_t, f_s]`` of eq. (1): normal force,
the two tangential forces along ``o`` and ``t``, and the spin moment about the normal.
Components a model cannot transmit must be zero.

* :class:`Frictionless`: ``f_n >= 0`` only. One edge, the normal.
* :class:`HardFinger`: point contact with Coulomb friction, ``||(f_o, f_t)|| <= mu f_n``;
  linearized by the ``J`` edges of the ``k = 0`` ring of eq. (9).
* :class:`SoftFinger` with ``friction="linear"``:
  ``f_n >= ||(f_o, f_t)|| / mu + |f_s| / mu_s``, a bicone section (eq. 5, 7); linearized
  by the ring ``k = 0`` and the two poles (``K = 1`` whatever ``K`` a call passes, as in the
  paper), ``J + 2`` edges.
* :class:`SoftFinger` with ``friction="elliptical"``:
  ``f_n >= sqrt((f_o^2 + f_t^2) / mu^2 + f_s^2 / mu_s^2)`` (eq. 6, 8, with ``mu_s`` playing
  the paper's ``mu_s'``); linearized by the rings ``k = -K..K`` of eq. (9),
  ``l = 2 J K - J + 2`` edges.

Each model owns everything about its cone through the :class:`ContactModel` interface:
the edges of its linearization, the violation of a force, its second-order-cone blocks
(:meth:`ContactModel.soc_layout`), the support function and the volume of its section,
whether ``K`` refines it, and its file description (:meth:`ContactModel.to_dict`,
:func:`model_from_dict`). Code that needs one of these asks the model, never its type.

The *section* of a cone is ``S = {t : (1, t) in C}`` in the space ``t = (t_1, t_2, t_3)
= (f_o, f_t, f_s) / f_n``: the cone is ``{f_n >= 0, (f_o, f_t, f_s) in f_n S}``.

Edges are rows ``s = [1, t_1, t_2, t_3]`` (eq. 10) whose vertices ``t`` lie on the boundary
of the exact section, so the polyhedral cone is inscribed in the exact one. Angles are
computed as ``2 pi (j / J)`` so that nested grids (``J -> 2 J``, ``K -> 2 K``) produce
bit-identical shared edges, and values within 1e-15 of zero (cos(pi/2) in floating point)
are snapped to exactly zero so that the poles are exact.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from .errors import InputError
from .validation import as_scalar, check_resolution

__all__ = [
    "ContactModel",
    "Frictionless",
    "HardFinger",
    "SOCLayout",
    "SoftFinger",
    "model_from_dict",
    "model_label",
    "ring_vertices",
]

_SNAP = 1e-15
_N, _O, _T, _S = 0, 1, 2, 3  # components of f = [f_n, f_o, f_t, f_s]
AUXILIARY = -1
"""Component index of a variable that is no force component (see :class:`SOCLayout`)."""


def _snap(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    values[np.abs(values) < _SNAP] = 0.0
    return values


def ring_vertices(J: int, mu: float, mu_spin: float, k: int, K: int) -> np.ndarray:
    """Vertices ``t_jk`` of eq. (9) for one ring ``k`` (``-K <= k <= K``).

    Parameters
    ----------
    J : int
        Vertices per ring.
    mu, mu_spin : float
        Half-axes of the section along ``t_1, t_2`` and along ``t_3``.
    k, K : int
        The ring and the number of rings per half.

    Returns
    -------
    ndarray, shape (J, 3) or (1, 3)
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


def _directions(directions: Any) -> np.ndarray:
    a = np.asarray(directions, dtype=float)
    if a.ndim == 0 or a.shape[-1] not in (2, 3):
        raise InputError(f"support directions need shape (..., 3), got {a.shape}")
    if a.shape[-1] == 2:  # a direction in the (t_1, t_2) plane of a flat section
        a = np.concatenate([a, np.zeros((*a.shape[:-1], 1))], axis=-1)
    return a


@dataclass(frozen=True)
class SOCLayout:
    """The variables and second-order-cone blocks of one contact's exact cone.

    Attributes
    ----------
    variables : tuple of (int, float)
        One ``(component, scale)`` pair per variable: force component ``f[component]`` is
        ``scale`` times the variable; component :data:`AUXILIARY` (-1) marks a variable
        that is no force component. The first variable is always ``f_n`` with scale 1.
    blocks : tuple of (kind, rows)
        ``kind`` is ``"nonneg"`` (every row ``>= 0``) or ``"soc"`` (``row_0 >= ||rows_1:||``);
        each row is a mapping ``{variable index: coefficient}`` over this contact's
        variables.
    """

    variables: tuple[tuple[int, float], ...]
    blocks: tuple[tuple[Literal["nonneg", "soc"], tuple[Mapping[int, float], ...]], ...]


class ContactModel(ABC):
    """The interface every contact model implements (the model owns its cone).

    Subclasses are frozen dataclasses; ``kind`` names the type in files and tables.
    """

    kind: ClassVar[str]
    transmits: ClassVar[tuple[bool, bool, bool, bool]]
    _TYPES: ClassVar[dict[str, type[ContactModel]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        kind = cls.__dict__.get("kind")
        if isinstance(kind, str):
            ContactModel._TYPES[kind] = cls

    @property
    def label(self) -> str:
        """Short name used in tables (``frictionless``, ``hard``, ``soft-linear``...)."""
        return self.kind

    @property
    def refines_K(self) -> bool:
        """Whether ``K`` changes the linearization (only the soft-elliptical model)."""
        return False

    @abstractmethod
    def n_edges(self, J: int, K: int) -> int:
        """Number of linearization edges at resolution ``(J, K)``."""

    @abstractmethod
    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, t3]`` of the linearization, shape (n_edges, 4)."""

    @abstractmethod
    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in force units (>= 0)."""

    def contains(self, forces: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each force (..., 4) lies in the exact cone, within ``tol`` force units."""
        return self.cone_violation(forces) <= tol

    @abstractmethod
    def soc_layout(self) -> SOCLayout:
        """The exact cone as variables and second-order-cone blocks (see :class:`SOCLayout`)."""

    @abstractmethod
    def support(self, directions: Any) -> np.ndarray:
        """Support function of the exact section, ``sigma(c) = max_{t in S} c . t``.

        With ``c = (c_1, c_2, c_3)`` the coefficients of ``(f_o, f_t, f_s)``, the largest
        value of ``c_n f_n + c_1 f_o + c_2 f_t + c_3 f_s`` over the cone's forces with
        ``f_n = 1`` is ``c_n + sigma(c)``. Closed forms: ``0`` (frictionless),
        ``mu |(c_1, c_2)|`` (hard finger, a disk), ``max(mu |(c_1, c_2)|, mu_s |c_3|)``
        (soft linear: the convex hull of the rim circle and the two poles) and
        ``sqrt(mu^2 (c_1^2 + c_2^2) + mu_s^2 c_3^2)`` (soft elliptical).

        Parameters
        ----------
        directions : array_like, shape (..., 3)
            The vectors ``c`` (need not be unit); shape (..., 2) means ``c_3 = 0``.

        Returns
        -------
        ndarray, shape (...)
            ``sigma(c)`` for each direction; positively homogeneous and convex in ``c``.
        """

    @abstractmethod
    def section_dim(self) -> int:
        """Dimension of the section: 0 (a point), 2 (a disk) or 3."""

    def section_vertices(self, J: int, K: int = 1) -> np.ndarray:
        """Vertices ``t_jk`` of eq. (9) in the section's own coordinates, (l, section_dim)."""
        self._require_section()
        return self.edges(J, K)[:, 1 : 1 + self.section_dim()]

    def section_volume(self) -> float:
        """Volume of the exact section (the area for a flat one).

        Raises
        ------
        InputError
            When the section is a point (a frictionless contact) or flat inside a 3-D
            model (a soft finger with ``mu_s = 0``).
        """
        self._require_section()
        return self._section_volume()

    def _section_volume(self) -> float:  # pragma: no cover - models with a section override
        raise NotImplementedError

    def _require_section(self) -> None:
        if self.section_dim() == 0:
            raise InputError(f"the section of {self!r} is a single point")

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The file description of the model (inverse of :func:`model_from_dict`)."""

    @classmethod
    @abstractmethod
    def _from_spec(cls, spec: Mapping[str, Any], variant: str | None) -> ContactModel:
        """Build from a file description (``variant``: the part after ``soft-``)."""


def model_from_dict(spec: Any) -> ContactModel:
    """A contact model from its file description (a dict, or a bare type name).

    Parameters
    ----------
    spec : dict or str
        ``{"type": "frictionless"}``, ``{"type": "hard", "mu": ...}``,
        ``{"type": "soft", "mu": ..., "mu_s": ..., "friction": "linear"}``; the type may
        also be ``soft-linear`` or ``soft-elliptical``, and a string is a bare type.

    Raises
    ------
    InputError
        For an unknown type or a missing coefficient.
    """
    if isinstance(spec, str):
        spec = {"type": spec}
    if not isinstance(spec, Mapping) or "type" not in spec:
        raise InputError(f"a contact model needs a 'type', got {spec!r}")
    kind, _, variant = str(spec["type"]).lower().partition("-")
    cls = ContactModel._TYPES.get(kind)
    if cls is None:
        names = ", ".join(sorted(ContactModel._TYPES))
        raise InputError(
            f"unknown contact model type {spec['type']!r}; use {names}, soft-linear or "
            "soft-elliptical"
        )
    try:
        return cls._from_spec(spec, variant or None)
    except KeyError as exc:
        raise InputError(f"contact model {spec!r} misses {exc.args[0]!r}") from exc


@dataclass(frozen=True)
class Frictionless(ContactModel):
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

    def soc_layout(self) -> SOCLayout:
        """One variable ``f_n`` with ``f_n >= 0``."""
        return SOCLayout(((_N, 1.0),), (("nonneg", ({0: 1.0},)),))

    def support(self, directions: Any) -> np.ndarray:
        """Support function of the section ``{0}``: zero (see :meth:`ContactModel.support`)."""
        return np.zeros(_directions(directions).shape[:-1])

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

    def soc_layout(self) -> SOCLayout:
        """Variables ``f_n, f_o, f_t`` with ``||(f_o, f_t)|| <= mu f_n``."""
        return _friction_layout(self.mu)

    def support(self, directions: Any) -> np.ndarray:
        """``mu |(c_1, c_2)|``, the disk's support function (see :meth:`ContactModel.support`)."""
        a = _directions(directions)
        return self.mu * np.hypot(a[..., 0], a[..., 1])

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


def _friction_layout(mu: float) -> SOCLayout:
    return SOCLayout(((_N, 1.0), (_O, 1.0), (_T, 1.0)), (("soc", ({0: mu}, {1: 1.0}, {2: 1.0})),))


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
        model: Literal["linear", "elliptical"] | None = None,
        *,
        friction: Literal["linear", "elliptical"] | None = None,
    ) -> None:
        if model is not None and friction is not None and model != friction:
            raise InputError(f"SoftFinger got model={model!r} and friction={friction!r}")
        choice = model if model is not None else friction
        choice = "linear" if choice is None else choice
        if choice not in _FRICTIONS:
            raise InputError(f"SoftFinger model must be 'linear' or 'elliptical', got {choice!r}")
        object.__setattr__(self, "mu", as_scalar(mu, "mu", lower=0.0))
        object.__setattr__(self, "mu_s", as_scalar(mu_s, "mu_s", lower=0.0, strict=False))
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
        """The number of rings actually used: 1 for the linear model, ``K`` otherwise."""
        return K if self.refines_K else 1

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

    def soc_layout(self) -> SOCLayout:
        """The soft-finger cone as SOC blocks, with ``g = f_s / mu_s`` as spin variable.

        Linear: variables ``f_n, f_o, f_t, g, a`` with ``||(f_o, f_t)|| <= mu a`` and
        ``|g| <= f_n - a`` (the bicone is the projection of these two blocks onto ``f``).
        Elliptical: ``f_n, f_o, f_t, g`` with ``||(f_o / mu, f_t / mu, g)|| <= f_n``.
        ``mu_s = 0``: the hard finger's block (no spin moment).
        """
        mu, mu_s = self.mu, self.mu_s
        if mu_s == 0:
            return _friction_layout(mu)
        friction_vars = ((_N, 1.0), (_O, 1.0), (_T, 1.0), (_S, mu_s))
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
        a = _directions(directions)
        radial = self.mu * np.hypot(a[..., 0], a[..., 1])
        spin = self.mu_s * np.abs(a[..., 2])
        return np.maximum(radial, spin) if self.model == "linear" else np.hypot(radial, spin)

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


def model_label(model: ContactModel) -> str:
    """Short name of a contact model for tables (``frictionless``, ``hard``, ``soft-linear``...)."""
    return model.label
