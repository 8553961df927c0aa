"""Grasps from JSON or TOML files, wrenches from CSV or ``.npy`` files.

Grasp file format (JSON shown; TOML has the same keys, and :func:`save_grasp` writes
either, by the file's suffix)::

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

import csv
import json
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import ContactModel, model_from_dict
from gripbench.model.grasp import Grasp
from gripbench.validation import as_wrench_array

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


_CONTACT_KEYS = ("position", "normal", "tangent", "model")
_GRASP_KEYS = ("id", "model", "contacts")
_FILE_KEYS = ("id", "model", "contacts", "grasps")


def _no_unknown_keys(spec: dict, known: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(spec) - set(known))
    if unknown:
        raise InputError(
            f"{where}: unknown key(s) {', '.join(map(repr, unknown))}; known: {', '.join(known)}"
        )


def model_to_dict(model: ContactModel) -> dict[str, Any]:
    """Return the file description of a contact model (inverse of :func:`model_from_dict`)."""
    return model.to_dict()


def grasp_to_dict(grasp: Grasp) -> dict[str, Any]:
    """Return the file description of a grasp (positions, normals, tangents, models)."""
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
        _no_unknown_keys(c, _CONTACT_KEYS, f"{where}: contact {idx}")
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
    if suffix not in (".json", ".toml"):
        raise InputError(f"grasp file must be .json or .toml, got {path.name!r}")
    try:
        text = path.read_text(encoding="utf-8-sig")
        data = json.loads(text) if suffix == ".json" else tomllib.loads(text)
    except FileNotFoundError as exc:
        raise InputError(f"grasp file {path} does not exist") from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not a UTF-8 text file ({exc.reason})") from exc
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc}") from exc
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot parse {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise InputError(f"{path}: the top level must be an object/table")
    return data


def load_grasps(path: str | Path) -> dict[str, Grasp]:
    """All grasps of a JSON/TOML file, by id (``"grasp"`` for a single-grasp file)."""
    path = Path(path)
    data = _read_mapping(path)
    _no_unknown_keys(data, _FILE_KEYS, str(path))
    default_model = data.get("model")
    if "grasps" in data:
        if not isinstance(data["grasps"], list) or not data["grasps"]:
            raise InputError(f"{path}: 'grasps' must be a non-empty list")
        out: dict[str, Grasp] = {}
        for idx, spec in enumerate(data["grasps"]):
            gid = str(spec.get("id", f"grasp{idx}")) if isinstance(spec, dict) else str(idx)
            if gid in out:
                raise InputError(f"{path}: duplicate grasp id {gid!r}")
            if isinstance(spec, dict):
                _no_unknown_keys(spec, _GRASP_KEYS, f"{path} grasp {gid!r}")
            out[gid] = _grasp_from_dict(spec, default_model, f"{path} grasp {gid!r}")
        return out
    return {"grasp": _grasp_from_dict(data, default_model, str(path))}


def load_grasp(path: str | Path) -> Grasp:
    """Load the single grasp of a JSON/TOML file."""
    grasps = load_grasps(path)
    if len(grasps) != 1:
        raise InputError(f"{path} holds {len(grasps)} grasps; use load_grasps")
    return next(iter(grasps.values()))


def save_grasp(grasp: Grasp, path: str | Path) -> Path:
    """Write a grasp as JSON or TOML, by the file's suffix (readable by :func:`load_grasp`).

    Raises
    ------
    InputError
        If the suffix is neither ``.json`` nor ``.toml``, or the file cannot be written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    data = grasp_to_dict(grasp)
    if suffix == ".json":
        text = json.dumps(data, indent=2) + "\n"
    elif suffix == ".toml":
        text = _grasp_toml(data)
    else:
        raise InputError(f"grasp file must be .json or .toml, got {path.name!r}")
    try:
        path.write_text(text)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def _toml_value(value: Any) -> str:
    """One TOML value: a number, a string, a list or an inline table (the grasp's kinds)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return repr(v) if np.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise InputError(f"cannot write {value!r} to TOML")


def _grasp_toml(data: dict[str, Any]) -> str:
    """Return the grasp file as TOML: one ``[[contacts]]`` table per contact."""
    blocks = ["[[contacts]]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in c.items())
              for c in data["contacts"]]
    return "\n".join(blocks)


def load_wrenches(path: str | Path) -> np.ndarray:
    """Load an ``(n, 6)`` wrench array from a ``.npy`` or CSV file.

    CSV: six comma-separated numbers a line (quoted cells are fine, blank lines and lines
    starting with ``#`` are skipped, a UTF-8 byte-order mark is ignored). The first line is
    a header only when none of its cells is a number, so a typo in the first data row is an
    error that names it, never a row silently dropped.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise InputError(f"wrench file {path} does not exist (or is not a file)")
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except ValueError as exc:  # object arrays and pickles
            raise InputError(f"{path}: not a numeric .npy array ({exc})") from exc
        except OSError as exc:
            raise InputError(f"cannot read {path}: {exc}") from exc
        if arr.dtype.kind not in "iuf":
            raise InputError(f"{path}: the .npy array must be numeric, got dtype {arr.dtype}")
    elif suffix in (".csv", ".txt"):
        arr = _read_wrench_csv(path)
    else:
        raise InputError(f"wrench file must be .npy or .csv, got {path.name!r}")
    return as_wrench_array(arr, f"wrenches in {path.name}")


def _read_wrench_csv(path: Path) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not a UTF-8 text file ({exc.reason})") from exc
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc}") from exc
    rows = [
        (number, cells)
        for number, cells in enumerate(csv.reader(text.splitlines()), start=1)
        if cells and any(c.strip() for c in cells) and not cells[0].lstrip().startswith("#")
    ]
    if rows and not any(_holds_a_number(c) for c in rows[0][1]):
        number, header = rows.pop(0)
        if len(header) != 6:
            raise InputError(
                f"{path} line {number}: the header has {len(header)} column(s) "
                f"{header!r}; a wrench file has six (fx, fy, fz, tx, ty, tz)"
            )
    if not rows:
        raise InputError(f"{path} holds no wrench rows")
    out = np.empty((len(rows), 6))
    for k, (number, cells) in enumerate(rows):
        if len(cells) != 6:
            hint = ""
            if len(cells) == 1 and (";" in cells[0] or len(cells[0].split()) > 1):
                hint = " (separate the six numbers with commas)"
            elif cells and not cells[-1].strip():
                hint = " (a trailing comma adds an empty seventh cell)"
            raise InputError(
                f"{path} line {number}: expected 6 comma-separated numbers, got "
                f"{len(cells)} cell(s) {cells!r}{hint}"
            )
        bad = [c for c in cells if not _is_number(c)]
        if bad:
            raise InputError(f"{path} line {number}: not a number: {bad[0]!r} in {cells!r}")
        out[k] = [float(c) for c in cells]
    return out


def _holds_a_number(cell: str) -> bool:
    """Whether a cell is, or holds (space or semicolon separated), a number."""
    return any(_is_number(part) for part in re.split(r"[\s;]+", cell) if part)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
