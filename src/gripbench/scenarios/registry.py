"""Benchmark scenarios registered by name: seeded factories of grasp cases.

A scenario is a function ``factory(*, seed=0, **params) -> list[Case]``. Each
:class:`Case` holds an id, an ``(n, 6)`` array of external wrenches, and either one fixed
grasp or a grasp factory keyed by contact-model name (``"linear"``, ``"elliptical"``,
``"mixed"``...), so that one geometry can be swept over several contact models.
Randomness comes only from ``np.random.default_rng(seed)``: the same name, parameters and
seed give the same cases.

>>> @register_scenario("tiny")
... def tiny(*, seed=0):
...     ...
>>> get_scenario("flask", n_points=10)    # doctest: +SKIP
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gripbench.errors import (
    GripbenchError,
    InputError,
    NameTakenError,
    PluginError,
    UnknownNameError,
)
from gripbench.model.grasp import Grasp
from gripbench.plugins import entry_points
from gripbench.validation import as_wrench_array

__all__ = ["Case", "get_scenario", "register_scenario", "scenarios"]

GIVEN = "given"
"""Model name of a case whose grasp is fixed (its contact models are part of the case)."""

ScenarioFactory = Callable[..., list["Case"]]
_SCENARIOS: dict[str, ScenarioFactory] = {}


@dataclass(frozen=True, eq=False)
class Case:
    """One grasp geometry of a scenario with its external wrenches.

    Attributes
    ----------
    id : str
        Unique within its scenario (used in result rows and task keys).
    wrenches : ndarray, shape (n, 6)
        External wrenches on the object (force; torque about the object origin).
    grasps : Mapping[str, Grasp | Callable[[], Grasp]]
        The grasp for each contact-model name; a value may be a zero-argument factory,
        called on demand. A case with a single fixed grasp uses the key ``"given"``.
    info : dict
        Scenario details (times of a trajectory, number of fingers, draw parameters...).
    """

    id: str
    wrenches: np.ndarray
    grasps: Mapping[str, Grasp | Callable[[], Grasp]]
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Validate the id, wrenches and grasps (InputError if bad) and freeze the wrenches."""
        if not isinstance(self.id, str) or not self.id:
            raise InputError(f"case id must be a non-empty string, got {self.id!r}")
        W = as_wrench_array(self.wrenches, f"wrenches of case {self.id!r}")
        W.setflags(write=False)
        object.__setattr__(self, "wrenches", W)
        if not self.grasps:
            raise InputError(f"case {self.id!r} has no grasp")
        object.__setattr__(self, "grasps", dict(self.grasps))

    @property
    def models(self) -> tuple[str, ...]:
        """The contact-model names this case can provide a grasp for."""
        return tuple(self.grasps)

    def grasp(self, model: str | None = None) -> Grasp:
        """Return the grasp under contact model ``model`` (the only one when omitted)."""
        if model is None:
            if len(self.grasps) != 1:
                raise InputError(
                    f"case {self.id!r} has grasps for {self.models}; name the model"
                )
            model = next(iter(self.grasps))
        if model not in self.grasps:
            raise UnknownNameError(
                f"case {self.id!r} has no grasp for model {model!r}; known: "
                f"{', '.join(self.models)}"
            )
        value = self.grasps[model]
        grasp = value if isinstance(value, Grasp) else value()
        if not isinstance(grasp, Grasp):
            raise InputError(f"grasp factory of case {self.id!r} returned {type(grasp)!r}")
        return grasp


def register_scenario(
    name: str, *, replace: bool = False
) -> Callable[[ScenarioFactory], ScenarioFactory]:
    """Make a decorator that registers a scenario factory under ``name``.

    The factory takes keyword parameters (at least ``seed``) and returns a list of
    :class:`Case`.

    Parameters
    ----------
    name : str
        The scenario's name (what :func:`get_scenario` and ``gripbench bench`` take).
    replace : bool
        Allow replacing a scenario already registered under ``name``.

    Raises
    ------
    InputError
        When ``name`` is empty, or taken and ``replace`` is false.
    """
    if not isinstance(name, str) or not name:
        raise InputError(f"scenario name must be a non-empty string, got {name!r}")

    def decorate(factory: ScenarioFactory) -> ScenarioFactory:
        if name in _SCENARIOS and not replace and _SCENARIOS[name] is not factory:
            raise NameTakenError(
                f"scenario {name!r} is already registered; pass replace=True to replace it"
            )
        _SCENARIOS[name] = factory
        return factory

    return decorate


def _discover_plugins() -> None:
    # installed packages' scenarios: the ``gripbench.scenarios`` entry points
    entry_points.discover("scenarios", _register_entry_point)


def _register_entry_point(ep: Any) -> None:
    """Register one ``gripbench.scenarios`` entry point: a module or a scenario factory."""
    entry_points.register_named(ep, register_scenario, "scenario factory")


def scenarios() -> list[str]:
    """Names of the registered scenarios (entry-point plugins included)."""
    _discover_plugins()
    return sorted(_SCENARIOS)


def _check_parameters(name: str, factory: Any, params: dict[str, Any]) -> None:
    """Raise :class:`InputError` for a parameter ``factory`` does not take, or one missing."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a callable without a signature: nothing to check
        return
    accepted = signature.parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in accepted):
        return
    names = [p.name for p in accepted if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise InputError(
            f"scenario {name!r} has no parameter(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(names)}"
        )
    missing = [p.name for p in accepted if p.default is p.empty and p.name not in params
               and p.kind is not p.VAR_POSITIONAL]
    if missing:
        raise InputError(
            f"scenario {name!r} needs the parameter(s) {', '.join(map(repr, missing))}"
            + (" (--grasps and --wrenches on the command line)" if name == "file" else "")
        )


def get_scenario(name: str, **params: Any) -> list[Case]:
    """Build the cases of scenario ``name`` with ``params`` (``seed`` among them).

    Raises
    ------
    UnknownNameError
        When no scenario has that name.
    """
    _discover_plugins()
    if name not in _SCENARIOS:
        raise UnknownNameError(f"unknown scenario {name!r}; known: {', '.join(scenarios())}")
    factory = _SCENARIOS[name]
    _check_parameters(name, factory, params)
    try:
        produced = factory(**params)
    except GripbenchError:
        raise
    except (TypeError, ValueError) as exc:  # a parameter of the wrong type or value
        raise InputError(f"scenario {name!r}: {exc}") from exc
    except Exception as exc:  # a plugin's factory that breaks
        raise PluginError(f"scenario {name!r} raised {type(exc).__name__}: {exc}") from exc
    if isinstance(produced, (Case, str, bytes, Mapping)) or not hasattr(produced, "__iter__"):
        raise InputError(f"scenario {name!r} returned {type(produced)!r}, not a list of Cases")
    cases = list(produced)
    for case in cases:  # before anything reads a case's fields
        if not isinstance(case, Case):
            raise InputError(f"scenario {name!r} returned {type(case)!r}, not a Case")
    ids = [c.id for c in cases]
    if len(set(ids)) != len(ids):
        raise InputError(f"scenario {name!r} returned duplicate case ids")
    return cases
