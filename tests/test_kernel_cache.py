"""A cold numba cache is seen before the kernels compile, and ``gripbench warmup``."""

from __future__ import annotations

import hashlib
import io
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from gripbench import kernel_cache
from gripbench.kernel_cache import KERNEL_MODULES, cold_kernels, notify_if_cold

SRC = Path(kernel_cache.__file__).resolve().parent
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC.parent),
                                                    os.environ.get("PYTHONPATH", "")])}


def _cold_in(cache_dir: Path) -> list[str]:
    code = ("from gripbench.kernel_cache import cold_kernels; "
            "print(','.join(cold_kernels()))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**ENV, "NUMBA_CACHE_DIR": str(cache_dir)}, check=True)
    return [n for n in done.stdout.strip().split(",") if n]


def _index_dir(cache_dir: Path, source: Path) -> Path:
    from numba.core import caching

    return cache_dir / caching.UserProvidedCacheLocator.get_suitable_cache_subpath(str(source))


def _write_index(cache_dir: Path, name: str, stamp: bytes, line: int = 1) -> None:
    source = SRC / f"{name}.py"
    folder = _index_dir(cache_dir, source)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"{source.stem}.kernel-{line}.py311.nbi", "wb") as fh:
        pickle.dump(numba.__version__, fh)
        fh.write(pickle.dumps((stamp, {"sig": "kernel-1.py311.1.nbc"})))


@pytest.mark.slow
def test_an_empty_cache_is_cold_for_every_kernel(tmp_path):
    assert _cold_in(tmp_path) == list(KERNEL_MODULES)


@pytest.mark.slow
def test_an_index_of_this_source_is_warm_and_one_of_another_is_stale(tmp_path):
    for name in KERNEL_MODULES:
        digest = hashlib.sha256((SRC / f"{name}.py").read_bytes()).digest()
        _write_index(tmp_path, name, digest)
    assert _cold_in(tmp_path) == []
    _write_index(tmp_path, "verify/kernel", b"another source")
    assert _cold_in(tmp_path) == ["verify/kernel"]


@pytest.mark.slow
def test_an_older_sources_leftover_index_beside_a_current_one_is_warm(tmp_path):
    """An edit moves functions to other lines; numba never deletes the old indexes."""
    for name in KERNEL_MODULES:
        digest = hashlib.sha256((SRC / f"{name}.py").read_bytes()).digest()
        _write_index(tmp_path, name, b"the source before an edit", line=48)
        _write_index(tmp_path, name, digest, line=53)
    assert _cold_in(tmp_path) == []


def test_the_notice_is_one_line_printed_once(monkeypatch):
    monkeypatch.setattr(kernel_cache, "cold_kernels", lambda: ["_ipm_kernel"])
    monkeypatch.setattr(kernel_cache, "_NOTIFIED", False)
    monkeypatch.delenv("GRIPBENCH_QUIET_COMPILE", raising=False)
    out = io.StringIO()
    assert notify_if_cold(out) is True
    assert notify_if_cold(out) is False
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and "compiling the numba kernels" in lines[0]
    assert "gripbench warmup" in lines[0]


def _report(tmp_path: Path, env: dict) -> subprocess.CompletedProcess:
    env = {k: v for k, v in env.items() if k != "GRIPBENCH_QUIET_COMPILE"}
    return subprocess.run([sys.executable, "-m", "gripbench.cli", "report", "--quick", "--only",
                           "geometry", "--out", str(tmp_path / "r"), "--no-progress"],
                          capture_output=True, text=True, env=env, timeout=600)


NOTICE = "gripbench: compiling the numba kernels on first use"

_LIBRARY_USE = """
import sys
import gripbench as gb
flask = gb.scenarios.whirling_flask("linear")
_, w = flask.trajectory(n_points=2)
print("before the solve", file=sys.stderr, flush=True)
solution = gb.solve(flask.grasp, w[0], "socp", backend="clarabel")
print("solved", solution.status, file=sys.stderr, flush=True)
"""


