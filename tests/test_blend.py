"""Blended actuators and sensors : blends in the pipeline, their feasibility, maps.

Independent checks: a blend's chain is the chain of the modal data ``b = B w``, ``c = C v``
computed here by hand; the blended closed loop is assembled here from the rocket's matrices;
the feasibility verdicts are checked against a dense random search and against the single
pairs of the paper (Section 5: 3 of 12 single pairs of the 3-segment rocket are feasible).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import segrocket
from segrocket import (
    DataError,
    NameLookupError,
    SignConditionError,
    blend_map,
    close_loop,
    equivalent_chain,
    feasible_blend,
    modal_form,
    rocket_chain,
    rocket_plant,
    screen,
    simulate,
    step_response,
    wbc,
)
from segrocket.core._weights import input_blend, output_blend
from segrocket.wavecontrol._step import analyse


@pytest.fixture(scope="module")
def modal(vega_modal):
    return vega_modal


# --- spelling and normalisation -------------------------------------------------------------

def test_single_names_are_blends_with_weight_one(vega):
    """A name is the blend {name: 1}: same chain, label and sign as before blends existed."""
    for pair in [("delta", "alpha1"), ("-f2", "alpha2"), ("f3", "alpha3")]:
        single = rocket_chain(vega, *pair)
        as_map = rocket_chain(vega, {pair[0].lstrip("-"): 1.0}, {pair[1]: 1.0})
        assert single.input == pair[0].lstrip("-") and single.output == pair[1]
        assert dict(single.input_weights) == {pair[0].lstrip("-"): 1.0}
        assert np.array_equal(single.masses, as_map.masses)
        assert single.sign == as_map.sign


def test_input_weights_are_scaled_to_largest_plus_one_and_the_sign_is_the_chains(vega):
    """{"f2": -2, "f3": -0.5} is normalised to f2 = 1, f3 = 0.25 and needs sign -1 (Eq. 31)."""
    chain = rocket_chain(vega, {"f2": -2.0, "f3": -0.5}, "alpha2")
    assert dict(chain.input_weights) == {"f2": 1.0, "f3": 0.25}
    assert chain.input == "f2=1,f3=0.25" and chain.sign == -1
    assert chain.signed_input == "f2=-1,f3=-0.25"
    same = rocket_chain(vega, chain.signed_input, "alpha2")   # the text form, signed
    assert np.array_equal(same.masses, chain.masses) and same.sign == chain.sign


def test_output_weights_are_a_weighted_mean(vega):
    """Output weights are normalised to sum 1, so the step turns every segment by r."""
    resp = simulate(vega, "delta", {"alpha1": 3.0, "alpha3": 1.0})
    assert dict(rocket_chain(vega, "delta", {"alpha1": 3.0, "alpha3": 1.0}
                             ).output_weights) == {"alpha1": 0.75, "alpha3": 0.25}
    assert resp.stable and resp.sensor == "x1"
    for y in vega.outputs:
        assert resp.final[y] == pytest.approx(1.0, abs=1e-9)


@given(st.lists(st.floats(-10, 10, allow_nan=False), min_size=4, max_size=4),
       st.lists(st.floats(0.01, 10), min_size=3, max_size=3))
@settings(max_examples=60, deadline=None)
def test_normalisation_is_idempotent(w, v):
    """Normalising a normalised blend changes no bit (so reported blends re-simulate exactly)."""
    names_in, names_out = ("delta", "f1", "f2", "f3"), ("alpha1", "alpha2", "alpha3")
    if not any(w):
        return
    _, once = input_blend(dict(zip(names_in, w, strict=True)), names_in)
    _, twice = input_blend(dict(once.weights), names_in)
    assert dict(once.weights) == dict(twice.weights)
    assert max(abs(x) for x in once.weights.values()) == 1.0
    out_once = output_blend(dict(zip(names_out, v, strict=True)), names_out)
    out_twice = output_blend(dict(out_once.weights), names_out)
    assert dict(out_once.weights) == dict(out_twice.weights)
    assert math.fsum(out_once.weights.values()) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("spec, error, words", [
    ({"f9": 1.0}, NameLookupError, "unknown input 'f9'"),
    ({"f2": 0.0, "f3": 0.0}, DataError, "every weight is zero"),
    ({"f2": float("nan")}, DataError, "finite real number"),
    ({"f2": True}, DataError, "finite real number"),
    ({"f2": "1"}, DataError, "finite real number"),
    ("f2=1,f3=x", DataError, "must be a number"),
    ("f2=1,,f3=2", DataError, "name=weight"),
    ("f2=1,f2=2", DataError, "appears twice"),
    ({}, DataError, "empty"),
])
def test_bad_input_blends_are_named(vega, spec, error, words):
    with pytest.raises(error, match=words):
        rocket_chain(vega, spec, "alpha1")


@pytest.mark.parametrize("spec, error, words", [
    ({"alpha1": 1.0, "alpha2": -1.0}, DataError, "sum to 0"),
    ("-alpha1", NameLookupError, "cannot be negated"),
    ({"alpha9": 1.0}, NameLookupError, "unknown output"),
])
def test_bad_output_blends_are_named(vega, spec, error, words):
    with pytest.raises(error, match=words):
        rocket_chain(vega, "delta", spec)


# --- the pipeline on blends -----------------------------------------------------------------

def test_blended_chain_is_the_chain_of_the_blended_modal_data(vega, modal):
    """rocket_chain of a blend == equivalent_chain(lambda, B w, v C) built here by hand."""
    w = np.array([0.3, 0.0, 0.0, 1.0])    # delta = 0.3, f3 = 1
    v = np.array([0.5, 0.0, 0.5])
    chain = rocket_chain(vega, {"delta": 0.3, "f3": 1.0}, {"alpha1": 1.0, "alpha3": 1.0})
    ref = equivalent_chain(modal.eigenvalues, modal.b @ w, v @ modal.c, allow_sign_flip=True)
    np.testing.assert_allclose(chain.masses, ref.masses, rtol=1e-12)
    np.testing.assert_allclose(chain.springs, ref.springs, rtol=1e-12)
    assert chain.sign == ref.sign
    # the first row of P is the blended sensor row (Eq. 36: x1 is the sensed output)
    np.testing.assert_allclose(chain.P[0], v @ vega.C, rtol=1e-12, atol=1e-14)


def test_blended_closed_loop_is_the_rocket_driven_by_the_blend(vega):
    """rocket_plant of a blend drives sign * B w and senses v C (assembled here)."""
    chain = rocket_chain(vega, {"delta": 1.0, "f3": -0.2}, {"alpha1": 0.6, "alpha2": 0.4})
    plant = rocket_plant(vega, chain)
    w = np.array([1.0, 0.0, 0.0, -0.2])
    np.testing.assert_allclose(plant.b, chain.sign * vega.B @ w, rtol=1e-15)
    np.testing.assert_allclose(plant.c, np.array([0.6, 0.4, 0.0]) @ vega.C, rtol=1e-15)
    resp = step_response(close_loop(plant, wbc(chain)))
    assert resp.stable and resp.at_rest


def test_screen_of_given_blends(modal):
    """screen(pairs=...) screens blends; the single pairs are Section 5's three."""
    assert [p.signed_input for p in screen(modal).feasible] == ["delta", "-f2", "-f3"]
    verdicts = screen(modal, pairs=[({"f2": 1.0, "f3": 0.25}, "alpha2"),
                                    ({"f2": 1.0, "f3": 1.0}, "alpha2"), ("f1", "alpha1")])
    assert [v.feasible for v in verdicts] == [True, False, False]
    assert verdicts[0].signed_input == "f2=-1,f3=-0.25"
    assert verdicts[2].input == "f1" and verdicts[2].signed_input == "f1"
    with pytest.raises(segrocket.ArgumentTypeError, match="pairs"):
        screen(modal, pairs=("f1", "alpha1"))


