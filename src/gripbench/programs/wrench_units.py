"""Force units of wrenches: what a backend sees is the wrench divided by its unit.

Every formulation's optimum is homogeneous of degree one in the wrench, but solvers have
absolute tolerances and floating point has a range. So :class:`~.base.CompiledProblem`
divides each wrench by :func:`wrench_scale` (a power of two, so the division is exact)
before the backend sees it, verifies the forces in those units and scales only the
verified answer back (:mod:`.solution_builder`). One wrench takes :func:`unit_free`, one
compiled call; many take :func:`wrench_scale` on the whole array.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gripbench.validation import as_wrench
from gripbench.verify import compiled_kernel

__all__ = ["kernel_wrench", "one_wrench", "unit_free", "wrench_scale"]

_NORMALIZE: Any = None
"""The compiled :func:`~gripbench.verify.kernel.normalize_one` once looked up (False: no numba)."""


def wrench_scale(wrenches: np.ndarray, length_scale: float) -> np.ndarray:
    """Return the force unit of each wrench, shape (n,): a power of two.

    The largest power of two not above ``max(max_k |F_k|, max_k |T_k| / L)``, so that
    dividing by it is exact (a grasp ``1e8`` from its origin has torques whose rounding
    would otherwise move the wrench by ``1e-6`` of its own scale about the contacts).

    ``L = length_scale`` is the largest distance of a contact from the object origin (1 if
    all sit at it), so the scale does not depend on the length unit; maxima of absolute
    values neither overflow nor underflow. Zero for the zero wrench.
    """
    w = np.abs(np.atleast_2d(wrenches))
    scale = np.maximum(w[:, :3].max(axis=1), w[:, 3:].max(axis=1) / length_scale)
    mantissa, exponent = np.frexp(scale)  # a power of two: dividing by it is exact
    return np.where((mantissa > 0.0) & np.isfinite(scale), np.ldexp(0.5, exponent), scale)


def unit_free(w_ext: Any, length_scale: float) -> tuple[np.ndarray, float]:
    """Validate one wrench; return it divided by its force unit, and the unit.

    The unit is :func:`wrench_scale`'s; 0 for the zero wrench (returned as given). Every
    wrench takes one compiled call (:func:`gripbench.verify.kernel.normalize_one`),
    which is compiled for writable C-contiguous float64 arrays: a read-only or strided
    float64 wrench (``np.load(mmap_mode=...)``, ``DataFrame.to_numpy()``, a column of a
    larger array) is first copied into a fresh buffer, anything else (a list, another
    dtype) is validated by :func:`~gripbench.validation.as_wrench` first. A wrench the
    kernel finds not finite gets ``as_wrench``'s error.
    """
    normalize = _NORMALIZE if _NORMALIZE is not None else _normalizer()
    if normalize:
        src = kernel_wrench(w_ext)
        out = np.empty(6)
        unit = normalize(src, length_scale, out)
        if unit > 0.0:
            return out, unit
        if unit == 0.0:
            return src, 0.0
    w, _ = one_wrench(w_ext)  # raises InputError for the wrench normalize refused
    unit = float(wrench_scale(w, length_scale)[0])  # a power of two, as normalize_one's
    return (w / unit if unit else w), unit


def _normalizer() -> Any:
    """Return the compiled :func:`~gripbench.verify.kernel.normalize_one` (False: no numba)."""
    global _NORMALIZE
    if _NORMALIZE is None:
        kernel = compiled_kernel()
        _NORMALIZE = kernel.normalize_one if kernel else False
    return _NORMALIZE


def kernel_wrench(w_ext: Any) -> np.ndarray:
    """Return ``w_ext`` as the writable C-contiguous float64 (6,) array the kernels take.

    A writable C-contiguous float64 (6,) array is returned as it is; a read-only or strided
    one is copied; anything else is validated by :func:`as_wrench` (its InputError) and
    copied when the result is not such an array.
    """
    if type(w_ext) is np.ndarray and w_ext.dtype == np.float64 and w_ext.shape == (6,):
        flags = w_ext.flags
        if flags.writeable and flags.c_contiguous:
            return w_ext
        return np.array(w_ext)  # a fresh writable C-contiguous copy
    w = as_wrench(w_ext)
    flags = w.flags
    if w.dtype != np.float64 or not (flags.writeable and flags.c_contiguous):
        w = np.array(w, dtype=np.float64)
    return w


def one_wrench(w_ext: Any) -> tuple[np.ndarray, list[float]]:
    """Return one validated wrench (6,) and its entries as floats (:func:`as_wrench`'s checks)."""
    if type(w_ext) is np.ndarray and w_ext.shape == (6,) and w_ext.dtype == np.float64:
        wl = w_ext.tolist()
        if all(map(math.isfinite, wl)):
            return w_ext, wl
    w = as_wrench(w_ext)
    return w, w.tolist()
