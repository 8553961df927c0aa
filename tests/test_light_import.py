"""``import gripbench`` loads no solver package; backends load on first use."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import gripbench as gb
from gripbench.errors import InputError
from gripbench.programs import (
    BUILTIN_BACKENDS,
    backend_class,
    default_backend,
    register,
    register_path,
)
from gripbench.programs import registry as programs
from gripbench.programs.base import CompiledProblem

HEAVY = ("cvxpy", "clarabel", "highspy", "osqp", "qpsolvers", "numba", "mujoco", "pybullet")

_BLOCKER = textwrap.dedent(
    """
    import sys

    HEAVY = {heavy!r}

    class Block:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in HEAVY:
                raise ImportError(f"blocked: {{name}}")
            return None

    sys.meta_path.insert(0, Block())
    """
)


def _run(code: str) -> subprocess.CompletedProcess:
    script = _BLOCKER.format(heavy=HEAVY) + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.slow
def test_import_and_build_a_grasp_with_the_solvers_blocked():
    proc = _run(
        """
        import gripbench as gb
        grasp = gb.scenarios.whirling_flask("elliptical").grasp
        W = grasp.primitive_wrenches(8, 2)
        assert W.shape == (6, 3 * (2 * 8 * 2 - 8 + 2)), W.shape
        assert "socp" in gb.formulations() and "cvxpy" in gb.backends("socp")
        assert gb.scenarios.get_scenario("random", m=[3], n_grasps=1, n_wrenches=2)
        assert gb.force_closure(grasp)
        print(sorted(m for m in sys.modules if m.split(".")[0] in HEAVY))
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


@pytest.mark.slow
def test_the_simulator_layer_and_check_forces_load_with_solvers_and_simulators_blocked():
    proc = _run(
        """
        import gripbench as gb
        import gripbench.sim
        assert callable(gb.check_forces) and gb.ForceCheck.__name__ == "ForceCheck"
        assert callable(gripbench.sim.from_mujoco) and callable(gripbench.sim.from_pybullet)
        print(sorted(m for m in sys.modules if m.split(".")[0] in HEAVY))
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


@pytest.mark.slow
def test_a_blocked_solver_fails_only_when_its_backend_is_compiled():
    proc = _run(
        """
        import gripbench as gb
        grasp = gb.scenarios.whirling_flask().grasp
        try:
            gb.compile(grasp, "socp", "clarabel")
        except ImportError as exc:
            print("ImportError", exc)
        """
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("ImportError blocked: clarabel")


@pytest.fixture
def scratch_registry(monkeypatch):
    """Backends registered by a test vanish after it."""
    monkeypatch.setattr(programs, "_REGISTRY",
                        {k: dict(v) for k, v in programs._REGISTRY.items()})
    monkeypatch.setattr(programs, "_DEFAULT_BACKEND", dict(programs._DEFAULT_BACKEND))


def test_every_builtin_backend_path_names_its_class():
    for (formulation, backend), path in BUILTIN_BACKENDS.items():
        cls = backend_class(formulation, backend)
        assert issubclass(cls, CompiledProblem)
        assert f"{cls.__module__}:{cls.__qualname__}" == path
        assert (cls.formulation, cls.backend) == (formulation, backend)
    assert default_backend("polar_lp") == "highs" and default_backend("socp") == "clarabel"


def test_registering_a_taken_backend_is_an_error_unless_replace(scratch_registry):
    cls = backend_class("primal_lp", "highs")
    with pytest.raises(InputError, match="already registered"):
        register_path("primal_lp", "highs", "somewhere:Else")
    with pytest.raises(InputError, match="already registered"):
        register("socp", "clarabel")(cls)
    register("primal_lp", "highs")(cls)  # the same class again (a module reload) is fine
    assert backend_class("primal_lp", "highs") is cls
    register("socp", "clarabel", replace=True)(cls)
    assert backend_class("socp", "clarabel") is cls
    with pytest.raises(InputError, match="not a CompiledProblem"):
        register("socp", "other")(gb.Grasp)


def test_a_path_registered_backend_loads_on_first_compile(scratch_registry):
    register_path("primal_lp", "highs-by-path", "gripbench.programs.lp.primal_lp:PrimalLP")
    grasp = gb.scenarios.whirling_flask().grasp
    problem = gb.compile(grasp, "primal_lp", "highs-by-path", J=6)
    assert problem.solve(gb.scenarios.whirling_flask().trajectory(3)[1][0]).found
    assert "highs-by-path" in gb.backends("primal_lp")
    with pytest.raises(InputError, match="module:Class"):
        register_path("primal_lp", "x", "no-colon")
    register_path("primal_lp", "not-a-problem", "gripbench.model.grasp:Grasp")
    with pytest.raises(InputError, match="not a CompiledProblem"):
        gb.compile(grasp, "primal_lp", "not-a-problem")
