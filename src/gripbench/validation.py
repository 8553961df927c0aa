"""Small validators that turn bad input into :class:`~.errors.InputError`."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from gripbench.errors import InputError

__all__ = [
    "as_count",
    "as_finite_array",
    "as_option_dict",
    "as_scalar",
    "as_seed",
    "as_unit_vector",
    "as_wrench",
    "as_wrench_array",
    "check_edge_count",
    "check_resolution",
    "real_floats",
    "show_beside",
]

MAX_FRICTION = 1e12
"""Largest accepted friction coefficient ``mu`` or ``mu_s`` (larger ones are input errors)."""

MAX_EDGES = 2_000_000
"""Largest number of linearization edges (primitive wrenches) of a grasp, and of ``J`` and
``K`` each: the primitive wrenches alone take ``48 * MAX_EDGES`` bytes (96 MB); a larger
resolution is an input error before anything is allocated."""

UNIT_TOL = 1e-6
"""Largest accepted deviation of a direction's norm from 1, and of a dot product from 0."""


_REAL_KINDS = frozenset("iuf")  # not "b": True is no coordinate, friction or force


def real_floats(value: Any, what: str) -> np.ndarray:
    """Return ``value`` as a new float array; real numbers only (InputError: ``what``, got ...).

    numpy would turn strings (``"1.5"``) into numbers and drop the imaginary part of complex
    ones with a warning; here both are errors, like anything else that is not a real number.
    """
    if type(value) is np.ndarray and value.dtype.kind in _REAL_KINDS:
        return np.array(value, dtype=float)
    if isinstance(value, (bool, np.bool_)):
        raise InputError(f"{what} (real numbers, not booleans), got {value!r}")
    try:
        src = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what}, got {value!r}") from exc
    kind = src.dtype.kind
    if kind in "iuf" and isinstance(value, (list, tuple)) and _holds_bool(value):
        kind = "b"  # numpy casts [True, 0.5] to floats: a boolean among numbers is still one
    if kind == "O":
        if not all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
                   for v in src.flat):
            raise InputError(f"{what} (real numbers), got {value!r}")
    elif kind == "b":
        raise InputError(f"{what} (real numbers, not booleans), got {value!r}")
    elif kind not in _REAL_KINDS:
        raise InputError(f"{what} (real numbers), got dtype {src.dtype}: {value!r}")
    try:
        return np.array(src, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what}, got {value!r}") from exc


def _holds_bool(value: list | tuple) -> bool:
    """Tell whether a (nested) list or tuple holds a Python or numpy boolean."""
    try:
        items = np.array(value, dtype=object).ravel().tolist()
    except (TypeError, ValueError):
        return False
    return any(type(v) is bool or type(v) is np.bool_ for v in items)


def as_finite_array(
    value: Any, shape: tuple[int, ...], name: str, *, batch: bool = False
) -> np.ndarray:
    """Return ``value`` as a float array of exactly ``shape`` with finite entries.

    With ``batch``, any leading dimensions may come first: the shape is ``(..., *shape)``
    (and a non-finite entry is not listed in the error).
    """
    want = f"(..., {', '.join(map(str, shape))})" if batch else str(shape)
    arr = real_floats(value, f"{name} must be numeric with shape {want}")
    if (arr.shape[arr.ndim - len(shape) :] if batch else arr.shape) != shape:
        raise InputError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        got = "" if batch else f", got {arr.tolist()}"
        raise InputError(f"{name} must be finite (no NaN or inf){got}")
    return arr


def as_scalar(
    value: Any,
    name: str,
    lower: float | None = None,
    strict: bool = True,
    upper: float | None = None,
) -> float:
    """Return a finite float; with ``lower`` it must be ``> lower`` (``>=`` if not strict).

    With ``upper`` it must also be ``<= upper`` (for values whose squares and products
    would overflow into wrong verdicts long before they mean anything physical).
    """
    if isinstance(value, (bool, np.bool_)) or getattr(value, "dtype", None) == np.bool_:
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        val = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(val):
        raise InputError(f"{name} must be finite, got {val}")
    if lower is not None and (val < lower or (strict and val == lower)):
        raise InputError(f"{name} must be {'>' if strict else '>='} {lower:g}, "
                         f"got {show_beside(val, lower)}")
    if upper is not None and val > upper:
        raise InputError(f"{name} must be <= {upper:g}, got {show_beside(val, upper)}")
    return val


