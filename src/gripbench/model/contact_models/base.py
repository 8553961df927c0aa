"""The interface every contact model implements, and the helpers the models share.

See :mod:`gripbench.model.contact_models` for the models and the conventions (the force
4-vector, the section ``S``, the edges of eq. (9)-(10)).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models.compiled_cone import CompiledCone

__all__ = [
    "AUXILIARY",
    "F_N",
    "F_O",
    "F_S",
    "F_T",
    "ContactModel",
    "SOCLayout",
    "as_directions",
    "coulomb_layout",
    "model_from_dict",
    "radial_unit",
    "ring_vertices",
    "tangential_norm",
]

_SNAP = 1e-15
F_N, F_O, F_T, F_S = 0, 1, 2, 3
"""Indices of the components of ``f = [f_n, f_o, f_t, f_s]``."""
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


def tangential_norm(f: np.ndarray) -> np.ndarray:
    """Return the magnitude ``||(f_o, f_t)||`` of the tangential force of forces (..., 4)."""
    return np.hypot(f[..., 1], f[..., 2])


def radial_unit(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``r = |(a_1, a_2)|`` and ``(a_1, a_2) / r`` (zero where ``r = 0``) of directions (..., 3)."""
    r = np.hypot(a[..., 0], a[..., 1])
    safe = np.where(r > 0, r, 1.0)
    return r, np.where(r[..., None] > 0, a[..., :2] / safe[..., None], 0.0)


def as_directions(directions: Any) -> np.ndarray:
    """Directions ``c`` as an (..., 3) array; (..., 2) rows get ``c_3 = 0``."""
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
        """Register a subclass under its ``kind`` (for :func:`model_from_dict`).

        A subclass that redefines :meth:`cone_violation` but not :meth:`compiled_cone` has a
        cone of its own: it gets the base class's :meth:`compiled_cone` (None), so that the
        verifier evaluates its own :meth:`cone_violation`, never the parent's cone.
        """
        super().__init_subclass__(**kwargs)
        kind = cls.__dict__.get("kind")
        if isinstance(kind, str):
            ContactModel._TYPES[kind] = cls
        if "cone_violation" in cls.__dict__ and "compiled_cone" not in cls.__dict__:
            cls.compiled_cone = ContactModel.compiled_cone  # type: ignore[method-assign]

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
        """Return the number of linearization edges at resolution ``(J, K)``."""

    @abstractmethod
    def edges(self, J: int, K: int) -> np.ndarray:
        """Edge rows ``[1, t1, t2, t3]`` of the linearization, shape (n_edges, 4)."""

    @abstractmethod
    def cone_violation(self, forces: np.ndarray) -> np.ndarray:
        """How far ``forces`` (..., 4) lie outside the exact cone, in force units (>= 0)."""

    def compiled_cone(self) -> CompiledCone | None:
        """Return the exact cone for the compiled verification, or None (a cone of its own).

        The built-in models return their family and coefficients
        (:mod:`~gripbench.model.contact_models.compiled_cone`), whose violation the
        verification's kernel computes with the formula of :meth:`cone_violation`; a model
        that returns None (the default) is verified by its own :meth:`cone_violation`.
        """
        return None

    def contains(self, forces: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each force (..., 4) lies in the exact cone, within ``tol`` force units."""
        return self.cone_violation(forces) <= tol

    @abstractmethod
    def soc_layout(self) -> SOCLayout:
        """Describe the exact cone as variables and SOC blocks (see :class:`SOCLayout`)."""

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
    def support_point(self, directions: Any) -> np.ndarray:
        """Return a point ``t`` of the exact section attaining ``sigma(c) = c . t``, shape (..., 3).

        Closed forms: the origin (frictionless), ``mu (c_1, c_2, 0) / r`` (hard finger,
        ``r = |(c_1, c_2)|``), the rim point or the pole ``(0, 0, mu_s sign(c_3))``, whichever
        is higher (soft linear), ``D^2 c / |D c|`` with ``D = diag(mu, mu, mu_s)`` (soft
        elliptical). Where ``c`` has no preferred point (``r = 0``, ``D c = 0``) the origin of
        the section's plane is returned.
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
        """Return the file description of the model (inverse of :func:`model_from_dict`)."""

    @classmethod
    @abstractmethod
    def _from_spec(cls, spec: Mapping[str, Any], variant: str | None) -> ContactModel:
        """Build from a file description (``variant``: the part after ``soft-``)."""


def model_from_dict(spec: Any) -> ContactModel:
    """Build a contact model from its file description (a dict, or a bare type name).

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
    unknown = sorted(set(spec) - {"type", "mu", "mu_s", "friction"})
    if unknown:
        raise InputError(
            f"contact model {spec!r}: unknown key(s) {', '.join(map(repr, unknown))}; "
            "known: type, mu, mu_s, friction"
        )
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


def coulomb_layout(mu: float) -> SOCLayout:
    """Variables ``f_n, f_o, f_t`` with ``||(f_o, f_t)|| <= mu f_n`` (no spin moment)."""
    variables = ((F_N, 1.0), (F_O, 1.0), (F_T, 1.0))
    return SOCLayout(variables, (("soc", ({0: mu}, {1: 1.0}, {2: 1.0})),))
