"""The whirling conical flask of the paper's section 4 (Fig. 2 and Fig. 3).

A soft three-fingered hand holds a conical flask of mass ``M = 0.1 kg`` near its neck and
moves it so that its axis sweeps a cone about the vertical while the flask spins about its
own axis. The paper's printed formula for the motion is not self-consistent; gripbench uses
this reading of it:

* World frame ``{x0, y0, z0}`` with ``z0`` up and its origin at the centre of the circle
  that the mass centre travels. The flask axis and ``z0`` meet at the pivot
  ``O = (0, 0, a cos(phi))`` at the angle ``phi = pi/12``; ``a = 0.12 m`` is the distance
  from ``O`` to the mass centre.
* Orientation of the body frame ``R(t) = Rz(Omega t) Ry(-phi) Rz(-omega_s t)`` with the
  whirl rate ``Omega = 2 pi rad/s`` and the spin rate ``omega_s = 2 pi / 3 rad/s``. The
  flask axis is ``z_b(t) = R(t) e3``; the paper's axis ``w2`` is ``-z_b``.
* Mass centre ``p_c(t) = O - a z_b(t)``, a horizontal circle of radius ``a sin(phi)`` in
  the plane ``z0 = 0``. The body frame has its origin at the mass centre and axes ``R(t)``.
* Contacts, in the body frame (mm), as printed: ``r1 = (16, 0, 105)``,
  ``r2 = (-8, -8 sqrt3, 105)``, ``r3 = (-8, 8 sqrt3, 105)``; horizontal inward normals
  ``n_i`` (towards the ``z_b`` axis), ``o_i = z_b = (0, 0, 1)``, ``t_i = n_i x o_i``. The
  contact matrices ``G_i`` are then exactly the paper's printed ones.
* Soft fingers with ``mu = 0.2`` and ``mu_s = 0.4 mm`` (``mu_s`` is the paper's ``mu_s'``
  for the elliptical model).
* The paper gives no inertia tensor. The default is a homogeneous solid cone of base radius
  40 mm and height 140 mm about its mass centre, axis ``z_b``
  (``diag(9.75e-5, 9.75e-5, 4.8e-5) kg m^2``).

The wrench the hand must supply, in the body frame and about the mass centre, is the
Newton-Euler wrench (:class:`gripbench.model.dynamics.RigidBody`) with ``g = (0, 0, -9.8) m/s^2``;
the external wrench ``w_ext`` is its negative, and the fingers balance it:
``sum_i G_i f_i = -w_ext``. Every body-frame quantity depends on time through
``Rz(omega_s t)`` alone, so ``w_ext`` has the period ``2 pi / omega_s = 3 s``.

Units
-----
Inputs describing the motion are SI: ``mass`` in kg, ``inertia`` in **kg m^2**, ``a`` in m,
angles in rad, rates in rad/s, ``g`` in m/s^2. The grasp geometry is in mm (contact
positions, ``mu_s``), so wrenches are returned as ``[force in N; torque in N mm]``, the
units of the paper's Fig. 3. Kinematic helpers (:meth:`WhirlingFlask.mass_centre`,
:meth:`WhirlingFlask.body_velocity`...) return SI values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import SoftFinger
from gripbench.model.dynamics import RigidBody, solid_cone_inertia
from gripbench.model.grasp import Grasp
from gripbench.validation import as_scalar

__all__ = ["CONTACT_POSITIONS_MM", "WhirlingFlask", "whirling_flask"]

_SQRT3 = float(np.sqrt(3.0))
CONTACT_POSITIONS_MM = np.array(
    [[16.0, 0.0, 105.0], [-8.0, -8.0 * _SQRT3, 105.0], [-8.0, 8.0 * _SQRT3, 105.0]]
)
"""Fingertip positions ``r_i`` in the body frame (mm), as printed in the paper."""
CONTACT_POSITIONS_MM.setflags(write=False)

_E3 = np.array([0.0, 0.0, 1.0])
_MM_PER_M = 1000.0
_CONE_RADIUS_M = 0.040  # default inertia: solid cone, base radius 40 mm ...
_CONE_HEIGHT_M = 0.140  # ... and height 140 mm
_MAX_GYRATION_M = 1.0  # a radius of gyration beyond this means the inertia is not in kg m^2


def _flask_grasp(model: str, mu: float, mu_s: float) -> Grasp:
    finger = SoftFinger(mu, mu_s, model)
    contacts = []
    for r in CONTACT_POSITIONS_MM:
        radial = np.array([r[0], r[1], 0.0])
        contacts.append(
            Contact(r, -radial / np.linalg.norm(radial), _E3, model=finger)
        )
    return Grasp(contacts)


def _times(t: Any) -> np.ndarray:
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"t must be a time or an array of times, got {t!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise InputError("t must be finite (no NaN or inf)")
    return arr


@dataclass(frozen=True, eq=False)
class WhirlingFlask:
    """The whirling flask scenario (see the module docstring for the motion and units).

    Build it with :func:`whirling_flask`. All time arguments ``t`` (s) may be scalars or
    arrays; results get the trailing shape of the quantity (``(3,)``, ``(3, 3)``, ``(6,)``).

    Attributes
    ----------
    model : {"linear", "elliptical"}
        Soft-finger friction model of the three contacts.
    mu : float
        Coulomb friction coefficient.
    mu_s : float
        Spin-moment coefficient (mm).
    inertia : ndarray, shape (3, 3)
        Inertia tensor about the mass centre in body axes (kg m^2); ``None`` at
        construction means the default solid cone of mass ``mass``.
    mass : float
        Mass (kg).
    a : float
        Distance from the pivot ``O`` to the mass centre (m).
    phi : float
        Angle between the flask axis and the vertical (rad).
    whirl_rate : float
        ``Omega``, rate of the whirl about ``z0`` (rad/s).
    spin_rate : float
        ``omega_s``, rate of the spin about ``-z_b`` (rad/s), nonzero.
    g : float
        Gravitational acceleration (m/s^2), pointing down ``-z0``.
    grasp : Grasp
        The three soft-finger contacts in the body frame (mm).
    """

    model: str = "linear"
    mu: float = 0.2
    mu_s: float = 0.4
    inertia: np.ndarray | None = None
    mass: float = 0.1
    a: float = 0.12
    phi: float = np.pi / 12
    whirl_rate: float = 2 * np.pi
    spin_rate: float = 2 * np.pi / 3
    g: float = 9.8
    grasp: Grasp = field(init=False, repr=False)
    _body: RigidBody = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Validate the parameters (InputError if bad), derive the inertia and build the grasp."""
        for name in ("a", "phi", "whirl_rate", "spin_rate", "g"):
            object.__setattr__(self, name, as_scalar(getattr(self, name), name))
        if self.a < 0:
            raise InputError(f"a must be >= 0, got {self.a}")
        if self.spin_rate == 0:
            raise InputError("spin_rate must be nonzero (the period is 2 pi / |spin_rate|)")
        inertia = self.inertia
        if inertia is None:
            inertia = solid_cone_inertia(self.mass, _CONE_RADIUS_M, _CONE_HEIGHT_M)
        body = RigidBody(self.mass, inertia)
        gyration = np.sqrt(np.linalg.eigvalsh(body.inertia)[-1] / body.mass)
        if gyration > _MAX_GYRATION_M:
            raise InputError(
                f"inertia gives a radius of gyration of {gyration:.3g} m; inertia is in "
                "kg m^2 (divide a kg mm^2 tensor by 1e6)"
            )
        object.__setattr__(self, "mass", body.mass)
        object.__setattr__(self, "inertia", body.inertia)
        object.__setattr__(self, "_body", body)
        object.__setattr__(self, "grasp", _flask_grasp(self.model, self.mu, self.mu_s))

    @property
    def period(self) -> float:
        """Period of ``w_ext`` in the body frame, ``2 pi / |omega_s|`` (s); 3 s by default."""
        return 2 * np.pi / abs(self.spin_rate)

    @property
    def pivot(self) -> np.ndarray:
        """The pivot ``O = (0, 0, a cos(phi))`` where the flask axis meets ``z0`` (m)."""
        return np.array([0.0, 0.0, self.a * np.cos(self.phi)])

    def rotation(self, t: Any) -> np.ndarray:
        """Orientation ``R(t) = Rz(Omega t) Ry(-phi) Rz(-omega_s t)``, shape (..., 3, 3)."""
        t = _times(t)
        flat = t.ravel()
        angles = np.column_stack(
            [self.whirl_rate * flat, np.full(flat.shape, -self.phi), -self.spin_rate * flat]
        )
        return Rotation.from_euler("ZYZ", angles).as_matrix().reshape(*t.shape, 3, 3)

    def axis(self, t: Any) -> np.ndarray:
        """Flask axis ``z_b(t) = R(t) e3`` in the world frame, shape (..., 3)."""
        return self.rotation(t)[..., :, 2]

    def mass_centre(self, t: Any) -> np.ndarray:
        """Mass centre ``p_c(t) = O - a z_b(t)`` in the world frame (m), shape (..., 3)."""
        return self.pivot - self.a * self.axis(t)

    def _up_in_body(self, t: Any) -> np.ndarray:
        """``u(t) = R(t)^T e3``, the world vertical in body coordinates."""
        return self.rotation(t)[..., 2, :]

    def body_velocity(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """Body twist ``(omega_b, v_b)`` (rad/s, m/s), each of shape (..., 3).

        ``omega_b = Omega u - omega_s e3`` and ``v_b = -a Omega u x e3`` with ``u = R^T e3``.
        """
        u = self._up_in_body(t)
        omega_b = self.whirl_rate * u - self.spin_rate * _E3
        v_b = -self.a * self.whirl_rate * np.cross(u, _E3)
        return omega_b, v_b

    def body_acceleration(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """Time derivatives ``(d omega_b/dt, d v_b/dt)`` (rad/s^2, m/s^2), each (..., 3).

        With ``du/dt = omega_s e3 x u`` (constant rates):
        ``d omega_b/dt = Omega omega_s e3 x u`` and
        ``d v_b/dt = -a Omega omega_s (e3 x u) x e3``.
        """
        u = self._up_in_body(t)
        du = self.spin_rate * np.cross(_E3, u)
        return self.whirl_rate * du, -self.a * self.whirl_rate * np.cross(du, _E3)

    def required_wrench(self, t: Any) -> np.ndarray:
        """Wrench the hand must supply, body frame, about the mass centre (N, N mm), (..., 6)."""
        omega_b, v_b = self.body_velocity(t)
        domega_b, dv_b = self.body_acceleration(t)
        wrench = self._body.required_wrench(
            self.rotation(t), omega_b, domega_b, v_b, dv_b, gravity=(0.0, 0.0, -self.g)
        )
        wrench[..., 3:] *= _MM_PER_M
        return wrench

    def external_wrench(self, t: Any) -> np.ndarray:
        """External wrench ``w_ext = -required_wrench(t)`` (N, N mm), shape (..., 6)."""
        return -self.required_wrench(t)

    def trajectory(self, n_points: int = 300) -> tuple[np.ndarray, np.ndarray]:
        """``n_points`` times evenly spaced over ``[0, period]`` (both ends) and ``w_ext``.

        Returns
        -------
        times : ndarray, shape (n_points,)
            Times (s).
        wrenches : ndarray, shape (n_points, 6)
            External wrenches (N, N mm).
        """
        if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)):
            raise InputError(f"n_points must be an integer, got {n_points!r}")
        if n_points < 2:
            raise InputError(f"n_points must be >= 2, got {n_points}")
        times = np.linspace(0.0, self.period, int(n_points))
        return times, self.external_wrench(times)