def _library(cache: Path) -> subprocess.CompletedProcess:
    env = {**ENV, "NUMBA_CACHE_DIR": str(cache)}
    env.pop("GRIPBENCH_QUIET_COMPILE", None)
    return subprocess.run([sys.executable, "-c", _LIBRARY_USE], capture_output=True,
                          text=True, env=env, timeout=600)


@pytest.mark.slow
def test_the_library_says_so_when_a_cold_kernel_compiles_and_not_when_warm(tmp_path):
    """A library user (no CLI) on a cold cache: the verification kernel compiles (seconds)."""
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    cold = _library(cache)
    assert cold.returncode == 0, cold.stderr
    lines = cold.stderr.splitlines()
    assert lines[0] == "before the solve"
    assert lines[1].startswith(NOTICE) and "verify/kernel" in lines[1]
    assert lines[2] == "solved optimal" and len(lines) == 3
    assert any(cache.rglob("kernel.*.nbi"))  # it did compile, into this cache
    warm = _library(cache)
    assert warm.returncode == 0, warm.stderr
    assert warm.stderr.splitlines() == ["before the solve", "solved optimal"]


@pytest.mark.slow
def test_the_notice_is_printed_once_per_process_on_a_cold_cache(tmp_path):
    code = ("from gripbench import kernel_cache as k; "
            "d = k._package_dir() / 'programs'; "
            "print(k.before_compile(str(d / 'fast_polar/facet_kernel.py')), "
            "k.before_compile(str(d / 'socp_batch/ipm_kernel.py')))")
    env = {**ENV, "NUMBA_CACHE_DIR": str(tmp_path)}
    env.pop("GRIPBENCH_QUIET_COMPILE", None)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True)
    assert done.stdout.split() == ["True", "False"]
    assert len(done.stderr.splitlines()) == 1 and done.stderr.startswith(NOTICE)
    quiet = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env={**env, "GRIPBENCH_QUIET_COMPILE": "1"}, check=True)
    assert quiet.stdout.split() == ["False", "False"] and quiet.stderr == ""


@pytest.mark.slow
def test_a_command_that_compiles_nothing_says_nothing_on_a_cold_cache(tmp_path):
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    done = _report(tmp_path, {**ENV, "NUMBA_CACHE_DIR": str(cache)})
    assert done.returncode == 0, done.stderr
    assert NOTICE not in done.stderr
    assert not any(cache.iterdir())  # nothing was compiled


@pytest.mark.slow
def test_the_real_command_says_so_before_it_compiles(tmp_path):
    """A bench of the polar LP on HiGHS compiles the verification kernel only (seconds)."""
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    env = {k: v for k, v in ENV.items() if k != "GRIPBENCH_QUIET_COMPILE"}
    done = subprocess.run(
        [sys.executable, "-m", "gripbench.cli", "bench", "--scenario", "flask", "--n-points",
         "2", "--J", "4", "--K", "1", "--methods", "polar_lp/highs", "--no-progress",
         "--out", str(tmp_path / "r.csv")],
        capture_output=True, text=True, env={**env, "NUMBA_CACHE_DIR": str(cache)},
        timeout=600)
    assert done.returncode == 0, done.stderr
    first = done.stderr.splitlines()[0]
    assert first.startswith(NOTICE)
    assert done.stderr.count(NOTICE) == 1


@pytest.mark.slow
def test_a_warm_cache_prints_no_notice(tmp_path):
    if cold_kernels():
        pytest.skip("this checkout's kernels are not compiled yet")
    done = _report(tmp_path, ENV)
    assert done.returncode == 0, done.stderr
    assert "compiling the numba" not in done.stderr


@pytest.mark.slow
def test_warmup_compiles_or_loads_every_kernel_and_says_how_long():
    if cold_kernels():
        pytest.skip("would compile for minutes; `make venv` compiles the kernels")
    done = subprocess.run([sys.executable, "-m", "gripbench.cli", "warmup"],
                          capture_output=True, text=True, env=ENV, timeout=1200)
    assert done.returncode == 0, done.stderr
    assert "cache is warm" in done.stdout and "numba kernels ready in" in done.stdout
    assert cold_kernels() == []
