"""The exact reference of a sweep: exact is what the backend class says, never a name."""

from __future__ import annotations

import pytest

import gripbench as gb
from _plugin_registry import isolated  # noqa: F401
from gripbench.cli import main
from gripbench.harness.sweep import (
    ScenarioSpec,
    SweepConfig,
    default_reference,
    parse_methods,
    run_sweep,
)
from gripbench.harness.tasks import Method
from gripbench.programs import exact_backends, is_exact
from gripbench.programs.lp.primal_lp import PrimalLP
from gripbench.programs.socp.clarabel_backend import ClarabelSOCP
from gripbench.testing import formulation_kind


class LinearPosingAsSOCP(PrimalLP):
    """The primal LP registered under ``socp``: a linearization, whatever its name says."""

    formulation = "socp"
    backend = "lp_in_disguise"


class KeptClarabel(ClarabelSOCP):
    """Clarabel on the exact cones under another name (exact, like its parent)."""

    backend = "kept"


def _sweep(methods: list[str], reference="auto") -> SweepConfig:
    return SweepConfig((ScenarioSpec.make("flask", n_points=4),), models=("linear",), J=(6,),
                       K=(1,), methods=parse_methods(methods), reference=reference,
                       timing=False)


def test_the_builtin_exact_backends_are_those_of_the_exact_cones():
    assert exact_backends() == [("socp", "batch"), ("socp", "clarabel"), ("socp", "cvxpy")]
    assert not any(is_exact(f, b) for f in ("polar_lp", "primal_lp", "qp")
                   for b in gb.backends(f))
    assert default_reference() == Method("socp", "clarabel")


@pytest.mark.slow
@pytest.mark.usefixtures("isolated")
def test_a_linearization_made_the_socp_default_is_not_the_reference():
    gb.register_backend("socp", "lp_in_disguise", default=True)(LinearPosingAsSOCP)
    assert gb.programs.default_backend("socp") == "lp_in_disguise"
    assert not is_exact("socp", "lp_in_disguise") and not is_exact("socp")
    assert default_reference() == Method("socp", "clarabel")
    assert formulation_kind("socp", "lp_in_disguise") == "inscribed"
    rows = run_sweep(_sweep(["socp/lp_in_disguise", "polar_lp/highs"]), progress=False)
    assert rows.found.all() and rows.exact_optimum.notna().all()
    # an inscribed linearization is never below the exact optimum (it was -0.58 % when
    # the disguised LP was its own reference)
    assert (rows.rel_error >= -1e-9).all() and (rows.rel_error > 1e-6).any()
    mine = rows[rows.backend == "lp_in_disguise"]
    assert (mine.J == 6).all() and (mine.n_primitives > 0).all()  # a linearization's rows


@pytest.mark.usefixtures("isolated")
def test_an_exact_plugin_made_the_socp_default_is_the_reference():
    gb.register_backend("socp", "kept", default=True)(KeptClarabel)
    assert is_exact("socp", "kept") and default_reference() == Method("socp", "kept")


@pytest.mark.usefixtures("isolated")
@pytest.mark.parametrize("reference", ["primal_lp", "qp", "polar_lp/fast",
                                       "socp/lp_in_disguise"])
def test_a_reference_that_is_not_exact_is_refused(tmp_path, capsys, reference):
    gb.register_backend("socp", "lp_in_disguise")(LinearPosingAsSOCP)
    with pytest.raises(gb.InputError, match=r"is not exact .*exact backends: socp/batch"):
        run_sweep(_sweep(["polar_lp/highs"], Method.parse(reference)), progress=False)
    out = tmp_path / "rows.csv"
    code = main(["bench", "--scenario", "flask", "--n-points", "2", "--methods",
                 "polar_lp/highs", "--reference", reference, "--no-timing", "--no-progress",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "is not exact" in err and not out.exists()


@pytest.mark.slow
def test_bench_names_its_reference(tmp_path, capsys):
    code = main(["bench", "--scenario", "flask", "--n-points", "2", "--models", "linear",
                 "--J", "6", "--K", "1", "--methods", "polar_lp/highs", "--reference",
                 "socp/cvxpy", "--no-timing", "--no-progress", "--out",
                 str(tmp_path / "rows.csv")])
    assert code == 0
    assert "exact reference: socp/cvxpy" in capsys.readouterr().out
