"""A grasp imported from a simulator: contacts, the simulator's forces and the external wrench.

Frame. Everything of a :class:`SimGrasp` (contact positions, normals, tangents, forces and
the external wrench) is written in the *object frame*: the axes of the body's frame (MuJoCo
``xmat``; PyBullet's base inertial frame) with the origin at the body's centre of mass
(MuJoCo ``xipos``), so torques are about the centre of mass. ``rotation`` and ``origin`` map
it back to the world: ``x_world = origin + rotation @ x_object``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel
from gripbench.model.grasp import Grasp

__all__ = ["SimGrasp", "WorldContact", "build_sim_grasp"]


@dataclass(frozen=True)
class WorldContact:
    """One contact as a simulator reports it, in world coordinates, forces on the object.

    Attributes
    ----------
    position, normal, tangent : ndarray (3,)
        Contact point, inward unit normal (into the object) and first tangent ``o``; the
        third axis is ``normal x tangent``.
    force : ndarray (4,)
        ``[f_n, f_o, f_t, f_s]`` on the object in that frame.
    model : ContactModel
    partner : str
        The finger: the other geom (MuJoCo) or ``body:link`` (PyBullet).
    """

    position: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    force: np.ndarray
    model: ContactModel
    partner: str


@dataclass(frozen=True)
class SimGrasp:
    """A simulated grasp as gripbench sees it.

    Attributes
    ----------
    grasp : Grasp
        One contact per active contact of the object, in the object frame.
    forces : ndarray (m, 4)
        The simulator's contact forces on the object, ``[f_n, f_o, f_t, f_s]`` per contact.
    w_ext : ndarray (6,)
        The external wrench on the object that the contacts balance (``G f + w_ext = 0`` up
        to the simulator's accuracy): gravity, applied forces and the inertial term
        ``-(M a)``, about the centre of mass, in the object frame.
    partners : tuple of str
        Per contact, the finger that touches (geom name, or ``body:link`` in PyBullet).
    notes : tuple of str
        What the import changed or could not represent.
    rotation : ndarray (3, 3)
        Object frame axes in world coordinates (columns).
    origin : ndarray (3,)
        The centre of mass in world coordinates.
    source : str
        ``"mujoco"`` or ``"pybullet"``.
    """

    grasp: Grasp
    forces: np.ndarray
    w_ext: np.ndarray
    partners: tuple[str, ...]
    notes: tuple[str, ...] = field(default_factory=tuple)
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    source: str = ""

    @property
    def m(self) -> int:
        """Number of contacts."""
        return self.grasp.m

    def residual(self) -> np.ndarray:
        """Return the equilibrium residual ``G f + w_ext`` (6,), in the caller's units."""
        return np.asarray(self.grasp.wrench(self.forces) + self.w_ext, dtype=float)

    def check(self, *, objectives: Sequence[str] = ("sum_normal",), tol: Any = None) -> Any:
        """Check the simulator's forces with :func:`gripbench.check_forces`.

        Parameters
        ----------
        objectives : sequence of str
            Objectives whose exact optima the forces are compared with.
        tol : Tolerances, optional
            Default: :data:`~gripbench.analysis.force_check.SIM_TOLERANCES`
            (a simulator's forces are accurate to its solver tolerance, not to round-off).

        Returns
        -------
        ForceCheck
        """
        from gripbench.analysis.force_check import SIM_TOLERANCES, check_forces

        return check_forces(self.grasp, self.forces, self.w_ext, objectives=objectives,
                            tol=SIM_TOLERANCES if tol is None else tol)

    def merge_by_geom(self) -> SimGrasp:
        """Sum the contacts of each finger into one contact per finger.

        The merged contact sits at the normal-force-weighted centroid of the finger's
        contacts, with the normalized force-weighted mean normal and the model of the
        finger's first contact. It carries the finger's total force and, as its spin moment,
        the component along the merged normal of the finger's total moment about that point.
        What is lost: the moment components perpendicular to the merged normal (a contact
        patch's rolling resistance, which no gripbench model transmits); the largest one is
        reported in ``notes``, and the residual of the merged grasp grows by it. The merged
        force may also lie outside the merged cone (a patch's pressure spread is not a soft
        finger's spin limit), which :meth:`check` then reports.

        Returns
        -------
        SimGrasp

        Raises
        ------
        InputError
            A finger whose contacts push from opposite sides (normals that cancel).
        """
        order: dict[str, list[int]] = {}
        for i, name in enumerate(self.partners):
            order.setdefault(name, []).append(i)
        contacts, forces, lost = [], [], 0.0
        for finger, idx in order.items():
            cs = [self.grasp.contacts[i] for i in idx]
            world = [c.frame @ self.forces[i, :3] for c, i in zip(cs, idx)]
            fn = np.array([max(self.forces[i, 0], 0.0) for i in idx])
            weights = fn / fn.sum() if fn.sum() > 0 else np.full(len(idx), 1.0 / len(idx))
            point = np.sum([w * c.position for w, c in zip(weights, cs)], axis=0)
            normal = np.sum([w * c.normal for w, c in zip(weights, cs)], axis=0)
            if np.linalg.norm(normal) < 1e-6:
                raise InputError(f"the contacts of finger {finger!r} push from opposite sides "
                                 "(their weighted normals cancel): they are not one contact "
                                 "patch and cannot be merged")
            normal = normal / np.linalg.norm(normal)
            tangent = cs[0].tangent - (cs[0].tangent @ normal) * normal
            if np.linalg.norm(tangent) < 1e-9:
                tangent = np.cross(normal, cs[0].binormal)
            tangent = tangent / np.linalg.norm(tangent)
            total = np.sum(world, axis=0)
            moment = np.sum([np.cross(c.position - point, F) + self.forces[i, 3] * c.normal
                             for c, i, F in zip(cs, idx, world)], axis=0)
            spin = float(moment @ normal)
            lost = max(lost, float(np.linalg.norm(moment - spin * normal)))
            contact = Contact(point, normal, tangent, model=cs[0].model)
            forces.append([total @ normal, total @ tangent, total @ contact.binormal, spin])
            contacts.append(contact)
        note = (f"merge_by_geom: {self.m} contacts merged into {len(contacts)}, one per finger; "
                f"moments perpendicular to the merged normals dropped (largest "
                f"{lost:.3g} in the caller's force x length unit)")
        return SimGrasp(Grasp(contacts), np.array(forces, dtype=float), self.w_ext,
                        tuple(order), (*self.notes, note), self.rotation, self.origin,
                        self.source)


def build_sim_grasp(
    contacts: Sequence[WorldContact],
    rotation: np.ndarray,
    origin: np.ndarray,
    w_ext_world: np.ndarray,
    notes: Sequence[str],
    source: str,
    body: str,
) -> SimGrasp:
    """Express world-frame contacts and wrench in the object frame and build the SimGrasp.

    Parameters
    ----------
    contacts : sequence of WorldContact
    rotation : ndarray (3, 3)
        Object frame axes (columns) in the world.
    origin : ndarray (3,)
        The centre of mass in the world.
    w_ext_world : ndarray (6,)
        External wrench in world axes, torque about the centre of mass.
    notes : sequence of str
    source, body : str
        Simulator and body name, for messages.

    Returns
    -------
    SimGrasp

    Raises
    ------
    InputError
        No contacts: an empty grasp.
    """
    if not contacts:
        raise InputError(f"{source} body {body!r} has no active contacts: a grasp needs at least "
                         "one contact (step or forward the simulation with the fingers touching)")
    R = np.asarray(rotation, dtype=float)
    c = np.asarray(origin, dtype=float)
    built = [
        Contact(R.T @ (wc.position - c), R.T @ wc.normal, R.T @ wc.tangent, model=wc.model)
        for wc in contacts
    ]
    forces = np.array([wc.force for wc in contacts], dtype=float)
    w = np.concatenate([R.T @ w_ext_world[:3], R.T @ w_ext_world[3:]])
    return SimGrasp(Grasp(built), forces, w, tuple(wc.partner for wc in contacts),
                    tuple(notes), R.copy(), c.copy(), source)
