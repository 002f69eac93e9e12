"""Actuator histories of the exact linear step response: the commanded chain force ``f_r``
(the WBC controller's output) and the applied ``f0`` (after the actuator lag).

The reference is the controller itself integrated on its own by ``scipy.signal.lsim``
(first-order hold of its inputs), driven by the response's sensor reading and applied force:
its output must be the commanded history; with a lag ``tau``, ``tau f0' + f0 = f_r``.
"""

import numpy as np
import pytest
import scipy.signal

import segrocket


def _loop(lag):
    vega = segrocket.derive(3).numeric()
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    plant = segrocket.rocket_plant(vega, chain)
    return segrocket.close_loop(plant, segrocket.wbc(chain), actuator_lag=lag)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_linear_step_response_carries_the_commanded_and_applied_forces(lag):
    loop = _loop(lag)
    r = 0.1
    resp = segrocket.step_response(loop, r=r, t_end=8.0, n_samples=16001)
    f_r, f0 = resp.actuators["f_r"], resp.actuators["f0"]
    ctrl = loop.controller
    x1 = resp.y[resp.sensor]
    inputs = np.column_stack([x1, f0, np.full_like(x1, r)])
    _, out, _ = scipy.signal.lsim((ctrl.A, ctrl.B, ctrl.C, ctrl.D), inputs, resp.t)
    scale = np.abs(f_r).max()
    assert np.abs(out - f_r).max() <= 1e-5 * scale
    # the jump at t = 0+: the controller's feedthrough of r
    assert f_r[0] == pytest.approx(ctrl.D[0, 2] * r, rel=1e-12)
    if lag:
        rate = np.gradient(f0, resp.t)
        inner = slice(2, -2)
        assert np.abs((lag * rate + f0 - f_r)[inner]).max() <= 1e-4 * scale
        assert f0[0] == 0.0
    else:
        np.testing.assert_array_equal(f0, f_r)
    assert resp.actuator_peaks["f_r"] == np.abs(f_r).max()
    assert resp.actuator_peak_rates["f0"] == np.abs(np.gradient(f0, resp.t)).max()


@pytest.mark.parametrize("pair", [("delta", "alpha1"), ("-f3", "alpha3")])
def test_exact_and_time_stepped_loops_report_the_same_actuator_histories(pair):
    """``simulate``'s exact linear response against its time-stepped loop (DOP853, rtol 1e-9)
    under a limit that never acts: the same physical input (``sign f0``), commanded and
    applied histories, to 1e-6 of their peaks."""
    vega = segrocket.derive(3).numeric()
    name = pair[0].lstrip("-")
    exact = segrocket.simulate(vega, *pair, actuator_lag=0.02, t_end=6.0)
    stepped = segrocket.simulate(vega, *pair, actuator_lag=0.02, t_end=6.0,
                                 saturation={name: 1e12})
    assert stepped.plant == "linear, saturated" and exact.plant == "linear"
    assert list(exact.actuators) == list(stepped.actuators)
    for key, values in stepped.actuators.items():
        ours = np.interp(stepped.t, exact.t, exact.actuators[key])
        assert np.abs(ours - values).max() <= 1e-6 * np.abs(values).max(), key
    assert exact.actuator_peaks[pair[0]] == pytest.approx(
        np.abs(stepped.actuators[pair[0]]).max(), rel=1e-6)
