"""Contact models: edge counts, exact vertices, nesting, cone membership, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import gripbench as gb
from gripbench.model.contact_models import model_from_dict

SOFT_E = gb.SoftFinger(mu=0.3, mu_s=0.5, model="elliptical")
SOFT_L = gb.SoftFinger(mu=0.3, mu_s=0.5, model="linear")
HARD = gb.HardFinger(mu=0.3)


@pytest.mark.parametrize("J,K", [(3, 1), (4, 2), (10, 1), (10, 3), (7, 5), (32, 8)])
def test_elliptical_edge_count_is_2JK_minus_J_plus_2(J, K):
    assert len(SOFT_E.edges(J, K)) == 2 * J * K - J + 2 == SOFT_E.n_edges(J, K)


@pytest.mark.parametrize("J,K", [(3, 1), (10, 1), (10, 4)])
def test_linear_uses_the_bicone_whatever_K(J, K):
    assert len(SOFT_L.edges(J, K)) == J + 2
    np.testing.assert_array_equal(SOFT_L.edges(J, K), SOFT_L.edges(J, 1))


def test_hard_and_frictionless_edge_counts():
    assert HARD.edges(10, 3).shape == (10, 4)
    assert np.all(HARD.edges(10, 3)[:, 3] == 0)
    np.testing.assert_array_equal(gb.Frictionless().edges(5, 2), [[1, 0, 0, 0]])


def test_poles_are_exact():
    for model in (SOFT_L, SOFT_E):
        e = model.edges(8, 4 if model is SOFT_E else 1)
        np.testing.assert_array_equal(e[0], [1.0, 0.0, 0.0, -0.5])
        np.testing.assert_array_equal(e[-1], [1.0, 0.0, 0.0, 0.5])


def test_quarter_turn_vertices_are_exact():
    e = HARD.edges(4, 1)
    np.testing.assert_array_equal(e[:, 1:3], [[0.3, 0], [0, 0.3], [-0.3, 0], [0, -0.3]])


@pytest.mark.parametrize("model", [SOFT_L, SOFT_E, HARD])
def test_vertices_lie_on_the_exact_boundary(model):
    e = model.edges(12, 3)
    t = e[:, 1:]
    if model is HARD:
        level = np.hypot(t[:, 0], t[:, 1]) / model.mu
    elif model.model == "linear":
        level = np.hypot(t[:, 0], t[:, 1]) / model.mu + np.abs(t[:, 2]) / model.mu_s
    else:
        level = np.sqrt((t[:, 0] ** 2 + t[:, 1] ** 2) / model.mu**2 + t[:, 2] ** 2 / model.mu_s**2)
    np.testing.assert_allclose(level, 1.0, rtol=1e-14)
    np.testing.assert_allclose(model.cone_violation(e), 0.0, atol=1e-15)


@pytest.mark.parametrize("J,K", [(3, 1), (5, 2), (8, 4)])
def test_nested_grids_share_bit_identical_edges(J, K):
    coarse = {tuple(r) for r in SOFT_E.edges(J, K)}
    fine = {tuple(r) for r in SOFT_E.edges(2 * J, 2 * K)}
    assert coarse <= fine


def test_cone_violation_inside_and_outside():
    # linear: f_n >= ||(fo, ft)||/mu + |fs|/mu_s  -> need = 0.1/0.3 + 0.1/0.5
    need = 0.1 / 0.3 + 0.1 / 0.5
    f_in = np.array([need + 0.01, 0.06, 0.08, 0.1])
    f_out = np.array([need - 0.01, 0.06, 0.08, 0.1])
    assert SOFT_L.contains(f_in) and not SOFT_L.contains(f_out)
    assert SOFT_L.cone_violation(f_out) == pytest.approx(0.01)
    need_e = np.hypot(0.1 / 0.3, 0.1 / 0.5)
    assert SOFT_E.cone_violation(np.array([need_e - 0.02, 0.06, 0.08, 0.1])) == pytest.approx(0.02)
    # hard fingers cannot transmit spin; frictionless contacts transmit only f_n >= 0
    assert HARD.cone_violation(np.array([1.0, 0.0, 0.0, 0.2])) == pytest.approx(0.2)
    assert gb.Frictionless().cone_violation(np.array([-0.5, 0, 0, 0])) == pytest.approx(0.5)
    assert gb.Frictionless().cone_violation(np.array([1.0, 0.1, 0, 0])) == pytest.approx(0.1)


def test_zero_spin_coefficient_forbids_spin():
    model = gb.SoftFinger(mu=0.3, mu_s=0.0)
    assert model.contains(np.array([1.0, 0.1, 0.0, 0.0]))
    assert not model.contains(np.array([1.0, 0.0, 0.0, 1e-3]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: gb.HardFinger(mu=0),
        lambda: gb.HardFinger(mu=-0.1),
        lambda: gb.HardFinger(mu=float("nan")),
        lambda: gb.SoftFinger(mu=0.2, mu_s=-0.1),
        lambda: gb.SoftFinger(mu=0.0, mu_s=0.1),
        lambda: gb.SoftFinger(mu=0.2, mu_s=0.1, model="cubic"),
        lambda: gb.HardFinger(mu="high"),
    ],
)
def test_bad_coefficients_raise_input_error(make):
    with pytest.raises(gb.InputError):
        make()


@pytest.mark.parametrize("J,K", [(2, 1), (10, 0), (3.5, 1), (10, -1), (True, 1)])
def test_bad_resolution_raises_input_error(J, K):
    with pytest.raises(gb.InputError, match=r"J|K"):
        SOFT_E.edges(J, K)


def test_models_are_immutable():
    with pytest.raises(AttributeError):
        HARD.mu = 1.0  # type: ignore[misc]


ALL_MODELS = [gb.Frictionless(), HARD, SOFT_L, SOFT_E, gb.SoftFinger(0.3, 0.0, "elliptical")]


def _boundary_samples(model, n: int = 400) -> np.ndarray:
    """Points of the exact section's boundary (its extreme points), sampled densely."""
    theta = 2 * np.pi * np.arange(n) / n
    if isinstance(model, gb.Frictionless):
        return np.zeros((1, 3))
    rim = np.column_stack([model.mu * np.cos(theta), model.mu * np.sin(theta), np.zeros(n)])
    if isinstance(model, gb.HardFinger) or model.mu_s == 0:
        return rim
    if model.model == "linear":  # extreme points: the rim circle and the two poles
        return np.vstack([rim, [[0, 0, model.mu_s], [0, 0, -model.mu_s]]])
    phi = np.linspace(-np.pi / 2, np.pi / 2, n // 2)
    T, P = np.meshgrid(theta, phi)
    return np.column_stack([(model.mu * np.cos(T) * np.cos(P)).ravel(),
                            (model.mu * np.sin(T) * np.cos(P)).ravel(),
                            (model.mu_s * np.sin(P)).ravel()])


@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda m: m.label)
def test_support_function_matches_the_maximum_over_the_boundary(model):
    c = np.random.default_rng(3).normal(size=(50, 3)) * [1.0, 2.0, 5.0]
    sampled = (c @ _boundary_samples(model).T).max(axis=1)
    sigma = model.support(c)
    assert sigma.shape == (50,)
    assert np.all(sigma >= sampled - 1e-12)
    np.testing.assert_allclose(sigma, sampled, rtol=2e-4, atol=1e-12)
    np.testing.assert_allclose(model.support(3.0 * c), 3.0 * sigma)  # positively homogeneous
    assert model.support(c[0]).shape == ()


