"""Forced and initial responses of closed loops (any input signal, disturbances, x0).

Checked against independent computations: python-control's ``forced_response`` (its own
first-order-hold propagation, on the exported loop and on loops that
``control.interconnect`` assembles from the exported rocket and controller), an adaptive
Runge-Kutta integration of the true sine (``solve_ivp``, DOP853 at rtol 1e-12) with
Richardson extrapolation of the hold's O(h^2) error, ``expm(A t) x0`` at single times, and
the exact step response.
"""

import json
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import segrocket
from segrocket import DataError, NameLookupError, ShapeError
from segrocket.wavecontrol._propagate import step_groups

control = pytest.importorskip("control")


def _loop(vega, pair=("delta", "alpha1"), **kwargs):
    chain = segrocket.rocket_chain(vega, *pair)
    return segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                **kwargs)


def _theirs(sys_, t, U, X0=0.0):
    """``{output name: samples}`` of ``control.forced_response``."""
    out = control.forced_response(sys_, T=t, U=U, X0=X0)
    y = np.asarray(out.outputs).reshape(len(sys_.output_labels), -1)
    return {name: y[i] for i, name in enumerate(sys_.output_labels)}


def _agree(ours, theirs, tol=1e-9):
    """Largest difference over the outputs, relative to the largest output (at least 1)."""
    scale = max(1.0, max(np.abs(v).max() for v in theirs.values()))
    worst = max(np.abs(ours.y[k] - theirs[k]).max() for k in theirs)
    assert worst <= tol * scale, worst


def _with_inputs(sys_, columns, names):
    """``sys_`` with the extra input columns (unnamed systems compare by position)."""
    B = np.column_stack([sys_.B, *columns])
    return control.ss(sys_.A, B, sys_.C, np.zeros((sys_.C.shape[0], B.shape[1])),
                      outputs=list(sys_.output_labels), inputs=["r", *names])


T = np.linspace(0.0, 12.0, 3001)  # > the blocked recursion's shortest run (256 steps)


def test_ramp_reference_agrees_with_python_control(vega):
    """A ramp of r (then held) on the exported minimal loop: control.forced_response to 1e-9."""
    loop = _loop(vega)
    r = np.clip(T / 2.0, 0.0, 1.0)
    ours = loop.forced_response(T, reference=r)
    _agree(ours, _theirs(loop.to_control(), T, r))
    assert np.array_equal(ours.inputs["r"], r)


def test_sine_reference_agrees_with_python_control_and_a_lagged_loop(vega):
    """A sine of r on a loop with an actuator lag (python-control's propagation)."""
    loop = _loop(vega, ("-f3", "alpha3"), actuator_lag=0.002)
    ours = loop.forced_response(T, reference=lambda t: 0.1 * np.sin(3.0 * t))
    _agree(ours, _theirs(loop.to_control(), T, 0.1 * np.sin(3.0 * T)))


