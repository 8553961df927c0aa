"""The benchmark sweep: a grid over scenarios, contact models, ``J``, ``K`` and methods.

:class:`SweepConfig` describes the grid (in Python or in a TOML file,
:func:`load_config`); :func:`build_tasks` turns it into :class:`~.tasks.Task` objects, one
per (scenario case, contact model); :func:`run_sweep` runs them on an executor and appends
each finished task's rows to a :class:`~.store.ResultStore`. Running the same sweep into
the same file again resumes it: finished tasks are skipped.

Timing sweeps (``timing = true``, the default) must run in one process: the rows of one
task are timed with the methods interleaved wrench by wrench, and tasks run one after
another, so that time ratios between methods are meaningful. :func:`run_sweep` refuses a
timing sweep on an executor that is not in-process; set ``timing = false`` to spread an
accuracy-only sweep over worker processes or Dask.

Example TOML::

    J = [4, 8, 16, 32]
    K = [1, 2, 4, 8]
    models = ["linear", "elliptical"]
    methods = ["polar_lp", "primal_lp", "socp/clarabel", "qp/qpsolvers/osqp"]
    reference = "socp/clarabel"
    timing = true
    modes = ["single", "batch"]   # one solve per wrench, and solve_many over a case
    seed = 0
    plugins = ["my_backend.py"]     # modules or .py files (relative to this file), optional

    [[scenarios]]
    name = "flask"
    n_points = 300

    [[scenarios]]
    name = "random"
    m = [3, 10, 50]
    n_grasps = 3
    n_wrenches = 20
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from gripbench.errors import InputError, PluginError
from gripbench.harness.executors.dask_cluster import check_scheduler
from gripbench.harness.executors.registry import make_executor
from gripbench.harness.preflight import preflight
from gripbench.harness.reference import check_reference, default_reference
from gripbench.harness.store import ResultStore, typed_frame, writing
from gripbench.harness.sweep_models import check_models
from gripbench.harness.tasks import COLUMNS, Method, Task, failed_rows, run_task_safe
from gripbench.harness.timing import MODES
from gripbench.plugins.loading import load_plugins, with_plugins
from gripbench.programs import backends as _backends
from gripbench.programs import formulations as _formulation_names
from gripbench.scenarios.files import tomllib
from gripbench.scenarios.registry import GIVEN, get_scenario
from gripbench.validation import check_resolution

__all__ = [
    "ScenarioSpec",
    "SweepConfig",
    "all_methods",
    "build_tasks",
    "check_reference",
    "config_from_dict",
    "default_reference",
    "load_config",
    "parse_methods",
    "run_sweep",
]


@dataclass(frozen=True)
class ScenarioSpec:
    """A scenario name with its parameters (``seed`` defaults to the sweep's)."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def make(cls, name: str, **params: Any) -> ScenarioSpec:
        """``ScenarioSpec.make("random", m=[3, 10])``."""
        frozen = tuple(sorted((k, _freeze(v)) for k, v in params.items()))
        return cls(name, frozen)

    def kwargs(self) -> dict[str, Any]:
        """Return the parameters as keyword arguments."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.params}


def _freeze(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def all_methods() -> tuple[Method, ...]:
    """Every registered (formulation, backend), with each backend's default solver."""
    return tuple(
        Method(f, b) for f in _formulation_names() for b in _backends(f)
    )


@dataclass(frozen=True)
class SweepConfig:
    """The grid of a sweep.

    Attributes
    ----------
    scenarios : tuple of ScenarioSpec
    models : tuple of str or None
        Contact-model names to run each case under (``linear``, ``elliptical``,
        ``mixed``...); a case without one of them skips it; cases whose grasp is given
        (files) always run with their own models. None: every model a case offers.
    J, K : tuple of int
        Resolutions. ``K`` applies to grasps with soft-elliptical contacts only.
    methods : tuple of Method or None
        None: every registered formulation and backend (:func:`all_methods`).
    reference : Method or None or "auto"
        Exact method for the relative errors; ``"auto"``: :func:`default_reference`.
    timing : bool
        Whether timings are wanted (then only an in-process executor may run it).
    seed : int
        Seed given to scenarios that do not set their own.
    modes : tuple of str
        Timing modes of every method: ``single`` (one ``solve`` call per wrench) and/or
        ``batch`` (``solve_many`` over a case's wrenches); see
        :mod:`.timing`.
    plugins : tuple of str
        Plugin modules or ``.py`` files (:func:`gripbench.plugins.loading.load_plugin`) imported
        before the sweep, in this process and in every worker of the executor.
    """

    scenarios: tuple[ScenarioSpec, ...]
    models: tuple[str, ...] | None = None
    J: tuple[int, ...] = (4, 8, 16)
    K: tuple[int, ...] = (1, 2, 4)
    methods: tuple[Method, ...] | None = None
    reference: Method | str | None = "auto"
    timing: bool = True
    seed: int = 0
    label: str = field(default="sweep")
    modes: tuple[str, ...] = ("single",)
    plugins: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Load the plugins and validate scenarios, J, K, models and modes (InputError if bad)."""
        object.__setattr__(self, "plugins", load_plugins(self.plugins))
        if not self.scenarios:
            raise InputError("a sweep needs at least one scenario")
        if not self.J or not self.K:
            raise InputError("a sweep needs at least one J and one K")
        for J in self.J:
            for K in self.K:
                check_resolution(J, K)
        object.__setattr__(self, "J", tuple(int(j) for j in self.J))
        object.__setattr__(self, "K", tuple(int(k) for k in self.K))
        if self.models is not None:
            if isinstance(self.models, str) or not all(isinstance(m, str) for m in self.models):
                raise InputError(f"models must be a list of names, got {self.models!r}")
            object.__setattr__(self, "models", tuple(self.models))
        modes = tuple(dict.fromkeys(str(m) for m in self.modes))
        if not modes or set(modes) - set(MODES):
            raise InputError(f"modes must be some of {list(MODES)}, got {list(self.modes)}")
        object.__setattr__(self, "modes", modes)

    def describe(self) -> dict[str, Any]:
        """Return a JSON-able description of the grid (equal descriptions: the same sweep)."""
        reference = self.resolved_reference()
        return {
            "label": self.label,
            "scenarios": [{"name": s.name, **s.kwargs()} for s in self.scenarios],
            "models": None if self.models is None else list(self.models),
            "J": list(self.J), "K": list(self.K),
            "methods": [_method_name(m) for m in self.resolved_methods()],
            "reference": None if reference is None else _method_name(reference),
            "timing": self.timing, "modes": list(self.modes), "seed": self.seed,
        }

    def resolved_methods(self) -> tuple[Method, ...]:
        """Return the methods, with None meaning every registered one."""
        return self.methods if self.methods is not None else all_methods()

    def resolved_reference(self) -> Method | None:
        """Return the reference method, with ``"auto"`` resolved."""
        if self.reference == "auto":
            return default_reference()
        if isinstance(self.reference, str):
            return check_reference(Method.parse(self.reference))
        return check_reference(self.reference)


def _method_name(method: Method) -> str:
    """``formulation/backend[/solver]``, with its options when it has some."""
    if not method.options:
        return method.label
    return method.label + " " + ", ".join(f"{k}={v!r}" for k, v in method.options)


def _typed(data: dict[str, Any], key: str, default: Any, kind: type, words: str) -> Any:
    """``data[key]`` (or ``default``) if it is a ``kind`` (a bool is no int), else an error."""
    value = data.get(key, default)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise InputError(f"sweep setting {key!r} must be {words}, got {value!r}")
    return value


def parse_methods(values: Sequence[Any] | None) -> tuple[Method, ...] | None:
    """Methods from ``"formulation[/backend[/solver]]"`` strings or mappings (None: all)."""
    if values is None:
        return None
    out: list[Method] = []
    for value in values:
        if isinstance(value, Method):
            out.append(value)
        elif isinstance(value, dict):
            opts = dict(value)
            text = opts.pop("method")
            out.append(Method.parse(text, **opts))
        else:
            text = str(value)
            if "/" not in text:  # a bare formulation: all its backends
                out.extend(Method(text, b) for b in _backends(text))
            else:
                out.append(Method.parse(text))
    return tuple(out)


def config_from_dict(
    data: dict[str, Any], base: str | Path | None = None, plugins: Sequence[str] = ()
) -> SweepConfig:
    """Build a :class:`SweepConfig` from the mapping of a TOML file (see the module docstring).

    ``plugins`` (more plugin specs, e.g. from the command line) and the mapping's own
    ``plugins`` are loaded first, so that its methods may name their backends; relative
    plugin file paths of the mapping are taken relative to ``base`` (the TOML's folder).
    """
    data = dict(data.get("sweep", {}), **{k: v for k, v in data.items() if k != "sweep"})
    known = {"scenarios", "models", "J", "K", "methods", "reference", "timing", "seed", "label",
             "modes", "plugins"}
    unknown = set(data) - known
    if unknown:
        raise InputError(f"unknown sweep settings {sorted(unknown)}; known: {sorted(known)}")
    listed = data.get("plugins", [])
    if isinstance(listed, str) or not isinstance(listed, (list, tuple)):
        raise InputError(f"plugins must be a list of modules or .py files, got {listed!r}")
    specs = load_plugins([*plugins, *(_relative_to(base, str(p)) for p in listed)])
    scenario_specs = [
        _scenario_entry(entry, i)
        for i, entry in enumerate(_typed(data, "scenarios", [], list, "a list of scenarios"))
    ]
    methods = data.get("methods")
    if methods is not None:
        _typed(data, "methods", None, list, "a list of methods")
    reference = data.get("reference", "auto")
    if reference is not None and not isinstance(reference, str):
        raise InputError(f"sweep setting 'reference' must be a method name, got {reference!r}")
    kwargs: dict[str, Any] = {
        "scenarios": tuple(scenario_specs),
        "models": data.get("models"),
        "methods": parse_methods(methods),
        "reference": reference if reference in ("auto", None) else Method.parse(reference),
        "timing": _typed(data, "timing", True, bool, "true or false"),
        "seed": _typed(data, "seed", 0, int, "an integer"),
        "plugins": specs,
    }
    for name in ("J", "K", "modes"):
        if name in data:
            kwargs[name] = tuple(_typed(data, name, None, list, "a list"))
    if "label" in data:
        kwargs["label"] = _typed(data, "label", None, str, "a string")
    return SweepConfig(**kwargs)


def _scenario_entry(entry: Any, index: int) -> ScenarioSpec:
    """One ``[[scenarios]]`` entry (a name, or a table with ``name`` and parameters)."""
    if isinstance(entry, str):
        return ScenarioSpec.make(entry)
    if not isinstance(entry, dict):
        raise InputError(f"scenario {index + 1} must be a name or a table, got {entry!r}")
    params = dict(entry)
    name = params.pop("name", None)
    if not isinstance(name, str):
        raise InputError(
            f"scenario {index + 1} ({entry!r}) needs a name = \"...\" (e.g. flask, random, "
            "file)"
        )
    return ScenarioSpec.make(name, **params)


def _relative_to(base: str | Path | None, spec: str) -> str:
    """Take a relative plugin file path from ``base``; leave module names as they are."""
    if base is None or not (spec.endswith(".py") or "/" in spec) or Path(spec).is_absolute():
        return spec
    return str(Path(base) / spec)


def load_config(path: str | Path, plugins: Sequence[str] = ()) -> SweepConfig:
    """Read a sweep configuration from a TOML file (loading ``plugins`` first)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"cannot parse {path}: {exc}") from exc
    return config_from_dict(data, base=path.parent, plugins=plugins)


def build_tasks(config: SweepConfig) -> list[Task]:
    """Build the tasks of a sweep, in a deterministic order (scenario, case, model)."""
    methods = config.resolved_methods()
    labels = [m.label + repr(m.options) for m in methods]
    twice = sorted({m.label for m, lab in zip(methods, labels) if labels.count(lab) > 1})
    if twice:
        raise InputError(f"method(s) listed twice: {', '.join(twice)}")
    reference = config.resolved_reference()
    scenario_cases = [
        (spec, list(get_scenario(spec.name, **{"seed": config.seed, **spec.kwargs()})))
        for spec in config.scenarios
    ]
    check_models(config.models, scenario_cases)
    tasks = []
    for spec, cases in scenario_cases:
        for case in cases:
            if GIVEN in case.models:
                names = [GIVEN]
            elif config.models is None:
                names = list(case.models)
            else:
                names = [m for m in config.models if m in case.models]
            for model in names:
                grasp = case.grasp(model)
                tasks.append(
                    Task(
                        spec.name, case.id, model, grasp, case.wrenches, config.J, config.K,
                        methods, reference, config.timing, config.modes,
                    )
                )
    return tasks


def _progress(total: int, initial: int, enabled: bool | None, label: str = "sweep"):
    disable = not sys.stderr.isatty() if enabled is None else not enabled
    if disable:  # a bar never drawn: no notebook probe (tqdm.auto warns in Jupyter)
        from tqdm import tqdm
    else:
        from tqdm.auto import tqdm
    return tqdm(total=total, initial=initial, unit="task", disable=disable, dynamic_ncols=True,
                desc=label)


def run_sweep(
    config: SweepConfig,
    out: str | Path | ResultStore | None = None,
    *,
    executor: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
) -> pd.DataFrame:
    """Run a sweep and return its rows (one tidy long-format table).

    Parameters
    ----------
    config : SweepConfig
    out : path or ResultStore, optional
        Where rows are appended as tasks finish (``.csv`` or ``.parquet``); tasks already
        stored whole are skipped (resume). Without it, rows are kept in memory only.
    executor, workers, scheduler
        Passed to :func:`.executors.registry.make_executor`. A timing sweep needs
        an in-process executor (``serial``).
    progress : bool, optional
        Show a progress bar (by default when stderr is a terminal).

    Returns
    -------
    DataFrame
        The rows of this sweep's tasks (:data:`~.tasks.COLUMNS`).
    """
    store = out if isinstance(out, ResultStore) or out is None else ResultStore(out)
    if executor == "dask" and scheduler is not None:  # at once, before any other work
        check_scheduler(scheduler)
    tasks = build_tasks(config)
    preflight(tasks)
    if store is not None:
        store.check_writable()
    with writing(store, config.label, config.describe()), _executor(
            executor, workers, scheduler, config.timing) as ex:
        done = store.done_keys() if store is not None else set()
        todo = [t for t in tasks if t.key not in done]
        collected: list[dict[str, Any]] = []
        bar = _progress(len(tasks), len(tasks) - len(todo), progress, config.label)
        try:
            run = with_plugins(run_task_safe, config.plugins)
            for rows in ex.map_unordered(run, todo, on_error=_failed_rows_or_plugin_error):
                if store is not None:
                    store.append(rows)
                else:
                    collected.extend(rows)
                bar.update(1)
        finally:
            bar.close()
    keys = {t.key for t in tasks}
    if store is None:
        return typed_frame(collected, COLUMNS)
    frame = store.read()
    return frame[frame["task_key"].isin(keys)].reset_index(drop=True)


def _failed_rows_or_plugin_error(task: Task, exc: BaseException) -> list[dict[str, Any]]:
    """Return a task's failed rows, except that a plugin a worker cannot import stops the sweep."""
    if isinstance(exc, PluginError):
        raise PluginError(f"in a worker of the sweep: {exc}") from exc
    return failed_rows(task, exc)


def _executor(kind: str, workers: int | None, scheduler: str | None, timing: bool):
    ex = make_executor(kind, workers=workers, scheduler=scheduler)
    if timing and not ex.in_process:
        ex.close()
        raise InputError(
            f"this sweep records timings (timing = true), which must be measured in one "
            f"process with the methods interleaved; the {kind!r} executor runs tasks in other "
            "processes. Use --executor serial, or set timing = false (accuracy only) to "
            "distribute the sweep."
        )
    return ex
