"""The one timing method (gripbench.harness.timing): order, warm-up, modes, collector."""

from __future__ import annotations

import gc

import numpy as np
import pytest

import gripbench as gb
from gripbench.harness.timing import TimedPath, gc_paused, measure


class Recorder:
    """A fake compiled problem that logs who solved what, and whether gc was on."""

    def __init__(self, name: str, log: list) -> None:
        self.name, self.log = name, log
        self.build_time = 0.001

    def solve(self, w):
        self.log.append((self.name, "solve", float(w[0]), gc.isenabled()))
        return float(w[0])

    def solve_many(self, ws):
        self.log.append((self.name, "many", len(ws), gc.isenabled()))
        return [float(w[0]) for w in ws]


def _paths(log, modes=("single", "single", "single")):
    return [TimedPath(n, mode, (lambda n=n: Recorder(n, log)))
            for n, mode in zip("abc", modes)]


@pytest.mark.slow
def test_paths_take_turns_in_rotating_order_after_an_untimed_warmup():
    log: list = []
    wrenches = np.arange(12.0).repeat(6).reshape(12, 6)
    blocks = measure(_paths(log), wrenches, rounds=2, warmup=1, chunk=4)
    # warm-up: every path solves the first wrench once, untimed
    assert [e[:3] for e in log[:3]] == [("a", "solve", 0.0), ("b", "solve", 0.0),
                                        ("c", "solve", 0.0)]
    firsts = [b.path.name for b in blocks[::3]]
    assert firsts == ["a", "b", "c", "b", "c", "a"]  # block b of round r starts at r + b
    assert len(blocks) == 2 * 3 * 3
    for name in "abc":
        mine = [b for b in blocks if b.path.name == name and b.round == 0]
        assert [s for b in mine for s in b.solutions] == list(np.arange(12.0))
    assert all((b.times > 0).all() for b in blocks)


@pytest.mark.slow
def test_collector_is_paused_inside_blocks_and_restored():
    log: list = []
    assert gc.isenabled()
    measure(_paths(log), np.ones((3, 6)), rounds=1, warmup=0)
    assert log and not any(enabled for *_, enabled in log)
    assert gc.isenabled()
    gc.disable()
    try:
        with gc_paused():
            assert not gc.isenabled()
        assert not gc.isenabled()  # a disabled collector stays disabled
    finally:
        gc.enable()


@pytest.mark.slow
def test_batch_mode_charges_each_wrench_the_wall_time_over_n():
    log: list = []
    blocks = measure(_paths(log, ("batch", "single", "batch")), np.ones((5, 6)), warmup=0)
    batch = [b for b in blocks if b.path.mode == "batch"]
    assert len(batch) == 2 and all(np.unique(b.times).size == 1 for b in batch)
    assert ("a", "many", 5, False) in log


@pytest.mark.slow
def test_fresh_compiles_each_round_and_warmup_runs_everything_by_default():
    made: list = []
    log: list = []

    def make():
        made.append(1)
        return Recorder("a", log)

    measure([TimedPath("a", "single", make)], np.ones((4, 6)), rounds=3, fresh=True)
    assert len(made) == 4  # warm-up + 3 rounds
    assert sum(1 for e in log if e[1] == "solve") == 4 * 4


@pytest.mark.slow
@pytest.mark.parametrize("warmup, chunk", [(1, None), (3, 4), (10, 4), (None, 4)])
def test_a_batch_path_warms_up_on_at_least_one_whole_timed_block(warmup, chunk):
    """A batch path's warm-up batch is never smaller than a timed block.

    A batch path may branch on its batch's size (the fast backend's route probe runs on 64
    wrenches or more), so the branch's one-off costs fall in the warm-up, not in a round.
    """
    log: list = []
    wrenches = np.ones((12, 6))
    blocks = measure(_paths(log, ("batch", "single", "single")), wrenches, rounds=2,
                     warmup=warmup, chunk=chunk)
    block = len(wrenches) if chunk is None else chunk
    warm = [e for e in log[: len(log) - sum(len(b.solutions) if b.path.mode == "single"
                                            else 1 for b in blocks)]]
    batches = [e[2] for e in warm if e[1] == "many"]
    singles = [e for e in warm if e[0] == "b" and e[1] == "solve"]
    assert batches == [len(wrenches) if warmup is None else max(warmup, block)]
    assert len(singles) == (len(wrenches) if warmup is None else warmup)
    timed = [b for b in blocks if b.path.mode == "batch"]
    assert max(len(b.solutions) for b in timed) <= batches[0]


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="mode"):
        TimedPath("x", "parallel", lambda: None)


@pytest.mark.slow
def test_real_problems_give_the_same_optima_in_both_modes():
    flask = gb.scenarios.whirling_flask("linear")
    _, wrenches = flask.trajectory(6)
    problem = gb.compile(flask.grasp, "polar_lp", "fast", J=10, K=1)
    blocks = measure([TimedPath("fast", "single", lambda: problem),
                      TimedPath("fast-many", "batch", lambda: problem)], wrenches)
    one, many = ([s.total_normal_force for s in b.solutions] for b in blocks)
    np.testing.assert_allclose(one, many, rtol=1e-12)
