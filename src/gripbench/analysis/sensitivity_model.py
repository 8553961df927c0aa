"""A compiled problem rewritten as one parametrized conic program, for its derivatives.

Every formulation gripbench builds in is, in the unit force coordinates ``g = D^-1 f`` of
:mod:`.grasp_derivatives`, a program whose cones do not depend on the
parameters:

* ``"edges"`` (``polar_lp``, ``primal_lp``): ``f_i = D_i S0_i lambda_i``, ``lambda >= 0``,
  the LP of eq. (16) and its dual the polar LP (24);
* ``"facets"`` (``qp``): ``f_i = D_i g_i`` with ``H_i g_i >= 0``, the facets of the same
  linearized cones (unique multipliers);
* ``"exact"`` (``socp``): ``f_i = D_i g_i`` with the exact cone's SOC blocks.

The equality rows ``T (sum_i G_i D_i E_i x) = -T w_ext`` (torques about the contacts'
centroid over the grasp's size, for conditioning; any fixed invertible ``T`` leaves the
solution alone) carry every parameter: ``w_ext`` in ``b``, positions and normals in
``G_i``, ``mu`` and ``mu_s`` in ``D_i`` (and in ``P`` for ``norm2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gripbench.analysis.conic_ift import ConeProgram
from gripbench.analysis.grasp_derivatives import (
    contact_components,
    contact_matrix_derivatives,
    friction_scales,
    unit_edges,
    unit_facets,
)
from gripbench.errors import InputError
from gripbench.model.contact_models import SoftFinger
from gripbench.model.grasp import Grasp, centroid_shift

__all__ = ["FORMS", "PARAMETERS", "SensitivityModel", "form_of"]

FORMS = {
    ("polar_lp", "sum_normal"): "edges",
    ("primal_lp", "sum_normal"): "edges",
    ("primal_lp", "max_normal"): "edges",
    ("socp", "sum_normal"): "exact",
    ("socp", "max_normal"): "exact",
    ("socp", "norm2"): "exact",
    ("qp", "norm2"): "facets",
}
"""Formulation and objective -> the program the derivative is taken on."""

PARAMETERS = ("wrench", "positions", "normals", "mu", "mu_s")
"""Parameter names of ``d_value`` and ``d_forces`` (``"friction"`` asks for ``mu`` and ``mu_s``)."""


def form_of(formulation: str, objective: str) -> str:
    """Return the program form of a formulation and objective, or an InputError naming those."""
    form = FORMS.get((formulation, objective))
    if form is None:
        can = ", ".join(f"{f}/{o}" for f, o in FORMS)
        raise InputError(
            f"no sensitivity for formulation {formulation!r} with objective {objective!r}; "
            f"sensitivities exist for (formulation/objective): {can}"
        )
    return form


@dataclass
class _Block:
    """One contact's variables: ``f_i = D_i E_i x`` with ``E_i`` (4, n) fixed."""

    E: np.ndarray
    d: np.ndarray


