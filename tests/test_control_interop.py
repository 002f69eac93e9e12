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
from segrocket._control import velocity_names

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
        L = loop.open_loop(minimal=False)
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


# --- end to end: minimal exports, every python-control analysis, segrocket's own metrics ---

#: The loops of the acceptance: the three paper pairs (Fig. 4), a blended sensor
#: (test_blend) and a loop with a sensor delay and an actuator lag.
LOOPS = {"delta,alpha1": (("delta", "alpha1"), {}),
         "-f2,alpha2": (("-f2", "alpha2"), {}),
         "-f3,alpha3": (("-f3", "alpha3"), {}),
         "blend": (("delta", {"alpha1": 3.0, "alpha3": 1.0}), {}),
         "delay+lag": (("delta", "alpha1"), {"sensor_delay": 0.002, "actuator_lag": 0.003})}


#: The paper's other two pairs run in the slow run (the analyses are the same code).
_SLOW_LOOPS = {"-f2,alpha2", "-f3,alpha3"}


@pytest.fixture(scope="module", params=[
    pytest.param(name, marks=pytest.mark.slow) if name in _SLOW_LOOPS else name
    for name in LOOPS])
def exported(request):
    """(name, step response, closed-loop export, open-loop export) of each acceptance loop."""
    vega = segrocket.derive(3).numeric()
    pair, options = LOOPS[request.param]
    resp = segrocket.simulate(vega, *pair, **options)
    return request.param, resp, resp.loop.to_control(), resp.loop.open_loop()


def _tf(A, B, C, D, s):
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


def _settling_time(sys_, resp, name):
    """python-control's settling time of one output on its own step response, with the
    sample interval that holds segrocket's answer resampled to 5e-7 s (by its
    ``forced_response`` from the state it reaches there)."""
    i = sys_.output_labels.index(name)
    k = int(np.searchsorted(resp.t, resp.settling_time[name]))
    coarse = control.step_response(sys_, T=resp.t, return_x=True)
    t0, t1 = resp.t[k - 1], resp.t[k]
    fine_t = np.linspace(0.0, t1 - t0, int(np.ceil((t1 - t0) / 5e-7)) + 1)
    states = np.asarray(coarse.states).reshape(sys_.nstates, -1)
    fine = control.forced_response(sys_, T=fine_t, U=np.ones_like(fine_t), X0=states[:, k - 1])
    y_coarse = np.asarray(coarse.outputs).reshape(sys_.noutputs, -1)[i]
    y_fine = np.asarray(fine.outputs).reshape(sys_.noutputs, -1)[i]
    y = np.concatenate([y_coarse[:k - 1], y_fine, y_coarse[k + 1:]])
    t = np.concatenate([resp.t[:k - 1], t0 + fine_t, resp.t[k + 1:]])
    return control.step_info(y, T=t, yfinal=resp.final[name])["SettlingTime"]


def test_exports_are_minimal_and_have_the_same_transfer_function(exported):
    """The removed state is a structural zero mode: its left null vector ``w`` of the full
    ``A`` (``w^T A = 0``, rebuilt here from the kept and removed states) has ``w^T B = 0``
    to rounding (PBH test, Chen, Linear System Theory and Design, Thm. 6.01), and the
    transfer functions of the full and minimal realisations agree to 1e-10 on a grid."""
    _name, resp, sys_, L = exported
    loop = resp.loop
    for full, small in ((loop.to_control(minimal=False), sys_),
                        (loop.open_loop(minimal=False), L)):
        assert small.nstates == full.nstates - 1
        plant = [f"plant{i + 1}" for i in range(2 * loop.plant.n)]
        removed = set(full.state_labels) - set(small.state_labels) - set(velocity_names(
            loop.plant.coordinates)) if small is L else set(full.state_labels) - set(
            small.state_labels)
        assert len(removed) == 1
        if small is L:  # the plant in its Schur coordinates, the other states by name
            assert [s for s in L.state_labels if s.startswith("plant")] == plant
        # the conserved quantity: in the left null space of A's plant and controller rows
        # (SVD), the direction B cannot reach
        n0 = 2 * loop.plant.n + 4
        u, s, _vt = np.linalg.svd(full.A[:n0])
        null = u[:, s <= 1e-10 * s[0]]
        w = null @ np.linalg.svd(null.T @ full.B[:n0])[0][:, -1]
        assert np.abs(w @ full.A[:n0]).max() <= 1e-12 * np.abs(full.A).max()
        assert abs(w @ full.B[:n0, 0]) <= 1e-12 * np.abs(full.B).max()
        assert abs(w[full.state_labels.index(removed.pop())]) > 0.1 * np.abs(w).max()
        for omega in np.concatenate([np.logspace(-2, 3, 60), [0.37, 11.0]]):
            if np.min(np.abs(np.linalg.eigvals(full.A) - 1j * omega)) < 1e-6:
                continue
            a = _tf(full.A, full.B, full.C, full.D, 1j * omega)
            b = _tf(small.A, small.B, small.C, small.D, 1j * omega)
            assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max(), omega
    # the closed-loop export is stable: nothing left at 0
    assert np.linalg.eigvals(sys_.A).real.max() < 0


