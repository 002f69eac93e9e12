"""optimise_blend: never worse than the best single pair, exactly re-simulated, reproducible,
and clear errors.

Each search costs seconds: the default run keeps one small settling search (and the progress
messages of another); the other objectives, options and budgets are slow-marked.
"""

import math

import numpy as np
import pytest

import segrocket
from segrocket import OptionError, SignConditionError, derive, optimise_blend, simulate
from segrocket.app._optimise import uniformity

SMALL = {"maxiter": 2, "popsize": 3}
PART = {"inputs": ["delta", "f3"], "outputs": ["alpha1", "alpha3"]}


def _slowest(resp, rocket):
    return max(resp.settling_time[y] for y in rocket.outputs)


def _best_single(vega, inputs, outputs):
    """Brute force over the single pairs through the public simulate (independent of the
    optimiser's own bookkeeping)."""
    best = math.inf
    for u in inputs:
        for y in outputs:
            try:
                best = min(best, _slowest(simulate(vega, u, y), vega))
            except SignConditionError:
                continue
    return best


@pytest.fixture(scope="module")
def messages():
    """The progress messages of the :func:`settling` search."""
    return []


@pytest.fixture(scope="module")
def settling(vega, messages):
    return optimise_blend(vega, **PART, **SMALL, progress=messages.append)


def test_settling_optimum_is_never_worse_than_the_best_single_pair(vega, settling):
    """Every attitude settles no later than with the best single pair of the search space
    (on the paper's rocket, Section 5: (delta, alpha1) and (-f3, alpha3) are feasible there)."""
    single = _best_single(vega, PART["inputs"], PART["outputs"])
    assert settling.single[2] == single
    assert settling.settling_time <= single
    assert settling.value == settling.settling_time


def test_reported_blend_resimulates_exactly_through_simulate(vega, settling):
    """The reported mappings, passed back to simulate, give the same number."""
    again = simulate(vega, dict(settling.input), dict(settling.output))
    assert _slowest(again, vega) == settling.settling_time
    text = simulate(vega, settling.signed_input, dict(settling.output))  # the signed spelling
    assert _slowest(text, vega) == pytest.approx(settling.settling_time, rel=1e-9)


@pytest.mark.slow
def test_same_seed_same_result_and_another_seed_runs(vega):
    a = optimise_blend(vega, seed=3, **PART, **SMALL)
    b = optimise_blend(vega, seed=3, **PART, **SMALL)
    assert dict(a.input) == dict(b.input) and dict(a.output) == dict(b.output)
    assert a.settling_time == b.settling_time and a.evaluations == b.evaluations


@pytest.mark.slow
def test_uniformity_objective(vega):
    best = optimise_blend(vega, objective="uniformity", **PART, **SMALL)
    assert best.value == uniformity(best.chain) <= best.single[2]


def test_uniformity_measure():
    """0 for a uniform chain, ln(2)/2 for springs alternating k, 2k."""
    uniform = segrocket.equivalent_chain(*_chain_data([1.0] * 4, [1.0] * 3))
    assert uniformity(uniform) == pytest.approx(0.0, abs=1e-7)
    alternating = segrocket.equivalent_chain(*_chain_data([1.0] * 3, [1.0, 2.0]))
    assert uniformity(alternating) == pytest.approx(math.log(2) / 2, rel=1e-7)


def _chain_data(masses, springs):
    """(eigenvalues, b, c) of a free-free chain driven and sensed at mass 1."""
    k = np.concatenate([[0.0], springs, [0.0]])
    K = np.diag(k[:-1] + k[1:]) - np.diag(springs, 1) - np.diag(springs, -1)
    Mh = np.diag(1 / np.sqrt(masses))
    lam, U = np.linalg.eigh(Mh @ K @ Mh)
    lam[0] = 0.0
    x1 = U[0] / math.sqrt(masses[0])
    return lam, x1, x1


@pytest.mark.slow
def test_robustness_objective_maximises_the_sensor_delay_margin(vega):
    best = optimise_blend(vega, objective="robustness", **PART, **SMALL)
    assert best.value == best.delay_margin >= best.single[2] > 0
    chain = segrocket.rocket_chain(vega, dict(best.input), dict(best.output))
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain))
    assert loop.delay_margin("sensor") == best.delay_margin


@pytest.mark.slow
def test_tuning_is_searched_and_used(vega):
    best = optimise_blend(vega, inputs=["delta"], outputs=["alpha1"], tune=True, **SMALL)
    assert best.omega is not None and best.omega > 0
    again = simulate(vega, dict(best.input), dict(best.output), omega=best.omega)
    assert _slowest(again, vega) == best.settling_time <= best.single[2]


