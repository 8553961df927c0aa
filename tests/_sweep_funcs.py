"""A scenario with poisoned grasps, for the distributed-sweep tests.

Its contact models are defined here, so worker processes must import this module to unpickle
a task: pytest puts ``tests/`` on ``sys.path`` and the ``spawn`` start method of Dask's
LocalCluster hands that path on to the workers (a cluster started by the tests themselves).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from gripbench.model.contact_models import HardFinger
from gripbench.model.grasp import Grasp
from gripbench.scenarios.registry import Case, get_scenario, register_scenario

POISON_SCENARIO = "_test_poison"


@dataclass(frozen=True)
class FailingFinger(HardFinger):
    """A hard finger whose linearization raises ``RuntimeError``: its task fails."""

    def n_edges(self, J: int, K: int) -> int:
        raise RuntimeError("injected failure: this finger cannot be linearized")

    def edges(self, J: int, K: int):
        raise RuntimeError("injected failure: this finger cannot be linearized")


@dataclass(frozen=True)
class LethalFinger(HardFinger):
    """A hard finger that kills the worker process linearizing it (spares ``driver_pid``)."""

    driver_pid: int = field(default_factory=os.getpid)

    def _die(self) -> None:
        if os.getpid() != self.driver_pid:
            os._exit(7)
        raise RuntimeError("a lethal finger was linearized in the driver process")

    def n_edges(self, J: int, K: int) -> int:
        self._die()
        return 0

    def edges(self, J: int, K: int):
        self._die()


def _with_finger(grasp: Grasp, finger: type[HardFinger]) -> Grasp:
    cs = grasp.contacts
    return Grasp.from_arrays(
        [c.position for c in cs],
        [c.normal for c in cs],
        [finger(mu=0.5) for _ in cs],
        tangents=[c.tangent for c in cs],
    )


@register_scenario(POISON_SCENARIO)
def poison_scenario(*, seed: int = 0, poison: bool = True) -> list[Case]:
    """Three random hard-finger grasps; with ``poison``, one that raises and one that kills."""
    cases = get_scenario("random", seed=seed, m=[3], n_grasps=3, n_wrenches=3, models=["hard"])
    out = [Case(c.id, c.wrenches, {"hard": c.grasp("hard")}) for c in cases]
    if poison:
        base = cases[0]
        out.append(Case("raises", base.wrenches, {"hard": _with_finger(base.grasp("hard"),
                                                                       FailingFinger)}))
        out.append(Case("kills", base.wrenches, {"hard": _with_finger(base.grasp("hard"),
                                                                      LethalFinger)}))
    return out