def test_blend_of_an_infeasible_pair_names_the_blend(vega):
    with pytest.raises(SignConditionError, match=r"pair \(f2=1,f3=1, alpha2\)"):
        rocket_chain(vega, {"f2": 1.0, "f3": 1.0}, "alpha2")


def test_saturated_blend_limits_every_input(vega):
    """With a blend, each input's saturation bounds its own share of the command."""
    resp = simulate(vega, {"f2": -1.0, "f3": -0.25}, "alpha2", r=0.01,
                    saturation={"f2": 2e5, "f3": 2e4}, t_end=5.0)
    assert set(resp.actuators) == {"f2", "f3", "f0", "f_r"}
    assert np.abs(resp.actuators["f2"]).max() <= 2e5 * (1 + 1e-12)
    assert np.abs(resp.actuators["f3"]).max() <= 2e4 * (1 + 1e-12)
    np.testing.assert_allclose(resp.actuators["f3"], 0.25 * resp.actuators["f2"], rtol=1e-12)


def test_linear_loop_without_limits_equals_the_integrated_one_for_a_blend(vega):
    """Exact blocked response (step_response) vs DOP853 integration of the same blended loop
    (saturation far above the forces: the integrated path, same linear plant)."""
    blend = ({"delta": 1.0, "f3": 0.3}, {"alpha1": 0.5, "alpha3": 0.5})
    exact = simulate(vega, *blend, t_end=8.0)
    integrated = simulate(vega, *blend, t_end=8.0, saturation={"delta": 1e6, "f3": 1e12})
    for y in vega.outputs:
        np.testing.assert_allclose(np.interp(integrated.t, exact.t, exact.y[y]),
                                   integrated.y[y], atol=2e-6)


