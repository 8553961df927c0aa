"""One wrench takes the compiled path whatever array it comes in, and every harness times it.

Read-only arrays (``np.load(mmap_mode=...)``, ``DataFrame.to_numpy()``, a sweep task's
frozen wrenches), strided views and lists must reach the compiled wrench scaling
(:func:`gripbench.verify.kernel.normalize_one`) like a writable array, not the slow
fallback. The tests count which function runs; they do not time it. One test compares
the sweep harness's and the speed study's times of the same path with a generous bound:
it detects a wrong path (an 8x difference), it makes no speed claim.
"""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.harness.path_timing import FAST, SINGLE, measure_paths
from gripbench.harness.tasks import Method, Task, run_task
from gripbench.programs import wrench_units

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def flask():
    case = gb.scenarios.whirling_flask("linear")
    _, wrenches = case.trajectory(n_points=40)
    return case.grasp, np.ascontiguousarray(wrenches)


def _variants(wrenches: np.ndarray) -> dict[str, list]:
    frozen = wrenches.copy()
    frozen.setflags(write=False)
    wide = np.zeros((len(wrenches), 12))
    wide[:, ::2] = wrenches
    return {
        "writable": list(wrenches),
        "read-only": list(frozen),
        "strided": list(wide[:, ::2]),
        "list": [w.tolist() for w in wrenches],
        "fortran column": [np.asfortranarray(wrenches)[i] for i in range(len(wrenches))],
    }


@pytest.fixture()
def counted(monkeypatch):
    """Count calls of the compiled scaling and of the slow fallback of ``solve``."""
    calls = {"kernel": 0, "fallback": 0}
    kernel = wrench_units._normalizer()
    assert kernel, "numba is installed: the compiled wrench scaling must exist"

    def counting_kernel(w, length_scale, out):
        calls["kernel"] += 1
        return kernel(w, length_scale, out)

    slow = wrench_units.one_wrench

    def counting_fallback(w_ext):
        calls["fallback"] += 1
        return slow(w_ext)

    monkeypatch.setattr(wrench_units, "_NORMALIZE", counting_kernel)
    monkeypatch.setattr(wrench_units, "one_wrench", counting_fallback)
    return calls


@pytest.mark.parametrize("kind", ["writable", "read-only", "strided", "list", "fortran column"])
def test_every_kind_of_wrench_takes_the_compiled_scaling(flask, counted, kind):
    grasp, wrenches = flask
    problem = gb.compile(grasp, "polar_lp", "fast", J=8, K=1)
    reference = [s.total_normal_force for s in problem.solve_many(wrenches)]
    variant = _variants(wrenches)[kind]
    counted["kernel"] = counted["fallback"] = 0
    sols = [problem.solve(w) for w in variant]
    assert counted == {"kernel": len(variant), "fallback": 0}
    assert all(s.found for s in sols)
    assert all(s.extras["route"] == "facets" for s in sols)  # the one-call facet path
    np.testing.assert_allclose([s.total_normal_force for s in sols], reference, rtol=1e-9)
    if kind == "read-only":
        assert not variant[0].flags.writeable  # the caller's array is left as it was


@pytest.mark.slow
def test_a_sweep_task_hands_read_only_wrenches_to_the_compiled_path(flask, counted):
    grasp, wrenches = flask
    task = Task("flask", "flask", "linear", grasp, wrenches, (8,), (1,),
                (Method("polar_lp", "fast"),), None, True)
    assert not task.wrenches.flags.writeable  # why this test exists
    rows = run_task(task)
    assert all(r["found"] for r in rows)
    assert counted["fallback"] == 0
    assert counted["kernel"] >= len(wrenches)


@pytest.mark.parametrize("bad, match", [
    ([1.0, 2.0, np.nan, 0.0, 0.0, 0.0], "finite"),
    ([1.0, 2.0], "shape"),
    (["a"] * 6, "numeric"),
])
def test_a_bad_list_still_gets_the_validation_error(flask, bad, match):
    grasp, _ = flask
    problem = gb.compile(grasp, "polar_lp", "fast", J=8, K=1)
    with pytest.raises(gb.InputError, match=match):
        problem.solve(bad)


def test_a_read_only_non_finite_wrench_gets_the_validation_error(flask):
    grasp, _ = flask
    problem = gb.compile(grasp, "polar_lp", "fast", J=8, K=1)
    w = np.array([1.0, np.inf, 0.0, 0.0, 0.0, 0.0])
    w.setflags(write=False)
    with pytest.raises(gb.InputError, match="finite"):
        problem.solve(w)


@pytest.mark.slow
def test_the_sweep_and_the_speed_study_time_the_same_path_alike(flask):
    """polar_lp/fast single, flask J = 8, K = 1: the two harnesses' medians within 3x.

    Before the read-only wrenches took the compiled path, the sweep's median was about 7x
    the speed study's (32 us against 4.5 us); 3x leaves room for a loaded machine.
    """
    grasp, wrenches = flask
    task = Task("flask", "flask", "linear", grasp, wrenches, (8,), (1,),
                (Method("polar_lp", "fast"),), None, True)
    sweep = float(np.median([r["solve_time"] for r in run_task(task)]))
    samples = measure_paths(grasp, wrenches, J=8, K=1, repeats=1,
                            paths=[(Method.parse(FAST), SINGLE)])
    speed = float(samples["time_s"].median())
    ratio = sweep / speed
    assert 1 / 3 < ratio < 3, (sweep, speed)


@pytest.mark.slow
def test_every_timed_study_warms_up_before_its_timed_rounds(monkeypatch):
    """Every measurement of the speed and scaling studies runs an untimed warm-up first.

    The scaling study timed its first case cold (1.5 s per wrench against 60 us after).
    """
    from gripbench.harness import path_timing
    from gripbench.studies.speed_scaling import scaling_study

    warmups: list = []
    real = path_timing.measure

    def recording(paths, wrenches, **kwargs):
        warmups.append(kwargs.get("warmup"))
        return real(paths, wrenches, **kwargs)

    monkeypatch.setattr(path_timing, "measure", recording)
    result = scaling_study(ms=(3,), Js=(4,), Ks=(1,), n_points=4)
    assert warmups and all(w is None or w > 0 for w in warmups), warmups
    assert result.fingers["all_found"].all()
