"""The named reference cases of the conformance kit, with their exact reference optima.

Each :class:`ReferenceCase` is a grasp, a few external wrenches and a linearization
resolution ``(J, K)``; its exact optima (the least total normal force on the exact cones,
NaN for a wrench the grasp cannot balance) are computed on first use with the Clarabel
SOCP at tight tolerances and cached for the process, as are the linearized LP optima at the
case's ``(J, K)`` (the primal LP on HiGHS). Building the list (:func:`cases`) solves nothing.

The cases:

``flask-linear``, ``flask-elliptical``
    The paper's whirling flask (both soft-finger models) at 8 points of its period.
``random-hard``, ``random-linear``, ``random-elliptical``, ``random-mixed``
    Seeded random force-closure grasps on a sphere; ``random-mixed`` has a frictionless,
    hard, soft-linear and soft-elliptical contact in one grasp. Some wrenches are
    torque-dominated.
``degenerate-square``
    Four soft fingers at 90 degrees in a plane: supporting faces with more than six
    primitive wrenches, where the paper's pseudo-inverse step returns negative
    coefficients.
``pure-force-square``
    The same grasp pushed by forces along two contact normals: the contact torques cancel
    exactly, so the torque part of the equilibrium is round-off only.
``unbalanceable-square``
    Four frictionless contacts in a plane (not force-closure): a wrench along the normal of
    the plane, or a torque about an axis of the plane or about its normal, cannot be
    balanced; two pushes in the plane can.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from gripbench.analysis.closure import force_closure
from gripbench.errors import InputError, UnknownNameError
from gripbench.model.contact_models import Frictionless, SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.programs.objectives import OBJECTIVES, check_spin_scale
from gripbench.scenarios.flask import whirling_flask
from gripbench.scenarios.random_grasps import random_geometry, random_wrenches

__all__ = ["REFERENCE_SETTINGS", "ReferenceCase", "case", "cases"]

REFERENCE_SETTINGS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                      "max_iter": 500}
"""Clarabel settings of the exact reference solves."""

LOOSER_SETTINGS = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 500}
"""Then these, then Clarabel's defaults, for a wrench of another objective than
``sum_normal`` that Clarabel leaves undecided at :data:`REFERENCE_SETTINGS` (``norm2`` on
``degenerate-square`` stops 'AlmostSolved')."""


@dataclass(frozen=True, eq=False)
class ReferenceCase:
    """One named reference case.

    Attributes
    ----------
    name : str
        Unique; also the pytest id of the ``gripbench_case`` fixture.
    grasp : Grasp
    wrenches : ndarray, shape (n, 6)
        External wrenches on the object.
    J, K : int
        Resolution at which linearized formulations are compiled for this case.
    description : str
    """

    name: str
    grasp: Grasp
    wrenches: np.ndarray
    J: int
    K: int
    description: str = ""

    @property
    def exact_optima(self) -> np.ndarray:
        """Exact least total normal force per wrench (NaN: unbalanceable), cached."""
        return _exact_optima(self.name)

    def exact_optima_of(self, objective: str = "sum_normal",
                        spin_scale: float = 1.0) -> np.ndarray:
        """Exact optimum of ``objective`` per wrench (NaN: unbalanceable), cached.

        Clarabel on the exact cones at :data:`REFERENCE_SETTINGS`; ``spin_scale`` as in
        :func:`gripbench.compile` (``norm2`` only).
        """
        return _exact_optima(self.name, *_objective_key(objective, spin_scale))

    @property
    def balanceable(self) -> np.ndarray:
        """Per wrench, whether the exact cones can balance it."""
        return np.isfinite(self.exact_optima)

    def lp_optima(self, J: int | None = None, K: int | None = None,
                  objective: str = "sum_normal", spin_scale: float = 1.0) -> np.ndarray:
        """Linearized optimum of ``objective`` per wrench at ``(J, K)`` (the case's by default).

        The primal LP on HiGHS for ``sum_normal`` and ``max_normal``; for ``norm2`` the QP
        over the linearized cones (``qp/qpsolvers`` with Clarabel). Cached.
        """
        return _lp_optima(self.name, self.J if J is None else J, self.K if K is None else K,
                          *_objective_key(objective, spin_scale))

    def __repr__(self) -> str:
        """Show the case's name, number of contacts and wrenches, J and K."""
        return (f"ReferenceCase({self.name!r}, m={self.grasp.m}, "
                f"n_wrenches={len(self.wrenches)}, J={self.J}, K={self.K})")


def _flask(model: str) -> tuple[Grasp, np.ndarray]:
    flask = whirling_flask(model=model)
    _, wrenches = flask.trajectory(n_points=8)
    return flask.grasp, wrenches


def _random(model: str, seed: int, m: int) -> tuple[Grasp, np.ndarray]:
    rng = np.random.default_rng(seed)
    geometry = random_geometry(m, rng, models=(model,), radius=0.05, closure_J=4)
    wrenches, _ = random_wrenches(6, rng, radius=0.05, torque_fraction=0.5)
    return geometry.grasp(model), wrenches


def _random_all_types(seed: int = 7) -> tuple[Grasp, np.ndarray]:
    rng = np.random.default_rng(seed)
    for _ in range(200):
        geometry = random_geometry(6, rng, models=("mixed",), radius=0.05, closure_J=4)
        kinds = geometry.contact_models("mixed")
        kinds[0] = Frictionless()
        kinds[1] = SoftFinger(float(geometry.mu[1]), float(geometry.mu_s[1]), "linear")
        kinds[2] = SoftFinger(float(geometry.mu[2]), float(geometry.mu_s[2]), "elliptical")
        grasp = Grasp.from_arrays(geometry.positions, geometry.normals, kinds,
                                  list(geometry.tangents))
        if force_closure(grasp, J=4, K=1):
            wrenches, _ = random_wrenches(6, rng, radius=0.05, torque_fraction=0.5)
            return grasp, wrenches
    raise InputError("no force-closure grasp with every contact type")  # pragma: no cover


def _square(model, centre=(0.0, 0.0, 0.0)) -> Grasp:
    ang = np.arange(4) * np.pi / 2
    directions = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(4)])
    return Grasp.from_arrays(directions + np.asarray(centre), -directions, model,
                             tangents=[(0, 0, 1)] * 4)