def test_sine_reference_agrees_with_an_ode_integration(vega):
    """The true sine integrated by DOP853 (rtol 1e-12); the hold's O(h^2) error removed by
    Richardson extrapolation of the responses on ``h`` and ``h / 2`` (to 1e-9), and the
    coarse response itself within the hold's bound ``(w h)^2 / 8`` times the peak gain."""
    loop = _loop(vega)
    w = 2.0
    sol = solve_ivp(lambda s, z: loop.A @ z + loop.B * np.sin(w * s), (0.0, 5.0),
                    np.zeros(loop.n_states), method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    t1, t2 = np.linspace(0.0, 5.0, 2001), np.linspace(0.0, 5.0, 4001)
    y1 = loop.forced_response(t1, reference=lambda s: np.sin(w * s))
    y2 = loop.forced_response(t2, reference=lambda s: np.sin(w * s))
    exact = loop.Yz @ sol.sol(t1)
    for i, name in enumerate(loop.names):
        extrapolated = (4.0 * y2.y[name][::2] - y1.y[name]) / 3.0
        assert np.abs(extrapolated - exact[i]).max() < 1e-9, name
        hold = (w * (t1[1] - t1[0])) ** 2 / 8.0
        assert 0 < np.abs(y1.y[name] - exact[i]).max() < 4.0 * hold, name


def test_piecewise_linear_torque_agrees_with_python_control(vega):
    """A trapezoidal torque pulse on the top segment: the generalised force C_3^T tau
    (virtual work) built here from the rocket's M and C, on the full exported loop."""
    loop = _loop(vega)
    tau = np.interp(T, [0.0, 0.5, 1.0, 2.0, 2.5], [0.0, 0.0, 2e4, 2e4, 0.0])
    ours = loop.forced_response(T, disturbances={"torque_alpha3": tau})
    column = np.zeros(loop.n_states)
    column[3:6] = np.linalg.solve(vega.M, vega.C[2])
    sys_ = _with_inputs(loop.to_control(minimal=False), [column], ["tau"])
    _agree(ours, _theirs(sys_, T, np.vstack([0.0 * T, tau])))


def test_other_thruster_and_reference_agree_with_interconnect(vega):
    """Thruster f2 disturbing the (delta, alpha1) loop, with a ramp of r at once: the loop
    assembled by control.interconnect from the exported rocket (f2 left as an input)."""
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    ctrl = segrocket.wbc(chain)
    actuator = control.ss([], [], [], [[1.0]], inputs="f_r", outputs="delta", name="act")
    sensor = control.ss([], [], [], [[1.0]], inputs="alpha1", outputs="x1", name="sensor")
    fwd = control.ss([], [], [], [[1.0]], inputs="delta", outputs="f0", name="f0")
    sys_ = control.interconnect([vega.to_control(), ctrl.to_control(), actuator, sensor, fwd],
                                inputs=["r", "f2"], outputs=list(vega.outputs),
                                ignore_inputs=["f1", "f3"])
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), ctrl)
    f2 = np.interp(T, [0.0, 1.0, 3.0, 4.0], [0.0, 5e3, -5e3, 0.0])
    r = np.clip(T - 1.0, 0.0, 0.5)
    ours = loop.forced_response(T, reference=r, disturbances={"f2": f2})
    _agree(ours, _theirs(sys_, T, np.vstack([r, f2])))


def test_own_actuator_disturbance_is_at_its_command(vega):
    """On the (-f3, alpha3) loop a disturbance of f3 is the actuator command ``u = -d``
    (sign of Eq. 31), and ``u`` is added to the request: f0 = f_r + u, the force both the
    rocket and the controller see (control.interconnect with a summing actuator)."""
    chain = segrocket.rocket_chain(vega, "-f3", "alpha3")
    ctrl = segrocket.wbc(chain)
    actuator = control.ss([], [], [], [[1.0, 1.0]], inputs=["f_r", "u"], outputs="f0",
                          name="act")
    gimbal = control.ss([], [], [], [[-1.0]], inputs="f0", outputs="f3", name="sign")
    sensor = control.ss([], [], [], [[1.0]], inputs="alpha3", outputs="x1", name="sensor")
    sys_ = control.interconnect([vega.to_control(), ctrl.to_control(), actuator, gimbal,
                                 sensor], inputs=["r", "u"], outputs=list(vega.outputs),
                                ignore_inputs=["delta", "f1", "f2"])
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), ctrl)
    d = np.interp(T, [0.0, 0.2, 0.4, 5.0], [0.0, 1e4, 0.0, 0.0])
    by_u = loop.forced_response(T, disturbances={"u": d})
    _agree(by_u, _theirs(sys_, T, np.vstack([0.0 * T, d])))
    by_name = loop.forced_response(T, disturbances={"f3": -d})
    for name in loop.names:
        assert np.abs(by_name.y[name] - by_u.y[name]).max() <= 1e-12 * np.abs(
            by_u.y[name]).max()


def test_actuator_disturbance_passes_the_lag(vega):
    """With a lag, ``u`` enters at the lag's input: the open loop's input column (the
    exported open_loop), on the full exported closed loop."""
    loop = _loop(vega, actuator_lag=0.01)
    d = np.interp(T, [0.0, 0.1, 0.3], [0.0, 0.02, 0.0])
    ours = loop.forced_response(T, disturbances={"u": d})
    column = np.asarray(loop.open_loop(minimal=False).B)[:, 0]
    assert column[loop.state_names.index("f0")] == pytest.approx(100.0)
    sys_ = _with_inputs(loop.to_control(minimal=False), [column], ["u"])
    _agree(ours, _theirs(sys_, T, np.vstack([0.0 * T, d])))


