"""Import a PyBullet grasp: the contact points of one body, their forces and the wrench.

``getContactPoints(bodyA=object)`` gives, per point, the position on the object, the normal
on the other body (pointing from it into the object: gripbench's inward normal), the normal
force and two lateral friction forces along ``lateralFrictionDir1`` and ``...Dir2``, all on
the object. ``o`` is ``lateralFrictionDir1``. Bullet reports no torsional moment, so every
contact is a :class:`~gripbench.HardFinger` with the pair's combined lateral friction
(Bullet's rule: the product of the two bodies' ``lateralFriction``, clamped to 10), or
:class:`~gripbench.Frictionless` when that product is zero. See ``docs/simulators.md``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger
from gripbench.sim.requirements import require_simulator
from gripbench.sim.simgrasp import SimGrasp, WorldContact, build_sim_grasp
from gripbench.validation import as_finite_array, as_scalar

__all__ = ["BULLET_MAX_FRICTION", "from_pybullet"]

BULLET_MAX_FRICTION = 10.0
"""Bullet clamps the combined friction coefficient to this value."""


def _checked_body(pb: Any, body_id: Any, client: Any) -> list[int]:
    """Check the client and the object; return the client's body ids."""
    if isinstance(client, bool) or not isinstance(client, (int, np.integer)):
        raise InputError(f"client must be a PyBullet physics client id (int), got {client!r}")
    if not pb.isConnected(physicsClientId=int(client)):
        raise InputError(f"PyBullet client {client} is not connected")
    if isinstance(body_id, bool) or not isinstance(body_id, (int, np.integer)):
        raise InputError(f"body_id must be a PyBullet body unique id (int), got {body_id!r}")
    ids = [pb.getBodyUniqueId(i, physicsClientId=client)
           for i in range(pb.getNumBodies(physicsClientId=client))]
    if int(body_id) not in ids:
        raise InputError(f"PyBullet client {client} has no body {body_id}; bodies: {ids}")
    if pb.getNumJoints(int(body_id), physicsClientId=client) > 0:
        raise InputError(f"body {body_id} has joints: import a single rigid body (its joint "
                         "forces would be part of its equilibrium)")
    return ids


def _excluded(values: Any, ids: list[int], client: int) -> set[int]:
    """Return the body ids in ``exclude`` (one id, or an iterable of them), each a body."""
    if isinstance(values, (int, np.integer)) and not isinstance(values, bool):
        values = (values,)
    try:
        given = list(values)
    except TypeError:
        raise InputError(f"exclude takes a body id or an iterable of body ids, got "
                         f"{values!r}") from None
    bad = [v for v in given if isinstance(v, bool) or not isinstance(v, (int, np.integer))]
    if bad:
        raise InputError(f"exclude takes PyBullet body ids (int), got {bad}")
    unknown = [int(v) for v in given if int(v) not in ids]
    if unknown:
        raise InputError(f"exclude: PyBullet client {client} has no body {unknown}; "
                         f"bodies: {ids}")
    return {int(v) for v in given}


def _friction(pb: Any, body: int, link: int, client: int) -> tuple[float, float, float]:
    info = pb.getDynamicsInfo(body, link, physicsClientId=client)
    return float(info[1]), float(info[7]), float(info[6])  # lateral, spinning, rolling


def _model(mu: float) -> ContactModel:
    mu = min(mu, BULLET_MAX_FRICTION)
    return HardFinger(mu) if mu > 0 else Frictionless()


