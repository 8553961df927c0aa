"""A fixture that undoes what plugins register during a test (registries are process-wide)."""

from __future__ import annotations

import sys

import pytest

from gripbench.harness import row_metrics
from gripbench.plugins import entry_points
from gripbench.plugins import loading as plugins
from gripbench.programs import registry as programs
from gripbench.scenarios import registry as scenario_registry


@pytest.fixture
def isolated(monkeypatch):
    """Backend, scenario and metric registries, plugin caches and sys.path restored after."""
    programs.formulations(), scenario_registry.scenarios(), row_metrics.metrics()  # built-ins
    for module, name in [(programs, "_REGISTRY"), (programs, "_DEFAULT_BACKEND"),
                         (scenario_registry, "_SCENARIOS"), (row_metrics, "_METRICS"),
                         (plugins, "_loaded"), (entry_points, "_discovered")]:
        value = getattr(module, name)
        copy = ({k: dict(v) for k, v in value.items()} if name == "_REGISTRY"
                else type(value)(value))
        monkeypatch.setattr(module, name, copy)
    monkeypatch.setattr(sys, "path", list(sys.path))
