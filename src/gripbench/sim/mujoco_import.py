"""Import a MuJoCo grasp: the contacts of one body, MuJoCo's contact forces and the wrench.

Mapping (see ``docs/simulators.md``):

* ``condim`` 1 -> :class:`~gripbench.Frictionless`; 3 -> :class:`~gripbench.HardFinger`
  with the contact's sliding friction; 4 -> :class:`~gripbench.SoftFinger` ``"elliptical"``
  with ``mu_s`` the torsional friction. MuJoCo's elliptic cone ``f_n^2 >= (f_1/mu_1)^2 +
  (f_2/mu_2)^2 + (f_3/mu_3)^2`` is gripbench's elliptical soft finger with ``mu = mu_1 =
  mu_2`` and ``mu_s = mu_3`` (a length). The coefficients are the contact's own
  (``mjContact.friction``), so MuJoCo's mixing rule (the larger of the two geoms', or the
  geom of higher ``priority``) and explicit ``<pair>`` values are MuJoCo's, not re-derived.
* Refused unless ``approximate=True``: ``condim`` 6 (the rolling moments are dropped), a
  pyramidal cone (MuJoCo's pyramid is inscribed in the elliptic cone, so its forces are
  checked against the elliptic cone they lie in), anisotropic sliding friction (the smaller
  coefficient is used).
* Contact frame: MuJoCo's first frame row is the normal from ``geom1`` to ``geom2`` and
  ``mj_contactForce`` gives the force on ``geom2``. The inward normal is that row when the
  object is ``geom2`` and its negative otherwise; ``o`` is the first tangent row, and the
  force components are signed for the frame ``[n, o, n x o]`` of the force on the object.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact_models import ContactModel, Frictionless, HardFinger, SoftFinger
from gripbench.sim.requirements import require_simulator
from gripbench.sim.simgrasp import SimGrasp, WorldContact, build_sim_grasp

__all__ = ["MJ_MIN_MU", "from_mujoco"]

MJ_MIN_MU = 1e-5
"""MuJoCo's ``mjMINMU``: friction coefficients below it are raised to it by MuJoCo."""


def _name(mj: Any, model: Any, kind: Any, index: int, prefix: str) -> str:
    name = mj.mj_id2name(model, kind, index)
    return name if name else f"{prefix}{index}"


def _body_id(mj: Any, model: Any, body: Any) -> int:
    if isinstance(body, str):
        b = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, body)
        if b < 0:
            names = [_name(mj, model, mj.mjtObj.mjOBJ_BODY, i, "body") for i in range(model.nbody)]
            raise InputError(f"MuJoCo model has no body named {body!r}; bodies: {names}")
        return int(b)
    if isinstance(body, (int, np.integer)) and not isinstance(body, bool):
        if not 0 <= int(body) < model.nbody:
            raise InputError(f"body id {body} out of range [0, {model.nbody})")
        return int(body)
    raise InputError(f"body must be a body name or id, got {body!r}")


def _check_free_body(mj: Any, model: Any, b: int, name: str) -> None:
    if b == 0:
        raise InputError("the world body cannot be the grasped object")
    adr, num = int(model.body_jntadr[b]), int(model.body_jntnum[b])
    types = [int(model.jnt_type[j]) for j in range(adr, adr + num)]
    if types != [int(mj.mjtJoint.mjJNT_FREE)]:
        raise InputError(
            f"body {name!r} must have exactly one free joint (its contacts then balance "
            f"gravity and inertia alone); it has joint types {types}: joint forces would "
            "be part of its equilibrium"
        )
    children = [i for i in range(model.nbody) if i != b and int(model.body_parentid[i]) == b]
    if children:
        raise InputError(f"body {name!r} has child bodies {children}: their joint forces act "
                         "on it; import a body without children")