def test_step_is_the_step_response(vega):
    """A constant reference is a step: the exact step response (zero-order hold), 1e-9."""
    for loop in (_loop(vega), _loop(vega, sensor_delay=0.003)):
        step = segrocket.step_response(loop, 0.2, t_end=8.0)
        ours = loop.forced_response(step.t, reference=0.2)
        for name in loop.names:
            assert np.abs(ours.y[name] - step.y[name]).max() < 1e-9 * 0.2, name


@pytest.mark.parametrize("x0", ["names", "vector"])
def test_initial_response_is_expm(vega, x0):
    """``Yz expm(A (t - t0)) x0`` at single times (scipy's expm, one per time), t0 != 0."""
    loop = _loop(vega)
    state = {"phi1": 2e-3, "theta_dot": -1e-3, "b0": 5e-4}
    vector = np.array([state.get(name, 0.0) for name in loop.state_names])
    t = np.linspace(1.0, 6.0, 501)
    resp = loop.initial_response(t, state if x0 == "names" else vector)
    assert np.array_equal(resp.x0, vector) and resp.inputs == {}
    for k in (0, 37, 250, 500):
        exact = loop.Yz @ (scipy.linalg.expm(loop.A * (t[k] - t[0])) @ vector)
        got = np.array([resp.y[name][k] for name in loop.names])
        assert np.abs(got - exact).max() < 1e-12, k


def test_initial_state_and_reference_superpose(vega):
    """forced(r, x0) = forced(r) + initial(x0) (linearity), on a short (sequential) grid."""
    loop = _loop(vega)
    t = np.linspace(0.0, 3.0, 120)
    x0 = {"phi2": 1e-3}
    both = loop.forced_response(t, reference=np.sin(t), x0=x0)
    a = loop.forced_response(t, reference=np.sin(t))
    b = loop.initial_response(t, x0)
    for name in loop.names:
        assert np.abs(both.y[name] - a.y[name] - b.y[name]).max() < 1e-14


def test_non_uniform_grid_groups_equal_steps(vega):
    """A piecewise-linear input on a grid of two step lengths (two runs of blocked
    propagation) gives, at its points, the same response as on a uniform fine grid
    holding them (both exact)."""
    loop = _loop(vega)
    coarse = np.unique(np.r_[np.linspace(0.0, 1.0, 1001), np.linspace(1.0, 8.0, 701)])
    fine = np.linspace(0.0, 8.0, 8001)
    assert step_groups(coarse)[0].size == 2 and step_groups(fine)[0].size == 1
    signal = [0.0, 0.5, 1.0, 4.0, 8.0], [0.0, 1.0, -0.5, 0.2, 0.2]
    a = loop.forced_response(coarse, reference=np.interp(coarse, *signal))
    b = loop.forced_response(fine, reference=np.interp(fine, *signal))
    at = np.rint(coarse / 0.001).astype(int)
    assert np.abs(fine[at] - coarse).max() < 1e-12
    for name in loop.names:
        assert np.abs(a.y[name] - b.y[name][at]).max() < 1e-12, name


def test_signals_as_functions_constants_and_samples(vega):
    """A function of the array t, a function of one time, and samples are one signal."""
    loop = _loop(vega)
    t = np.linspace(0.0, 2.0, 201)
    by_array = loop.forced_response(t, reference=lambda s: np.cos(s))
    by_time = loop.forced_response(t, reference=math.cos)
    by_samples = loop.forced_response(t, reference=np.cos(t))
    for other in (by_time, by_samples):
        assert all(np.array_equal(other.y[k], by_array.y[k]) for k in loop.names)
    const = loop.forced_response(t, reference=lambda s: 0.5)
    assert np.array_equal(const.inputs["r"], np.full(t.size, 0.5))