def _degenerate() -> tuple[Grasp, np.ndarray]:
    wrenches = np.array([
        [-1.0, -1.0, 0.0, 0.0, 0.0, -1.0],
        [1.0, 0.3, 0.0, 0.0, 0.0, 0.2],
        [0.0, 0.0, -1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    ])
    return _square(SoftFinger(0.5, 0.2)), wrenches


def _pure_force() -> tuple[Grasp, np.ndarray]:
    # forces through the contacts along their normals: every torque is zero but round-off
    wrenches = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, -2.0, 0.0, 0.0, 0.0, 0.0]])
    return _square(SoftFinger(0.5, 0.2)), wrenches


CLOSED_FORM = {"pure-force-square": (1.0, 2.0)}
"""Optima known in closed form (exact and linearized alike): one contact pushes along its
normal with the force's magnitude (friction costs normal force, so no cheaper mix exists)."""


def _unbalanceable() -> tuple[Grasp, np.ndarray]:
    grasp = _square(Frictionless(), centre=(0.3, -0.2, 0.1))
    pushed = np.zeros((2, 4, 4))
    pushed[0, [0, 1], 0] = (1.0, 0.5)   # balanceable: what two of the contacts push
    pushed[1, [1, 2, 3], 0] = (2.0, 0.7, 1.0)
    balanceable = -np.array([grasp.wrench(f) for f in pushed])
    wrenches = np.array([
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],   # along the plane's normal: nothing resists it
        balanceable[0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],   # a torque about an in-plane axis
        balanceable[1],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],   # a torque about the normal: no friction to twist
    ])
    return grasp, wrenches


_BUILDERS: dict[str, tuple[Callable[[], tuple[Grasp, np.ndarray]], int, int, str]] = {
    "flask-linear": (lambda: _flask("linear"), 10, 1,
                     "the paper's whirling flask, soft-linear, 8 points of one period"),
    "flask-elliptical": (lambda: _flask("elliptical"), 10, 3,
                         "the paper's whirling flask, soft-elliptical, 8 points"),
    "random-hard": (lambda: _random("hard", 11, 4), 8, 1, "random grasp, 4 hard fingers"),
    "random-linear": (lambda: _random("linear", 12, 3), 8, 1,
                      "random grasp, 3 soft-linear fingers"),
    "random-elliptical": (lambda: _random("elliptical", 13, 3), 8, 2,
                          "random grasp, 3 soft-elliptical fingers"),
    "random-mixed": (_random_all_types, 8, 2,
                     "random grasp, 6 contacts of every type (frictionless, hard, soft)"),
    "degenerate-square": (_degenerate, 8, 1,
                          "square 4-finger grasp: supporting faces of > 6 primitives"),
    "pure-force-square": (_pure_force, 8, 1,
                          "square grasp, forces along contact normals: zero torques"),
    "unbalanceable-square": (_unbalanceable, 4, 1,
                             "frictionless square (not force-closure): unbalanceable wrenches"),
}