def _model_of(mj: Any, model: Any, con: Any, approximate: bool, notes: set[str]) -> ContactModel:
    dim = int(con.dim)
    fr = np.asarray(con.friction, dtype=float)
    pyramidal = int(model.opt.cone) == int(mj.mjtCone.mjCONE_PYRAMIDAL)
    if dim == 1:
        return Frictionless()
    if dim not in (3, 4, 6):
        raise InputError(f"unknown MuJoCo condim {dim}")
    if pyramidal:
        if not approximate:
            raise InputError(
                "the model uses pyramidal friction cones (option cone='pyramidal', MuJoCo's "
                "default), which are not gripbench's contact models; set "
                "model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC (cone=\"elliptic\" in the "
                "MJCF), or pass approximate=True to check the forces against the elliptic cone"
            )
        notes.add("pyramidal cones: forces checked against the elliptic cone of the same "
                  "coefficients (MuJoCo's pyramid is inscribed in it)")
    if dim == 6:
        if not approximate:
            raise InputError(
                "condim 6 adds rolling friction, which gripbench has no model of; use condim "
                "4 (soft finger), or pass approximate=True to drop the rolling moments"
            )
        notes.add("condim 6: rolling friction dropped (the rolling moments are left out of "
                  "the forces, so the residual carries them)")
    mu = float(fr[0])
    if fr[1] != fr[0]:
        if not approximate:
            raise InputError(f"anisotropic sliding friction {fr[:2]} (a <pair>); gripbench's "
                             "cones are isotropic: pass approximate=True to use the smaller")
        mu = float(min(fr[0], fr[1]))
        notes.add("anisotropic sliding friction: the smaller coefficient is used")
    if mu < MJ_MIN_MU:
        notes.add(f"sliding friction below mjMINMU raised to {MJ_MIN_MU} as MuJoCo does")
        mu = MJ_MIN_MU
    if dim == 3:
        return HardFinger(mu)
    mu_s = float(fr[2])
    if mu_s < MJ_MIN_MU:
        notes.add(f"torsional friction below mjMINMU raised to {MJ_MIN_MU} as MuJoCo does")
        mu_s = MJ_MIN_MU
    return SoftFinger(mu, mu_s, "elliptical")


def _equalities_on(mj: Any, model: Any, data: Any, b: int) -> list[str]:
    """Names of the active connect and weld constraints that attach body ``b``."""
    kinds = {int(mj.mjtEq.mjEQ_CONNECT), int(mj.mjtEq.mjEQ_WELD)}
    site = int(mj.mjtObj.mjOBJ_SITE)
    found = []
    for i in range(int(model.neq)):
        if not data.eq_active[i] or int(model.eq_type[i]) not in kinds:
            continue
        ends = [int(model.eq_obj1id[i]), int(model.eq_obj2id[i])]
        if int(model.eq_objtype[i]) == site:
            ends = [int(model.site_bodyid[k]) if k >= 0 else 0 for k in ends]
        if b in ends:
            found.append(_name(mj, model, mj.mjtObj.mjOBJ_EQUALITY, i, "equality"))
    return found


def _joint_wrench(mj: Any, model: Any, data: Any, b: int, notes: set[str]) -> np.ndarray:
    """Return what MuJoCo applies through the free joint of ``b`` as a wrench about the COM.

    Actuators (site transmissions), passive forces (damping, tendon springs, fluid, gravity
    compensation), ``qfrc_applied`` and the armature's ``-armature * qacc``. The free joint's
    generalized force is ``[F (world); T (body axes, about the body origin)]``, exactly one
    wrench since its dofs move this body alone.
    """
    dofs = slice(int(model.body_dofadr[b]), int(model.body_dofadr[b]) + 6)
    parts = {
        "actuators": np.asarray(data.qfrc_actuator[dofs], dtype=float),
        "passive forces (damping, springs, fluid, gravity compensation)":
            np.asarray(data.qfrc_passive[dofs], dtype=float),
        "qfrc_applied": np.asarray(data.qfrc_applied[dofs], dtype=float),
        "armature": -np.asarray(model.dof_armature[dofs], dtype=float)
        * np.asarray(data.qacc[dofs], dtype=float),
    }
    present = [name for name, q in parts.items() if np.any(q != 0.0)]
    if not present:
        return np.zeros(6)
    notes.add(f"{', '.join(present)} on the object's free joint included in w_ext")
    q = np.sum(list(parts.values()), axis=0)
    R = np.asarray(data.xmat[b], dtype=float).reshape(3, 3)
    r = np.asarray(data.xipos[b], dtype=float) - np.asarray(data.xpos[b], dtype=float)
    return np.concatenate([q[:3], R @ q[3:] - np.cross(r, q[:3])])


