"""The exact friction cones of a grasp as second-order-cone blocks, described once.

Both SOCP backends (cvxpy and Clarabel) and the exact force-closure test read the cone
structure from :func:`build_socp_model`, which stacks the blocks each contact model
describes (:meth:`~gripbench.ContactModel.soc_layout`), so the bookkeeping lives in one place.

Variables. Each contact contributes only the components it can transmit, plus, for the
soft-finger linear model, one auxiliary ``a``:

==========================  ==========================  ===================================
contact                     variables                   cone blocks (``D x`` in the cone)
==========================  ==========================  ===================================
Frictionless                ``f_n``                     ``f_n >= 0``
HardFinger(mu)              ``f_n, f_o, f_t``           ``||(f_o, f_t)|| <= mu f_n``
SoftFinger linear           ``f_n, f_o, f_t, g, a``     ``||(f_o, f_t)|| <= mu a``,
                                                        ``|g| <= f_n - a`` (2 rows)
SoftFinger elliptical       ``f_n, f_o, f_t, g``        ``||(f_o/mu, f_t/mu, g)|| <= f_n``
SoftFinger, ``mu_s = 0``    ``f_n, f_o, f_t``           as HardFinger (no spin moment)
==========================  ==========================  ===================================

The spin variable is ``g = f_s / mu_s``, a force: every variable is then in force units,
whatever the unit of length (the spin column of ``G E`` is ``mu_s n``, a length times a
direction like the ``r x n`` of the other torque columns), which keeps the solvers'
scaling the same in mm and in m. ``|g| <= f_n - a`` is ``|f_s| <= mu_s (f_n - a)``.

The soft-linear bicone ``f_n >= ||(f_o, f_t)|| / mu + |f_s| / mu_s`` is exactly the
projection of its two blocks onto ``f`` (take ``a = ||(f_o, f_t)|| / mu``). Components a
contact cannot transmit are not variables at all, so they are exactly zero.

Every block is an affine map ``s = D x`` of the variable vector that must lie in a cone:
``"nonneg"`` (every entry ``>= 0``) or ``"soc"`` (``s_0 >= ||s_1:||``). The equilibrium
``G E x = -w_ext`` (``E`` maps variables to the stacked forces) is kept apart because only
its right-hand side changes from wrench to wrench.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp

from gripbench.model.grasp import Grasp, centroid_shift
from gripbench.verify.about import torque_about

__all__ = ["ConeBlock", "SOCPModel", "build_socp_model", "centroid_grasp_matrix",
           "map_wrenches", "rhs_scale", "solver_equilibrium", "torque_arm"]

@dataclass(frozen=True)
class ConeBlock:
    """One cone constraint ``D x in K`` of one contact.

    Attributes
    ----------
    kind : {"nonneg", "soc"}
        ``"nonneg"``: every row ``>= 0``; ``"soc"``: ``row_0 >= ||rows_1:||``.
    D : scipy.sparse.csr_matrix, shape (rows, n_vars)
    contact : int
        Index of the contact the block belongs to.
    """

    kind: Literal["nonneg", "soc"]
    D: sp.csr_matrix
    contact: int

    @property
    def size(self) -> int:
        """Number of rows of the block."""
        return self.D.shape[0]


@dataclass(frozen=True, eq=False)
class SOCPModel:
    """The exact-cone model of a grasp.

    Attributes
    ----------
    n_vars : int
        Number of variables ``x``.
    force_map : scipy.sparse.csr_matrix, shape (4 m, n_vars)
        ``E``: stacked forces ``f.ravel() = E x``.
    equilibrium : ndarray, shape (6, n_vars)
        ``G E``: the wrench the forces apply, ``G E x``.
    normal_index : ndarray of int, shape (m,)
        Variable index of each contact's ``f_n``.
    cost : ndarray, shape (n_vars,)
        ``1`` on every ``f_n``, so ``cost @ x`` is the total normal force.
    blocks : tuple of ConeBlock
        The cone constraints, contact by contact.
    """

    n_vars: int
    force_map: sp.csr_matrix
    equilibrium: np.ndarray
    normal_index: np.ndarray
    cost: np.ndarray
    blocks: tuple[ConeBlock, ...]

    def equilibrium_row_scale(self) -> np.ndarray:
        """Row norms of ``G E`` (1 for a zero row).

        Dividing both sides of the equilibrium by them leaves it unchanged and makes force
        and torque rows weigh alike.
        """
        return _row_scale(self.equilibrium)

    def forces(self, x: np.ndarray) -> np.ndarray:
        """Contact forces (m, 4) from a variable vector ``x``."""
        return (self.force_map @ np.asarray(x, dtype=float)).reshape(-1, 4)

    def stacked_cones(self) -> tuple[sp.csr_matrix, list[tuple[str, int]]]:
        """All blocks stacked: ``D`` (rows, n_vars) and the ``(kind, size)`` of each block."""
        D = sp.vstack([blk.D for blk in self.blocks], format="csr")
        return D, [(blk.kind, blk.size) for blk in self.blocks]

    def shift_column(self) -> np.ndarray:
        """Column ``d`` with ``D x + t d`` = the blocks after ``f_n -> f_n - t`` at every contact.

        Used by the exact force-closure margin: a force ``f`` whose shifted version
        ``f - t e_n`` still lies in its cone lies at least ``t`` inside it along the normal.
        """
        D, _ = self.stacked_cones()
        return -np.asarray(D[:, self.normal_index].sum(axis=1)).ravel()


SHIFTED_ZERO_ROW = 1e-9
"""A shifted equilibrium row below this share of the largest one counts as zero."""

FAR_ORIGIN = 100.0
"""Distance of the frame's origin from the contacts' centroid, in contact spreads, beyond
which the SOCP solvers get torques about the centroid (:func:`solver_equilibrium`)."""


def solver_equilibrium(
    model: SOCPModel, grasp: Grasp
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """Return the equilibrium rows as the SOCP solvers get them, the wrench map, the row scale.

    The rows are ``diag(1 / row_scale) M G E`` and a wrench's right-hand side is
    ``-diag(1 / row_scale) M w_ext``. ``M`` is the identity (returned as None) unless the
    object frame's origin lies more than :data:`FAR_ORIGIN` times the contacts' spread
    from their centroid; then ``M`` is :func:`~gripbench.model.grasp.centroid_shift`, torques
    about the centroid. Both are exact (``M`` is invertible). Far from the origin the
    torque rows about it are nearly ``c x`` the force rows: without the shift Clarabel and
    the cvxpy solvers failed (``inaccurate``, ``verification_failed``) on the flask moved
    1e5 away, about 6000 spreads. Nearer, the origin is kept as given: shifting the flask
    at its own pose (origin 6.6 spreads from the centroid) made Clarabel stop
    ``AlmostSolved`` on one wrench of its trajectory that it solves about the origin.
    Nor is it shifted when a row about the centroid is (nearly) zero, as for one contact or
    contacts at one point (no force makes a torque about them): the shifted wrench's torque
    there is round-off, not zero, and Clarabel would call a balanceable wrench infeasible.

    The shifted rows are built from the lever arms ``p_i - c``
    (:func:`centroid_grasp_matrix`), not as ``M G E``: about an origin ``d`` away the
    torque entries ``p_i x n_i`` carry round-off of ``1e-16 d``, which ``M`` leaves in
    rows of size ``spread`` (relative errors of 1e-8 at 1e8 spreads). The right-hand side
    is scaled by :func:`rhs_scale` in the backends.
    """
    rows = model.equilibrium
    centroid = grasp.centroid
    spread = max(float(np.linalg.norm(c.position - centroid)) for c in grasp.contacts)
    wrench_map = None
    if float(np.linalg.norm(centroid)) > FAR_ORIGIN * spread:
        shift = centroid_shift(grasp)
        shifted = centroid_grasp_matrix(grasp) @ model.force_map.toarray()
        norms = np.linalg.norm(shifted, axis=1)
        if norms.min() > SHIFTED_ZERO_ROW * norms.max():  # every row still reached
            wrench_map, rows = shift, shifted
    rows = _drop_roundoff_rows(rows, torque_arm(grasp, wrench_map))
    scale = _row_scale(rows)
    return rows / scale[:, None], wrench_map, scale


ROUNDOFF_ROW = 1e-12
"""An equilibrium row below this share of its natural size (the largest force row, times the
largest lever arm for a torque row) is round-off: :func:`solver_equilibrium` zeroes it."""


def _drop_roundoff_rows(rows: np.ndarray, arm: float) -> np.ndarray:
    """Zero the rows of ``G E`` that hold only round-off (a torque no force can make).

    Frictionless contacts whose normals all pass through one point make no torque about
    it, but the computed torque rows are ``1e-17``, not zero. Scaled to unit norm, such
    a row is noise that forces of ``1e17`` "balance": Clarabel reported unbalanceable
    wrenches ``Solved`` with such forces once the right-hand side had unit norm
    (:func:`rhs_scale`). A zero row instead makes any torque on it infeasible.
    """
    norms = np.linalg.norm(rows, axis=1)
    force = float(norms[:3].max())
    natural = np.r_[np.full(3, force), np.full(3, force * max(arm, 0.0))]
    noise = norms <= ROUNDOFF_ROW * natural
    if not noise.any():
        return rows
    out = np.array(rows, dtype=float)
    out[noise] = 0.0
    return out


def rhs_scale(w_ext: np.ndarray, wrench_map: np.ndarray | None, arm: float) -> float:
    """Return the unit a backend divides ``w_ext`` by: largest force, or torque over ``arm``.

    ``wrench_map`` takes the torques about the point the solver's rows use and ``arm`` is
    the largest distance of a contact from that point (:func:`torque_arm`). This is the
    base class's normalization (:meth:`~.base.CompiledProblem.wrench_scale`) about that
    point instead of the frame's origin: far from the origin the base class divides by the
    largest torque over the origin's distance, and about the centroid the wrench's torque
    rows were then 1e5 times its force rows, where Clarabel stopped 0.3 % above the
    optimum or called it infeasible under ``norm2``. The cones and every objective are
    homogeneous, so solving for ``w_ext / rhs_scale`` and scaling back is exact. Near the
    origin (``wrench_map`` None) it is 1 up to rounding for a wrench the base class has
    normalized.
    """
    v = map_wrenches(wrench_map, np.asarray(w_ext, dtype=float)[None])[0]
    force = float(np.abs(v[:3]).max())
    torque = float(np.abs(v[3:]).max()) / arm if arm > 0 else 0.0
    s = max(force, torque)
    return s if np.isfinite(s) and s > 0 else 1.0


def map_wrenches(wrench_map: np.ndarray | None, wrenches: np.ndarray) -> np.ndarray:
    """Return ``wrenches`` (n, 6) mapped by ``wrench_map`` as the solver's rows take them.

    A map that is a :func:`~gripbench.model.grasp.centroid_shift` (every one
    :func:`solver_equilibrium` returns) moves the torques to the centroid with
    :func:`gripbench.verify.about.torque_about`: exact products and error-free sums, where
    ``wrenches @ M.T`` loses ``eps |c| |F|`` (``1e-6`` of a 1 cm grasp's torques ``1e8``
    from the origin, so the solvers balanced a wrench other than the caller's). Any other
    map is applied as it is; None is the identity.
    """
    W = np.asarray(wrenches, dtype=float)
    if wrench_map is None:
        return W
    M = np.asarray(wrench_map, dtype=float)
    eye = np.eye(3)
    if np.array_equal(M[:3, :3], eye) and np.array_equal(M[3:, 3:], eye) \
            and not M[:3, 3:].any():
        skew = -M[3:, :3]
        center = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        if np.array_equal(skew, -skew.T):
            return torque_about(W, center)
    return W @ M.T


def torque_arm(grasp: Grasp, wrench_map: np.ndarray | None) -> float:
    """Return the largest distance of a contact from the point the solver's torques are about.

    That point is the contacts' centroid when ``wrench_map`` is given (the shift of
    :func:`solver_equilibrium`), else the frame's origin.
    """
    about = grasp.centroid if wrench_map is not None else np.zeros(3)
    return max(float(np.linalg.norm(c.position - about)) for c in grasp.contacts)


def centroid_grasp_matrix(grasp: Grasp) -> np.ndarray:
    """Return the grasp matrix (6, 4 m) with torques about the contacts' centroid ``c``.

    Mathematically ``centroid_shift(grasp) @ grasp.grasp_matrix()``, but computed from the
    lever arms ``p_i - c`` (differences of nearby numbers, exact in floating point), so its
    torque rows have round-off relative to the contacts' spread, not to the distance of the
    object frame's origin.
    """
    c = grasp.centroid
    blocks = []
    for contact in grasp.contacts:
        r = contact.position - c
        n, o, t = contact.normal, contact.tangent, contact.binormal
        top = np.column_stack([n, o, t, np.zeros(3)])
        bottom = np.column_stack([np.cross(r, n), np.cross(r, o), np.cross(r, t), n])
        blocks.append(np.vstack([top, bottom]))
    return np.hstack(blocks)


def _row_scale(rows: np.ndarray) -> np.ndarray:
    """Row norms of ``rows`` (1 for a zero row): dividing by them makes the rows weigh alike."""
    scale = np.linalg.norm(rows, axis=1)
    scale[scale == 0] = 1.0
    return scale


def build_socp_model(grasp: Grasp) -> SOCPModel:
    """Describe the exact cones of every contact of ``grasp`` as SOC blocks.

    Parameters
    ----------
    grasp : Grasp

    Returns
    -------
    SOCPModel
    """
    layouts = []
    offset = 0
    for c in grasp.contacts:
        layout = c.model.soc_layout()
        comps, blocks = layout.variables, layout.blocks
        layouts.append((offset, comps, blocks))
        offset += len(comps)
    n_vars = offset

    E = sp.lil_matrix((4 * grasp.m, n_vars))
    normal_index = np.zeros(grasp.m, dtype=int)
    cone_blocks: list[ConeBlock] = []
    for i, (start, comps, blocks) in enumerate(layouts):
        for local, (comp, scale) in enumerate(comps):
            if comp >= 0:
                E[4 * i + comp, start + local] = scale
        normal_index[i] = start  # f_n is always the first local variable
        for kind, rows in blocks:
            D = sp.lil_matrix((len(rows), n_vars))
            for r, row in enumerate(rows):
                for local, coef in row.items():
                    D[r, start + local] = coef
            cone_blocks.append(ConeBlock(kind, D.tocsr(), i))
    E = E.tocsr()
    equilibrium = np.asarray(grasp.grasp_matrix() @ E.toarray())
    cost = np.zeros(n_vars)
    cost[normal_index] = 1.0
    for arr in (equilibrium, normal_index, cost):
        arr.setflags(write=False)
    return SOCPModel(n_vars, E, equilibrium, normal_index, cost, tuple(cone_blocks))