@cache
def case(name: str) -> ReferenceCase:
    """Return the reference case called ``name`` (see the module docstring)."""
    if name not in _BUILDERS:
        raise UnknownNameError(f"unknown reference case {name!r}; known: {', '.join(_BUILDERS)}")
    build, J, K, text = _BUILDERS[name]
    grasp, wrenches = build()
    W = np.array(wrenches, dtype=float)
    W.setflags(write=False)
    return ReferenceCase(name, grasp, W, J, K, text)


def cases() -> list[ReferenceCase]:
    """Every reference case, in a fixed order."""
    return [case(name) for name in _BUILDERS]


def _objective_key(objective: str, spin_scale: float) -> tuple[str, float]:
    if not (isinstance(objective, str) and objective in OBJECTIVES):
        raise UnknownNameError(f"unknown objective {objective!r}; known: {', '.join(OBJECTIVES)}")
    return objective, check_spin_scale(spin_scale) if objective == "norm2" else 1.0


def _optima(problem, wrenches: np.ndarray, what: str, *fallbacks) -> np.ndarray:
    """Return the optimized objective per wrench (NaN: unbalanceable).

    ``fallbacks`` are asked, in order, for the wrenches a problem before them left undecided.
    """
    out = np.full(len(wrenches), np.nan)
    todo = np.arange(len(wrenches))
    for k, solver in enumerate((problem, *fallbacks)):
        left = []
        for i, sol in zip(todo.tolist(), solver.solve_many(wrenches[todo])):
            if sol.found:
                out[i] = sol.objective
            elif sol.status.value != "unbalanceable":
                if k == len(fallbacks):
                    raise InputError(f"{what} failed on wrench {i}: {sol.status} {sol.message}")
                left.append(i)
        todo = np.array(left, dtype=int)
        if not todo.size:
            break
    out.setflags(write=False)
    return out


def _closed_form(name: str) -> np.ndarray:
    out = np.array(CLOSED_FORM[name], dtype=float)
    out.setflags(write=False)
    return out


def _goal(objective: str, spin_scale: float) -> dict[str, object]:
    """Return the options of a reference compile for ``objective`` (none for the default)."""
    if objective == "sum_normal":
        return {}
    goal: dict[str, object] = {"objective": objective}
    if objective == "norm2":
        goal["spin_scale"] = spin_scale
    return goal


@cache
def _exact_optima(name: str, objective: str = "sum_normal",
                  spin_scale: float = 1.0) -> np.ndarray:
    from gripbench.programs import compile  # noqa: A004

    if name in CLOSED_FORM and objective == "sum_normal":
        return _closed_form(name)
    c = case(name)
    goal = _goal(objective, spin_scale)
    problem = compile(c.grasp, "socp", "clarabel", settings=REFERENCE_SETTINGS, **goal)
    fallbacks = () if objective == "sum_normal" else (  # norm2 may stop 'AlmostSolved'
        compile(c.grasp, "socp", "clarabel", settings=LOOSER_SETTINGS, **goal),
        compile(c.grasp, "socp", "clarabel", **goal))
    return _optima(problem, c.wrenches, f"the exact {objective} reference of {name!r}",
                   *fallbacks)


@cache
def _lp_optima(name: str, J: int, K: int, objective: str = "sum_normal",
               spin_scale: float = 1.0) -> np.ndarray:
    from gripbench.programs import compile  # noqa: A004

    if name in CLOSED_FORM and objective == "sum_normal":
        return _closed_form(name)
    c = case(name)
    goal = _goal(objective, spin_scale)
    if objective == "norm2":  # no LP has it: the QP over the same linearized cones
        problem = compile(c.grasp, "qp", "qpsolvers", J=J, K=K, **goal)
    else:
        problem = compile(c.grasp, "primal_lp", "highs", J=J, K=K, **goal)
    return _optima(problem, c.wrenches, f"the linearized {objective} reference of {name!r}")
