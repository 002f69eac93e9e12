"""Reference shaping (SmoothStep): the binomial filter's step, the shaped loop against
python-control's own series connection, and the actuator demand it bounds."""

import numpy as np
import pytest
import scipy.linalg

import segrocket
from segrocket import ArgumentTypeError, SmoothStep, TuningError


def test_smooth_step_is_the_binomial_filters_step():
    """P(n, t / tau) (Abramowitz and Stegun 6.5.1) equals the step response of n equal
    lags computed by expm, and reaches 0.98 at the duration."""
    shape = SmoothStep(2.0, order=4)
    A, b, c = shape.matrices()
    for t in (0.1, 0.7, 2.0, 5.0):
        aug = np.zeros((5, 5))
        aug[:4, :4], aug[:4, 4] = A, b
        state = scipy.linalg.expm(aug * t)[:4, 4]
        assert c @ state == pytest.approx(float(shape.value(t)), rel=1e-12)
    assert float(shape.value(2.0)) == pytest.approx(0.98, rel=1e-12)
    assert float(shape.value(-1.0)) == 0.0


@pytest.fixture(scope="module")
def launcher():
    """The 30 m vehicle in 10 segments, damped (the launcher study's vehicle)."""
    beam = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
    return segrocket.rocket_matrices(10, {**segrocket.beam_parameters(10, **beam),
                                          "zeta": 0.005})


def test_shaped_response_equals_python_controls_series_connection(vega):
    """The shaped step response of the Vega (delta, alpha1) loop at the samples equals
    python-control's step response of the filter in series with the exported loop."""
    control = pytest.importorskip("control")
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain))
    shape = SmoothStep(0.5)
    resp = segrocket.step_response(loop, 0.1, t_end=4.0, n_samples=4001, shaping=shape)
    A, b, c = shape.matrices()
    exported = loop.to_control(minimal=False)
    series = control.series(control.ss(A, b[:, None], c[None, :], 0.0), exported)
    ref = control.step_response(series, T=resp.t)
    names = list(exported.output_labels)       # the series keeps the loop's output order
    for name in ("alpha1", "alpha3"):
        y = 0.1 * np.asarray(ref.outputs)[names.index(name)]
        assert np.abs(resp.y[name] - y).max() <= 1e-9 * 0.1


def test_shaping_keeps_the_loop_and_its_final_values(vega):
    plain = segrocket.simulate(vega, "delta", "alpha1")
    shaped = segrocket.simulate(vega, "delta", "alpha1", shaping=SmoothStep(1.0))
    assert shaped.final == plain.final
    np.testing.assert_array_equal(shaped.eigenvalues, plain.eigenvalues)
    assert shaped.t[-1] == pytest.approx(plain.t[-1] + 2.0)
    assert shaped.actuators["f_r"][0] == 0.0 and plain.actuators["f_r"][0] != 0.0


def test_shaped_step_keeps_the_gimbal_within_its_limits(launcher):
    """The shaping requirement: a 0.05 rad step of the 30 m vehicle with the paper's tuning asks
    for a gimbal jump beyond 0.1 rad; shaped over 1 s it keeps |delta| <= 0.1 rad and
    |delta'| <= 0.5 rad/s (the launcher study's servo limits) without saturating."""
    plain = segrocket.simulate(launcher, "delta", "alpha1", r=0.05)
    shaped = segrocket.simulate(launcher, "delta", "alpha1", r=0.05, shaping=SmoothStep(1.0))
    assert plain.actuator_peaks["delta"] > 0.1
    assert shaped.actuator_peaks["delta"] <= 0.1
    assert shaped.actuator_peak_rates["delta"] <= 0.5
    assert shaped.stable and shaped.at_rest


@pytest.mark.parametrize("make, error, match", [
    (lambda: SmoothStep(0.0), TuningError, "SmoothStep duration must be positive"),
    (lambda: SmoothStep(1.0, order=9), TuningError, "SmoothStep order must be"),
    (lambda: SmoothStep(float("inf")), TuningError, "SmoothStep duration must be finite"),
])
def test_bad_shapes_are_refused(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_shaping_is_for_the_exact_linear_step(vega):
    with pytest.raises(ArgumentTypeError, match="shaping must be a SmoothStep"):
        segrocket.simulate(vega, "delta", "alpha1", shaping=1.0)
    with pytest.raises(TuningError, match="give the shaped step as a signal"):
        segrocket.simulate(vega, "delta", "alpha1", shaping=SmoothStep(1.0),
                           saturation={"delta": 0.1})
