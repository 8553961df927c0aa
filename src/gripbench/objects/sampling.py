"""Grasps sampled on a mesh: antipodal pairs by ray casts, or points even by area.

Contacts lie on the mesh surface with the inward normal of the face they lie on, in the
object frame (mesh axes, origin at the centre of mass). Sampling uses trimesh's own tools:
``trimesh.sample.sample_surface_even`` (a seeded pool of points spread evenly by area) and
``mesh.ray.intersects_location`` (Embree when it is installed) for the antipodal partner.

``antipodal``: from a pool point ``p`` a ray is cast into the object along a direction
drawn inside the friction cone about ``p``'s inward normal; the point ``q`` where it leaves
the object is kept when ``q``'s inward normal lies inside the friction cone of the line
``q -> p`` (both contacts can push along the line between them). For more than two
fingers the pair is the seed and the other contacts are pool points. ``surface``: every
contact is a pool point.

Soft fingers: ``mu_s`` is a length, the largest spin moment per unit normal force. For a
circular patch of radius ``a`` under Hertzian pressure it is ``3 pi / 16 * mu * a``
(``2 / 3 * mu * a`` under uniform pressure). The default model
(:func:`default_model`) is a soft-elliptical finger with ``mu = 0.5`` and a patch of radius
5 % of the object's size.
"""

from __future__ import annotations

import logging
import sys
from collections import Counter

import numpy as np

from gripbench.analysis.closure import force_closure
from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel, SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.objects.extra import require
from gripbench.objects.rigid import RigidObject
from gripbench.validation import as_count, as_scalar, as_seed, check_resolution

__all__ = ["MAX_GRASPS", "METHODS", "SamplingError", "default_model", "sample_grasps"]

METHODS = ("antipodal", "surface")
MAX_GRASPS = 10 ** 6
"""Most grasps one call samples (the default ``max_tries`` is 200 per grasp)."""
Pick = tuple[np.ndarray, np.ndarray, int]
"""A chosen contact: mesh point, inward normal, face index."""
CLOSURES = ("exact", "linearized", None)


class SamplingError(InputError):
    """``max_tries`` ran out before ``n`` grasps were found (the message says why)."""


def default_model(obj: RigidObject, mu: float = 0.5, patch: float = 0.05) -> SoftFinger:
    """Soft-elliptical finger: ``mu``, and ``mu_s = 3 pi / 16 mu a`` with ``a = patch * size``."""
    if not isinstance(obj, RigidObject):
        raise InputError(f"obj must be a RigidObject (gripbench.objects.load), got {obj!r}")
    mu = as_scalar(mu, "mu", lower=0.0)
    patch = as_scalar(patch, "patch (the patch radius over the object's size)", lower=0.0)
    return SoftFinger(mu, 3 * np.pi / 16 * mu * patch * obj.size, "elliptical")


def _cone_direction(rng: np.random.Generator, axis: np.ndarray, half_angle: float,
                    ref: np.ndarray) -> np.ndarray:
    """Draw a unit vector within ``half_angle`` of ``axis`` (uniform on the cap).

    The azimuth is measured from ``ref`` (an edge of the face): the draw moves with the
    mesh, so a rigid motion of the mesh moves the sampled grasps along.
    """
    cos_t = 1 - rng.uniform() * (1 - np.cos(half_angle))
    phi = rng.uniform(0, 2 * np.pi)
    u = ref - (ref @ axis) * axis
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    sin_t = np.sqrt(max(0.0, 1 - cos_t ** 2))
    return cos_t * axis + sin_t * (np.cos(phi) * u + np.sin(phi) * v)


class _Sampler:
    """The pool, the ray caster and the refusal counts of one ``sample_grasps`` call."""

    def __init__(self, obj: RigidObject, mu: float, rng: np.random.Generator) -> None:
        trimesh = require()
        self.obj, self.mu, self.rng = obj, mu, rng
        self.mesh = obj.mesh
        self.tol = 1e-6 * obj.size
        count = max(200, 20 * len(self.mesh.faces)) if len(self.mesh.faces) < 500 else 4000
        quiet = logging.getLogger("trimesh")
        level = quiet.level
        quiet.setLevel(logging.ERROR)  # "only got k/n samples": fewer points, still even
        try:
            points, faces = trimesh.sample.sample_surface_even(
                self.mesh, count, seed=int(rng.integers(2 ** 31)))
        finally:
            quiet.setLevel(level)
        outward = self.mesh.face_normals[faces]
        keep = obj.is_exterior(points, outward)
        self.points, self.faces = points[keep], faces[keep]
        self.refused: Counter[str] = Counter()
        self.last_face = 0
        if len(self.points) == 0:
            raise InputError(f"no point of {obj.name!r}'s outer surface was sampled")

    def pool_point(self) -> Pick:
        k = int(self.rng.integers(len(self.points)))
        self.last_face = int(self.faces[k])
        return self.points[k], -self.mesh.face_normals[self.faces[k]], self.last_face

    def partner(self, p: np.ndarray, inward: np.ndarray) -> Pick | None:
        """Where a ray from ``p`` into the object leaves it, if that point is antipodal."""
        tri = self.mesh.triangles[self.last_face]
        d = _cone_direction(self.rng, inward, np.arctan(self.mu), tri[1] - tri[0])
        locs, _, tri = self.mesh.ray.intersects_location(
            (p + 10 * self.tol * d)[None], d[None], multiple_hits=True)
        order = np.argsort((locs - p) @ d)
        for k in order:
            q, out_q = locs[k], self.mesh.face_normals[tri[k]]
            if out_q @ d <= 0 or (q - p) @ d < 1e3 * self.tol:
                continue  # entering a face, or p itself
            if not self.obj.is_exterior(q, out_q)[0]:
                continue  # a face where two pieces touch, inside the object
            line = (p - q) / np.linalg.norm(p - q)
            if -out_q @ line < np.cos(np.arctan(self.mu)):
                self.refused["partner outside the friction cone of the line"] += 1
                return None
            return q, -out_q, int(tri[k])
        self.refused["ray found no exit point"] += 1
        return None

    def contacts(self, n_fingers: int, method: str) -> list[Pick] | None:
        chosen: list[Pick] = []
        if method == "antipodal" and n_fingers >= 2:
            seed = self.pool_point()
            pair = self.partner(seed[0], seed[1])
            if pair is None:
                return None
            chosen += [seed, pair]
        while len(chosen) < n_fingers:
            chosen.append(self.pool_point())
        pts = np.array([c[0] for c in chosen])
        gaps = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts)) * 1e300
        if gaps.min() < 1e-3 * self.obj.size:
            self.refused["two contacts closer than 0.1 % of the size"] += 1
            return None
        return chosen