# --- feasibility ----------------------------------------------------------------------------

def test_feasible_blend_agrees_with_single_pairs(vega):
    """One actuator and one sensor: the verdict is the single pair's (Section 5)."""
    verdicts = screen(modal_form(vega))
    for p in verdicts:
        found = feasible_blend(vega, inputs=[p.input], outputs=[p.output])
        assert found.feasible == p.feasible, (p.input, p.output)
        if found.feasible:
            assert found.sign == p.sign


def test_feasible_blend_example_is_certified_and_its_margin_is_its_products(vega):
    found = feasible_blend(vega, inputs=["f2", "f3"], outputs="alpha2")
    assert found.feasible and found.patterns
    chain = rocket_chain(vega, found.signed_input, found.output)     # a real chain
    assert chain.sign == found.sign and chain.signed_input == found.signed_input
    products = found.products
    assert found.margin == pytest.approx(products.min() / products.max(), rel=1e-12)
    assert "margin" in repr(found)


@pytest.mark.slow
def test_feasible_blend_margin_is_the_best_on_a_dense_grid(vega):
    """For two actuators and one sensor the best margin over all blends is found by a dense
    scan of the angle (independent of the linear programs)."""
    found = feasible_blend(vega, inputs=["f2", "f3"], outputs="alpha2")
    scan = blend_map(vega, ["f2", "f3"], ["alpha2"], n_angles=20000)
    assert scan.margin.max() <= found.margin * (1 + 1e-6)
    assert scan.margin.max() >= found.margin * (1 - 1e-3)


def test_infeasible_blend_is_confirmed_by_random_search(vega):
    """f2 alone with alpha1 and alpha3 blended: no pattern in common; 20000 random sensor
    blends confirm that no product vector has one sign."""
    found = feasible_blend(vega, inputs="f2", outputs=["alpha1", "alpha3"])
    assert not found.feasible and "none in common" in found.reason
    modal = modal_form(vega)
    b = modal.b[:, 2]
    rng = np.random.default_rng(1)
    v = rng.standard_normal((20000, 2))
    c = v @ modal.c[[0, 2], :]
    p = b[None, :] * c
    assert not np.any(np.all(p > 0, axis=1) | np.all(p < 0, axis=1))