def test_result_is_immutable_and_round_trips(vega):
    pd = pytest.importorskip("pandas")
    loop = _loop(vega)
    t = np.linspace(0.0, 2.0, 51)
    resp = loop.forced_response(t, reference=1.0, disturbances={"torque_alpha2": 1e3},
                                x0={"phi1": 1e-4})
    with pytest.raises(ValueError):
        resp.y["alpha1"][0] = 1.0
    with pytest.raises(ValueError):
        resp.t[0] = 1.0
    with pytest.raises(AttributeError):
        resp.t = t
    frame = resp.to_pandas(inputs=True)
    assert isinstance(frame, pd.DataFrame)
    assert np.array_equal(frame.index.to_numpy(), t)
    assert all(np.array_equal(frame[k].to_numpy(), v) for k, v in resp.y.items())
    assert np.array_equal(frame["input:torque_alpha2"].to_numpy(),
                          resp.inputs["torque_alpha2"])
    data = json.loads(json.dumps(resp.to_dict()))
    assert data["y"]["alpha3"] == resp.y["alpha3"].tolist()
    assert data["x0"]["phi1"] == 1e-4 and data["sensor"] == "alpha1"
    peak = resp.peak["alpha3"]
    assert peak == np.abs(resp.y["alpha3"]).max()
    assert abs(resp.y["alpha3"][list(t).index(resp.peak_time["alpha3"])]) == peak
    assert "ForcedResponse(" in repr(resp) and "torque_alpha2" in resp._repr_html_()


def test_plant_inputs_are_the_rocket_columns(vega):
    """The rocket plant's disturbance inputs: B's columns, C_j^T for the torques, and the
    actuator as their combination (b = E @ weights)."""
    chain = segrocket.rocket_chain(vega, "-f3", "alpha3")
    plant = segrocket.rocket_plant(vega, chain)
    assert plant.inputs == ("delta", "f1", "f2", "f3", "torque_alpha1", "torque_alpha2",
                            "torque_alpha3")
    assert np.array_equal(plant.E[:, :4], vega.B) and np.array_equal(plant.E[:, 4:], vega.C.T)
    assert np.array_equal(plant.E @ plant.weights, plant.b)
    assert segrocket.chain_plant(chain).inputs == ()
    loop = segrocket.close_loop(segrocket.chain_plant(chain), segrocket.wbc(chain))
    assert loop.disturbance_names == ("u",)


def test_entry_validation_names_the_argument(vega, monkeypatch):
    loop = _loop(vega)
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(NameLookupError, match="torque_alpha3"):  # lists the valid names
        loop.forced_response(t, disturbances={"torque_alpha9": 1.0})
    with pytest.raises(NameLookupError, match="unknown state 'psi'"):
        loop.initial_response(t, {"psi": 1.0})
    with pytest.raises(DataError, match=r"strictly increasing; t\[1\]"):
        loop.forced_response([0.0, 1.0, 1.0, 2.0], reference=1.0)
    with pytest.raises(ShapeError, match="at least 2"):
        loop.forced_response([0.0], reference=1.0)
    with pytest.raises(ShapeError, match="reference must have length 11"):
        loop.forced_response(t, reference=np.ones(10))
    with pytest.raises(DataError, match="must be finite"):
        loop.forced_response(t, reference=lambda s: np.where(s > 0.5, np.nan, 0.0))
    with pytest.raises(DataError, match=r"disturbances\['u'\]: the function"):
        loop.forced_response(t, disturbances={"u": lambda s: "x"})
    with pytest.raises(segrocket.ArgumentTypeError, match="disturbances must map"):
        loop.forced_response(t, disturbances=[1.0])
    with pytest.raises(segrocket.ArgumentTypeError, match="reference must be a number"):
        loop.forced_response(t, reference="ramp")
    with pytest.raises(ShapeError, match=r"x0 .* must have length 10"):
        loop.forced_response(t, x0=np.zeros(9))
    with pytest.raises(DataError, match="finite"):
        loop.initial_response(t, {"theta": np.inf})
    with pytest.raises(segrocket.ArgumentTypeError, match="needs x0"):
        loop.initial_response(t, None)
    monkeypatch.setattr("segrocket._validation.MAX_WORK_BYTES", 1e3)
    with pytest.raises(DataError, match="forced response of 11 samples"):
        loop.forced_response(t, reference=1.0)


