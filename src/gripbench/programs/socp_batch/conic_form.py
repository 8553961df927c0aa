"""The exact DFD of a grasp in padded standard conic form, for the batch interior-point method.

The exact DFD of one wrench (see :mod:`gripbench.programs.socp.cone_blocks`) has six equality rows
and ``m`` small cones. The cone blocks of
:func:`~gripbench.programs.socp.cone_blocks.build_socp_model` have one row per variable and are
invertible together, so the change of variables ``u = D x`` (``D`` the stacked blocks) turns the
problem into the standard conic form

    minimize  c^T u   subject to   A u = b,   u in K = K_1 x ... x K_q,

with ``A = S G E D^-1`` whitened to orthonormal rows (``S`` the equilibrium row scale),
``c = D^-T cost``, ``b`` the whitened wrench normalized to unit norm, and every ``K_j`` a
second-order cone. :class:`ConicData` is the padded form, which the numpy engine solves:
each ``nonneg`` row (the soft-linear spin pair ``f_n - a -+ g >= 0``, a frictionless
contact's ``f_n >= 0``) is a cone of dimension 1, and all cones are padded to one dimension
``d``: a cone of dimension ``d_j < d`` takes ``d - d_j`` entries with zero columns in ``A``
and zero cost, which the iterates keep exactly zero, so the padded problem is the original
one. :class:`ConeSplit` (``ConicData.split``) is the same problem as the compiled kernels
take it: the ``nonneg`` rows as orthant entries beside the cones, which need no cone algebra
and no padding, and the cones padded to their own largest dimension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gripbench.errors import InputError
from gripbench.model.grasp import Grasp
from gripbench.programs.socp.cone_blocks import SOCPModel, solver_equilibrium
from gripbench.programs.socp_batch.cone_algebra import sign_diagonal

__all__ = ["ConeSplit", "ConicData", "conic_data"]

_RANK_TOL = 1e-10


@dataclass(frozen=True, eq=False)
class ConeSplit:
    """The conic form with every ``nonneg`` row as an orthant entry (see the module docstring).

    The second-order cones are padded to their own largest dimension ``d``; the orthant
    entries have no padding. Variables ``v = (cones cone-major, orthant)``: the variables of
    :class:`ConicData` reordered, its padding of the ``nonneg`` rows dropped, so the rows
    stay orthonormal and the right-hand side is the same.

    Attributes
    ----------
    A_cones : ndarray, shape (r, q, d)
        The equilibrium rows of the cones, cone-major (``A_cones[k, j, i]`` is component
        ``i`` of cone ``j`` in row ``k``).
    c_cones : ndarray, shape (q, d)
        The cost of the cones.
    A_orth : ndarray, shape (r, p)
        The equilibrium rows of the ``p`` orthant entries (``p`` may be 0).
    c_orth : ndarray, shape (p,)
        Their cost.
    to_u : ndarray, shape (d_u * q_u, q * d + p)
        ``u = to_u @ v``: :class:`ConicData`'s padded cone variables (component-major).
    """

    A_cones: np.ndarray
    c_cones: np.ndarray
    A_orth: np.ndarray
    c_orth: np.ndarray
    to_u: np.ndarray

    @property
    def size(self) -> int:
        """Number of variables ``q * d + p``: one wrench's entries in a kernel's output row."""
        return self.to_u.shape[1]


@dataclass(frozen=True, eq=False)
class ConicData:
    """A grasp's exact DFD in padded standard conic form (see the module docstring).

    Cone variables are ordered component-major: entry ``i * q + j`` is component ``i`` of
    cone ``j``.

    Attributes
    ----------
    A : ndarray, shape (r, d * q)
        Whitened equilibrium rows (orthonormal).
    c : ndarray, shape (d * q,)
        Cost (the total normal force) in cone variables.
    q, d : int
        Number of cones and padded cone dimension.
    rhs_map : ndarray, shape (r, 6)
        ``b = rhs_map @ map_wrenches(wrench_map, w_ext)`` (sign, row scale and whitening
        of the mapped wrench, :func:`~gripbench.programs.socp.cone_blocks.map_wrenches`).
    null_map : ndarray, shape (6, 6)
        Projection of the row-scaled ``-w_ext`` onto the wrenches no force can produce
        (nonzero only for a rank-deficient ``G E``).
    row_scale : ndarray, shape (6,)
        The equilibrium row scale ``S``.
    wrench_map : ndarray, shape (6, 6)
        The map applied to ``w_ext`` before the row scale (torques about the contacts'
        centroid far from the frame's origin,
        :func:`~gripbench.programs.socp.cone_blocks.solver_equilibrium`; else the identity), with
        exact products (:func:`~gripbench.programs.socp.cone_blocks.map_wrenches`); ``rhs_map`` and
        ``null_map`` act after it.
    force_map : ndarray, shape (4 m, d * q)
        Stacked contact forces ``f.ravel() = force_map @ u``.
    schur_map : ndarray, shape (r * r, d * d * q)
        ``A W^-2 A^T`` (flattened) is ``schur_map @ W^-2`` for the stacked per-cone blocks
        ``W^-2[a, b, j]``.
    schur_sign : ndarray, shape (r * r, q)
        ``A_j J A_j^T`` per cone (flattened), the ``-J`` part of ``W^-2``.
    split : ConeSplit
        The same problem with the ``nonneg`` rows as orthant entries, for the compiled
        kernels.
    """

    A: np.ndarray
    c: np.ndarray
    q: int
    d: int
    rhs_map: np.ndarray
    null_map: np.ndarray
    row_scale: np.ndarray
    wrench_map: np.ndarray
    force_map: np.ndarray
    schur_map: np.ndarray
    schur_sign: np.ndarray
    split: ConeSplit

    @property
    def rank(self) -> int:
        """Number of independent equilibrium rows."""
        return self.A.shape[0]


def _cone_layout(kinds: list[tuple[str, int]]) -> np.ndarray:
    """Rows of ``D`` in the padded layout: index (d, q), -1 for padding."""
    dims: list[int] = []
    starts: list[int] = []
    offset = 0
    for kind, size in kinds:
        if kind == "nonneg":
            dims += [1] * size
            starts += list(range(offset, offset + size))
        else:
            dims.append(size)
            starts.append(offset)
        offset += size
    index = np.full((max(dims), len(dims)), -1)
    for j, (start, dim) in enumerate(zip(starts, dims)):
        index[:dim, j] = np.arange(start, start + dim)
    return index


def _cone_split(kinds: list[tuple[str, int]], index: np.ndarray, A: np.ndarray,
                c: np.ndarray) -> ConeSplit:
    """Build :class:`ConeSplit` from the padded form ``A``, ``c`` (layout ``index``)."""
    cones: list[list[int]] = []
    orth: list[int] = []
    offset = 0
    for kind, size in kinds:
        if kind == "soc":
            cones.append(list(range(offset, offset + size)))
        else:
            orth += list(range(offset, offset + size))
        offset += size
    d = max((len(cone) for cone in cones), default=1)
    rows = [-1] * (d * len(cones)) + orth  # row of D of each split variable, -1 padding
    for j, cone in enumerate(cones):
        rows[j * d:j * d + len(cone)] = cone
    position = {int(row): k for k, row in enumerate(index.ravel()) if row >= 0}
    to_u = np.zeros((index.size, len(rows)))
    for k, row in enumerate(rows):
        if row >= 0:
            to_u[position[row], k] = 1.0
    A_v, c_v = A @ to_u, to_u.T @ c
    q, r = len(cones), A.shape[0]
    split = ConeSplit(
        A_cones=np.ascontiguousarray(A_v[:, :q * d].reshape(r, q, d)),
        c_cones=np.ascontiguousarray(c_v[:q * d].reshape(q, d)),
        A_orth=np.ascontiguousarray(A_v[:, q * d:]),
        c_orth=np.ascontiguousarray(c_v[q * d:]),
        to_u=to_u,
    )
    for arr in (split.A_cones, split.c_cones, split.A_orth, split.c_orth, split.to_u):
        arr.setflags(write=False)
    return split


def conic_data(model: SOCPModel, grasp: Grasp | None = None) -> ConicData:
    """Build the padded standard conic form of a grasp's exact model.

    Parameters
    ----------
    model : SOCPModel
    grasp : Grasp, optional
        The grasp of ``model``: its equilibrium rows are then those the other SOCP
        backends get (:func:`~gripbench.programs.socp.cone_blocks.solver_equilibrium`: torques about
        the centroid far from the frame's origin, round-off rows zeroed). Without it, the
        rows about the frame's origin. About an origin 1e7 contact spreads away the
        torque rows are ``c x`` the force rows up to 1e-7, the whitening amplified their
        round-off, and balanceable wrenches got a Farkas certificate.

    Returns
    -------
    ConicData

    Raises
    ------
    InputError
        If the cone blocks do not define the variables one to one (``D`` not square and
        invertible), which the change of variables needs.
    """
    D_sparse, kinds = model.stacked_cones()
    D = D_sparse.toarray()
    if D.shape[0] != D.shape[1] or np.linalg.matrix_rank(D) < D.shape[0]:
        raise InputError(
            "the batch SOCP backend needs cone blocks with one row per variable "
            f"(got {D.shape[0]} rows for {D.shape[1]} variables, or a singular map)"
        )
    D_inv = np.linalg.inv(D)
    if grasp is None:
        row_scale = model.equilibrium_row_scale()
        rows, wrench_map = model.equilibrium / row_scale[:, None], np.eye(6)
    else:
        rows, shift, row_scale = solver_equilibrium(model, grasp)
        wrench_map = np.eye(6) if shift is None else shift
    A0 = rows @ D_inv  # (6, rows of D)
    index = _cone_layout(kinds)
    d, q = index.shape
    flat = index.ravel()
    real = flat >= 0

    def padded(M: np.ndarray) -> np.ndarray:
        out = np.zeros((*M.shape[:-1], d * q))
        out[..., real] = M[..., flat[real]]
        return out

    U, sing, _ = np.linalg.svd(A0, full_matrices=True)
    rank = int(np.sum(sing > _RANK_TOL * sing[0])) if sing[0] > 0 else 0
    whiten = (U[:, :rank] / sing[:rank]).T  # (r, 6)
    A = padded(whiten @ A0)
    A3 = A.reshape(rank, d, q)
    schur = np.einsum("iaj,kbj->ikabj", A3, A3).reshape(rank * rank, d * d * q)
    sign = sign_diagonal(d).ravel()
    schur_sign = np.einsum("iaj,a,kaj->ikj", A3, sign, A3).reshape(rank * rank, q)
    c = padded(D_inv.T @ model.cost)
    force_map = padded(np.asarray(model.force_map @ D_inv))
    arrays = ConicData(
        A=A,
        c=c,
        q=q,
        d=d,
        rhs_map=-whiten / row_scale[None, :],  # of the mapped wrench (map_wrenches)
        null_map=U[:, rank:] @ U[:, rank:].T,
        row_scale=row_scale,
        wrench_map=wrench_map,
        force_map=force_map,
        schur_map=schur,
        schur_sign=schur_sign,
        split=_cone_split(kinds, index, A, c),
    )
    for name in ("A", "c", "rhs_map", "null_map", "row_scale", "wrench_map", "force_map",
                 "schur_map", "schur_sign"):
        getattr(arrays, name).setflags(write=False)
    return arrays