class SensitivityModel:
    """The conic program of a grasp, formulation and objective, with its parameter derivatives.

    Parameters
    ----------
    grasp : Grasp
    form : {"edges", "facets", "exact"}
    objective : {"sum_normal", "max_normal", "norm2"}
    J, K : int
        Resolution of the linearization (edges and facets).
    spin_scale : float
        Length dividing the spin moment in ``norm2``.
    """

    def __init__(self, grasp: Grasp, form: str, objective: str, J: int, K: int,
                 spin_scale: float = 1.0) -> None:
        self.grasp, self.form, self.objective = grasp, form, objective
        self.J, self.K, self.spin_scale = J, K, spin_scale
        for c in grasp.contacts:
            contact_components(c.model)  # unknown models: InputError
        spread = max(float(np.linalg.norm(c.position - grasp.centroid))
                     for c in grasp.contacts) or 1.0
        self._directions: dict[str, tuple] = {}
        self._stacked: dict[tuple[str, ...], tuple] = {}
        self.kept: dict = {}  # the Clarabel solver of the program, updated per wrench
        self.T = np.diag([1.0, 1.0, 1.0] + [1.0 / spread] * 3) @ centroid_shift(grasp)
        self._build()

    # ------------------------------------------------------------ the program
    def _build(self) -> None:
        grasp = self.grasp
        var = 0
        nonneg: list[np.ndarray] = []  # rows C with C x >= 0
        soc: list[np.ndarray] = []
        pending: list[tuple[str, int, np.ndarray]] = []  # (kind, contact, local rows)
        layouts = []
        for i, c in enumerate(grasp.contacts):
            comps = contact_components(c.model)
            if self.form == "edges":
                S0 = unit_edges(c.model, self.J, self.K)
                layouts.append((var, len(S0), S0.T))
                pending.append(("nonneg", i, np.eye(len(S0))))
                var += len(S0)
                continue
            soft_linear = isinstance(c.model, SoftFinger) and c.model.model == "linear" \
                and 3 in comps and self.form == "exact"
            E = np.zeros((4, len(comps)))
            for k, comp in enumerate(comps):
                E[comp, k] = 1.0
            layouts.append((var, E.shape[1], E))
            var += E.shape[1]
            if self.form == "facets":
                H = unit_facets(c.model, self.J, self.K)
                pending.append(("nonneg", i, H @ E))
            elif len(comps) == 1:
                pending.append(("nonneg", i, E[:1]))
            elif soft_linear:  # ||(g_o, g_t)|| + |g_s| <= g_n: two cones, g_n -+ g_s
                pending.append(("soc", i, np.vstack([E[0] - E[3], E[1], E[2]])))
                pending.append(("soc", i, np.vstack([E[0] + E[3], E[1], E[2]])))
            else:
                pending.append(("soc", i, E[list(comps)]))
        self.n_forces_vars = var
        extra_t = self.objective == "max_normal"
        n = var + extra_t
        self.blocks = []
        for i, (start, size, E_local) in enumerate(layouts):
            E = np.zeros((4, n))
            E[:, start: start + size] = E_local
            self.blocks.append(_Block(E, friction_scales(grasp.contacts[i].model)))
        for kind, i, local in pending:
            start, size, _ = layouts[i]
            rows = np.zeros((len(local), n))
            rows[:, start: start + size] = local
            (nonneg if kind == "nonneg" else soc).append(rows)
        q = np.zeros(n)
        if extra_t:
            q[-1] = 1.0
            for blk in self.blocks:  # t - f_n,i >= 0
                row = -blk.E[0].copy()
                row[-1] = 1.0
                nonneg.append(row[None, :])
        elif self.objective == "sum_normal":
            q = np.sum([blk.E[0] for blk in self.blocks], axis=0)
        P = np.zeros((n, n))
        if self.objective == "norm2":
            P = self._hessian()
        cone_rows = ([np.vstack(nonneg)] if nonneg else []) + soc
        C = np.vstack(cone_rows)
        cones = [("zero", 6)] + ([("nonneg", sum(len(r) for r in nonneg))] if nonneg else [])
        cones += [("soc", len(r)) for r in soc]
        A = np.vstack([self.equality_matrix(), -C])
        self.n = n
        self.force_map = np.array([blk.d[:, None] * blk.E for blk in self.blocks])  # (m, 4, n)
        self.program = ConeProgram(P, q, A, np.zeros(len(A)), cones)

    def _weights(self) -> np.ndarray:
        return np.array([1.0, 1.0, 1.0, 1.0 / self.spin_scale]) ** 2

    def _hessian(self, dd: tuple[int, np.ndarray] | None = None) -> np.ndarray:
        """``P = 2 sum_i E_i' D_i W D_i E_i``, or its derivative for ``dd = (i, dD_i)``."""
        w = self._weights()
        if dd is None:
            return 2.0 * np.sum([blk.E.T @ np.diag(w * blk.d**2) @ blk.E
                                 for blk in self.blocks], axis=0)
        i, dD = dd
        blk = self.blocks[i]
        return 2.0 * blk.E.T @ np.diag(w * 2.0 * blk.d * dD) @ blk.E

    def equality_matrix(self) -> np.ndarray:
        """``T sum_i G_i D_i E_i`` (6, n)."""
        Gs = self.grasp.contact_matrix_stack
        return self.T @ sum(G @ (blk.d[:, None] * blk.E) for G, blk in zip(Gs, self.blocks))

    def set_wrench(self, w_unit: np.ndarray) -> None:
        """Put ``b = [-T w; 0]`` for the (unit-free) wrench."""
        self.program.b[:6] = -self.T @ w_unit

    # ------------------------------------------------------------ derivatives
    def directions(self, names: tuple[str, ...]) -> dict[str, tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray | None, tuple]]:
        """Per parameter name, ``(dA, db, dP, shape)`` stacked over its coordinates (cached)."""
        missing = tuple(name for name in names if name not in self._directions)
        if missing:
            self._directions.update(self._build_directions(missing))
        return {name: self._directions[name] for name in names}

    def stacked(self, names: tuple[str, ...]) -> tuple[dict[str, tuple], np.ndarray, np.ndarray,
                                                      np.ndarray | None]:
        """Return :meth:`directions` and their ``dA``, ``db``, ``dP`` stacked in order (cached)."""
        hit = self._stacked.get(names)
        if hit is None:
            directions = self.directions(names)
            dA = np.concatenate([d[0] for d in directions.values()])
            db = np.concatenate([d[1] for d in directions.values()])
            dP: np.ndarray | None = None
            if self.objective == "norm2":
                shape = self.program.P.shape
                dP = np.concatenate([d[2] if d[2] is not None else np.zeros((len(d[0]), *shape))
                                     for d in directions.values()])
            hit = self._stacked[names] = (directions, dA, db, dP)
        return hit

    def _build_directions(self, names: tuple[str, ...]) -> dict[str, tuple]:
        m, n, rows = self.grasp.m, self.n, self.program.A.shape[0]
        Gs = self.grasp.contact_matrix_stack
        out: dict[str, tuple] = {}
        for name in names:
            if name == "wrench":
                dA = np.zeros((6, rows, n))
                db = np.zeros((6, rows))
                db[:, :6] = -self.T.T  # d b / d w_k = -T e_k
                out[name] = (dA, db, None, (6,))
                continue
            per = {"positions": 3, "normals": 2, "mu": 1, "mu_s": 1}[name]
            dA = np.zeros((m, per, rows, n))
            dP = np.zeros((m, per, n, n)) if self.objective == "norm2" else None
            for i, (c, blk) in enumerate(zip(self.grasp.contacts, self.blocks)):
                DE = blk.d[:, None] * blk.E
                if name in ("positions", "normals"):
                    d_pos, d_rot = contact_matrix_derivatives(c)
                    dG = d_pos if name == "positions" else d_rot
                    for k in range(per):
                        dA[i, k, :6] = self.T @ dG[k] @ DE
                    continue
                dD = np.zeros(4)
                if name == "mu" and blk.d[1] > 0:
                    dD[1] = dD[2] = 1.0
                elif name == "mu_s" and blk.d[3] > 0:
                    dD[3] = 1.0
                dA[i, 0, :6] = self.T @ Gs[i] @ (dD[:, None] * blk.E)
                if dP is not None:
                    dP[i, 0] = self._hessian((i, dD))
            shape = (m, per) if per > 1 else (m,)
            out[name] = (dA.reshape(m * per, rows, n), np.zeros((m * per, rows)),
                         None if dP is None else dP.reshape(m * per, n, n), shape)
        return out

    def forces(self, x: np.ndarray) -> np.ndarray:
        """Contact forces (m, 4) of the program's variables ``x``."""
        return self.force_map @ x

    def force_derivative(self, name: str, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """``d f / d theta`` (m, 4, p) from ``dx`` (p, n) and the direct ``dD`` term."""
        m = self.grasp.m
        df = self.force_map @ dx.T
        if name in ("mu", "mu_s"):
            for i, blk in enumerate(self.blocks):
                comps = (1, 2) if name == "mu" else (3,)
                for k in comps:
                    if blk.d[k] > 0:
                        df[i, k, i] += blk.E[k] @ x
        return df.reshape(m, 4, -1)
