"""The flags of ``gripbench bench`` turned into a :class:`~.sweep.SweepConfig`."""

from __future__ import annotations

import argparse
from dataclasses import replace

from gripbench.errors import GripbenchError
from gripbench.harness.sweep import ScenarioSpec, SweepConfig, load_config, parse_methods
from gripbench.harness.tasks import Method
from gripbench.plugins.loading import load_plugins

__all__ = ["config_from_flags"]

_SCENARIO_FLAGS = {
    "flask": {"n_points": "n_points"},
    "random": {"m": "m", "n_grasps": "n_grasps", "n_wrenches": "n_wrenches"},
    "random-exact": {"m": "m", "n_grasps": "n_grasps", "n_wrenches": "n_wrenches"},
    "file": {"grasps": "grasps", "wrenches": "wrenches"},
}


def config_from_flags(args: argparse.Namespace) -> SweepConfig:
    """Build the sweep of ``gripbench bench``: its ``--config`` (if any), overridden by flags.

    Plugins (``--plugin``) are loaded first: methods and scenarios may be theirs.
    """
    plugins = load_plugins(args.plugins)  # first: methods and scenarios may be theirs
    config = load_config(args.config, plugins=plugins) if args.config else None
    if args.scenarios:
        specs = []
        for name in args.scenarios:
            params = {
                key: getattr(args, flag)
                for flag, key in _SCENARIO_FLAGS.get(name, {}).items()
                if getattr(args, flag) is not None
            }
            specs.append(ScenarioSpec.make(name, **params))
        scenarios = tuple(specs)
    elif config is not None:
        scenarios = config.scenarios
    else:
        raise GripbenchError("name a --scenario (flask, random, file) or give a --config")
    config = config or SweepConfig(scenarios)
    changes: dict = {"scenarios": scenarios,
                     "plugins": tuple(dict.fromkeys((*plugins, *config.plugins)))}
    if args.models:
        changes["models"] = tuple(args.models)
    if args.J:
        changes["J"] = tuple(args.J)
    if args.K:
        changes["K"] = tuple(args.K)
    if args.methods:
        changes["methods"] = parse_methods(args.methods)
    if args.reference:
        changes["reference"] = Method.parse(args.reference)
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.no_timing:
        changes["timing"] = False
    if args.modes:
        changes["modes"] = tuple(args.modes)
    return replace(config, **changes)
