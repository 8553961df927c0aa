"""The catalogue of real meshes (pybullet_data) and loading a mesh as a :class:`RigidObject`.

Catalogue. The wheel of pybullet ships ``pybullet_data``: 1000 procedurally made objects
``random_urdfs/000`` .. ``999`` (named ``"random/000"`` .. ``"random/999"`` here) and a few
named ones (:data:`NAMED`). Each catalogue object is read from its URDF with the standard
library (:mod:`xml.etree`): the visual mesh's file and its ``scale`` (URDF lengths are
metres, so the objects come in SI units). The URDF's inertial block is not used (in
pybullet_data it is a placeholder): mass properties come from the mesh and a density.

Checks. A mesh whose mass properties would be wrong is an :class:`~gripbench.InputError`
saying which check failed: not watertight (boundary or non-manifold edges), inconsistent
winding, zero volume, or several bodies that are not one rigid object. pybullet_data's
random objects are convex decompositions (V-HACD pieces, each closed, touching one
another): such a mesh is accepted as one body when its pieces form one connected group and
do not overlap (then the mass properties of the pieces add up exactly); pieces apart from
the rest, or overlapping ones (whose common volume would count twice), are refused.
"""

from __future__ import annotations

import difflib
import re
import warnings
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from gripbench.errors import GripbenchWarning, InputError, UnknownNameError
from gripbench.objects.extra import data_path, require
from gripbench.objects.pieces import (
    check_closed,
    check_one_body,
    oriented_pieces,
    overlaps,
    weld_pieces,
)
from gripbench.objects.rigid import RigidObject
from gripbench.validation import as_scalar, real_floats

__all__ = ["MESH_SUFFIXES", "NAMED", "catalog", "from_mesh", "load", "resolve", "urdf_mesh"]

NAMED: dict[str, tuple[str, float | None]] = {
    "bunny": ("bunny.obj", 0.1),
    "duck": ("duck_vhacd.urdf", None),
    "teddy": ("teddy_vhacd.urdf", None),
    "soccerball": ("soccerball.urdf", None),
    "cube": ("cube.urdf", None),
    "jenga": ("jenga/jenga.urdf", None),
    "domino": ("domino/domino.urdf", None),
}
"""Named catalogue objects: file in pybullet_data and, for a mesh without a URDF, its
scale (the Stanford bunny ships as ``bunny.obj`` alone, about 2 units tall; the catalogue
takes it at 0.1, a 0.2 m bunny). A URDF's own scale applies to the others."""

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".dae")
"""File types read as meshes (by trimesh); ``.urdf`` files are read for their mesh."""

MAX_EXTENT = 1e6
"""Largest extent (m) accepted at all (beyond it the mass properties overflow long before)."""

SIZE_RANGE = (1e-3, 5.0)
"""Largest extents (m) outside of which a mesh is probably not in metres (a warning)."""

def catalog() -> list[str]:
    """Return the names of the catalogue's objects (named ones, then ``random/NNN``).

    Raises
    ------
    MissingExtraError
        Without the ``objects`` extra.
    """
    root = data_path()
    named = [n for n, (f, _) in NAMED.items() if (root / f).exists()]
    folder = root / "random_urdfs"
    randoms = sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.urdf").exists()) \
        if folder.is_dir() else []
    return named + [f"random/{r}" for r in randoms]


def _scale_of(text: str | None, where: str) -> np.ndarray:
    if text is None:
        return np.ones(3)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError as exc:
        raise InputError(f"{where}: mesh scale {text!r} is not numbers") from exc
    if values.size == 1:
        values = np.repeat(values, 3)
    if values.size != 3:
        raise InputError(f"{where}: mesh scale {text!r} needs 1 or 3 numbers")
    return values


