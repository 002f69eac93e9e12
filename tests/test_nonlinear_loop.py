"""WBC designed on the linear model, closed around the nonlinear rocket and actuator limits."""

import numpy as np
import pytest

import segrocket
from segrocket import derive_nonlinear, simulate, step_response

T_END = 10.0


@pytest.fixture(scope="module")
def models(vega):
    return vega, derive_nonlinear(3).numeric()


def _exact_linear(vega, pair, r, like):
    """The exact (matrix exponential) linear response on the same time grid."""
    chain = segrocket.rocket_chain(vega, *pair)
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain))
    return step_response(loop, r, t_end=float(like.t[-1]), n_samples=like.t.size)


def _deviation(resp, linear, r):
    return max(np.abs(resp.y[a] - linear.y[a]).max() for a in ("alpha1", "alpha2", "alpha3")) / r


@pytest.mark.parametrize("pair", [("delta", "alpha1"),
                                  pytest.param(("-f3", "alpha3"), marks=pytest.mark.slow)])
def test_tiny_step_equals_the_exact_linear_response(models, pair):
    """A 1e-4 rad step on the nonlinear plant, normalised, equals the exact
    linear response to 1e-6 (the nonlinear terms are O(r^2) relative, the integrator's
    rtol 1e-9)."""
    vega, plant = models
    resp = simulate(vega, *pair, r=1e-4, plant=plant, t_end=T_END)
    linear = _exact_linear(vega, pair, 1e-4, resp)
    assert resp.plant == "nonlinear"
    assert _deviation(resp, linear, 1e-4) <= 1e-6


@pytest.mark.slow
def test_deviation_grows_as_step_squared(models):
    """The normalised nonlinear - linear deviation grows ~100x per decade of step (cubic
    absolute deviation: the mirror-symmetric plant has no quadratic terms). A ~10x per decade
    growth would need quadratic terms; the symmetry (tests/test_nonlinear.py) rules that out."""
    vega, plant = models
    devs = []
    for r in (1e-3, 1e-2, 1e-1):
        resp = simulate(vega, "delta", "alpha1", r=r, plant=plant, t_end=T_END)
        devs.append(_deviation(resp, _exact_linear(vega, ("delta", "alpha1"), r, resp), r))
    ratios = np.array(devs[1:]) / np.array(devs[:-1])
    assert np.all((ratios > 80) & (ratios < 120)), (devs, ratios)


@pytest.mark.slow
def test_small_step_reaches_the_target_and_settles_like_the_linear_design(models):
    vega, plant = models
    resp = simulate(vega, "delta", "alpha1", r=1e-3, plant=plant, t_end=40.0)
    linear = simulate(vega, "delta", "alpha1")
    assert resp.at_rest and resp.stable
    for a in ("alpha1", "alpha2", "alpha3"):
        assert abs(resp.final[a] / 1e-3 - 1) < 1e-5
        assert resp.settling_time[a] == pytest.approx(linear.settling_time[a], abs=1e-2)


@pytest.mark.parametrize("pair, limit", [
    pytest.param(("delta", "alpha1"), {"delta": 0.1}, marks=pytest.mark.slow),
    pytest.param(("-f3", "alpha3"), {"f3": 2.3e5}, marks=pytest.mark.slow)])
def test_saturated_manoeuvre_respects_the_limits(models, pair, limit):
    """0.5 rad step with the actuator limited: no NaN, the physical input never exceeds its
    limit, the rocket still reaches the target and comes to rest."""
    vega, plant = models
    resp = simulate(vega, *pair, r=0.5, plant=plant, saturation=limit, t_end=30.0)
    name, bound = next(iter(limit.items()))
    history = resp.actuators[("-" if pair[0].startswith("-") else "") + name]
    assert np.all(np.isfinite(history)) and all(np.all(np.isfinite(v)) for v in resp.y.values())
    assert np.abs(history).max() <= bound * (1 + 1e-12)
    assert np.abs(history).max() == pytest.approx(bound)  # it did saturate
    assert resp.at_rest and abs(resp.final["alpha3"] / 0.5 - 1) < 1e-3


@pytest.mark.slow
def test_rate_limited_gimbal(models):
    """Gimbal with a 5 ms lag, +-0.1 rad and a 1 rad/s slew limit: the applied gimbal angle
    never moves faster than the limit (sampled history) and the loop still comes to rest.
    (With a 20 ms lag the linear loop itself is unstable.)"""
    vega, plant = models
    resp = simulate(vega, "delta", "alpha1", r=0.2, plant=plant, actuator_lag=0.005,
                    saturation={"delta": 0.1}, rate_limit={"delta": 1.0}, t_end=20.0)
    delta = resp.actuators["delta"]
    rate = np.diff(delta) / np.diff(resp.t)
    assert np.abs(rate).max() <= 1.0 * (1 + 1e-6)
    assert np.abs(delta).max() <= 0.1 * (1 + 1e-12)
    assert resp.at_rest


def test_linear_plant_with_saturation_only(models):
    vega, _ = models
    resp = simulate(vega, "delta", "alpha1", r=0.5, saturation={"delta": 0.1}, t_end=20.0)
    assert resp.plant == "linear, saturated"
    assert np.abs(resp.actuators["delta"]).max() <= 0.1 * (1 + 1e-12)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"saturation": {"gimbal": 0.1}}, segrocket.NameLookupError, "unknown input 'gimbal'"),
    ({"saturation": {"delta": -0.1}}, segrocket.TuningError, r"saturation\['delta'\] must be"),
    ({"saturation": 0.1}, segrocket.TuningError, "saturation must map input names"),
    ({"rate_limit": {"delta": 1.0}}, segrocket.TuningError, "needs an actuator with dynamics"),
    ({"sensor_delay": 0.001, "saturation": {"delta": 0.1}}, segrocket.TuningError,
     "sensor_delay is supported for the exact linear response only"),
    ({"saturation": {"delta": 0.1}, "t_end": -1.0}, segrocket.TuningError, "t_end must be"),
])
def test_bad_nonlinear_simulation_arguments(models, kwargs, error, match):
    vega, _ = models
    with pytest.raises(error, match=match):
        simulate(vega, "delta", "alpha1", **kwargs)


def test_plant_of_another_size_is_refused(models):
    vega, _ = models
    with pytest.raises(segrocket.ShapeError, match="plant has 2 segments"):
        simulate(vega, "delta", "alpha1", plant=derive_nonlinear(2).numeric())
    with pytest.raises(segrocket.ArgumentTypeError, match="plant must be a"):
        simulate(vega, "delta", "alpha1", plant=segrocket.modal_form(vega))


@pytest.mark.slow
def test_nonlinear_cli(capsys):
    from segrocket.app._cli import main
    argv = ["simulate", "--input", "delta", "--output", "alpha1", "--nonlinear", "--step", "0.5",
            "--saturate", "delta=0.1", "--t-end", "10", "--json"]
    assert main(argv) == 0
    import json
    data = json.loads(capsys.readouterr().out)
    assert data["plant"] == "nonlinear" and data["peak_input"]["delta"] <= 0.1 + 1e-12
    assert main(["simulate", "--input", "delta", "--output", "alpha1", "--saturate", "delta"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err