def _world_wrench(mj: Any, model: Any, data: Any, b: int, notes: set[str]) -> np.ndarray:
    """Gravity, applied forces and ``-(M a)`` on body ``b``: world axes, torque about the COM."""
    vel = np.zeros(6)
    mj.mj_objectVelocity(model, data, mj.mjtObj.mjOBJ_BODY, b, vel, 0)  # from cvel
    omega = vel[:3]
    # free joint: qacc[0:3] is the body origin's linear acceleration (world), qacc[3:6] the
    # angular acceleration in the body frame; the COM's follows by rigid-body kinematics
    adr = int(model.body_dofadr[b])
    R = np.asarray(data.xmat[b], dtype=float).reshape(3, 3)
    r = np.asarray(data.xipos[b], dtype=float) - np.asarray(data.xpos[b], dtype=float)
    alpha = R @ np.asarray(data.qacc[adr + 3:adr + 6], dtype=float)
    a_lin = (np.asarray(data.qacc[adr:adr + 3], dtype=float) + np.cross(alpha, r)
             + np.cross(omega, np.cross(omega, r)))
    mass = float(model.body_mass[b])
    gravity = np.asarray(model.opt.gravity, dtype=float)
    if int(model.opt.disableflags) & int(mj.mjtDisableBit.mjDSBL_GRAVITY):
        gravity = np.zeros(3)
    Ri = np.asarray(data.ximat[b], dtype=float).reshape(3, 3)
    inertia = Ri @ np.diag(np.asarray(model.body_inertia[b], dtype=float)) @ Ri.T
    applied = np.asarray(data.xfrc_applied[b], dtype=float)
    force = mass * gravity + applied[:3] - mass * a_lin
    torque = applied[3:] - (inertia @ alpha + np.cross(omega, inertia @ omega))
    for e in _equalities_on(mj, model, data, b):
        notes.add(f"equality constraint {e!r} acts on the object: its force is not in w_ext "
                  "(the residual carries it)")
    return np.concatenate([force, torque]) + _joint_wrench(mj, model, data, b, notes)


def _excluded(mj: Any, model: Any, values: Any) -> set[str]:
    """Return the names in ``exclude`` (one name, or an iterable of them): geoms or bodies."""
    if isinstance(values, str):
        values = (values,)
    try:
        names = list(values)
    except TypeError:
        raise InputError(f"exclude takes a geom or body name or an iterable of them, got "
                         f"{values!r}") from None
    unknown = []
    for value in names:
        if not isinstance(value, str):
            raise InputError(f"exclude takes geom or body names, got {value!r}")
        if (mj.mj_name2id(model, mj.mjtObj.mjOBJ_GEOM, value) < 0
                and mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, value) < 0):
            unknown.append(value)
    if unknown:
        raise InputError(f"exclude names no geom or body of the model: {unknown}")
    return set(names)


def _check_pair(model: Any, data: Any) -> None:
    """Refuse a ``data`` made for another model (its arrays would be read with wrong sizes)."""
    own = data.model
    if own is model:
        return
    same = all(getattr(own, n) == getattr(model, n) for n in ("nq", "nv", "nbody", "ngeom"))
    if not (same and all(np.array_equal(getattr(own, n), getattr(model, n))
                         for n in ("body_mass", "geom_bodyid", "geom_size", "body_jntadr"))):
        raise InputError("data was made for another model (mujoco.MjData(model) of a "
                         "different MjModel): pass the model and its own data")