def _pl(points, values):
    """A piecewise-linear signal as a function of t (breakpoints on simulate's grid)."""
    return lambda t: np.interp(t, points, values)


SIGNALS = {"reference": _pl([0.0, 0.6, 3.0], [0.0, 0.02, 0.02]),
           "disturbances": {"f2": _pl([0.0, 0.6, 1.2], [0.0, 1e3, 0.0]),
                            "torque_alpha2": 2e3, "u": _pl([0.0, 3.0], [0.0, 3e-3])}}


def test_simulated_linear_loop_takes_the_same_signals(vega):
    """The integrated (saturated, limits never reached) linear loop driven by the signals
    as functions of t agrees with the exact forced response: DOP853 at rtol 1e-9."""
    exact = segrocket.simulate(vega, "delta", "alpha1", t_end=3.0, **SIGNALS)
    sim = segrocket.simulate(vega, "delta", "alpha1", t_end=3.0, saturation={"delta": 10.0},
                             **SIGNALS)
    assert exact.plant == "linear" and sim.plant == "linear, saturated"
    assert list(sim.inputs) == ["r", "f2", "torque_alpha2", "u"]
    assert all(np.array_equal(sim.inputs[k], exact.inputs[k]) for k in exact.inputs)
    for name in exact.y:
        assert np.abs(sim.y[name] - exact.y[name]).max() < 1e-7 * np.abs(exact.y[name]).max()
    # the actuator's force is the request plus the command disturbance u
    assert np.abs(sim.actuators["f0"] - sim.actuators["f_r"] - exact.inputs["u"]).max() < 1e-12


@pytest.mark.slow
def test_nonlinear_loop_takes_a_torque_like_the_linear_one(vega):
    """A small torque pulse on the nonlinear (Kane) rocket: the generalised force C_3^T tau
    gives the linear response to the integrator's accuracy (the angles stay ~1e-5 rad)."""
    pulse = {"torque_alpha3": _pl([0.0, 0.5, 1.0], [1e2, 1e2, 0.0])}
    nonlinear = segrocket.simulate(vega, "delta", "alpha1", plant=segrocket.derive_nonlinear(
        3).numeric(), disturbances=pulse, t_end=5.0)
    exact = segrocket.simulate(vega, "delta", "alpha1", disturbances=pulse, t_end=5.0)
    assert nonlinear.plant == "nonlinear"
    for name in exact.y:
        assert np.abs(nonlinear.y[name] - exact.y[name]).max() < 1e-7 * np.abs(
            exact.y[name]).max()


def test_simulated_signals_are_checked_at_the_entry(vega):
    with pytest.raises(segrocket.TuningError, match="either the step r"):
        segrocket.simulate(vega, "delta", "alpha1", r=0.5, reference=0.5)
    with pytest.raises(segrocket.ArgumentTypeError, match="a function of t"):
        segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.1},
                           reference=np.ones(2001))
    with pytest.raises(NameLookupError, match="torque_alpha1"):
        segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.1},
                           disturbances={"gust": 1.0})
    with pytest.raises(DataError, match="finite"):
        segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.1},
                           disturbances={"u": lambda t: np.inf})


@pytest.mark.slow
def test_signals_act_on_the_plant_of_a_finer_vehicle():
    """A 3-segment design flown on the nonlinear 6-segment description of the same vehicle:
    a torque on its top body and its thruster f4 (names of the plant, not of the design)
    give the exact response of its linear model to 1e-6 (the breakpoints on the grid; the
    attitudes stay ~1e-6 rad, so the nonlinear terms are far smaller)."""
    design = segrocket.segmented_rocket(3)
    fine = segrocket.segmented_rocket(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8})
    signals = {"torque_alpha6": _pl([0.0, 0.6], [1e2, 0.0]),
               "f4": _pl([0.0, 1.2, 2.4], [0.0, 10.0, 0.0])}
    nonlinear = segrocket.simulate(design.numeric(), "delta", "alpha1", plant=fine.nonlinear(),
                                   disturbances=signals, t_end=3.0)
    exact = segrocket.simulate(design.numeric(), "delta", "alpha1", plant=fine.numeric(),
                               disturbances=signals, t_end=3.0)
    assert nonlinear.plant == "nonlinear" and exact.plant == "linear"
    assert set(exact.y) == set(fine.numeric().outputs)
    for name in exact.y:
        assert np.abs(nonlinear.y[name] - exact.y[name]).max() < 1e-6 * np.abs(
            exact.y[name]).max()


