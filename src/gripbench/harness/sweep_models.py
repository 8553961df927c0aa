"""The contact models of a sweep checked against its scenarios, before any task is built."""

from __future__ import annotations

from gripbench.errors import InputError
from gripbench.scenarios.registry import GIVEN

__all__ = ["check_models"]


def check_models(models: tuple[str, ...] | None, scenario_cases: list) -> None:
    """Check a sweep's models against its scenarios' cases (``[(spec, cases), ...]``).

    Every requested model must be offered by some case (else the sweep has no rows), and
    a scenario given its own ``models = [...]`` must not lose any to the sweep's filter.

    Raises
    ------
    InputError
        If not.
    """
    if models is None:
        return
    offered = {m for _, cases in scenario_cases for case in cases for m in case.models}
    for spec, _ in scenario_cases:  # a scenario's own models = [...] is not filtered silently
        own = spec.kwargs().get("models")
        dropped = [m for m in own or () if m not in models]
        if dropped:
            raise InputError(f"the sweep's models {list(models)} drop {dropped} from the "
                             f"{spec.name!r} scenario's own models {list(own)}; give the "
                             "models in one place (the scenario's, or the sweep's)")
    if offered <= {GIVEN}:
        raise InputError(
            "the sweep's grasps come from files with their own contact models; models do not "
            "apply to them (drop --models / models)"
        )
    unknown = sorted(set(models) - offered)
    if unknown:
        raise InputError(
            f"no scenario of this sweep offers the model(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(sorted(offered - {GIVEN}))}"
        )
