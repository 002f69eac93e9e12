"""WBC tuned on margins (tune_wbc): requirements met on the truth model, the search's
result checked by independent closed loops, refusals that state the best reachable."""

import math

import numpy as np
import pytest

from segrocket import (
    TuningError,
    WBCDesign,
    close_loop,
    derive,
    rocket_chain,
    rocket_plant,
    simulate,
    tune_wbc,
    wbc,
)


@pytest.fixture(scope="module")
def vega():
    return derive(3).numeric()


@pytest.mark.parametrize("kwargs, match", [
    ({"gain_margin": 0.5}, "gain_margin must be a factor >= 1"),
    ({"gain_margin": math.nan}, "gain_margin must be finite"),
    ({"phase_margin": 180.0}, r"phase_margin must be in \[0, 180\)"),
    ({"phase_margin": -1.0}, r"phase_margin must be in \[0, 180\)"),
    ({"delay_margin": -1e-3}, "delay_margin must be >= 0"),
    ({"actuator": -0.1}, "actuator must be >= 0"),
    ({"actuator": "servo"}, "actuator must be a"),
])
def test_requirements_are_checked_before_the_search(vega, kwargs, match):
    with pytest.raises(TuningError, match=match):
        tune_wbc(vega, "delta", "alpha1", **kwargs)


@pytest.mark.slow
def test_vega_design_meets_the_margins_it_was_asked_for(vega):
    """The paper's tuning of (delta, alpha1) keeps about 12 deg of phase (checked here);
    asked for 20 deg and a gain margin of 2, tune_wbc returns a tuning that
    keeps them, and its loop, margins and settling time are those of an independent
    closed loop at that tuning."""
    chain = rocket_chain(vega, "delta", "alpha1")
    paper = close_loop(rocket_plant(vega, chain), wbc(chain)).margins()
    assert paper["phase_margin"] < 20.0
    design = tune_wbc(vega, "delta", "alpha1", phase_margin=20.0)
    assert isinstance(design, WBCDesign)
    assert design.margins["gain_margin"] >= 2.0 and design.margins["phase_margin"] >= 20.0
    again = close_loop(rocket_plant(vega, chain), wbc(chain, omega=design.omega,
                                                       k0=design.k0)).margins()
    for key in ("gain_margin", "phase_margin", "delay_margin"):
        assert again[key] == pytest.approx(design.margins[key], rel=1e-9)
    flown = simulate(vega, "delta", "alpha1", omega=design.omega, k0=design.k0)
    slowest = max(flown.settling_time[name] for name in vega.outputs)
    assert slowest == pytest.approx(design.settling_time, rel=1e-9)
    # the search's neighbours of the result are slower or miss a margin
    for factor in (2 ** (1 / 32), 2 ** (-1 / 32)):
        loop = close_loop(rocket_plant(vega, chain), wbc(chain, omega=design.omega * factor,
                                                          k0=design.k0))
        m = loop.margins()
        meets = m["gain_margin"] >= 2.0 and m["phase_margin"] >= 20.0
        settle = max(simulate(vega, "delta", "alpha1", omega=design.omega * factor,
                              k0=design.k0).settling_time[name] for name in vega.outputs)
        assert not meets or settle >= design.settling_time * (1 - 1e-9)
    assert "WBCDesign" in repr(design) and "<table" in design._repr_html_()


@pytest.mark.slow
def test_unreachable_margins_are_refused_with_the_best_reached(vega):
    with pytest.raises(TuningError, match=r"no tuning visited meets the margins; the best "
                                          r"reached .* delay_margin 0\.0\d+ s "
                                          r"\(required 1; at omega = "):
        tune_wbc(vega, "delta", "alpha1", delay_margin=1.0)


@pytest.mark.slow
def test_surrogate_search_is_verified_on_the_truth_model():
    """On a 16-segment truth model the search runs on its low modes; the returned design's
    margins are the truth model's own (recomputed here) and meet the requirements."""
    from segrocket import beam_parameters, rocket_matrices
    beam = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
    design_model = rocket_matrices(6, {**beam_parameters(6, **beam), "zeta": 0.005})
    truth = rocket_matrices(16, {**beam_parameters(16, **beam), "zeta": 0.005})
    design = tune_wbc(design_model, "delta", "alpha1", plant=truth, modes=2,
                      phase_margin=30.0)
    chain = rocket_chain(design_model, "delta", "alpha1", modes=2)
    loop = close_loop(rocket_plant(truth, chain), wbc(chain, omega=design.omega, k0=design.k0))
    m = loop.margins()
    assert m["phase_margin"] >= 30.0 and m["gain_margin"] >= 2.0
    np.testing.assert_allclose(m["phase_margin"], design.margins["phase_margin"], rtol=1e-9)
    assert design.loop.plant.n == truth.n_segments


@pytest.mark.slow
def test_a_slow_servo_grows_the_grid_to_the_stable_tunings():
    """With a 50 rad/s gimbal servo no tuning of the 7 x 7 grid (1/16..4 times the paper's
    omega and k0) of the 5-segment 30 m vehicle meets gain margin 1.5 and phase margin 30 deg
    (checked here loop by loop: unstable by its eigenvalues, or short of a margin); the search
    grows toward slow filters and soft springs and returns a design below the grid whose
    margins, recomputed on its own loop, meet the requirements."""
    from segrocket import Servo, beam_parameters, rocket_matrices
    beam = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
    rocket = rocket_matrices(5, {**beam_parameters(5, **beam), "zeta": 0.005})
    servo = Servo(50.0, 0.7)
    chain = rocket_chain(rocket, "delta", "alpha1", modes=2)
    rule, plant = wbc(chain), rocket_plant(rocket, chain)
    for a in range(-4, 3):
        for b in range(-4, 3):
            loop = close_loop(plant, wbc(chain, omega=2.0 ** a * rule.omega,
                                         k0=2.0 ** b * rule.k0), actuator=servo)
            if np.linalg.eigvals(loop.A).real.max() > 1e-9:
                continue
            m = loop.margins()
            assert m["gain_margin"] < 1.5 or abs(m["phase_margin"]) < 30.0
    design = tune_wbc(rocket, "delta", "alpha1", modes=2, actuator=servo, gain_margin=1.5)
    assert design.omega < rule.omega / 16 or design.k0 < rule.k0 / 16
    m = close_loop(plant, design.controller, actuator=servo).margins()
    assert m["gain_margin"] >= 1.5 and m["phase_margin"] >= 30.0
    assert design.response.stable and design.response.at_rest