def test_a_slosh_sensor_takes_no_torque():
    """Torques act on bodies: a slosh sensor (a pendulum angle) has none."""
    wet = segrocket.rocket_with_slosh(3, tanks=[{"segment": 1, "mass": 5e3, "at": 2.0,
                                                 "length": 1.2}])
    spec = wet.to_dict()
    spec["sensors"].append({"name": "s1", "slosh": "slosh1"})
    model = segrocket.Multibody.from_dict(spec).numeric()
    plant = segrocket.rocket_plant(model, segrocket.rocket_chain(model, "delta", "alpha1"))
    torques = [name for name in plant.inputs if name.startswith("torque_")]
    assert torques == ["torque_alpha1", "torque_alpha2", "torque_alpha3"]
    assert "s1" in model.outputs


def test_negligible_lag_and_delay_give_the_ideal_loop(vega):
    """A 1e-12 s lag and delay: their poles are ~1e12 times faster than the loop, so the
    response is the ideal loop's (within their O(|lambda| tau) effect); a 1 ms delay is not
    negligible, and a start on a delay state keeps the full loop."""
    t = np.linspace(0.0, 5.0, 501)
    signals = {"reference": np.sin(t), "disturbances": {"torque_alpha3": 1e3, "u": 1.0}}
    ideal = _loop(vega).forced_response(t, **signals)
    tiny = _loop(vega, actuator_lag=1e-12, sensor_delay=1e-12)
    fast = tiny.forced_response(t, **signals)
    for name in ideal.y:
        assert np.abs(fast.y[name] - ideal.y[name]).max() <= 1e-9 * np.abs(
            ideal.y[name]).max()
    slow = _loop(vega, sensor_delay=1e-3).forced_response(t, **signals)
    assert np.abs(slow.y["alpha1"] - ideal.y["alpha1"]).max() > 1e-4 * np.abs(
        ideal.y["alpha1"]).max()
    from segrocket.wavecontrol._forced import _propagated_loop
    assert _propagated_loop(tiny, np.zeros(tiny.n_states)) is tiny.dc_loop
    bent = np.zeros(tiny.n_states)
    bent[tiny.state_names.index("delay1")] = 1e-3
    assert _propagated_loop(tiny, bent) is tiny


def test_disturbances_by_station():
    """On a stacked rocket (6 segments of 5 m) an input can be named by station, as every
    signal can: the thruster nearest 21 m is f4 (at the top of segment 4, 20 m), the body
    holding 12.5 m is segment 3; the same signals by name give the same response."""
    fine = segrocket.segmented_rocket(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8})
    model = fine.numeric()
    chain = segrocket.rocket_chain(model, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(model, chain), segrocket.wbc(chain))
    t = np.linspace(0.0, 2.0, 201)
    by_station = loop.forced_response(t, disturbances={"f@21": 1e3, "torque@12.5": 1e2})
    by_name = loop.forced_response(t, disturbances={"f4": 1e3, "torque_alpha3": 1e2})
    assert list(by_station.inputs) == ["f4", "torque_alpha3"]
    assert all(np.array_equal(by_station.y[k], by_name.y[k]) for k in by_name.y)
    with pytest.raises(NameLookupError, match="length 30 m"):
        loop.forced_response(t, disturbances={"f@99": 1.0})
    with pytest.raises(NameLookupError, match="torque@<station in m>"):
        loop.forced_response(t, disturbances={"torque@top": 1.0})
    with pytest.raises(DataError, match="'f4' twice"):
        loop.forced_response(t, disturbances={"f4": 1.0, "f@20": 2.0})