def from_mujoco(
    model: Any,
    data: Any,
    body: str | int,
    *,
    exclude: str | Iterable[str] = (),
    approximate: bool = False,
) -> SimGrasp:
    """Import the contacts of ``body`` (the object) from MuJoCo as a :class:`SimGrasp`.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        ``data`` after ``mj_forward`` or ``mj_step`` (its contacts, forces, positions and
        ``qacc`` are those of one forward pass); it is read, never written.
    body : str or int
        The grasped object: a body with one free joint and no child bodies.
    exclude : str or iterable of str
        Geom or body names whose contacts with the object are not contacts of the grasp
        (a table, say): their wrench is added to ``w_ext`` instead. A name the model does
        not have is an :class:`~gripbench.InputError` (a typo would keep the table in).
    approximate : bool
        Accept condim 6, pyramidal cones and anisotropic friction with the approximations
        listed in the module docstring, recorded in ``.notes``.

    Returns
    -------
    SimGrasp

    Raises
    ------
    InputError
        Unknown body, a body that is not free, ``data`` of another model, an unknown name in
        ``exclude``, no active contacts (besides the excluded ones), a contact that is not
        gripbench's model (without ``approximate``); :class:`SimulatorNotInstalledError`
        without mujoco.
    """
    mj = require_simulator("mujoco", "mujoco")
    if not isinstance(model, mj.MjModel) or not isinstance(data, mj.MjData):
        raise InputError("from_mujoco needs a mujoco.MjModel and its mujoco.MjData")
    _check_pair(model, data)
    b = _body_id(mj, model, body)
    name = _name(mj, model, mj.mjtObj.mjOBJ_BODY, b, "body")
    _check_free_body(mj, model, b, name)
    skip = _excluded(mj, model, exclude)
    notes: set[str] = set()
    R = np.asarray(data.xmat[b], dtype=float).reshape(3, 3)
    com = np.asarray(data.xipos[b], dtype=float)
    w_world = _world_wrench(mj, model, data, b, notes)
    contacts: list[WorldContact] = []
    excluded = 0
    six = np.zeros(6)
    for i in range(int(data.ncon)):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
        if b not in (b1, b2) or b1 == b2 or int(con.efc_address) < 0:
            continue
        sign = 1.0 if b2 == b else -1.0
        other = g1 if b2 == b else g2
        frame = np.asarray(con.frame, dtype=float).reshape(3, 3)
        mj.mj_contactForce(model, data, i, six)
        normal, o = sign * frame[0], frame[1]
        handed = 1.0 if np.cross(frame[0], frame[1]) @ frame[2] > 0 else -1.0
        f = np.array([six[0], sign * six[1], handed * six[2], six[3]], dtype=float)
        if int(con.dim) < 4:
            f[3] = 0.0
        if int(con.dim) < 3:
            f[1:3] = 0.0
        pos = np.asarray(con.pos, dtype=float)
        partner = _name(mj, model, mj.mjtObj.mjOBJ_GEOM, other, "geom")
        partner_body = _name(mj, model, mj.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[other]),
                             "body")
        if partner in skip or partner_body in skip:
            # the whole 6-D contact wrench on the object (rolling moments too), as cfrc_ext
            F, T = sign * (frame.T @ six[:3]), sign * (frame.T @ six[3:])
            w_world += np.concatenate([F, np.cross(pos - com, F) + T])
            notes.add("excluded contacts' wrench added to w_ext")
            excluded += 1
            continue
        model_i = _model_of(mj, model, con, approximate, notes)
        if int(con.dim) == 6 and np.any(six[4:6] != 0.0):
            notes.add("condim 6: rolling moments dropped from the forces")
        contacts.append(WorldContact(pos, normal, o, f, model_i, partner))
    if not contacts and excluded:
        raise InputError(f"mujoco body {name!r} has no active contacts besides the {excluded} "
                         f"that exclude={sorted(skip)} removes: a grasp needs at least one")
    return build_sim_grasp(contacts, R, com, w_world, sorted(notes), "mujoco", name)
