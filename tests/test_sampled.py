"""Sampled-data WBC loops: zero-order hold, one sample of computation delay, sampled margins.

The independent route of every check is python-control: the plant (with its actuator and
sensor delay) and the controller discretised by ``control.c2d(..., "zoh")`` (Franklin,
Powell and Workman, *Digital Control of Dynamic Systems*, 3rd ed., Sec. 4.3: the
zero-order-hold equivalent), the controller's command fed back through a one-sample delay
``z^-1`` (ibid., Sec. 6.3: computation delay), connected by ``control.interconnect``. The
plant's matrices are built here from ``M, K, D, b, c, Y`` of the mechanical plant, not from
the loop under test.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import segrocket
from segrocket import (
    ClosedLoop,
    Servo,
    SmoothStep,
    close_loop,
    derive,
    rocket_chain,
    rocket_plant,
    simulate,
    step_response,
    wbc,
)

control = pytest.importorskip("control")


@pytest.fixture(scope="module")
def parts():
    vega = derive(3).numeric()
    chain = rocket_chain(vega, "delta", "alpha1")
    return vega, rocket_plant(vega, chain), wbc(chain)


def _plant_ss(plant, servo=None, delay=0.0, sections=6):
    """Continuous ``u -> [x1 read, f0, Y q]`` of the plant behind the actuator, and the
    sensor's delay as ``sections`` cascaded [2/2] Padé approximants (``control.pade``)."""
    n = plant.n
    Minv = np.linalg.inv(plant.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Minv @ plant.K, -Minv @ plant.damping]])
    B = np.concatenate([np.zeros(n), Minv @ plant.b])[:, None]
    Cx = np.hstack([plant.c, np.zeros(n)])[None, :]
    Cy = np.hstack([plant.Y, np.zeros_like(plant.Y)])
    names = [f"y{i}" for i in range(plant.Y.shape[0])]
    body = control.ss(A, B, np.vstack([Cx, Cy]), np.zeros((1 + Cy.shape[0], 1)),
                      inputs=["f0"], outputs=["x1", *names], name="body")
    systems = [body]
    conn = []
    if servo is None:
        act = control.ss([], [], [], [[1.0]], inputs=["u"], outputs=["f0"], name="act")
    else:
        w, z = servo.bandwidth, servo.damping
        act = control.ss([[0.0, 1.0], [-w * w, -2 * z * w]], [[0.0], [w * w]], [[1.0, 0.0]],
                         [[0.0]], inputs=["u"], outputs=["f0"], name="act")
    systems.append(act)
    conn.append(["body.f0", "act.f0"])
    if delay:
        num, den = control.pade(delay / sections, 2)
        sec = control.tf2ss(control.tf(num, den))
        chainsys = sec
        for _ in range(sections - 1):
            chainsys = control.series(chainsys, sec)
        pad = control.ss(chainsys.A, chainsys.B, chainsys.C, chainsys.D, inputs=["x1"],
                         outputs=["x1m"], name="pade")
        systems.append(pad)
        conn.append(["pade.x1", "body.x1"])
        read = "pade.x1m"
    else:
        read = "body.x1"
    return control.interconnect(systems, connections=conn, inplist=["act.u"],
                                outlist=[read, "act.f0", *(f"body.{y}" for y in names)],
                                outputs=["x1m", "f0", *names], inputs=["u"], name="P")


def _renamed(sys, T, name):
    d = control.c2d(sys, T, "zoh")
    return control.ss(d.A, d.B, d.C, d.D, T, inputs=sys.input_labels,
                      outputs=sys.output_labels, name=name)


def _discrete(plant, ctrl, T, servo=None, delay=0.0, *, open_at=None):
    """The independent discrete loop: closed (input r, outputs the reported positions), or
    broken at the actuator (input u, output -f_r one sample later)."""
    P = _renamed(_plant_ss(plant, servo, delay), T, "P")
    K = _renamed(control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, inputs=["x1", "f0", "r"],
                            outputs=["fr"]), T, "K")
    Z = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], T, inputs=["fr"], outputs=["u"],
                   name="Z")
    names = [f"P.y{i}" for i in range(plant.Y.shape[0])]
    if open_at is None:
        return control.interconnect(
            [P, K, Z], connections=[["P.u", "Z.u"], ["K.x1", "P.x1m"], ["K.f0", "P.f0"],
                                    ["Z.fr", "K.fr"]], inplist=["K.r"], outlist=names, dt=T)
    L = control.interconnect([P, K, Z], connections=[["K.x1", "P.x1m"], ["K.f0", "P.f0"],
                                                     ["Z.fr", "K.fr"]],
                             inplist=["P.u"], outlist=["Z.u"], dt=T)
    return -L


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("servo, delay", [(None, 0.0), (Servo(300.0, 0.7), 0.0),
                                          (None, 0.002)])