def _as_pair(value: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(linear, angular)`` from a pair of 3-vectors or a (2, 3) array."""
    try:
        pair = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        pair = np.empty(0)
    if pair.shape != (2, 3):
        raise InputError(f"{name} must be a pair (linear, angular) of 3-vectors, got {value!r}")
    return (as_finite_array(pair[0], (3,), f"{name}[0]"),
            as_finite_array(pair[1], (3,), f"{name}[1]"))


def _wrench(pb: Any, body: int, client: int, R: np.ndarray, velocity_before: Any,
            dt: float | None, applied: Any, notes: list[str]) -> np.ndarray:
    params = pb.getPhysicsEngineParameters(physicsClientId=client)
    gravity = np.array([params["gravityAccelerationX"], params["gravityAccelerationY"],
                        params["gravityAccelerationZ"]], dtype=float)
    info = pb.getDynamicsInfo(body, -1, physicsClientId=client)
    mass, inertia_local = float(info[0]), np.asarray(info[2], dtype=float)
    if mass <= 0:
        raise InputError(f"body {body} is static (mass 0): it needs no grasp")
    inertia = R @ np.diag(inertia_local) @ R.T
    v1, w1 = (np.asarray(x, dtype=float) for x in pb.getBaseVelocity(body,
                                                                      physicsClientId=client))
    force = mass * gravity
    torque = np.zeros(3)
    if applied is not None:
        f_app, t_app = _as_pair(applied, "applied")
        force, torque = force + f_app, torque + t_app
    if velocity_before is None:
        notes.append("no velocity_before given: the object's acceleration is taken as zero")
        alpha, acc = np.zeros(3), np.zeros(3)
    else:
        v0, w0 = _as_pair(velocity_before, "velocity_before")
        step = float(params["fixedTimeStep"]) if dt is None else dt
        acc, alpha = (v1 - v0) / step, (w1 - w0) / step
        if int(params.get("numSubSteps", 0)) > 1:
            notes.append("numSubSteps > 1: the contact forces are the last substep's, the "
                         "acceleration the whole step's")
    force = force - mass * acc
    torque = torque - (inertia @ alpha + np.cross(w1, inertia @ w1))
    return np.concatenate([force, torque])


def _pose_of_contacts(pb: Any, body: int, client: int,
                      dt: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Return the object's rotation and COM at which Bullet found this step's contacts.

    Bullet finds the contacts, solves, then moves the body with its new velocity
    (``x1 = x0 + v1 h``, ``R1 = exp(w1 h) R0`` over the (last sub)step ``h``): the contacts'
    lever arms are those of the pose before the move, which this undoes.
    """
    from scipy.spatial.transform import Rotation

    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    R1 = np.asarray(pb.getMatrixFromQuaternion(orn), dtype=float).reshape(3, 3)
    v1, w1 = (np.asarray(x, dtype=float) for x in pb.getBaseVelocity(body,
                                                                      physicsClientId=client))
    params = pb.getPhysicsEngineParameters(physicsClientId=client)
    h = (float(params["fixedTimeStep"]) if dt is None else float(dt)) / max(
        int(params.get("numSubSteps", 0)), 1)
    R0 = Rotation.from_rotvec(-w1 * h).as_matrix() @ R1
    return R0, np.asarray(pos, dtype=float) - v1 * h


def from_pybullet(
    body_id: int,
    *,
    client: int = 0,
    exclude: int | Iterable[int] = (),
    velocity_before: Any = None,
    dt: float | None = None,
    applied: Any = None,
    cone_friction: bool | None = None,
) -> SimGrasp:
    """Import the contacts of ``body_id`` (the object) from PyBullet as a :class:`SimGrasp`.

    Call it right after ``stepSimulation`` (the contact points are that step's).

    Parameters
    ----------
    body_id : int
        The grasped object: a single rigid body (no joints). Its frame is PyBullet's base
        frame, which is the base's inertial frame (origin at the centre of mass), at the pose
        where Bullet found the step's contacts: before the step moved it (``x - v dt``,
        ``exp(-w dt) R`` with the velocity after the step; the same as after it for a
        settled hold).
    client : int
        The physics client id.
    exclude : int or iterable of int
        Body ids whose contacts with the object are not contacts of the grasp (a table):
        their wrench is added to ``w_ext`` instead. An id the client does not have is an
        :class:`~gripbench.InputError`.
    velocity_before : (linear, angular) or array (2, 3), optional
        ``getBaseVelocity`` of the object before the step; the acceleration is then the
        velocity change over ``dt`` (default: the engine's ``fixedTimeStep``). Without it the
        object is taken as not accelerating (fine for a settled hold).
    applied : (force, torque) or array (2, 3), optional
        Forces you applied to the object in this step (``applyExternalForce`` at the centre
        of mass, ``applyExternalTorque``), world axes: PyBullet does not report them.
    cone_friction : bool, optional
        Whether ``enableConeFriction`` is on (PyBullet does not report it); only for the
        notes.

    Returns
    -------
    SimGrasp

    Raises
    ------
    InputError
        Not connected, unknown body, a body with joints, no contacts, an unknown or
        non-integer id in ``exclude``, a bad ``dt``, ``velocity_before`` or ``applied``;
        :class:`SimulatorNotInstalledError` without pybullet.
    """
    pb = require_simulator("pybullet", "pybullet")
    ids = _checked_body(pb, body_id, client)
    body, client = int(body_id), int(client)
    skip = _excluded(exclude, ids, client)
    notes = ["PyBullet reports no torsional moment: contacts are hard fingers, spinning "
             "friction is not represented",
             "PyBullet does not report velocity damping (linearDamping, angularDamping: 0.04 "
             "by default), so on a moving object it shows in the residual"]
    if cone_friction is None:
        notes.append("enableConeFriction unknown (PyBullet does not report it); with it off, "
                     "Bullet's square friction pyramid can exceed the cone by sqrt(2)")
    elif not cone_friction:
        notes.append("enableConeFriction off: Bullet clamps each lateral direction apart, so "
                     "forces may exceed the circular cone by up to sqrt(2)")
    if dt is not None:
        dt = as_scalar(dt, "dt (the step's duration)", lower=0.0)
    R, com = _pose_of_contacts(pb, body, client, dt)
    w_world = _wrench(pb, body, client, R, velocity_before, dt, applied, notes)
    mu_obj, spin_obj, roll_obj = _friction(pb, body, -1, client)
    contacts: list[WorldContact] = []
    for point in pb.getContactPoints(bodyA=body, physicsClientId=client):
        a, b_id, link_b = int(point[1]), int(point[2]), int(point[4])
        if a != body or b_id == body:
            continue
        p_on, normal = np.asarray(point[5], dtype=float), np.asarray(point[7], dtype=float)
        d1, d2 = np.asarray(point[11], dtype=float), np.asarray(point[13], dtype=float)
        handed = 1.0 if np.cross(normal, d1) @ d2 > 0 else -1.0
        f = np.array([point[9], point[10], handed * point[12], 0.0], dtype=float)
        if b_id in skip:
            F = f[0] * normal + point[10] * d1 + point[12] * d2
            w_world += np.concatenate([F, np.cross(p_on - com, F)])
            if "excluded contacts' wrench added to w_ext" not in notes:
                notes.append("excluded contacts' wrench added to w_ext")
            continue
        mu_b, spin_b, roll_b = _friction(pb, b_id, link_b, client)
        # Bullet's combined spinning and rolling coefficients: s_a mu_b + s_b mu_a
        for word, s_obj, s_b in (("spinning", spin_obj, spin_b), ("rolling", roll_obj, roll_b)):
            note = (f"{word} friction is on for some contacts: its moments are not "
                    "reported, so the residual carries them")
            if s_obj * mu_b + s_b * mu_obj > 0 and note not in notes:
                notes.append(note)
        contacts.append(WorldContact(p_on, normal, d1, f, _model(mu_obj * mu_b),
                                     f"{b_id}:{link_b}"))
    return build_sim_grasp(contacts, R, com, w_world, notes, "pybullet", str(body))
