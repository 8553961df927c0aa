"""Plugins: decorators, entry points of an installed distribution, --plugin on every executor."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.cli import main
from gripbench.harness import row_metrics
from gripbench.plugins import entry_points

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
LINPROG = EXAMPLES / "linprog_backend.py"

PLUGIN_MODULE = '''
"""A throwaway plugin: a backend class, a scenario factory and a metric, no decorators."""
import numpy as np
import gripbench as gb
from gripbench.programs.lp.primal_lp import PrimalLP


class Doubled(PrimalLP):
    """The primal LP under another name (its optimum is the LP's)."""

    formulation = "primal_lp"
    backend = "throwaway"


def tiny(*, seed=0):
    grasp = gb.scenarios.whirling_flask(model="linear").grasp
    w = np.random.default_rng(seed).normal(size=(2, 6))
    return [gb.scenarios.Case("flask-2", w, {"given": grasp})]


def excess(rows):
    return rows["optimum"] - rows["exact_optimum"]
'''

DIST_INFO = {
    "METADATA": "Metadata-Version: 2.1\nName: throwaway-plugin\nVersion: 0.1\n",
    "entry_points.txt": textwrap.dedent("""\
        [gripbench.backends]
        throwaway = gb_throwaway_plugin:Doubled

        [gripbench.scenarios]
        tiny = gb_throwaway_plugin:tiny

        [gripbench.metrics]
        excess = gb_throwaway_plugin:excess
        """),
}


def _install_throwaway(where: Path, entry_points: str | None = None) -> Path:
    """Write a module and its ``.dist-info`` (with entry points) on a folder meant for sys.path."""
    where.mkdir(parents=True, exist_ok=True)
    (where / "gb_throwaway_plugin.py").write_text(PLUGIN_MODULE)
    info = where / "throwaway_plugin-0.1.dist-info"
    info.mkdir()
    for name, text in DIST_INFO.items():
        (info / name).write_text(text if entry_points is None or name == "METADATA"
                                 else entry_points)
    return where


def _env(path: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(path), env.get("PYTHONPATH", "")])
    return env


DISCOVERY = r'''
import sys
import gripbench as gb
assert "gb_throwaway_plugin" not in sys.modules, "entry points loaded at import"
heavy = [m for m in ("cvxpy", "clarabel", "highspy", "osqp", "qpsolvers") if m in sys.modules]
assert not heavy, heavy
assert "throwaway" in gb.backends("primal_lp"), gb.backends("primal_lp")
assert "tiny" in gb.scenarios.scenarios()
from gripbench.harness.row_metrics import metrics
assert metrics() == ["excess"], metrics()
from gripbench.cli import main
code = main(["bench", "--scenario", "tiny", "--methods", "primal_lp/throwaway",
             "primal_lp/highs", "--J", "6", "--K", "1", "--no-timing", "--no-progress",
             "--out", sys.argv[1]])
assert code == 0
'''


@pytest.mark.slow
def test_an_installed_distribution_is_found_through_its_entry_points(tmp_path):
    site = _install_throwaway(tmp_path / "site")
    out = tmp_path / "rows.csv"
    run = subprocess.run([sys.executable, "-c", DISCOVERY, str(out)], env=_env(site),
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    rows = pd.read_csv(out)
    mine = rows[rows.backend == "throwaway"].set_index("wrench")
    ref = rows[rows.backend == "highs"].set_index("wrench")
    assert len(mine) == 2 and mine.found.all()
    np.testing.assert_allclose(mine.optimum, ref.optimum, rtol=1e-9)
    assert "per-row metrics (mean):" in run.stdout and "excess" in run.stdout


@pytest.mark.usefixtures("isolated")
def test_a_broken_entry_point_is_an_error_naming_it(tmp_path):
    broken = "[gripbench.backends]\nbroken = gb_no_such_module_here:Backend\n"
    sys.path.insert(0, str(_install_throwaway(tmp_path / "site", broken)))
    entry_points._discovered.clear()  # the fixture's copy: read the entry points again
    with pytest.raises(gb.PluginError, match=r"'broken'.*throwaway-plugin 0\.1"):
        gb.formulations()


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize(("group", "listing", "what"), [
    ("scenarios", lambda: gb.scenarios.scenarios(), "scenario factory"),
    ("metrics", lambda: row_metrics.metrics(), "metric function"),
])
def test_an_entry_point_naming_neither_a_module_nor_a_function_is_an_error(
        tmp_path, group, listing, what):
    not_callable = f"[gripbench.{group}]\nnot_callable = math:pi\n"
    sys.path.insert(0, str(_install_throwaway(tmp_path / "site", not_callable)))
    entry_points._discovered.clear()  # the fixture's copy: read the entry points again
    for _ in range(2):  # a failed group is read again on the next call, and fails again
        with pytest.raises(gb.PluginError,
                           match=rf"'not_callable'.*throwaway-plugin 0\.1.* nor a {what}"):
            listing()


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_decorators_register_a_backend_scenario_and_metric():
    gb.load_plugin(LINPROG)
    assert "linprog" in gb.backends("polar_lp")

    @gb.register_scenario("two-flask-wrenches")
    def two(*, seed=0):
        flask = gb.scenarios.get_scenario("flask", n_points=2)[0]
        return [gb.scenarios.Case("f", flask.wrenches, {"given": flask.grasp("linear")})]

    @gb.register_metric("n_ratio")
    def ratio(rows):
        return rows["optimum"] / rows["exact_optimum"]

    from gripbench.harness.sweep import ScenarioSpec, SweepConfig, parse_methods, run_sweep

    config = SweepConfig((ScenarioSpec.make("two-flask-wrenches"),), J=(10,), K=(1,),
                         methods=parse_methods(["polar_lp/linprog", "polar_lp/highs"]))
    rows = row_metrics.add_metrics(run_sweep(config, progress=False))
    assert rows.found.all() and len(rows) == 4
    by = rows.pivot_table(index="wrench", columns="backend", values="optimum")
    np.testing.assert_allclose(by["linprog"], by["highs"], rtol=1e-7)
    np.testing.assert_allclose(rows.n_ratio, rows.optimum / rows.exact_optimum)
    assert (rows.n_ratio >= 1 - 1e-9).all()


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["processes", "dask"])
@pytest.mark.usefixtures("isolated")
def test_bench_plugin_loads_in_the_workers(tmp_path, executor, capsys):
    out = tmp_path / "rows.csv"
    code = main(["bench", "--plugin", str(LINPROG), "--scenario", "random", "--m", "3",
                 "--n-grasps", "2", "--n-wrenches", "3", "--models", "linear", "--J", "6",
                 "--K", "1", "--methods", "polar_lp/linprog", "polar_lp/highs",
                 "--no-timing", "--executor", executor, "--workers", "2", "--no-progress",
                 "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    rows = pd.read_csv(out)
    assert set(rows.status) == {"optimal"}, rows.message.unique()
    by = rows.pivot_table(index=["case", "wrench"], columns="backend", values="optimum")
    assert len(by) == 6
    np.testing.assert_allclose(by["linprog"], by["highs"], rtol=1e-7)


@pytest.mark.usefixtures("isolated")
def test_plugins_in_the_toml_are_relative_to_it(tmp_path):
    from gripbench.harness.sweep import load_config

    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "backend.py").write_text(LINPROG.read_text())
    toml = tmp_path / "sweep.toml"
    toml.write_text('plugins = ["sub/backend.py"]\nmethods = ["polar_lp/linprog"]\n'
                    '[[scenarios]]\nname = "flask"\n')
    config = load_config(toml)
    assert config.plugins == (str((tmp_path / "sub" / "backend.py").resolve()),)
    assert [m.label for m in config.methods] == ["polar_lp/linprog"]


@pytest.mark.parametrize(
    "spec, source, match",
    [("gb_missing_plugin_module", None, "plugin module 'gb_missing_plugin_module' not found"),
     ("bad.py", "raise RuntimeError('boom')\n", r"plugin file .*bad\.py.* RuntimeError: boom"),
     ("absent.py", None, "plugin file 'absent.py' does not exist")],
)
@pytest.mark.usefixtures("isolated")
def test_a_plugin_that_fails_to_import_is_a_clear_error(tmp_path, capsys, monkeypatch,
                                                        spec, source, match):
    monkeypatch.chdir(tmp_path)
    if source is not None:
        (tmp_path / spec).write_text(source)
    with pytest.raises(gb.PluginError, match=match):
        gb.load_plugin(spec)
    code = main(["bench", "--plugin", spec, "--scenario", "flask", "--out",
                 str(tmp_path / "r.csv")])
    assert code == 2
    assert spec in capsys.readouterr().err
    assert not (tmp_path / "r.csv").exists()


def _clashing_site(tmp_path: Path, entry_points_text: str) -> Path:
    site = _install_throwaway(tmp_path / "site", entry_points_text)
    (site / "gb_clash.py").write_text(textwrap.dedent('''
        from gripbench.programs.lp.primal_lp import PrimalLP


        class Impostor(PrimalLP):
            """A backend that claims a built-in name."""

            formulation = "polar_lp"
            backend = "highs"
        '''))
    return site


CLASHES = {
    "path": "[gripbench.backends]\npolar_lp/highs = gb_clash:Impostor\n",
    "class": "[gripbench.backends]\nimpostor = gb_clash:Impostor\n",
    "scenario": "[gripbench.scenarios]\nflask = gb_throwaway_plugin:tiny\n",
}


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize("kind", sorted(CLASHES))
def test_an_entry_point_taking_a_builtin_name_is_refused_alone_with_a_warning(tmp_path, kind):
    text = CLASHES[kind] + "\n[gripbench.backends]\n" if kind == "scenario" else CLASHES[kind]
    text += "primal_lp/fine = gb_throwaway_plugin:Doubled\n"
    sys.path.insert(0, str(_clashing_site(tmp_path, text)))
    entry_points._discovered.clear()  # the fixture's copy: read the entry points again
    with pytest.warns(gb.GripbenchWarning) as caught:
        assert "fine" in gb.backends("primal_lp")  # the other entry point is registered
        gb.scenarios.scenarios()
    text = " ".join(str(w.message) for w in caught)
    assert "throwaway-plugin 0.1" in text and "is refused and not registered" in text
    assert "replace=True" not in text.split("(code can")[0]  # no advice an entry point can't take
    # the built-ins are untouched and every other call works
    grasp = gb.scenarios.whirling_flask(model="linear").grasp
    w = [0.1, 0.0, -0.98, 0.0, -0.65, 0.0]
    polar = gb.compile(grasp, "polar_lp", "highs", J=8, K=1)
    assert type(polar).__module__ == "gripbench.programs.lp.polar_lp"
    assert polar.solve(w).found and gb.solve(grasp, w, "socp").found
    assert [c.id for c in gb.scenarios.get_scenario("flask")] != ["flask-2"]  # not tiny's