def test_python_control_analyses_agree_with_segrocket(exported):
    """``dcgain``, ``step_info``, ``stability_margins``, ``bode_plot`` on
    the exports (warnings are errors) against segrocket's final values, settling times
    (located between samples) and margins (its own crossover search), to 1e-6."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _name, resp, sys_, L = exported
    loop = resp.loop
    dc = np.asarray(control.dcgain(sys_)).ravel()
    for i, out in enumerate(sys_.output_labels):
        assert dc[i] == pytest.approx(resp.final[out], abs=1e-6)
    info = control.step_info(sys_, T=resp.t)
    for i, out in enumerate(sys_.output_labels):
        theirs = info[i][0]
        assert theirs["SteadyStateValue"] == pytest.approx(resp.final[out], abs=1e-6)
    for out in (resp.sensor, loop.names[-1]):
        assert _settling_time(sys_, resp, out) == pytest.approx(resp.settling_time[out],
                                                               abs=1e-6), out
    with np.errstate(over="ignore"):
        gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(L)
    m = loop.margins()
    assert gm == pytest.approx(m["gain_margin"], rel=1e-6)
    assert pm == pytest.approx(m["phase_margin"], rel=1e-6)
    assert wpc == pytest.approx(m["phase_crossover"], rel=1e-6)
    assert wgc == pytest.approx(m["gain_crossover"], rel=1e-6)
    control.bode_plot(L, omega=np.logspace(-1, 3, 200))
    plt.close("all")


def test_open_loop_poles_on_the_axis_are_exact(exported):
    """The open loop's poles on the imaginary axis are the plant's: the rigid double pole
    at 0 and ``+-i sqrt(lambda)`` for the eigenvalues 674/11 and 5244/17 of ``M^-1 K``
    (Table 1 parameters, /work/shared/paper/NOTES.md), with real parts exactly 0 in
    ``numpy.linalg.eigvals`` (python-control's ``poles``), and the rest in the open left
    half plane."""
    _name, _resp, _sys, L = exported
    poles = L.poles()
    axis = poles[np.abs(poles.real) < 1e-6]
    assert np.all(axis.real == 0.0)
    expected = np.sqrt([674 / 11, 5244 / 17])
    assert np.sort(axis.imag) == pytest.approx(
        np.concatenate([-expected[::-1], [0.0, 0.0], expected]), rel=1e-12, abs=1e-12)
    assert poles[np.abs(poles.real) >= 1e-6].real.max() < 0


def test_nyquist_plot_counts_no_encirclement(exported):
    """``nyquist_plot`` of the open loop warns of nothing (warnings are errors here) and
    counts what the Nyquist criterion (Nyquist, Bell Syst. Tech. J. 11, 1932) requires of
    a loop that is stable with no open-loop pole in the right half plane: no
    encirclement of -1. (The closed-loop export is no loop gain: its channels under unity
    feedback are not this loop.)"""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _name, resp, _sys, L = exported
    lam = np.asarray(resp.eigenvalues)
    assert lam[np.argsort(np.abs(lam))][resp.structural_zeros:].real.max() < 0  # stable
    cplt = control.nyquist_plot(L)
    assert control.nyquist_response(L).count == 0
    assert cplt.lines.size
    plt.close("all")


def test_damped_open_loop_has_exact_rigid_poles_and_the_same_transfer(vega):
    """With joint dashpots only the rigid double pole stays on the axis: exactly at 0 in
    the export, and the export's transfer function is the physical realisation's (a
    direct solve of ``(s I - A) x = B`` on the full matrices) to 1e-10."""
    damped = segrocket.rocket_matrices(3, {**vega.params, "c": 1e6})
    loop = segrocket.simulate(damped, "delta", "alpha1", sensor_delay=0.002).loop
    L, full = loop.open_loop(), loop.open_loop(minimal=False)
    poles = L.poles()
    assert np.sum(poles.real == 0.0) == 2 and np.all(poles[poles.real != 0].real < 0)
    assert np.abs(poles[poles.real == 0.0]).max() == 0.0
    for omega in (0.3, 2.0, 9.0, 40.0):
        a = _tf(full.A, full.B, full.C, full.D, 1j * omega)
        b = _tf(L.A, L.B, L.C, L.D, 1j * omega)
        assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max()
    assert control.nyquist_response(L).count == 0


def test_interconnect_of_the_open_loop_is_the_closed_loop(exported):
    """``control.interconnect`` of the minimal open loop with a summing junction ``u = d
    - y`` has the closed-loop poles (the eigenvalues of the full loop but its structural
    zero) and, from ``d``, the step response python-control's ``feedback`` gives."""
    _name, resp, sys_, L = exported
    junction = control.summing_junction(inputs=["d", "-y"], output="u", name="junction")
    closed = control.interconnect([L, junction], inputs="d", outputs="y")
    theirs = np.sort_complex(closed.poles())
    lam = np.asarray(resp.eigenvalues)
    ours = np.sort_complex(lam[np.argsort(np.abs(lam))][resp.structural_zeros:])
    assert theirs.shape == ours.shape
    assert np.abs(theirs - ours).max() <= 1e-6 * np.abs(ours).max()
    fb = control.feedback(L, 1)
    t = resp.t[:400]
    a = control.step_response(closed, T=t).outputs
    b = control.step_response(fb, T=t).outputs
    assert np.abs(np.asarray(a) - np.asarray(b)).max() <= 1e-9 * np.abs(b).max()
    assert np.sort_complex(sys_.poles()) == pytest.approx(ours, rel=1e-6)


def test_frequency_response_agrees_with_python_control(exported):
    """:meth:`ClosedLoop.frequency_response` (Schur form) against python-control's
    ``frequency_response`` of the exports, closed and open, to 1e-10 relative."""
    _name, resp, sys_, L = exported
    omega = np.logspace(-1.5, 3, 80)
    ours = resp.loop.frequency_response(omega)
    theirs = control.frequency_response(sys_, omega)
    values = np.asarray(theirs.complex).reshape(sys_.noutputs, -1)
    assert ours.values.shape == (len(resp.loop.names), omega.size)
    assert ours.outputs == resp.loop.names and ours.input == "r"
    assert np.abs(ours.values - values).max() <= 1e-10 * np.abs(values).max()
    big = np.abs(values).max()
    assert np.abs(ours.magnitude - np.abs(values)).max() <= 1e-10 * big
    assert np.abs(ours.magnitude * np.exp(1j * ours.phase) - values).max() <= 1e-10 * big
    opened = resp.loop.frequency_response(omega, at="actuator")
    lvals = np.asarray(control.frequency_response(L, omega).complex).ravel()
    assert opened.outputs == ("y",) and opened.input == "u"
    # the delay loop's open loop spans 1e-5..1e4 over the grid; python-control's dense
    # solve and the balanced Schur form differ by ~1e-8 of the largest value there
    tol = 1e-10 if resp.loop.sensor_delay == 0 else 1e-7
    assert np.abs(opened.values[0] - lvals).max() <= tol * np.abs(lvals).max()
    # DC: the final values
    dc = resp.loop.frequency_response(0.0)
    for i, out in enumerate(dc.outputs):
        assert dc.values[i, 0].real == pytest.approx(resp.final[out], abs=1e-9)


def test_frequency_response_result_is_immutable_and_displayed(vega):
    loop = segrocket.simulate(vega, "delta", "alpha1").loop
    fr = loop.frequency_response([0.5, 1.0, 2.0])
    with pytest.raises(ValueError):
        fr.values[0, 0] = 0
    with pytest.raises(ValueError):
        fr.omega[0] = 0
    with pytest.raises(AttributeError):
        fr.omega = np.zeros(3)
    assert "FrequencyResponse(3 frequencies" in repr(fr)
    assert "<table" in fr._repr_html_()
    d = fr.to_dict()
    assert d["omega"] == [0.5, 1.0, 2.0]
    assert d["real"]["x1"] == fr["x1"].real.tolist()
    with pytest.raises(segrocket.NameLookupError):
        fr["alpha9"]


@pytest.mark.parametrize(("omega", "error", "match"), [
    ("fast", segrocket.ArgumentTypeError, "omega"),
    ([[1.0]], segrocket.ShapeError, "omega must be 1-D"),
    ([], segrocket.ShapeError, "omega must not be empty"),
    ([1.0, np.nan], segrocket.DataError, "omega must be finite"),
])
def test_frequency_response_refuses_bad_frequencies(vega, omega, error, match):
    loop = segrocket.simulate(vega, "delta", "alpha1").loop
    with pytest.raises(error, match=match):
        loop.frequency_response(omega)


def test_frequency_response_refuses_a_pole_on_the_axis(vega):
    """The open loop has the plant's rigid modes at 0 and undamped flexible modes."""
    loop = segrocket.simulate(vega, "delta", "alpha1").loop
    with pytest.raises(segrocket.ParameterError, match="omega = 0 rad/s is a pole"):
        loop.frequency_response([1.0, 0.0], at="actuator")
    with pytest.raises(segrocket.OptionError, match="at"):
        loop.frequency_response(1.0, at="sensor")