def urdf_mesh(path: str | Path) -> tuple[Path, np.ndarray]:
    """Return the mesh file of a URDF's first link (visual, else collision) and its scale."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise InputError(f"{path} is not a readable URDF: {exc}") from exc
    for tag in ("visual", "collision"):
        mesh = root.find(f"./link/{tag}/geometry/mesh")
        if mesh is not None and mesh.get("filename"):
            name = str(mesh.get("filename")).removeprefix("package://")
            if not (path.parent / name).is_file():
                raise InputError(f"{path} names the mesh file {name!r}, which does not exist "
                                 f"(looked for {path.parent / name})")
            return path.parent / name, _scale_of(mesh.get("scale"), str(path))
    raise InputError(f"{path} has no link with a mesh geometry")


def resolve(name_or_path: str | Path) -> tuple[str, Path, np.ndarray]:
    """Return the name, mesh file and default scale of a catalogue name or a file path."""
    if isinstance(name_or_path, Path) or str(name_or_path).lower().endswith(
            (*MESH_SUFFIXES, ".urdf")):
        path = Path(name_or_path)
        if not path.exists():
            raise InputError(f"mesh file {str(path)!r} does not exist")
        if path.suffix.lower() == ".urdf":
            mesh, scale = urdf_mesh(path)
            return path.stem, mesh, scale
        return path.stem, path, np.ones(3)
    name = str(name_or_path)
    root = data_path()
    if name in NAMED and (root / NAMED[name][0]).exists():
        file, fixed = NAMED[name]
        if file.endswith(".urdf"):
            mesh, scale = urdf_mesh(root / file)
            return name, mesh, scale
        return name, root / file, np.full(3, fixed if fixed is not None else 1.0)
    match = re.fullmatch(r"random/(\d{3})", name)
    if match and (root / "random_urdfs" / match[1] / f"{match[1]}.urdf").exists():
        mesh, scale = urdf_mesh(root / "random_urdfs" / match[1] / f"{match[1]}.urdf")
        return name, mesh, scale
    close = difflib.get_close_matches(name, catalog(), n=5, cutoff=0.6)
    number = re.fullmatch(r"random[/_ -]?0*(\d{1,3})", name.strip().lower())
    if number:  # "random/12", "random_12": the zero-padded name first
        close = [f"random/{int(number[1]):03d}", *close][:5]
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    raise UnknownNameError(
        f"{name!r} is neither a catalogue object (gripbench.objects.catalog(): "
        f"{', '.join(NAMED)}, random/000 .. random/999) nor a mesh file ({', '.join(MESH_SUFFIXES)}"
        f", .urdf){hint}")


MAX_SCALE = 1e6
"""Largest accepted scale factor (a mesh in micrometres is the extreme case)."""


def _scale_vector(scale: Any) -> np.ndarray:
    want = "scale must be a positive number or 3 positive numbers"
    values = real_floats(scale, want).ravel()
    if values.size == 1:
        values = np.repeat(values, 3)
    if values.shape != (3,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise InputError(f"{want}, got {scale!r}")
    if np.any(values > MAX_SCALE):
        raise InputError(f"scale must be <= {MAX_SCALE:g} (the file's unit to metres), got "
                         f"{scale!r}")
    return values


def _read(path: str) -> Any:
    """Read a mesh file (kept in memory while the file is unchanged)."""
    return _read_cached(path, Path(path).stat().st_mtime_ns)


@lru_cache(maxsize=64)
def _read_cached(path: str, mtime: int) -> Any:
    trimesh = require()
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types on unreadable files
        raise InputError(f"trimesh could not read {path}: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{path} holds no triangle mesh")
    # OBJ files split vertices by texture coordinate and normal: weld them, or the surface
    # is not closed
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    if not mesh.is_watertight:  # a decomposition whose pieces share an edge: weld each
        mesh = weld_pieces(path) or mesh
    return mesh


def load(name_or_path: str | Path, *, scale: Any = None, density: float = 1000.0
         ) -> RigidObject:
    """Load a catalogue object or a mesh file as a :class:`RigidObject` (SI units).

    Parameters
    ----------
    name_or_path : str or Path
        A name of :func:`catalog` (``"bunny"``, ``"random/042"``), or a mesh file
        (``.obj``, ``.stl``, ``.ply``...) or a URDF whose first link holds a mesh.
    scale : float or 3 floats, optional
        Multiplies the file's coordinates into metres, replacing the URDF's scale (or the
        catalogue's); default the URDF's scale, else 1.
    density : float
        kg / m^3 (default water's).

    Raises
    ------
    InputError
        A path that does not exist, a bad scale or density, or a mesh whose mass properties
        would be wrong (see the module's notes); an :class:`~gripbench.UnknownNameError`
        with close names for a name not in the catalogue; :class:`MissingExtraError`
        without the ``objects`` extra.

    Warns
    -----
    GripbenchWarning
        When the largest extent is outside 1 mm .. 5 m (a mesh in millimetres passed
        without ``scale``, say).
    """
    density = as_scalar(density, "density (kg/m^3)", lower=0.0)
    given = None if scale is None else _scale_vector(scale)
    name, path, default = resolve(name_or_path)
    factors = default if given is None else given
    mesh = _read(str(path)).copy()
    if not np.allclose(factors, 1.0):
        transform = np.diag([*factors, 1.0])
        mesh.apply_transform(transform)
    return from_mesh(mesh, name=name, density=density, source=str(path),
                     scale=(float(factors[0]), float(factors[1]), float(factors[2])),
                     stacklevel=3)


def from_mesh(mesh: Any, *, name: str = "mesh", density: float = 1000.0, source: str = "",
              scale: tuple[float, float, float] = (1.0, 1.0, 1.0), stacklevel: int = 2
              ) -> RigidObject:
    """Check a ``trimesh.Trimesh`` (in metres) and make it a :class:`RigidObject`.

    The checks and warnings of :func:`load`; the mesh is copied (never changed).
    """
    trimesh = require()
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"expected a trimesh.Trimesh with faces, got {type(mesh).__name__}")
    density = as_scalar(density, "density (kg/m^3)", lower=0.0)
    mesh = mesh.copy()
    label = f"mesh {name!r}" + (f" ({Path(source).name})" if source else "")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(f"{label} has non-finite vertex coordinates (NaN or inf)")
    check_closed(mesh, label)
    extent = float(mesh.extents.max())
    if extent > MAX_EXTENT:
        raise InputError(f"{label} is {extent:.3g} m across, more than {MAX_EXTENT:g} m: not an "
                         "object in metres (pass scale=)")
    if not SIZE_RANGE[0] <= extent <= SIZE_RANGE[1]:
        hint = " (pass scale=0.001 for a mesh in millimetres)" if extent > SIZE_RANGE[1] \
            else ""
        warnings.warn(f"{label}: its largest extent is {extent:.4g} m, outside "
                      f"{SIZE_RANGE[0]:g} .. {SIZE_RANGE[1]:g} m: is it in metres?{hint}",
                      GripbenchWarning, stacklevel=stacklevel)
    mesh, pieces = oriented_pieces(mesh, label)
    if not mesh.volume > 1e-9 * extent ** 3:
        raise InputError(f"{label} has zero volume ({mesh.volume:.3g} m^3): no mass "
                         "properties")
    check_one_body(pieces, label, extent)
    return RigidObject(name=name, mesh=mesh, density=density, source=source,
                       scale=scale, pieces=tuple(pieces),
                       overlaps=tuple(overlaps(pieces, extent)))