def _grasp(obj: RigidObject, chosen: list[Pick], model: ContactModel) -> Grasp:
    """Return the grasp in the object frame, each tangent along an edge of its face.

    The tangent orients the linearized cone: taken from the mesh (not the world's ``z``,
    :func:`~gripbench.model.contact.default_tangent`), the grasp, LP included, moves with the mesh.
    """
    com = obj.center_of_mass
    contacts = []
    for p, n, face in chosen:
        n = n / np.linalg.norm(n)
        tri = obj.mesh.triangles[face]
        edge = tri[1] - tri[0]
        t = edge - (edge @ n) * n
        length = float(np.linalg.norm(t))
        tangent = t / length if length > 1e-9 * obj.size else None  # a sliver: the default
        contacts.append(Contact(p - com, n, tangent, model=model))
    return Grasp(contacts)


def sample_grasps(
    obj: RigidObject,
    *,
    n_fingers: int = 3,
    model: ContactModel | None = None,
    n: int = 10,
    seed: int = 0,
    method: str = "antipodal",
    closure: str | None = "exact",
    max_tries: int | None = None,
    closure_J: int = 4,
    progress: bool | None = None,
) -> list[Grasp]:
    """Sample ``n`` seeded grasps of ``n_fingers`` contacts on ``obj``.

    Parameters
    ----------
    obj : RigidObject
        From :func:`.load`.
    n_fingers : int
        Contacts per grasp, ``>= 1``.
    model : ContactModel, optional
        The model of every contact (default :func:`default_model`); ``mu`` (for a soft or
        hard finger) sets the friction cone of the antipodal test.
    n : int
        Grasps to return, ``>= 1``.
    seed : int
        The same seed gives the same grasps.
    method : {"antipodal", "surface"}
        See the module's notes.
    closure : {"exact", "linearized", None}
        The force-closure test a grasp must pass: the exact conic one, the linearized one
        at ``(closure_J, 1)``, or none.
    max_tries : int, optional
        Candidate grasps drawn before giving up (default ``200 * n``).
    progress : bool, optional
        A progress bar (by default when stderr is a terminal and ``n >= 20``).

    Returns
    -------
    list of Grasp
        In the object frame: mesh axes, origin at the centre of mass.

    Raises
    ------
    InputError
        Bad arguments; :class:`SamplingError` when ``max_tries`` runs out (how many were
        found and why the others were refused).
    """
    if not isinstance(obj, RigidObject):
        raise InputError(f"obj must be a RigidObject (gripbench.objects.load), got {obj!r}")
    n_fingers = as_count(n_fingers, "n_fingers", 1)
    n = as_count(n, "n", 1, MAX_GRASPS)
    seed = as_seed(seed)
    check_resolution(closure_J, 1)
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    if closure not in CLOSURES:
        raise InputError(f"closure must be one of {CLOSURES}, got {closure!r}")
    if closure is not None and n_fingers == 1:
        raise InputError("one contact can never be force-closure: pass closure=None to "
                         "sample single contacts")
    tries = 200 * n if max_tries is None else as_count(max_tries, "max_tries", 1)
    model = default_model(obj) if model is None else model
    if not isinstance(model, ContactModel):
        raise InputError(f"model must be a gripbench ContactModel, got {model!r}")
    mu = float(getattr(model, "mu", 0.0))
    if method == "antipodal" and n_fingers >= 2 and mu <= 0:
        raise InputError("antipodal sampling needs friction (a model with mu > 0)")
    sampler = _Sampler(obj, mu, np.random.default_rng(seed))
    if n_fingers > len(sampler.points):
        raise InputError(f"n_fingers = {n_fingers} is more than the {len(sampler.points)} "
                         f"surface points sampled on {obj.name!r}")
    from tqdm.auto import tqdm

    show = (sys.stderr.isatty() and n >= 20) if progress is None else bool(progress)
    grasps: list[Grasp] = []
    with tqdm(total=n, desc=f"grasps on {obj.name}", disable=not show, leave=False) as bar:
        for _ in range(tries):
            chosen = sampler.contacts(n_fingers, method)
            if chosen is None:
                continue
            grasp = _grasp(obj, chosen, model)
            if closure is not None and not force_closure(
                    grasp, J=closure_J, K=1, exact=closure == "exact"):
                sampler.refused[f"not force-closure ({closure} test)"] += 1
                continue
            grasps.append(grasp)
            bar.update(1)
            if len(grasps) == n:
                return grasps
    why = "; ".join(f"{k}: {v}" for k, v in sampler.refused.most_common())
    raise SamplingError(
        f"found {len(grasps)} of {n} grasps of {n_fingers} contacts on {obj.name!r} in "
        f"{tries} tries (max_tries); refused: {why or 'none'}")