@pytest.mark.slow
def test_positions_are_searched_and_the_model_rebuilt(vega):
    """positions=True: the thrusters' s in [0, 1] are searched; the result's rocket is
    rocket_matrices with those s, and the blend re-simulates exactly on it."""
    best = optimise_blend(vega, inputs=["f2", "f3"], outputs=["alpha2", "alpha3"],
                          positions=True, **SMALL)
    assert set(best.positions) == {"f2", "f3"}
    assert all(0.0 <= s <= 1.0 for s in best.positions.values())
    s = best.rocket.params["s"]
    assert s[0] == 1.0 and (s[1], s[2]) == (best.positions["f2"], best.positions["f3"])
    rebuilt = segrocket.rocket_matrices(3, dict(best.rocket.params))
    assert np.array_equal(rebuilt.B, best.rocket.B)
    again = simulate(best.rocket, dict(best.input), dict(best.output))
    assert _slowest(again, vega) == best.settling_time <= best.single[2]
    assert np.array_equal(best.rocket.M, segrocket.rocket_matrices(3, dict(vega.params)).M)


@pytest.mark.slow
def test_overshoot_limit(vega):
    """With sensor alpha2 the settling optimum swings alpha1, alpha3 far beyond the reference
    (beyond 40 %); max_overshoot = 40 keeps every attitude within that limit."""
    free = optimise_blend(vega, outputs=["alpha2"], **SMALL)
    limited = optimise_blend(vega, outputs=["alpha2"], max_overshoot=40.0, **SMALL)
    assert max(free.response.overshoot[y] for y in vega.outputs) > 40.0
    assert max(limited.response.overshoot[y] for y in vega.outputs) <= 40.0
    with pytest.raises(segrocket.TuningError, match="max_overshoot = 0"):
        optimise_blend(vega, inputs=["delta"], outputs=["alpha1"], max_overshoot=0.0, **SMALL)


@pytest.mark.slow
def test_negative_sensor_weights_only_on_request(vega):
    plain = optimise_blend(vega, **PART, **SMALL)
    assert all(v >= 0 for v in plain.output.values())
    signed = optimise_blend(vega, negative_outputs=True, **PART, **SMALL)
    assert signed.settling_time <= signed.single[2]


def test_progress_messages(settling, messages):
    assert messages and all(m.startswith("best settling") for m in messages)


@pytest.mark.parametrize("kwargs, error, words", [
    ({"objective": "fast"}, OptionError, "objective"),
    ({"maxiter": 0}, OptionError, "maxiter must be an integer >= 1"),
    ({"seed": -1}, OptionError, "seed"),
    ({"popsize": 2.5}, OptionError, "popsize"),
    ({"max_overshoot": -1.0}, OptionError, "max_overshoot"),
    ({"max_settling": 0.0}, OptionError, "max_settling"),
    ({"tune": "yes"}, segrocket.ArgumentTypeError, "tune"),
    ({"negative_outputs": 1}, segrocket.ArgumentTypeError, "negative_outputs"),
    ({"positions": True, "inputs": ["delta"]}, OptionError, "needs thrusters"),
    ({"inputs": ["f9"]}, segrocket.NameLookupError, "f9"),
    ({"positions": ["delta"]}, segrocket.DataError, "not a blended thruster"),
    ({"inputs": ["f1"], "outputs": ["alpha1"]}, SignConditionError, "no blend"),
])
def test_bad_arguments(vega, kwargs, error, words):
    with pytest.raises(error, match=words):
        optimise_blend(vega, **{**SMALL, **kwargs})


def test_positions_need_the_rockets_parameters(vega):
    bare = segrocket.NumericRocket(vega.M, vega.K, vega.B, vega.C, vega.coordinates,
                                   vega.inputs, vega.outputs)
    with pytest.raises(segrocket.ArgumentTypeError, match="carry its parameters"):
        optimise_blend(bare, positions=True, **SMALL)


def test_rocket_must_be_numeric():
    with pytest.raises(segrocket.ArgumentTypeError, match="NumericRocket"):
        optimise_blend(derive(3))


@pytest.mark.slow
def test_default_search_on_the_paper_rocket(vega):
    """The default budget (the README's study): strictly better than the best single pair."""
    best = optimise_blend(vega)
    assert best.settling_time < 0.8 * best.single[2]
    assert _slowest(simulate(vega, dict(best.input), dict(best.output)), vega) == \
        best.settling_time
