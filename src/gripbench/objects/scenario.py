"""The ``objects`` scenario: grasps sampled on catalogue meshes, with the wrenches that hold them.

One case per (object, number of fingers, grasp): the grasp under each contact-model name
(``linear``, ``elliptical``: the same contacts, soft fingers of :func:`default_model`'s
``mu`` and ``mu_s``), and ``n_wrenches`` wrenches: gravity in a random direction plus a
seeded disturbance (:meth:`RigidObject.held_wrenches`). Objects the loader refuses or on
which ``max_tries`` runs out are left out, each with one line in the first case's
``info["refused"]``. Units: m, N, N m.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gripbench.errors import InputError
from gripbench.model.contact import Contact
from gripbench.model.contact_models import SoftFinger
from gripbench.model.grasp import Grasp
from gripbench.objects.catalog import load
from gripbench.objects.sampling import default_model, sample_grasps
from gripbench.scenarios.registry import Case
from gripbench.validation import as_count

__all__ = ["objects_cases", "pick_objects"]


def pick_objects(n: int, names: Sequence[str] | None = None) -> list[str]:
    """``n`` catalogue names spread over the catalogue (the named objects first)."""
    from gripbench.objects.catalog import catalog

    n = as_count(n, "n (objects)", 1)
    names = list(catalog() if names is None else names)
    if n >= len(names):
        return names
    idx = np.unique(np.linspace(0, len(names) - 1, int(n)).round().astype(int))
    return [names[i] for i in idx]


def objects_cases(
    *,
    seed: int = 0,
    objects: Sequence[str] | int = 5,
    m: int | Sequence[int] = 3,
    n_grasps: int = 1,
    n_wrenches: int = 8,
    models: Sequence[str] = ("linear", "elliptical"),
    mu: float = 0.5,
    patch: float = 0.05,
    method: str = "antipodal",
    closure: str | None = "exact",
    max_tries: int = 200,
    density: float = 1000.0,
) -> list[Case]:
    """Build the cases (see the module's notes); ``objects`` is names or how many to spread."""
    if isinstance(objects, str):
        objects = [objects]
    if isinstance(objects, (bool, int, np.integer)):
        names = pick_objects(as_count(objects, "objects (how many)", 1))
    else:
        names = [str(name) for name in objects]
    if not names:
        raise InputError("objects must name at least one object (or say how many)")
    sizes = [as_count(x, "m (fingers per grasp)", 1)
             for x in ([m] if isinstance(m, (int, np.integer, str)) else m)]
    unknown = set(models) - {"linear", "elliptical"}
    if unknown:
        raise InputError(f"objects scenario models are 'linear' and 'elliptical', got "
                         f"{sorted(unknown)}")
    cases: list[Case] = []
    refused: list[str] = []
    for k, name in enumerate(names):
        try:
            obj = load(name, density=density)
        except InputError as exc:
            refused.append(f"{name}: {exc}")
            continue
        base = default_model(obj, mu, patch)
        wrenches = obj.held_wrenches(int(n_wrenches), seed=seed + k)
        for size in sizes:
            try:
                grasps = sample_grasps(obj, n_fingers=size, model=base, n=int(n_grasps),
                                       seed=seed + k, method=method, closure=closure,
                                       max_tries=int(max_tries) * int(n_grasps),
                                       progress=False)
            except InputError as exc:
                refused.append(f"{name}, {size} fingers: {exc}")
                continue
            for g, grasp in enumerate(grasps):
                by_model: dict[str, Any] = {}
                for model in models:
                    soft = SoftFinger(base.mu, base.mu_s, model)
                    by_model[model] = _remodel(grasp, soft)
                info = {"m": size, "object": name, "mass_kg": obj.mass, "size_m": obj.size}
                case_id = f"{name.replace('/', '-')}-m{size:02d}-g{g:03d}"
                cases.append(Case(case_id, wrenches, by_model, info))
    if cases:
        cases[0].info["refused"] = refused
    elif refused:
        raise InputError("no object gave a grasp: " + "; ".join(refused))
    return cases


def _remodel(grasp: Grasp, model: SoftFinger) -> Grasp:
    return Grasp([Contact(c.position, c.normal, c.tangent, model=model)
                  for c in grasp.contacts])
