"""``segrocket.Servo``: the second-order gimbal servo and first-order lag as a loop's actuator.

References: the second-order servo ``w^2 / (s^2 + 2 zeta w s + w^2)`` (Franklin, Powell &
Emami-Naeini, *Feedback Control of Dynamic Systems*, ch. 3); the WBC loop broken at the
actuator, ``L = -(K_x G + K_f) S`` (the controller's two input channels, the plant ``G`` from
the applied force to the sensor), rebuilt here from its parts with python-control and its
margins taken by ``control.stability_margins``; the time-stepped loop (DOP853) against the
exact linear response under limits that never act.
"""

import numpy as np
import pytest

import segrocket
from segrocket import ArgumentTypeError, Servo, TuningError


@pytest.fixture(scope="module")
def parts():
    vega = segrocket.derive(3).numeric()
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    return vega, segrocket.rocket_plant(vega, chain), segrocket.wbc(chain)


def test_first_order_servo_is_the_actuator_lag(parts):
    _, plant, ctrl = parts
    lag = segrocket.close_loop(plant, ctrl, actuator_lag=0.005)
    servo = segrocket.close_loop(plant, ctrl, actuator=Servo(200.0, None))
    np.testing.assert_array_equal(servo.A, lag.A)
    assert servo.margins() == lag.margins() and servo.state_names == lag.state_names


def test_second_order_servo_margins_agree_with_python_control(parts):
    """Gain and phase margins of the loop with a 400 rad/s, 0.7 servo against the loop
    rebuilt from its parts in python-control, to 1e-8 relative."""
    control = pytest.importorskip("control")
    _, plant, ctrl = parts
    servo = Servo(400.0, 0.7)
    loop = segrocket.close_loop(plant, ctrl, actuator=servo)
    assert loop.n_actuator_states == 2 and loop.state_names[-2:] == ("f0", "f0_dot")
    n = plant.n
    Minv = np.linalg.inv(plant.M)
    Ap = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ plant.K, -Minv @ plant.damping]])
    G = control.ss(Ap, np.concatenate([np.zeros(n), Minv @ plant.b])[:, None],
                   np.concatenate([plant.c, np.zeros(n)])[None, :], 0.0)
    Kx = control.ss(ctrl.A, ctrl.B[:, :1], ctrl.C, ctrl.D[:, :1])
    Kf = control.ss(ctrl.A, ctrl.B[:, 1:2], ctrl.C, ctrl.D[:, 1:2])
    w, z = servo.bandwidth, servo.damping
    S = control.tf([w * w], [1.0, 2 * z * w, w * w])
    gm, pm, _, wpc, wgc, _ = control.stability_margins(-(Kx * G + Kf) * S)
    m = loop.margins()
    assert m["gain_margin"] == pytest.approx(gm, rel=1e-8)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-8)
    assert m["gain_crossover"] == pytest.approx(wgc, rel=1e-8)
    assert m["phase_crossover"] == pytest.approx(wpc, rel=1e-8)
    # a slow servo (its phase lag beyond the delay margin) destabilises the loop
    slow = segrocket.close_loop(plant, ctrl, actuator=Servo(30.0, 0.7))
    assert np.linalg.eigvals(slow.A).real.max() > 0


def test_exact_and_time_stepped_servo_loops_agree(parts):
    """The exact response with the servo against the time-stepped loop whose limits never
    act: the same actuator histories to 1e-5 of their peaks (linear interpolation between
    the exact samples)."""
    vega = parts[0]
    exact = segrocket.simulate(vega, "delta", "alpha1", actuator=Servo(400.0, 0.7), t_end=6.0)
    stepped = segrocket.simulate(vega, "delta", "alpha1", t_end=6.0, actuator=Servo(
        400.0, 0.7, position_limit=1e9, rate_limit=1e12))
    assert exact.plant == "linear" and stepped.plant == "linear, saturated"
    for key, values in stepped.actuators.items():
        ours = np.interp(stepped.t, exact.t, exact.actuators[key])
        assert np.abs(ours - values).max() <= 1e-5 * np.abs(values).max(), key
    ours = np.interp(stepped.t, exact.t, exact.y["alpha1"])
    assert np.abs(ours - stepped.y["alpha1"]).max() <= 1e-6


def test_servo_limits_hold_in_the_time_stepped_loop(parts):
    """|delta| <= 0.1 rad and |delta'| <= 0.5 rad/s along the response (the rate from the
    samples by central differences, bounded by the largest slope between them)."""
    vega = parts[0]
    servo = Servo(200.0, 0.7, position_limit=0.1, rate_limit=0.5)
    resp = segrocket.simulate(vega, "delta", "alpha1", actuator=servo, r=0.05, t_end=2.0)
    assert resp.plant == "linear, saturated"
    assert resp.actuator_peaks["delta"] <= 0.1 * (1 + 1e-12)
    assert resp.actuator_peak_rates["delta"] <= 0.5 * (1 + 1e-6)
    assert resp.actuator_peaks["f_r"] > 0.1          # the command asks for more


def test_bad_servos_are_refused(parts):
    vega, plant, ctrl = parts
    with pytest.raises(TuningError, match="Servo bandwidth must be positive"):
        Servo(-1.0, 0.7)
    with pytest.raises(TuningError, match="Servo damping"):
        Servo(10.0, 0.0)
    with pytest.raises(TuningError, match="give the actuator model once"):
        segrocket.close_loop(plant, ctrl, actuator=Servo(10.0, 0.7), actuator_lag=0.01)
    with pytest.raises(ArgumentTypeError, match=r"actuator must be a segrocket\.Servo"):
        segrocket.close_loop(plant, ctrl, actuator=0.01)
    with pytest.raises(TuningError, match="give it once"):
        segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.1},
                           actuator=Servo(400.0, 0.7, position_limit=0.2))
    assert Servo(50.0, 0.7).to_dict() == {"bandwidth": 50.0, "damping": 0.7,
                                          "position_limit": None, "rate_limit": None}
