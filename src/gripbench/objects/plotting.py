"""A picture of a grasp on its mesh: contacts, friction cones, contact forces (matplotlib 3-D)."""

from __future__ import annotations

from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.objects.rigid import RigidObject
from gripbench.validation import as_finite_array

__all__ = ["plot_grasp"]


def _cone_lines(origin: np.ndarray, axis: np.ndarray, mu: float, length: float
                ) -> list[np.ndarray]:
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0, 2 * np.pi, 25)
    rim = origin + length * (axis[None] + mu * (np.cos(angles)[:, None] * u
                                                  + np.sin(angles)[:, None] * v)) \
        / np.sqrt(1 + mu ** 2)
    spokes = [np.array([origin, rim[k]]) for k in range(0, 24, 6)]
    return [rim, *spokes]


def plot_grasp(obj: RigidObject, grasp: Grasp, forces: Any = None, ax: Any = None) -> Any:
    """Draw the mesh, the contacts, their friction cones and, when given, the forces.

    Parameters
    ----------
    obj : RigidObject
    grasp : Grasp
        In the object frame (as :func:`~.sample_grasps` returns it).
    forces : array_like, shape (m, 4), optional
        ``[f_n, f_o, f_t, f_s]`` per contact (a :class:`~gripbench.Solution`'s ``forces``):
        drawn as arrows of the contact force, scaled to the object's size.
    ax : matplotlib 3-D axes, optional
        Drawn into (a new figure otherwise).

    Returns
    -------
    matplotlib axes
    """
    if not isinstance(obj, RigidObject) or not isinstance(grasp, Grasp):
        raise InputError("plot_grasp needs a RigidObject and a Grasp")
    f = None if forces is None else as_finite_array(forces, (grasp.m, 4), "forces")
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(5, 5)).add_subplot(projection="3d")
    elif not hasattr(ax, "plot_trisurf"):
        raise InputError(f"ax must be matplotlib 3-D axes (projection='3d'), got {ax!r}")
    mesh = obj.mesh
    verts = mesh.vertices - obj.center_of_mass
    faces = mesh.faces
    if len(faces) > 3000:  # a picture, not a measurement: thin the faces
        faces = faces[np.linspace(0, len(faces) - 1, 3000).astype(int)]
    ax.plot_trisurf(verts[:, 0], verts[:, 1], verts[:, 2], triangles=faces, color="0.8",
                    alpha=0.35, linewidth=0)
    length = 0.25 * obj.size
    for c in grasp.contacts:
        mu = float(getattr(c.model, "mu", 0.0))
        ax.scatter(*c.position, color="C3", s=20)
        # apex at the contact, opening outside, where the finger's force comes from
        for line in _cone_lines(c.position, -c.normal, mu, length):
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color="C0", lw=0.7)
    if f is not None:
        vec = np.array([fi[0] * c.normal + fi[1] * c.tangent + fi[2] * c.binormal
                        for fi, c in zip(f, grasp.contacts)])
        scale = length / max(float(np.linalg.norm(vec, axis=1).max()), 1e-300)
        for c, v in zip(grasp.contacts, vec):
            tail = c.position - scale * v
            ax.quiver(*tail, *(scale * v), color="C2", arrow_length_ratio=0.2)
    span = verts.max(axis=0) - verts.min(axis=0)
    ax.set_box_aspect(tuple(np.maximum(span, 1e-3 * span.max())))
    ax.set_title(f"{obj.name}: {grasp.m} contacts", fontsize=9)
    ax.set_axis_off()
    return ax