def test_every_actuator_and_sensor_reach_margin_one(vega):
    """Three thrusters span the three modes, so the products can be made equal (margin 1)."""
    found = feasible_blend(vega, inputs=["f1", "f2", "f3"], outputs="alpha2")
    assert found.feasible and found.margin == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_full_rank_shortcut_agrees_with_the_linear_programs(seed):
    """A side of full row rank attains every sign pattern: the shortcut (w = B^+ sigma) gives
    the same set as the depth-first linear programs, on random 5 x 6 and 6 x 6 matrices."""
    from segrocket.core._blend import _patterns
    rng = np.random.default_rng(seed)
    for shape in ((5, 6), (6, 6), (4, 3)):   # the last is rank deficient: no shortcut
        G = rng.standard_normal(shape)
        G /= np.linalg.norm(G, axis=1)[:, None]
        fast, slow = _patterns(G), _patterns(G, shortcut=False)
        assert set(fast) == set(slow)
        assert len(fast) == (2 ** (shape[0] - 1) if shape[0] <= shape[1] else len(slow))
        for pattern, (t, x) in fast.items():
            sigma = np.array([1.0 if ch == "+" else -1.0 for ch in pattern])
            assert np.all(sigma * (G @ x) >= t * (1 - 1e-9)) and t > 0


def test_feasible_blend_refuses_too_many_modes():
    big = modal_form(np.eye(20), np.diag(np.arange(20.0)), np.ones((20, 1)), np.ones((1, 20)))
    with pytest.raises(segrocket.OptionError, match="max_modes = 16"):
        feasible_blend(big)
    assert feasible_blend(big, max_modes=20).feasible   # b = c = 1: every product is 1


def test_blend_map_ends_are_the_single_pairs(vega):
    """phi = 0 is f2 alone, phi = 90 deg is f3 alone: their verdicts are the single pairs'."""
    m = blend_map(vega, ["f2", "f3"], ["alpha2", "alpha3"], n_angles=4)
    assert m.angles.tolist() == [0.0, 45.0, 90.0, 135.0]
    single = screen(modal_form(vega))
    assert (m.margin[0, 0] > 0) == single.get("f2", "alpha2").feasible
    assert (m.margin[1, 2] > 0) == single.get("f3", "alpha3").feasible
    assert m.sign[0, 0] == single.get("f2", "alpha2").sign
    assert "feasible for phi" in repr(m)


# --- the sensor-delay margin ----------------------------------------------------------------

@pytest.mark.parametrize("pair", [("delta", "alpha1"), ("-f3", "alpha3")])
def test_sensor_delay_margin_is_where_the_delayed_loop_loses_stability(vega, pair):
    """delay_margin("sensor") against close_loop(sensor_delay=...) (its own Padé assembly):
    stable at 0.99 times it, unstable at 1.01 times it."""
    chain = rocket_chain(vega, *pair)
    loop = close_loop(rocket_plant(vega, chain), wbc(chain))
    margin = loop.delay_margin("sensor")
    assert 0 < margin < 0.05
    for factor, stable in ((0.99, True), (1.01, False)):
        delayed = close_loop(rocket_plant(vega, chain), wbc(chain), sensor_delay=factor * margin)
        assert analyse(delayed, 1.0).stable is stable
    assert loop.delay_margin("actuator") == pytest.approx(loop.margins()["delay_margin"])


def test_max_modes_32_refused_before_enumerating():
    """32 modes, every actuator and sensor (full rank): 2^31 sign patterns would be
    attainable (Cover's count sum_(k < 32) C(31, k)); refused up front, in little memory."""
    import resource
    import time
    rocket = segrocket.rocket_matrices(32, segrocket.beam_parameters(
        32, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))
    start = time.perf_counter()
    with pytest.raises(segrocket.OptionError,
                       match=r"up to 2147483648 sign patterns \(max_modes = 32\)"):
        feasible_blend(rocket, max_modes=32)
    assert time.perf_counter() - start < 5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < 2 * 1024**2  # KiB: 2 GB
