"""Grasps from JSON or TOML files, wrenches from CSV or ``.npy`` files.

Grasp file format (JSON shown; TOML has the same keys)::

    {
      "model": {"type": "soft", "mu": 0.2, "mu_s": 0.4, "friction": "elliptical"},
      "contacts": [
        {"position": [16, 0, 105], "normal": [-1, 0, 0], "tangent": [0, 0, 1]},
        {"position": [-8, -13.86, 105], "normal": [0.5, 0.866, 0],
         "model": {"type": "hard", "mu": 0.5}}
      ]
    }

``model`` at the top is the default for contacts without one; ``tangent`` is optional
(:func:`gripbench.default_tangent`). Model ``type`` is ``frictionless``, ``hard`` (with
``mu``), ``soft`` (with ``mu``, ``mu_s`` and ``friction`` = ``linear`` | ``elliptical``),
or the shorthands ``soft-linear`` / ``soft-elliptical``. Several grasps go in a list
``"grasps": [{"id": "a", "contacts": [...]}, ...]`` (each may carry its own ``model``).

A wrench file is an ``(n, 6)`` array: ``.npy``, or CSV with six numbers a line (a header
line of column names is skipped).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..contact import Contact
from ..contact_models import ContactModel, model_from_dict
from ..errors import InputError
from ..grasp import Grasp
from ..validation import as_wrench_array

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "grasp_to_dict",
    "load_grasp",
    "load_grasps",
    "load_wrenches",
    "model_from_dict",
    "model_to_dict",
    "save_grasp",
]


def model_to_dict(model: ContactModel) -> dict[str, Any]:
    """The file description of a contact model (inverse of :func:`model_from_dict`)."""
    return model.to_dict()


def grasp_to_dict(grasp: Grasp) -> dict[str, Any]:
    """The file description of a grasp (positions, normals, tangents, models)."""
    return {
        "contacts": [
            {
                "position": c.position.tolist(),
                "normal": c.normal.tolist(),
                "tangent": c.tangent.tolist(),
                "model": model_to_dict(c.model),
            }
            for c in grasp.contacts
        ]
    }


def _grasp_from_dict(spec: Any, default_model: Any, where: str) -> Grasp:
    if not isinstance(spec, dict) or not isinstance(spec.get("contacts"), list):
        raise InputError(f"{where}: a grasp needs a list 'contacts'")
    default_model = spec.get("model", default_model)
    contacts = []
    for idx, c in enumerate(spec["contacts"]):
        if not isinstance(c, dict):
            raise InputError(f"{where}: contact {idx} must be a table/object")
        model_spec = c.get("model", default_model)
        if model_spec is None:
            raise InputError(f"{where}: contact {idx} has no model and there is no default")
        try:
            contacts.append(
                Contact(
                    c["position"], c["normal"], c.get("tangent"), model=model_from_dict(model_spec)
                )
            )
        except KeyError as exc:
            raise InputError(f"{where}: contact {idx} misses {exc.args[0]!r}") from exc
        except InputError as exc:
            raise InputError(f"{where}: contact {idx}: {exc}") from exc
    return Grasp(contacts)


def _read_mapping(path: Path) -> dict[str, Any]:
    suffix = path.suffix.lower()
    try:
        if suffix == ".json":
            data = json.loads(path.read_text())
        elif suffix == ".toml":
            data = tomllib.loads(path.read_text())
        else:
            raise InputError(f"grasp file must be .json or .toml, got {path.name!r}")
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot parse {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise InputError(f"{path}: the top level must be an object/table")
    return data


def load_grasps(path: str | Path) -> dict[str, Grasp]:
    """All grasps of a JSON/TOML file, by id (``"grasp"`` for a single-grasp file)."""
    path = Path(path)
    data = _read_mapping(path)
    default_model = data.get("model")
    if "grasps" in data:
        if not isinstance(data["grasps"], list) or not data["grasps"]:
            raise InputError(f"{path}: 'grasps' must be a non-empty list")
        out: dict[str, Grasp] = {}
        for idx, spec in enumerate(data["grasps"]):
            gid = str(spec.get("id", f"grasp{idx}")) if isinstance(spec, dict) else str(idx)
            if gid in out:
                raise InputError(f"{path}: duplicate grasp id {gid!r}")
            out[gid] = _grasp_from_dict(spec, default_model, f"{path} grasp {gid!r}")
        return out
    return {"grasp": _grasp_from_dict(data, default_model, str(path))}


def load_grasp(path: str | Path) -> Grasp:
    """The single grasp of a JSON/TOML file."""
    grasps = load_grasps(path)
    if len(grasps) != 1:
        raise InputError(f"{path} holds {len(grasps)} grasps; use load_grasps")
    return next(iter(grasps.values()))


def save_grasp(grasp: Grasp, path: str | Path) -> Path:
    """Write a grasp as JSON (readable by :func:`load_grasp`)."""
    path = Path(path)
    path.write_text(json.dumps(grasp_to_dict(grasp), indent=2) + "\n")
    return path


def load_wrenches(path: str | Path) -> np.ndarray:
    """An ``(n, 6)`` wrench array from a ``.npy`` or CSV file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        arr = np.load(path, allow_pickle=False)
    elif suffix in (".csv", ".txt"):
        lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
        if lines and not _is_numeric_line(lines[0]):
            lines = lines[1:]
        try:
            arr = np.array([[float(x) for x in ln.split(",")] for ln in lines])
        except ValueError as exc:
            raise InputError(f"{path}: wrench rows must be six numbers: {exc}") from exc
    else:
        raise InputError(f"wrench file must be .npy or .csv, got {path.name!r}")
    return as_wrench_array(arr, f"wrenches in {path.name}")


def _is_numeric_line(line: str) -> bool:
    try:
        [float(x) for x in line.split(",")]
    except ValueError:
        return False
    return True