def show_beside(value: float, limit: float) -> str:
    """Format ``value`` for a message beside ``limit`` (``:g``): never as the same text.

    ``f"{1e12 * (1 + 1e-15):g}"`` prints ``1e+12``, which reads as the limit itself; then
    the shortest text that tells the float apart (its ``repr``) is given.
    """
    text = f"{value:g}"
    return repr(float(value)) if text == f"{limit:g}" and value != limit else text


def as_flag(value: Any, name: str) -> bool:
    """Return ``value`` as a bool, or raise an :class:`InputError` if it is not True or False."""
    if not isinstance(value, bool | np.bool_):
        raise InputError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def as_option_dict(value: Any, name: str) -> dict:
    """Return a backend's options as a dict (None is empty); anything else is an InputError."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise InputError(f"{name} must be a dict, got {value!r}")
    return value


def as_unit_vector(value: Any, name: str, tol: float = UNIT_TOL) -> np.ndarray:
    """Return a 3-vector that must already have unit length (within ``tol``), renormalized."""
    vec = as_finite_array(value, (3,), name)
    norm = float(np.linalg.norm(vec))
    if norm == 0.0:
        raise InputError(f"{name} must be a unit vector, got the zero vector")
    if abs(norm - 1.0) > tol:
        raise InputError(
            f"{name} must be a unit vector, got norm {norm:.9g}; "
            f"pass {name} / ||{name}|| if the direction is what you meant"
        )
    return vec / norm


def as_wrench(value: Any, name: str = "w_ext") -> np.ndarray:
    """Return one wrench [force (3), torque (3)] as a finite (6,) float array."""
    return as_finite_array(value, (6,), name)


def as_wrench_array(value: Any, name: str = "wrenches") -> np.ndarray:
    """Return an (n, 6) array of finite wrenches; a single (6,) wrench becomes (1, 6)."""
    arr = real_floats(value, f"{name} must be numeric with shape (n, 6)")
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise InputError(f"{name} must have shape (n, 6), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))
        raise InputError(f"{name} must be finite; rows {bad[:10].tolist()} hold NaN or inf")
    return arr


def check_resolution(J: Any, K: Any) -> tuple[int, int]:
    """Validate the linearization resolution: ``J >= 3`` edges per ring, ``K >= 1`` rings.

    Each is at most :data:`MAX_EDGES` (the edges of a whole grasp are bounded by
    :func:`check_edge_count`).
    """
    for label, val, low in (("J", J, 3), ("K", K, 1)):
        if isinstance(val, (bool, np.bool_)) or not isinstance(val, (int, np.integer)):
            raise InputError(f"{label} must be an integer, got {val!r}")
        if val < low:
            raise InputError(f"{label} must be >= {low}, got {val}")
        if val > MAX_EDGES:
            raise InputError(f"{label} must be <= {MAX_EDGES}, got {val}")
    return int(J), int(K)


def check_edge_count(n_edges: int, what: str, J: int, K: int) -> int:
    """Return ``n_edges`` if at most :data:`MAX_EDGES`; else an InputError naming ``what``."""
    if n_edges > MAX_EDGES:
        raise InputError(
            f"{what} at J={J}, K={K} has {n_edges} linearization edges, more than "
            f"{MAX_EDGES} (their primitive wrenches alone would take "
            f"{48 * n_edges / 2**30:.3g} GiB); choose a smaller J or K")
    return n_edges


def as_count(value: Any, name: str, minimum: int = 1, maximum: int | None = None) -> int:
    """Return an integer (not a bool) ``>= minimum`` (and ``<= maximum``) as an ``int``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise InputError(f"{name} must be an integer <= {maximum:_}, got {value!r}")
    return int(value)


def as_seed(value: Any, name: str = "seed") -> int:
    """Return a seed for :func:`numpy.random.default_rng`: an integer ``>= 0`` (reproducible)."""
    return as_count(value, name, minimum=0)
