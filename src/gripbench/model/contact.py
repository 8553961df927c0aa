"""A contact: where a fingertip touches the object, its frame and its contact model."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models import ContactModel
from gripbench.validation import UNIT_TOL, as_finite_array, as_unit_vector

__all__ = ["Contact", "default_tangent"]


def default_tangent(normal: np.ndarray) -> np.ndarray:
    """Return the deterministic tangent ``o`` used when a contact is given no tangent.

    ``o`` is the world ``z`` axis projected onto the tangent plane of ``normal`` and
    normalized; when the normal is within about 25 degrees of ``+-z`` (``|n_z| > 0.9``) the
    world ``x`` axis is projected instead. For horizontal normals this gives ``o = z``, the
    convention of the paper's flask example.
    """
    n = np.asarray(normal, dtype=float)
    ref = np.array([0.0, 0.0, 1.0]) if abs(n[2]) <= 0.9 else np.array([1.0, 0.0, 0.0])
    o = ref - (ref @ n) * n
    return o / np.linalg.norm(o)


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact of a grasp.

    Parameters
    ----------
    position : array_like, shape (3,)
        Contact point ``r_i`` in the object frame.
    normal : array_like, shape (3,)
        Inward unit normal ``n_i`` (pointing into the object). Must have unit length
        (within 1e-6); it is renormalized exactly.
    tangent : array_like, shape (3,), optional
        Unit tangent ``o_i``, orthogonal to ``normal`` (within 1e-6). The third axis is
        ``t_i = n_i x o_i`` (a right-handed frame). When omitted,
        :func:`default_tangent` builds one.
    model : ContactModel
        :class:`~gripbench.Frictionless`, :class:`~gripbench.HardFinger` or
        :class:`~gripbench.SoftFinger`, or any other :class:`~gripbench.ContactModel`
        (keyword only).
    """

    position: np.ndarray
    normal: np.ndarray
    tangent: Any = None  # an ndarray after __post_init__ (default_tangent when None)
    model: ContactModel = field(kw_only=True)

    def __post_init__(self) -> None:
        """Validate the position, frame and model (InputError if bad); store read-only arrays."""
        pos = as_finite_array(self.position, (3,), "position")
        n = as_unit_vector(self.normal, "normal")
        if self.tangent is None:
            o = default_tangent(n)
        else:
            o = as_unit_vector(self.tangent, "tangent")
            dot = float(o @ n)
            if abs(dot) > UNIT_TOL:
                raise InputError(
                    f"tangent must be orthogonal to normal, got tangent . normal = {dot:.3g}"
                )
            o = o - dot * n
            o = o / np.linalg.norm(o)
        if not isinstance(self.model, ContactModel):
            raise InputError(
                "model must be Frictionless(), HardFinger(mu) or SoftFinger(mu, mu_s, model), "
                f"got {self.model!r}"
            )
        for name, arr in (("position", pos), ("normal", n), ("tangent", o)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def binormal(self) -> np.ndarray:
        """The third frame axis ``t = n x o``."""
        return np.cross(self.normal, self.tangent)

    @property
    def frame(self) -> np.ndarray:
        """Rotation matrix with columns ``[n, o, t]``."""
        return np.column_stack([self.normal, self.tangent, self.binormal])

    def contact_matrix(self) -> np.ndarray:
        """Return the 6 x 4 matrix ``G_i`` of eq. (3), columns for ``f_n, f_o, f_t, f_s``."""
        n, o, t, r = self.normal, self.tangent, self.binormal, self.position
        top = np.column_stack([n, o, t, np.zeros(3)])
        bottom = np.column_stack([np.cross(r, n), np.cross(r, o), np.cross(r, t), n])
        return np.vstack([top, bottom])

    def moved(self, rotation: Any, translation: Any) -> Contact:
        """Return the contact after the rigid motion ``x -> R x + p`` of the object frame."""
        R = as_finite_array(rotation, (3, 3), "rotation")
        p = as_finite_array(translation, (3,), "translation")
        return Contact(
            position=R @ self.position + p,
            normal=R @ self.normal,
            tangent=R @ self.tangent,
            model=self.model,
        )

    def __repr__(self) -> str:
        """Show the position, normal, tangent and contact model."""
        return (
            f"Contact(position={self.position.tolist()}, normal={self.normal.tolist()}, "
            f"tangent={self.tangent.tolist()}, model={self.model!r})"
        )
