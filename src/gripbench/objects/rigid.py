"""A rigid object from a mesh: mass properties (trimesh's), and the wrenches that hold it.

Frames. ``mesh`` is in the file's coordinates, scaled into metres. Grasps sampled on the
object are in the *object frame*: the mesh's axes with the centre of mass as origin (a
mesh point ``p`` is at ``p - center_of_mass``). Wrenches are ``[force; torque about the
centre of mass]`` in that frame, in N and N m.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.validation import as_count, as_finite_array, as_scalar, as_seed

__all__ = ["MAX_WRENCHES", "RigidObject"]

MAX_WRENCHES = 10 ** 7
"""Most wrenches :meth:`RigidObject.disturbances` draws at once (480 MB of rows)."""

MAX_SCALE = 1e12
"""Largest ``force_scale`` or ``torque_scale`` (times the weight): beyond it, overflow."""


@dataclass(frozen=True, eq=False)
class RigidObject:
    """A mesh with a density: one rigid body.

    Attributes
    ----------
    name : str
        Catalogue name or file stem.
    mesh : trimesh.Trimesh
        Closed, outward-oriented, in metres (the file's coordinates times ``scale``).
    density : float
        kg / m^3.
    source : str
        The mesh file.
    scale : (float, float, float)
        The factors applied to the file's coordinates.
    pieces : tuple of trimesh.Trimesh
        The closed bodies the mesh is made of (one, or the touching pieces of a convex
        decomposition).
    overlaps : tuple of trimesh.Trimesh
        Where two convex pieces overlap (their intersections): counted once, not twice, in
        the mass properties.
    """

    name: str
    mesh: Any
    density: float
    source: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    pieces: tuple[Any, ...] = field(default=())
    overlaps: tuple[Any, ...] = field(default=())

    @cached_property
    def _mass_mesh(self) -> Any:
        """The mesh, plus each overlap wound inward (its volume subtracted once)."""
        if not self.overlaps:
            return self.mesh
        from gripbench.objects.extra import require

        trimesh = require()
        inward = [trimesh.Trimesh(o.vertices, o.faces[:, ::-1], process=False)
                  for o in self.overlaps]
        return trimesh.util.concatenate([self.mesh, *inward])

    def _properties(self) -> dict[str, Any]:
        # trimesh integrates the closed surfaces (signed: the overlaps count -1); per unit
        # density here
        return self._mass_mesh.mass_properties

    @property
    def volume(self) -> float:
        """Volume (m^3)."""
        return float(self._properties()["volume"])

    @property
    def mass(self) -> float:
        """Mass (kg): volume times density."""
        return self.volume * self.density

    @property
    def center_of_mass(self) -> np.ndarray:
        """Centre of mass in the mesh's coordinates (m)."""
        return np.array(self._properties()["center_mass"], dtype=float)

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor (kg m^2) about the centre of mass, in the mesh's axes."""
        return np.array(self._properties()["inertia"], dtype=float) * self.density

    @cached_property
    def size(self) -> float:
        """The object's diameter (m): the largest distance between two of its points.

        Its length scale (of the default finger patch, the disturbance torques and the
        sampling tolerances); unlike the bounding box it does not change with the mesh's
        orientation.
        """
        hull = self.mesh.convex_hull.vertices
        return float(max(np.linalg.norm(hull - v, axis=1).max() for v in hull))

    @property
    def weight(self) -> float:
        """Weight (N) at g = 9.81 m/s^2."""
        return self.mass * 9.81

    def to_object_frame(self, points: Any) -> np.ndarray:
        """Mesh coordinates to the object frame (origin at the centre of mass)."""
        return np.asarray(points, dtype=float) - self.center_of_mass

    def gravity_wrench(self, direction: Any = (0.0, 0.0, -1.0), g: float = 9.81
                       ) -> np.ndarray:
        """Return the weight as a wrench on the object, ``[m g d; 0]`` about its centre of mass.

        Parameters
        ----------
        direction : array_like, shape (3,)
            Direction of gravity in the object frame (normalized; nonzero).
        g : float
            Gravitational acceleration (m/s^2), ``>= 0``.
        """
        d = as_finite_array(direction, (3,), "direction")
        big = float(np.abs(d).max())
        if big == 0:
            raise InputError(f"direction must be a nonzero 3-vector, got {direction!r}")
        d = d / big  # first to the largest entry: the norm of a huge or tiny vector is finite
        g = as_scalar(g, "g", lower=0.0, strict=False)
        return np.concatenate([self.mass * g * d / np.linalg.norm(d), np.zeros(3)])

    def rigid_body(self) -> Any:
        """Return the :class:`~gripbench.model.dynamics.RigidBody` of this mass and inertia.

        Its ``required_wrench`` along a trajectory is what the hand supplies; the external
        wrench the grasp balances is its negative (at rest, :meth:`gravity_wrench` of the
        gravity seen in the object frame).
        """
        from gripbench.model.dynamics import RigidBody

        return RigidBody(self.mass, self.inertia)

    def disturbances(self, n: int, seed: int = 0, force_scale: float = 0.5,
                     torque_scale: float = 0.5) -> np.ndarray:
        """Return ``n`` seeded disturbance wrenches scaled to the object's weight and size.

        Each is a force of random direction and magnitude uniform in
        ``[0, force_scale * weight]`` plus a torque of random direction and magnitude
        uniform in ``[0, torque_scale * weight * size / 2]`` (a push at the object's edge).

        Returns
        -------
        ndarray, shape (n, 6)
        """
        n = as_count(n, "n", 1, MAX_WRENCHES)
        seed = as_seed(seed)
        force_scale = as_scalar(force_scale, "force_scale", 0.0, False, MAX_SCALE)
        torque_scale = as_scalar(torque_scale, "torque_scale", 0.0, False, MAX_SCALE)
        rng = np.random.default_rng(seed)
        dirs = rng.normal(size=(2, int(n), 3))
        dirs /= np.linalg.norm(dirs, axis=2, keepdims=True)
        mag = rng.uniform(size=(2, int(n), 1))
        force = dirs[0] * mag[0] * force_scale * self.weight
        torque = dirs[1] * mag[1] * torque_scale * self.weight * self.size / 2
        return np.hstack([force, torque])

    def held_wrenches(self, n: int, seed: int = 0, force_scale: float = 0.5,
                      torque_scale: float = 0.5) -> np.ndarray:
        """Gravity in a random direction (a random orientation) plus a disturbance, ``n`` rows.

        What the fingers must resist to hold the object, in any pose, while it is shaken.
        """
        n, seed = as_count(n, "n", 1, MAX_WRENCHES), as_seed(seed)
        d = np.random.default_rng([seed, 1]).normal(size=(n, 3))
        down = self.weight * d / np.linalg.norm(d, axis=1, keepdims=True)
        gravity = np.hstack([down, np.zeros((n, 3))])  # gravity_wrench(d) of each row
        return gravity + self.disturbances(n, seed, force_scale, torque_scale)

    def is_exterior(self, points: Any, outward: Any, eps: float | None = None) -> np.ndarray:
        """Whether surface points lie on the outer surface (not where two pieces touch).

        A point is exterior when ``p + eps * outward`` (``eps`` default 1 % of the size: a
        gap that thin between two pieces is inside) and ``p + 1e-4 size * outward`` (a face
        under a thinner layer of another piece is inside) lie in no piece; always true for
        a single body.
        """
        p = as_finite_array(points, (3,), "points", batch=True).reshape(-1, 3)
        out = as_finite_array(outward, (3,), "outward", batch=True).reshape(-1, 3)
        if out.shape != p.shape:
            raise InputError(f"outward must have the shape of points, got {out.shape} "
                             f"for {p.shape}")
        if len(self.pieces) <= 1:
            return np.ones(len(p), dtype=bool)
        step = 0.01 * self.size if eps is None else as_scalar(eps, "eps", lower=0.0)
        probe = np.vstack([p + step * out, p + min(step, 1e-4 * self.size) * out])
        inside = np.zeros(len(probe), dtype=bool)
        for piece in self.pieces:
            inside |= piece.contains(probe)
        return ~(inside[:len(p)] | inside[len(p):])

    def describe(self) -> dict[str, Any]:
        """Name, mass, size, volume, number of faces and of pieces (for tables)."""
        return {"object": self.name, "mass_kg": self.mass, "size_m": self.size,
                "volume_m3": self.volume, "faces": len(self.mesh.faces),
                "pieces": len(self.pieces), "density": self.density}
