r"""Newton-Euler dynamics of a rigid body: the wrench a hand must supply to move it.

For a body of mass ``M`` and inertia tensor ``I`` (about its mass centre, in body axes)
whose body frame sits at the mass centre, with orientation ``R`` (body to world), body
angular velocity ``omega_b = (R^T dR/dt)^vee``, body linear velocity ``v_b = R^T dp/dt`` and
their time derivatives, the wrench the hand must apply, in the body frame and about the
mass centre, is

.. math::

    F = M (\\dot v_b + \\omega_b \\times v_b) - M R^T g, \\qquad
    \\tau = I \\dot\\omega_b + \\omega_b \\times I \\omega_b,

where ``g`` is the gravitational acceleration in the world frame (``(0, 0, -9.81)`` for
gravity pointing down ``-z``). The external wrench the body feels besides the hand (its
weight and inertial reaction) is the negative of this.

Units are the caller's, as long as they are consistent (SI: kg, kg m^2, m/s, rad/s give N
and N m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.validation import as_finite_array, as_scalar

__all__ = ["RigidBody", "solid_cone_inertia"]

_ROTATION_TOL = 1e-8


def solid_cone_inertia(mass: float, radius: float, height: float) -> np.ndarray:
    """Inertia tensor of a homogeneous solid right circular cone about its mass centre.

    The axis of the cone is ``z``; the mass centre lies on it, ``height / 4`` above the base.

    Parameters
    ----------
    mass : float
        Mass ``M`` (> 0).
    radius : float
        Base radius ``r`` (> 0).
    height : float
        Height ``h`` (> 0).

    Returns
    -------
    ndarray, shape (3, 3)
        ``diag(I_xx, I_yy, I_zz)`` with ``I_zz = 3/10 M r^2`` and
        ``I_xx = I_yy = 3/20 M r^2 + 3/80 M h^2``, in ``mass * length^2`` units.
    """
    M = as_scalar(mass, "mass", lower=0.0)
    r = as_scalar(radius, "radius", lower=0.0)
    h = as_scalar(height, "height", lower=0.0)
    transverse = 3.0 / 20.0 * M * r**2 + 3.0 / 80.0 * M * h**2
    return np.diag([transverse, transverse, 3.0 / 10.0 * M * r**2])


@dataclass(frozen=True, eq=False)
class RigidBody:
    """Mass properties of a rigid body whose body frame sits at its mass centre.

    Parameters
    ----------
    mass : float
        Mass ``M`` (> 0).
    inertia : array_like, shape (3, 3)
        Inertia tensor about the mass centre in body axes; symmetric positive definite.
    """

    mass: float
    inertia: np.ndarray

    def __post_init__(self) -> None:
        """Check the mass and that the inertia is symmetric positive definite (else InputError)."""
        mass = as_scalar(self.mass, "mass", lower=0.0)
        inertia = as_finite_array(self.inertia, (3, 3), "inertia")
        scale = float(np.max(np.abs(inertia)))
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-9 * scale):
            raise InputError(f"inertia must be symmetric, got {inertia.tolist()}")
        inertia = 0.5 * (inertia + inertia.T)
        if scale == 0.0 or np.linalg.eigvalsh(inertia)[0] <= 0.0:
            raise InputError(f"inertia must be positive definite, got {inertia.tolist()}")
        inertia.setflags(write=False)
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "inertia", inertia)

    def required_wrench(
        self,
        rotation: Any,
        omega_b: Any,
        domega_b: Any,
        v_b: Any,
        dv_b: Any,
        gravity: Any = (0.0, 0.0, -9.81),
    ) -> np.ndarray:
        """Return the wrench ``[F; tau]`` the hand must apply (body frame, about the mass centre).

        Every argument but ``gravity`` may carry leading batch dimensions, which broadcast.

        Parameters
        ----------
        rotation : array_like, shape (..., 3, 3)
            Orientation ``R`` of the body frame in the world frame (a proper rotation).
        omega_b, domega_b : array_like, shape (..., 3)
            Body angular velocity ``(R^T dR/dt)^vee`` and its time derivative.
        v_b, dv_b : array_like, shape (..., 3)
            Body linear velocity ``R^T dp/dt`` of the mass centre and its time derivative.
        gravity : array_like, shape (3,)
            Gravitational acceleration in the world frame.

        Returns
        -------
        ndarray, shape (..., 6)
            ``F = M (dv_b + omega_b x v_b) - M R^T g`` and
            ``tau = I domega_b + omega_b x (I omega_b)``.
        """
        R = as_finite_array(rotation, (3, 3), "rotation", batch=True)
        w, dw, v, dv = (
            as_finite_array(x, (3,), name, batch=True)
            for x, name in ((omega_b, "omega_b"), (domega_b, "domega_b"), (v_b, "v_b"),
                            (dv_b, "dv_b"))
        )
        g = as_finite_array(gravity, (3,), "gravity")
        try:
            np.broadcast_shapes(R.shape[:-2], w.shape[:-1], dw.shape[:-1],
                                        v.shape[:-1], dv.shape[:-1])
        except ValueError as exc:
            raise InputError(f"batch dimensions do not broadcast: {exc}") from exc
        RtR = np.swapaxes(R, -1, -2) @ R
        if not np.allclose(RtR, np.eye(3), atol=_ROTATION_TOL) or np.any(np.linalg.det(R) < 0):
            raise InputError("rotation must be a proper rotation matrix (R^T R = I, det R = 1)")
        g_body = np.einsum("...ji,j->...i", R, g)  # R^T g
        force = self.mass * (dv + np.cross(w, v) - g_body)
        inertia_t = self.inertia.T
        torque = dw @ inertia_t + np.cross(w, w @ inertia_t)
        return np.concatenate(np.broadcast_arrays(force, torque), axis=-1)
