"""python-control interop: named state-space exports, open loops and margins.

python-control is an independent implementation of everything checked here: its step
response (``forced_response``), its ``interconnect`` of named signals, its ``feedback`` and
its ``stability_margins`` (polynomial method) are compared with segrocket's own.
"""

import subprocess
import sys

import numpy as np
import pytest

import segrocket

control = pytest.importorskip("control")

PAIRS = [("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3")]  # the paper's loops


def _outputs(result, sys_):
    """``{name: samples}`` of a python-control step response of a single-input system."""
    y = np.asarray(result.outputs).reshape(len(sys_.output_labels), -1)
    return dict(zip(sys_.output_labels, y, strict=True))


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
@pytest.mark.parametrize("options", [{}, {"sensor_delay": 0.002}, {"actuator_lag": 0.005}],
                         ids=["ideal", "delay", "lag"])
def test_step_response_of_the_exported_loop_equals_ours(vega, pair, options):
    """``control.step_response(resp.loop.to_control(), T=resp.t)``
    equals ``resp.y`` to 1e-9 for every output, by name."""
    resp = segrocket.simulate(vega, *pair, **options)
    sys_ = resp.loop.to_control()
    assert isinstance(sys_, control.StateSpace)
    theirs = _outputs(control.step_response(sys_, T=resp.t), sys_)
    assert set(theirs) == set(resp.y)
    for name, y in resp.y.items():
        assert np.abs(theirs[name] - y).max() < 1e-9, name


def test_step_response_with_another_step_size(vega):
    resp = segrocket.simulate(vega, "delta", "alpha1", r=0.25)
    sys_ = resp.loop.to_control()
    theirs = _outputs(control.step_response(sys_, T=resp.t), sys_)
    assert np.abs(0.25 * theirs["alpha2"] - resp.y["alpha2"]).max() < 1e-9


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_interconnect_of_rocket_and_controller_is_close_loop(vega, pair):
    """The WBC loop assembled by ``control.interconnect`` from the exported rocket and
    controller (signals connected by name) is ``close_loop(rocket_plant(...))``: same state
    matrices (same state order), same step responses to 1e-9."""
    chain = segrocket.rocket_chain(vega, *pair)
    ctrl = segrocket.wbc(chain)
    j = chain.input
    actuator = control.ss([], [], [], [[1.0]], inputs="f_r", outputs="f0", name="actuator")
    gimbal = control.ss([], [], [], [[float(chain.sign)]], inputs="f0", outputs=j,
                        name="sign")  # the rocket input is sign * f0 (Eq. 31)
    sensor = control.ss([], [], [], [[1.0]], inputs=chain.output, outputs="x1", name="sensor")
    outputs = list(vega.outputs)
    loop = control.interconnect(
        [vega.to_control(), ctrl.to_control(), actuator, gimbal, sensor], inputs="r",
        outputs=outputs, ignore_inputs=[u for u in vega.inputs if u != j])
    ours = segrocket.close_loop(segrocket.rocket_plant(vega, chain), ctrl)
    assert loop.nstates == ours.n_states
    scale = np.abs(ours.A).max()
    assert np.abs(loop.A - ours.A).max() <= 1e-12 * scale
    assert np.abs(loop.B[:, 0] - ours.B).max() <= 1e-12 * np.abs(ours.B).max()
    resp = segrocket.step_response(ours)
    theirs = _outputs(control.step_response(loop, T=resp.t), loop)
    for name in outputs:
        assert np.abs(theirs[name] - resp.y[name]).max() < 1e-9, name


def test_interconnect_of_chain_and_controller_is_close_loop(vega):
    chain = segrocket.rocket_chain(vega, "-f2", "alpha2")
    ctrl = segrocket.wbc(chain)
    loop = control.interconnect(
        [chain.to_control(), ctrl.to_control()], inputs="r", outputs=["x1", "x2", "x3"],
        connections=[["chain.f0", "wbc.f_r"], ["wbc.f0", "wbc.f_r"], ["wbc.x1", "chain.x1"]])
    ours = segrocket.close_loop(segrocket.chain_plant(chain), ctrl)
    assert np.abs(loop.A - ours.A).max() <= 1e-12 * np.abs(ours.A).max()
    # the plant export gives the same loop with the rocket's reported outputs
    plant = segrocket.rocket_plant(vega, chain).to_control()
    assert plant.output_labels == ["alpha1", "alpha2", "alpha3", "x1", "x2", "x3"]
    assert plant.state_labels[:3] == ["theta", "phi1", "phi2"]


