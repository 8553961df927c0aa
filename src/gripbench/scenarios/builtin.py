"""The built-in scenarios: ``flask``, ``random``, ``file`` and ``objects``."""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from pathlib import Path

import numpy as np

from gripbench.errors import InputError
from gripbench.scenarios.files import load_grasps, load_wrenches
from gripbench.scenarios.flask import whirling_flask
from gripbench.scenarios.random_grasps import random_geometry, random_wrenches
from gripbench.scenarios.registry import GIVEN, Case, register_scenario

__all__ = ["file_scenario", "flask_scenario", "objects_scenario", "random_exact_scenario",
           "random_scenario"]


def _flask_grasp(model: str, mu: float, mu_s: float):
    return whirling_flask(model=model, mu=mu, mu_s=mu_s).grasp


@register_scenario("flask")
def flask_scenario(
    *,
    seed: int = 0,
    n_points: int = 300,
    mu: float = 0.2,
    mu_s: float = 0.4,
    models: Sequence[str] = ("linear", "elliptical"),
) -> list[Case]:
    """Build the paper's whirling flask over one period (one case, ``n_points`` wrenches).

    ``seed`` is accepted for uniformity and unused (the scenario is deterministic). The
    case provides the grasp for the soft-finger ``linear`` and ``elliptical`` models; its
    ``info["times"]`` holds the trajectory times (s). Units: mm, N, N mm.
    """
    del seed
    flask = whirling_flask(mu=mu, mu_s=mu_s)
    times, wrenches = flask.trajectory(int(n_points))
    grasps = {model: partial(_flask_grasp, model, mu, mu_s) for model in models}
    return [Case("flask", wrenches, grasps, {"times": times, "m": 3})]


def _as_sizes(m: int | Sequence[int]) -> list[int]:
    sizes = [m] if isinstance(m, (int, np.integer)) else list(m)
    if not sizes:
        raise InputError("m must name at least one number of fingers")
    return [int(x) for x in sizes]


@register_scenario("random")
def random_scenario(
    *,
    seed: int = 0,
    m: int | Sequence[int] = (3, 10, 50),
    n_grasps: int = 3,
    n_wrenches: int = 20,
    models: Sequence[str] = ("linear", "elliptical"),
    radius: float = 1.0,
    mu_range: Sequence[float] = (0.2, 0.8),
    mu_s_range: Sequence[float] = (0.01, 0.1),
    tilt: float = 0.5,
    torque_fraction: float = 0.25,
    closure: str = "linearized",
) -> list[Case]:
    """Seeded random force-closure grasps on a sphere with random external wrenches.

    For each number of fingers in ``m`` (2 to 50 is the intended range), ``n_grasps``
    geometries force-closure under every model of ``models`` (``linear``,
    ``elliptical``, ``hard``, ``mixed``), each with ``n_wrenches`` wrenches of which about
    ``torque_fraction`` are torque-dominated. Case ids are ``m{m:02d}-g{k:03d}``.
    ``closure`` names the force-closure test a draw must pass (``linearized`` at J = 4,
    or ``exact``; see :func:`~.random_grasps.random_geometry`).
    """
    rng = np.random.default_rng(seed)
    models = tuple(models)
    cases = []
    for size in _as_sizes(m):
        for k in range(int(n_grasps)):
            geometry = random_geometry(
                size, rng, models=models, radius=radius, mu_range=tuple(mu_range),
                mu_s_range=tuple(mu_s_range), tilt=tilt, closure=closure,
            )
            wrenches, dominated = random_wrenches(
                int(n_wrenches), rng, radius=radius, torque_fraction=torque_fraction
            )
            grasps = {model: partial(geometry.grasp, model) for model in models}
            info = {"m": size, "torque_dominated": dominated}
            cases.append(Case(f"m{size:02d}-g{k:03d}", wrenches, grasps, info))
    return cases


@register_scenario("random-exact")
def random_exact_scenario(**params: object) -> list[Case]:
    """:func:`random_scenario` with draws kept by the *exact* force-closure test.

    Defaults lean towards grasps the coarse linearization refuses: 3 to 5 fingers, low
    friction (``mu`` in 0.1..0.4) and normals tilted up to 0.9 of the friction angle.
    """
    defaults = {"m": (3, 4, 5), "n_grasps": 5, "n_wrenches": 5, "mu_range": (0.1, 0.4),
                "tilt": 0.9}
    return random_scenario(**{**defaults, **params, "closure": "exact"})


@register_scenario("file")
def file_scenario(*, seed: int = 0, grasps: str | Path, wrenches: str | Path) -> list[Case]:
    """Grasps from a JSON/TOML file and wrenches from a CSV/``.npy`` file.

    Every grasp of the file becomes one case (its id from the file) with the same wrenches;
    its contact models are those of the file (model name ``"given"``).
    """
    del seed
    W = load_wrenches(wrenches)
    return [
        Case(gid, W, {GIVEN: grasp}, {"m": grasp.m, "source": str(grasps)})
        for gid, grasp in load_grasps(grasps).items()
    ]


@register_scenario("objects")
def objects_scenario(**params: object) -> list[Case]:
    """Grasps sampled on real meshes (the ``objects`` extra): :mod:`gripbench.objects.scenario`.

    Parameters are those of :func:`gripbench.objects.scenario.objects_cases` (``objects``:
    catalogue names or how many to spread over the catalogue, ``m``, ``n_grasps``,
    ``n_wrenches``, ``models``, ``mu``, ``patch``, ``method``, ``closure``...). The mesh
    packages are imported only when the scenario is built.
    """
    from gripbench.objects.scenario import objects_cases

    return objects_cases(**params)  # type: ignore[arg-type]