def test_step_at_the_samples_is_the_zoh_loop_of_python_control(parts, servo, delay):
    """Franklin, Powell and Workman Sec. 4.3 / 6.3: the c2d(zoh) plant and controller with
    z^-1 in the loop; step_response at the sample instants agrees to 1e-9."""
    _vega, plant, ctrl = parts
    fs = 1000.0
    loop = close_loop(plant, ctrl, sample_rate=fs, actuator=servo, sensor_delay=delay)
    resp = step_response(loop, t_end=4.0)
    T = 1.0 / fs
    ks = np.arange(round(resp.t[-1] / T) + 1)
    p = (resp.t.size - 1) // (ks.size - 1)
    out = control.step_response(_discrete(plant, ctrl, T, servo, delay), T=ks * T)
    for i, name in enumerate(loop.names):
        assert np.abs(out.outputs[i].ravel() - resp.y[name][::p]).max() < 1e-9


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_between_samples_is_the_plant_flow_with_the_held_command(parts):
    """Between t_k and t_k+1 the plant flows from its sampled state with the held command
    (ZOH): y(t_k + T/2) from expm of the continuous plant, its state and held input taken
    from the independent discrete loop's states."""
    _vega, plant, ctrl = parts
    fs = 500.0
    T = 1.0 / fs
    loop = close_loop(plant, ctrl, sample_rate=fs)
    resp = step_response(loop, t_end=2.0, n_samples=4001)  # 4 grid steps a period
    p = (resp.t.size - 1) // round(resp.t[-1] / T)
    assert p == 4
    sysd = _discrete(plant, ctrl, T)
    ks = np.arange(round(resp.t[-1] / T) + 1)
    out = control.step_response(sysd, T=ks * T, return_x=True)
    X = out.states[:, 0, :]
    n = plant.n
    labels = sysd.state_labels
    q = [labels.index(f"P_body_x[{i}]") if f"P_body_x[{i}]" in labels else i
         for i in range(2 * n)]
    held = X[labels.index(next(s for s in labels if s.startswith("Z")))]
    Minv = np.linalg.inv(plant.M)
    A = np.zeros((2 * n + 1, 2 * n + 1))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Minv @ plant.K
    A[n:2 * n, n:2 * n] = -Minv @ plant.damping
    A[n:2 * n, 2 * n] = Minv @ plant.b
    E = scipy.linalg.expm(A * T / 2)
    mid = E @ np.vstack([X[q], held])
    Y = plant.Y
    for i, name in enumerate(loop.names):
        exact = Y[i] @ mid[:n, :-1]
        assert np.abs(resp.y[name][p // 2::p] - exact).max() < 1e-9
    # the commanded force is the held staircase, the one computed a sample earlier
    fr = resp.actuators["f_r"]
    assert np.abs(fr[::p][:-1] - held[:-1]).max() < 1e-9
    assert np.array_equal(fr[1:p], np.zeros(p - 1))
    assert fr[p] == pytest.approx(ctrl.D[0, 2])  # k0 r / 2 from t = T on


def test_converges_to_the_continuous_loop_at_order_one(parts):
    """As T -> 0 the sampled loop tends to the continuous one; the hold and the computation
    delay (1.5 T of effective delay) make the error O(T): halving T halves it."""
    _vega, plant, ctrl = parts
    cont = close_loop(plant, ctrl)
    errors = []
    for fs in (2000.0, 4000.0, 8000.0):
        resp = step_response(close_loop(plant, ctrl, sample_rate=fs), t_end=3.0)
        ref = step_response(cont, t_end=float(resp.t[-1]), n_samples=resp.t.size)
        errors.append(max(np.abs(resp.y[k] - ref.y[k]).max() for k in resp.y))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(1.7 < q < 2.3 for q in ratios), (errors, ratios)


def test_final_values_are_the_continuous_loops(parts):
    """The ZOH equivalent keeps the continuous equilibria (a constant input holds them):
    the sampled loop settles where the continuous WBC loop does (x = r at every mass)."""
    _vega, plant, ctrl = parts
    cont = step_response(close_loop(plant, ctrl), r=0.1)
    samp = step_response(close_loop(plant, ctrl, sample_rate=1000.0), r=0.1)
    assert samp.at_rest and samp.structural_zeros == cont.structural_zeros == 1
    for k in cont.final:
        assert samp.final[k] == pytest.approx(cont.final[k], rel=1e-9)
        assert samp.y[k][-1] == pytest.approx(cont.final[k], rel=1e-4)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("fs", [100.0, 1000.0])
def test_stability_is_the_spectral_radius_of_the_independent_loop(parts, fs):
    """Stable iff every closed-loop pole of the discrete loop but the drift mode's z = 1
    lies inside the unit circle (python-control's poles of the c2d loop): the Vega loop
    with a delay margin of ~10 ms loses stability at 100 Hz (1.5 T = 15 ms of effective
    delay) and keeps it at 1000 Hz."""
    _vega, plant, ctrl = parts
    resp = step_response(close_loop(plant, ctrl, sample_rate=fs), t_end=2.0)
    poles = _discrete(plant, ctrl, 1.0 / fs).poles()
    rest = np.sort(np.abs(poles))[::-1]
    rest = rest[np.abs(rest - 1.0) > 1e-8] if fs > 500 else rest
    assert resp.stable == bool(rest.max() < 1.0)
    assert resp.stable == (fs > 500)
    assert np.abs(resp.eigenvalues).max() == pytest.approx(np.abs(poles).max(), rel=1e-8)


def _crossovers(L, T):
    """Gain and phase crossovers of the discrete ``L`` on (0, pi/T): brackets on a
    logarithmic grid of ``L(e^{j w T})`` (python-control's evaluation), refined by
    scipy's brentq."""
    w = np.geomspace(0.5, math.pi / T * (1 - 1e-9), 3000)

    def value(x):
        return complex(L(np.exp(1j * x * T)))

    def gain(x):
        return abs(value(x)) - 1.0

    def imag(x):
        v = value(x)
        return v.imag / abs(v)

    vals = np.asarray(L(np.exp(1j * w * T))).ravel()
    out = []
    for f, fv, keep in ((gain, np.abs(vals) - 1.0, lambda v: True),
                        (imag, vals.imag, lambda v: v.real < 0)):
        roots = [scipy.optimize.brentq(f, w[i], w[i + 1], xtol=1e-14, rtol=1e-14)
                 for i in np.flatnonzero(np.sign(fv[:-1]) * np.sign(fv[1:]) < 0)]
        out.append([r for r in roots if keep(value(r))])
    return out, value


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("servo", [None, Servo(300.0, 0.7)])
def test_margins_are_those_of_the_discrete_open_loop(parts, servo):
    """The crossovers of python-control's independent discrete open loop L(e^{j w T})
    (plant ZOH equivalent x controller x z^-1) on (0, pi/T), refined by brentq: gain
    margin -1 / Re L at the phase crossover, phase margin 180 + arg L at the gain
    crossover, delay margin their ratio (the standard sampled definition); checked also
    against control.stability_margins on a frequency grid."""
    _vega, plant, ctrl = parts
    fs = 1000.0
    T = 1.0 / fs
    loop = close_loop(plant, ctrl, sample_rate=fs, actuator=servo)
    m = loop.margins()
    L = _discrete(plant, ctrl, T, servo, open_at="actuator")
    (gains, phases), value = _crossovers(L, T)
    assert gains and phases
    # phase margin: the smallest |180 + arg L| over the gain crossovers; delay margin: the
    # smallest added phase lag (180 + arg L, mod 360) over its crossover frequency
    pms = [(180.0 + math.degrees(np.angle(value(x)))) % 360.0 for x in gains]
    pms = [p - 360.0 if p >= 180.0 else p for p in pms]
    pm, wgc = min(zip(pms, gains, strict=True), key=lambda pair: abs(pair[0]))
    delay = min(math.radians(p % 360.0) / x for p, x in zip(pms, gains, strict=True))
    gm = min(g for g in (-1.0 / value(x).real for x in phases) if g > 1)
    assert m["gain_margin"] == pytest.approx(gm, rel=1e-8)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-8)
    assert m["gain_crossover"] == pytest.approx(wgc, rel=1e-8)
    assert m["delay_margin"] == pytest.approx(delay, rel=1e-8)
    grid = np.geomspace(0.5, math.pi / T * 0.999, 4000)
    cgm, cpm, *_ = control.stability_margins(control.frd(L, grid))
    assert m["gain_margin"] == pytest.approx(cgm, rel=1e-4)
    assert m["phase_margin"] == pytest.approx(cpm, rel=1e-4)


def test_delay_margin_is_the_continuous_delay_the_sampled_loop_tolerates(parts):
    """A continuous sensor delay of 0.8 x delay_margin("sensor") keeps the sampled loop
    stable, 1.2 x destabilises it (the margin is phase margin / crossover, exact for a
    delay after the sampler and close for one before it)."""
    _vega, plant, ctrl = parts
    fs = 1000.0
    dm = close_loop(plant, ctrl, sample_rate=fs).delay_margin()
    continuous = close_loop(plant, ctrl).delay_margin()
    assert 0.5 * continuous < dm < continuous  # the hold and the delay use some of it
    for factor, stable in ((0.8, True), (1.2, False)):
        loop = close_loop(plant, ctrl, sample_rate=fs, sensor_delay=factor * dm)
        assert segrocket.wavecontrol._step.analyse(loop, 1.0).stable == stable


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_to_control_and_open_loop_are_discrete_and_close_on_each_other(parts):
    """to_control() is the independent ZOH loop (same step at the samples); open_loop()
    closed by unit negative feedback has the poles of to_control()."""
    _vega, plant, ctrl = parts
    fs = 1000.0
    loop = close_loop(plant, ctrl, sample_rate=fs)
    sys, L = loop.to_control(), loop.open_loop()
    assert sys.dt == L.dt == 1.0 / fs
    assert sys.state_labels[-1] == "f_held"
    t = np.arange(2001) / fs
    mine = control.step_response(sys, T=t).outputs
    ref = control.step_response(_discrete(plant, ctrl, 1.0 / fs), T=t).outputs
    assert np.abs(mine - ref).max() < 1e-9
    closed = control.feedback(L, 1)
    assert np.allclose(np.sort_complex(closed.poles()), np.sort_complex(sys.poles()),
                       atol=1e-9)


def test_metrics_do_not_depend_on_the_grid(parts):
    """Settling time and overshoot are located between the grid points on the exact flow:
    4 and 20 grid steps per sample period give the same values."""
    _vega, plant, ctrl = parts
    loop = close_loop(plant, ctrl, sample_rate=500.0)
    coarse = step_response(loop, t_end=6.0, n_samples=3001 * 4 - 3)
    fine = step_response(loop, t_end=6.0, n_samples=3000 * 20 + 1)
    for k in coarse.y:
        assert coarse.settling_time[k] == pytest.approx(fine.settling_time[k], abs=1e-9)
        assert coarse.overshoot[k] == pytest.approx(fine.overshoot[k], abs=1e-7)
    # and they are the dense grid's own: the last sample outside the band is just before
    y, f, t = fine.y["alpha1"], fine.final["alpha1"], fine.t
    outside = np.flatnonzero(np.abs(y - f) > 0.02 * abs(f))
    assert t[outside[-1]] <= fine.settling_time["alpha1"] <= t[outside[-1] + 1]


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_shaped_step_samples_the_filtered_reference(parts):
    """SmoothStep in front of a sampled loop: the controller reads the filter's output at
    the samples; python-control's discrete loop driven by that sampled reference."""
    _vega, plant, ctrl = parts
    fs = 1000.0
    shape = SmoothStep(0.5)
    loop = close_loop(plant, ctrl, sample_rate=fs)
    resp = step_response(loop, t_end=3.0, shaping=shape)
    t = np.arange(round(resp.t[-1] * fs) + 1) / fs
    out = control.forced_response(_discrete(plant, ctrl, 1.0 / fs), T=t, U=shape.value(t))
    p = (resp.t.size - 1) // (t.size - 1)
    for i, name in enumerate(loop.names):
        assert np.abs(out.outputs[i] - resp.y[name][::p]).max() < 1e-9


def test_simulate_and_round_trip_carry_the_rate(parts):
    vega, _plant, _ctrl = parts
    resp = simulate(vega, "delta", "alpha1", sample_rate=1000.0)
    assert resp.loop is not None and resp.loop.sample_rate == 1000.0
    assert set(resp.actuators) == {"delta", "f0", "f_r"}
    back = ClosedLoop.from_dict(resp.loop.to_dict())
    assert back.sample_rate == 1000.0
    assert "1000 Hz" in repr(resp.loop) and "1000 Hz" in resp.loop._repr_html_()


def test_saturated_sampled_loop_is_the_clipped_zoh_recursion(parts):
    """Ideal actuator with a position limit under a digital controller: the applied force
    is the held command clipped (constant over every sample interval), and the integrated
    loop of simulate is, at the samples, the recursion z_(k+1) = Phi z_k + Gamma sat(h_k)
    of the plant's ZOH equivalent with the controller's (Franklin, Powell and Workman Sec.
    4.3), written here from expm of the plant and controller matrices."""
    vega, plant, ctrl = parts
    fs, r = 200.0, 0.05
    T = 1.0 / fs
    resp = simulate(vega, "delta", "alpha1", sample_rate=fs, r=r, t_end=2.0,
                    saturation={"delta": 0.1})
    assert resp.plant == "linear, saturated"
    f0 = resp.actuators["f0"]
    gain = float(np.abs(resp.actuators["delta"]).max() / np.abs(f0).max())
    limit = 0.1 / gain
    assert np.abs(resp.actuators["delta"]).max() == pytest.approx(0.1, rel=1e-12)
    n = plant.n
    Minv = np.linalg.inv(plant.M)
    aug = np.zeros((2 * n + 1, 2 * n + 1))
    aug[:n, n:2 * n] = np.eye(n)
    aug[n:2 * n, :n] = -Minv @ plant.K
    aug[n:2 * n, n:2 * n] = -Minv @ plant.damping
    aug[n:2 * n, 2 * n] = Minv @ plant.b
    E = scipy.linalg.expm(aug * T)
    caug = np.zeros((7, 7))
    caug[:4, :4], caug[:4, 4:] = ctrl.A, ctrl.B
    Ec = scipy.linalg.expm(caug * T)
    z, xw, held = np.zeros(2 * n), np.zeros(4), 0.0
    periods = round(2.0 * fs)
    Y = np.empty((plant.Y.shape[0], periods + 1))
    applied = np.empty(periods)
    for k in range(periods + 1):
        Y[:, k] = plant.Y @ z[:n]
        if k == periods:
            break
        force = min(max(held, -limit), limit)
        u = np.array([plant.c @ z[:n], force, r])
        command = float(ctrl.C[0] @ xw + ctrl.D[0] @ u)
        xw = Ec[:4, :4] @ xw + Ec[:4, 4:] @ u
        z = E[:2 * n, :2 * n] @ z + E[:2 * n, 2 * n] * force
        applied[k] = force
        held = command
    step = (resp.t.size - 1) // periods
    for i, name in enumerate(resp.y):
        assert np.abs(resp.y[name][::step] - Y[i]).max() < 1e-8 * r
    assert np.abs(f0[:-1] - np.repeat(applied, step)).max() < 1e-12


def test_integrated_sampled_loop_is_the_exact_one_when_no_limit_acts(parts):
    """The interval-by-interval integration (limits that never act, a servo) against the
    exact sampled propagation: the same loop by two methods."""
    vega, _plant, _ctrl = parts
    kw = {"sample_rate": 200.0, "r": 1e-3, "t_end": 1.0, "actuator": Servo(300.0, 0.7)}
    exact = simulate(vega, "delta", "alpha1", **kw)
    integ = simulate(vega, "delta", "alpha1", saturation={"delta": 10.0}, **kw)
    assert integ.plant == "linear, saturated"
    for name in exact.y:
        y = np.interp(integ.t, exact.t, exact.y[name])
        assert np.abs(integ.y[name] - y).max() < 1e-8 * 1e-3


@pytest.mark.parametrize("rate, words", [
    (0.0, "sample_rate"), (-5.0, "sample_rate"), (math.inf, "sample_rate"),
    (math.nan, "sample_rate"), ("100", "sample_rate"), (1.0, "Nyquist")])
def test_bad_sample_rates_are_refused(parts, rate, words):
    _vega, plant, ctrl = parts
    with pytest.raises(segrocket.TuningError, match=words):
        close_loop(plant, ctrl, sample_rate=rate)


def test_what_a_sampled_loop_does_not_do_is_refused(parts):
    vega, plant, ctrl = parts
    loop = close_loop(plant, ctrl, sample_rate=1000.0)
    for call in (lambda: loop.forced_response(np.linspace(0, 1, 11)),
                 lambda: loop.initial_response(np.linspace(0, 1, 11), {"theta": 1e-3}),
                 lambda: loop.frequency_response([1.0])):
        with pytest.raises(segrocket.TuningError, match="sample"):
            call()
    with pytest.raises(segrocket.TuningError, match="sample_rate"):
        simulate(vega, "delta", "alpha1", sample_rate=1000.0, reference=lambda t: 1e-3)
    with pytest.raises(segrocket.TuningError, match="3 per period"):
        step_response(loop, t_end=1.0, n_samples=1001)


@pytest.mark.slow
def test_tune_wbc_tunes_the_sampled_loop(parts):
    """tune_wbc(..., sample_rate=) designs on the sampled loop: its margins are the sampled
    loop's and meet the requirements; the continuous design loses margin when sampled."""
    vega, _plant, _ctrl = parts
    design = segrocket.tune_wbc(vega, "delta", "alpha1", sample_rate=200.0,
                                gain_margin=1.5, phase_margin=20.0)
    assert design.loop.sample_rate == 200.0
    again = design.loop.margins()
    assert again["gain_margin"] >= 1.5 and again["phase_margin"] >= 20.0
    assert again == pytest.approx(design.margins, nan_ok=True)
    cont = segrocket.tune_wbc(vega, "delta", "alpha1", gain_margin=1.5, phase_margin=20.0)
    sampled = close_loop(cont.loop.plant, cont.controller, sample_rate=200.0)
    if segrocket.wavecontrol._step.analyse(sampled, 1.0).stable:
        assert sampled.margins()["phase_margin"] < cont.margins["phase_margin"]


def test_nonlinear_plant_under_the_digital_controller(parts):
    """The Kane rocket (derive_nonlinear) flown by the sampled loop: for a 1 mrad step it
    follows the sampled linear loop to O(step^2) relative (the nonlinear terms are
    quadratic in the attitudes), and its commanded force is the held staircase."""
    vega, _plant, _ctrl = parts
    kw = {"sample_rate": 200.0, "r": 1e-3, "t_end": 1.0}
    lin = simulate(vega, "delta", "alpha1", **kw)
    nl = simulate(vega, "delta", "alpha1", plant=segrocket.derive_nonlinear(3).numeric(),
                  **kw)
    assert nl.plant == "nonlinear"
    for name in lin.y:
        y = np.interp(nl.t, lin.t, lin.y[name])
        assert np.abs(nl.y[name] - y).max() < 1e-5 * 1e-3   # (1.4e-6 of the step)
    fr = nl.actuators["f_r"]
    step = (nl.t.size - 1) // 200
    assert all(np.ptp(fr[k * step:(k + 1) * step]) == 0 for k in range(200))


@pytest.mark.slow
def test_a_slow_creep_cut_short_is_not_at_rest():
    """A soft WBC tuning of the 30 m vehicle at 100 Hz creeps toward its final value with a
    ~20 s time constant after a fast transient: cut at 54 s, its velocities have decayed
    to 1e-3 of their peak but its slowest mode has not (exp(-sigma t) > 1e-3), so the
    response is not at rest (and the final values are not checked against its end);
    at the default duration (10 time constants) it is, and they agree."""
    from segrocket import Servo, beam_parameters, rocket_matrices
    beam = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
    design = rocket_matrices(10, {**beam_parameters(10, **beam), "zeta": 0.005})
    truth = rocket_matrices(20, {**beam_parameters(20, **beam), "zeta": 0.005})
    chain = rocket_chain(design, "delta", "alpha1", modes=2)
    loop = close_loop(rocket_plant(truth, chain), wbc(chain, omega=1.09787, k0=0.0965967),
                      actuator=Servo(50.0, 0.7), sample_rate=100.0)
    short = step_response(loop, t_end=54.0)
    assert short.stable and not short.at_rest
    full = step_response(loop)
    assert full.at_rest
    for name in truth.outputs:
        assert abs(full.y[name][-1] - full.final[name]) < 1e-3 * abs(full.final[name])