def test_open_loop_closes_to_the_loop_for_every_actuator_and_sensor(vega):
    """``control.feedback(L, 1)`` (negative unity feedback) is the closed loop: the sign
    convention of :meth:`ClosedLoop.open_loop`."""
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    plant, ctrl = segrocket.rocket_plant(vega, chain), segrocket.wbc(chain)
    for options in ({}, {"actuator_lag": 0.004}, {"sensor_delay": 0.003},
                    {"actuator_lag": 0.004, "sensor_delay": 0.003}):
        loop = segrocket.close_loop(plant, ctrl, **options)
        L = loop.open_loop()
        assert L.input_labels == ["u"] and L.output_labels == ["y"]
        assert L.state_labels == list(loop.state_names)
        closed = control.feedback(L, 1)
        assert np.abs(closed.A - loop.A).max() <= 1e-12 * np.abs(loop.A).max(), options


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
@pytest.mark.parametrize("options", [{}, {"sensor_delay": 0.002}], ids=["ideal", "delay"])
def test_margins_agree_with_python_control(vega, pair, options):
    """Our margins against python-control's polynomial method."""
    chain = segrocket.rocket_chain(vega, *pair)
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                **options)
    ours = loop.margins()
    # python-control's polynomial method evaluates the degree-2n polynomials of L(jw)L(-jw)
    # and overflows (harmlessly, here) at the Pade frequencies of the delay loop
    with np.errstate(over="ignore"):
        gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(loop.open_loop())
    assert ours["gain_margin"] == pytest.approx(gm, rel=1e-7)
    assert ours["phase_crossover"] == pytest.approx(wpc, rel=1e-7)
    assert ours["phase_margin"] == pytest.approx(pm, rel=1e-7)
    assert ours["gain_crossover"] == pytest.approx(wgc, rel=1e-7)
    assert ours["delay_margin"] == pytest.approx(np.radians(pm) / wgc, rel=1e-7)
    assert ours["lower_gain_margin"] == 0.0


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_margins_are_where_the_closed_loop_loses_stability(vega, pair):
    """Independent of both margin computations: python-control's feedback of k L is stable
    just below the gain margin and unstable just above; the same for the delay margin with
    python-control's own Padé approximant of the delay (order 10)."""
    chain = segrocket.rocket_chain(vega, *pair)
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain))
    m = loop.margins()
    L = loop.open_loop()

    def growth(sys_):
        poles = sys_.poles()
        poles = poles[np.argsort(np.abs(poles))][1:]  # without the structural zero
        return poles.real.max()

    for k, sign in ((1 - 1e-4, -1), (1 + 1e-4, 1)):
        assert np.sign(growth(control.feedback(m["gain_margin"] * k * L, 1))) == sign
        num, den = control.pade(m["delay_margin"] * k, 10)
        assert np.sign(growth(control.feedback(control.tf2ss(num, den) * L, 1))) == sign
    assert growth(control.feedback(0.01 * L, 1)) < 0  # no lower gain margin


def test_margins_of_an_unstable_loop_are_refused(vega):
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                sensor_delay=0.012)
    with pytest.raises(segrocket.TuningError, match="closed loop is unstable"):
        loop.margins()


def test_rocket_and_modal_exports_are_the_same_system(vega):
    """The physical and the modal realisations have the same frequency response."""
    rocket = vega.to_control()
    modal = segrocket.modal_form(vega).to_control()
    assert rocket.input_labels == ["delta", "f1", "f2", "f3"] == modal.input_labels
    assert rocket.output_labels == ["alpha1", "alpha2", "alpha3"] == modal.output_labels
    assert rocket.state_labels == ["theta", "phi1", "phi2", "theta_dot", "phi1_dot", "phi2_dot"]
    for s in (0.3j, 2.0 + 5.0j, 40.0j):
        a, b = rocket(s), modal(s)
        assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max()


def test_chain_export_matches_its_transfer(vega):
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    sys_ = chain.to_control()
    s = np.array([0.5j, 3.0 + 1.0j])
    ours = chain.transfer(s)
    theirs = np.array([sys_(v)[0, 0] for v in s])
    assert np.allclose(theirs, ours, rtol=1e-12)


def test_nonlinear_responses_have_no_loop(vega):
    resp = segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.5}, t_end=2.0)
    assert resp.loop is None
    assert segrocket.simulate(vega, "delta", "alpha1").loop is not None


def test_missing_python_control_is_a_clear_import_error(vega, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # `import control` now fails
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.chain_plant(chain), segrocket.wbc(chain))
    for call in (vega.to_control, chain.to_control, loop.to_control, loop.open_loop,
                 segrocket.wbc(chain).to_control, segrocket.modal_form(vega).to_control):
        with pytest.raises(ImportError, match=r"pip install 'segrocket\[control\]'"):
            call()
    assert loop.margins()["gain_margin"] > 1  # margins need no python-control


@pytest.mark.subprocess
def test_python_control_is_imported_only_by_the_exports():
    code = ("import sys, segrocket\n"
            "v = segrocket.derive(3).numeric()\n"
            "r = segrocket.simulate(v, 'delta', 'alpha1')\n"
            "r.loop.margins()\n"
            "assert 'control' not in sys.modules, 'imported too early'\n"
            "r.loop.to_control()\n"
            "print('control' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "True"