@pytest.mark.parametrize("model", [SOFT_L, SOFT_E], ids=lambda m: m.label)
def test_support_function_matches_an_socp(model):
    import cvxpy as cp
    c = np.array([0.3, -1.2, 2.5])
    f = cp.Variable(4)
    cons = [f[0] == 1]
    if model.model == "linear":
        cons.append(cp.norm(f[1:3]) / model.mu + cp.abs(f[3]) / model.mu_s <= f[0])
    else:
        cons.append(cp.norm(cp.hstack([f[1] / model.mu, f[2] / model.mu, f[3] / model.mu_s]))
                    <= f[0])
    value = cp.Problem(cp.Maximize(c @ f[1:]), cons).solve(solver="CLARABEL")
    assert model.support(c) == pytest.approx(value, rel=1e-6)


@pytest.mark.parametrize("model", [HARD, SOFT_L, pytest.param(SOFT_E, marks=pytest.mark.slow)],
                         ids=lambda m: m.label)
def test_section_volume_is_the_limit_of_the_inscribed_polytopes(model):
    from scipy.spatial import ConvexHull

    fine = ConvexHull(model.section_vertices(256, 64)).volume
    assert fine < model.section_volume() < fine * 1.002


def test_flat_or_point_sections_have_no_volume():
    for model in (gb.Frictionless(), gb.SoftFinger(0.3, 0.0)):
        with pytest.raises(gb.InputError):
            model.section_volume()


def test_only_the_elliptical_model_is_refined_by_K():
    assert [m.refines_K for m in ALL_MODELS] == [False, False, False, True, True]
    for model in ALL_MODELS:
        assert (model.n_edges(6, 3) != model.n_edges(6, 1)) == model.refines_K


@pytest.mark.parametrize("model", ALL_MODELS, ids=lambda m: m.label)
def test_file_description_round_trips(model):
    spec = model.to_dict()
    back = model_from_dict(spec)
    assert back == model and type(back) is type(model)


def test_file_types_and_bad_descriptions():
    from_dict = model_from_dict
    assert from_dict({"type": "soft-elliptical", "mu": 0.3, "mu_s": 0.5}) == SOFT_E
    assert from_dict("frictionless") == gb.Frictionless()
    for bad in ({"type": "glue"}, {"mu": 0.3}, {"type": "hard"}, {"type": "soft-cubic",
                "mu": 0.3, "mu_s": 0.1}, 3):
        with pytest.raises(gb.InputError):
            from_dict(bad)


def test_friction_is_an_alias_of_model():
    alias = gb.SoftFinger(0.3, 0.5, friction="elliptical")
    assert alias == SOFT_E and alias.friction == alias.model == "elliptical"
    assert gb.SoftFinger(0.3, 0.5, "linear", friction="linear") == SOFT_L
    assert gb.SoftFinger(0.3, 0.5) == SOFT_L
    with pytest.raises(gb.InputError, match="friction"):
        gb.SoftFinger(0.3, 0.5, "linear", friction="elliptical")


def test_models_pickle_and_hash():
    import pickle

    for model in ALL_MODELS:
        assert pickle.loads(pickle.dumps(model)) == model
    assert len({SOFT_L, gb.SoftFinger(0.3, 0.5, "linear"), SOFT_E}) == 2