def whirling_flask(
    model: str = "linear",
    mu: float = 0.2,
    mu_s: float = 0.4,
    inertia: Any = None,
    *,
    mass: float = 0.1,
    a: float = 0.12,
    phi: float = np.pi / 12,
    whirl_rate: float = 2 * np.pi,
    spin_rate: float = 2 * np.pi / 3,
    g: float = 9.8,
) -> WhirlingFlask:
    """Build the paper's whirling flask with soft-finger contacts.

    Parameters
    ----------
    model : {"linear", "elliptical"}
        Soft-finger friction model.
    mu : float
        Coulomb friction coefficient.
    mu_s : float
        Spin-moment coefficient in mm (``mu_s'`` for the elliptical model).
    inertia : array_like, shape (3, 3), optional
        Inertia tensor about the mass centre in body axes, in **kg m^2**. Defaults to a
        solid cone of mass ``mass``, base radius 40 mm and height 140 mm (axis ``z_b``).
    mass, a, phi, whirl_rate, spin_rate, g : float
        Motion parameters in SI units; see :class:`WhirlingFlask`.

    Returns
    -------
    WhirlingFlask
    """
    return WhirlingFlask(
        model=model, mu=mu, mu_s=mu_s, inertia=inertia, mass=mass, a=a, phi=phi,
        whirl_rate=whirl_rate, spin_rate=spin_rate, g=g,
    )
