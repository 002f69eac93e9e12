"""Gain, phase and delay margins (``ClosedLoop.margins``, ``ClosedLoop.delay_margin``).

Every margin is checked by brute force, independently of the frequency sweep that finds
it: the loop is closed with the gain (or an added delay) at 0.99x and 1.01x the reported
margin and its stability decided from closed-loop eigenvalues. The eigenvalues come from
a shift-and-invert of the closed-loop matrix (its LU factors resolve the slow modes
accurately next to the 1e15 rad/s poles of a 1e-15 s lag or delay, where a plain
eigenvalue call on the matrix loses them); added delays are cascades of 20 [2/2] Padé
sections. Phase margins are checked on ``L(j w)`` evaluated by dense LU solves of the
loop's state-space matrices. Closed forms of textbook loops and python-control's
``stability_margins`` are further references.
"""

import numpy as np
import pytest
import scipy.linalg
from scipy.signal import tf2ss

import segrocket
from segrocket._threads import blas_threads
from segrocket.wavecontrol._loop_matrices import _pade_delay
from segrocket.wavecontrol._margins import margins_of

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}  # the Table 1 vehicle


def _loop(model, pair=("delta", "alpha1"), **options):
    chain = segrocket.rocket_chain(model, *pair)
    return segrocket.close_loop(segrocket.rocket_plant(model, chain), segrocket.wbc(chain),
                                **options)


def _beam_loop(n, **options):
    rocket = segrocket.rocket_matrices(n, segrocket.beam_parameters(n, **BEAM))
    return _loop(rocket, **options)


def _spectrum(A, scale):
    """Eigenvalues of ``A``: those above ``1e6 scale`` direct, the others (as many as remain)
    by shift-and-invert: the largest eigenvalues ``mu = 1 / (lambda - sigma)`` of
    ``(A - sigma)^-1``, ``sigma = 0.37 scale`` (``scale``: the spectral radius of the loop
    with the ideal actuator and sensor)."""
    with blas_threads(len(A)):
        direct = scipy.linalg.eigvals(A)
        fast = direct[np.abs(direct) >= 1e6 * scale]
        sigma = 0.37 * scale
        with np.errstate(invalid="ignore"):  # scipy casts scalings beyond 2**63 to int
            Ab, _ = scipy.linalg.matrix_balance(A - sigma * np.eye(len(A)), permute=False)
        mu = scipy.linalg.eigvals(np.linalg.inv(Ab))
    slow = sigma + 1.0 / mu[np.argsort(-np.abs(mu))[:len(A) - len(fast)]]
    return np.concatenate([slow, fast])


def _growth(A, scale):
    """Largest real part of the eigenvalues of ``A`` without the structural zero modes."""
    values = _spectrum(A, scale)
    return float(values[np.abs(values) > 1e-9 * scale].real.max())


def _scale(loop):
    ideal = loop.dc_loop if loop.dc_loop is not None else loop
    return float(np.abs(np.linalg.eigvals(ideal.A)).max())


def _with_gain(A, B, C, D, k):
    return A - k * B @ C / (1.0 + k * D[0, 0])


def _with_delay(A, B, C, D, delay):
    """``exp(-s delay)`` (20 Padé sections) in front of ``L``, closed by negative feedback."""
    Ad, Bd, Cd, Dd = _pade_delay(delay, 20)
    n, m = len(A), len(Ad)
    As = np.block([[A, B @ Cd], [np.zeros((m, n)), Ad]])
    return _with_gain(As, np.vstack([B @ Dd, Bd]), np.hstack([C, D @ Cd]), D @ Dd, 1.0)


def _response(A, B, C, D, w):
    """``L(j w)`` by a dense LU solve of the loop's (diagonally balanced) matrices."""
    with np.errstate(invalid="ignore"):  # scipy casts scalings beyond 2**63 to int
        Ab, T = scipy.linalg.matrix_balance(A, permute=False)
    t = np.diag(T)
    x = np.linalg.solve(1j * w * np.eye(len(A)) - Ab, B[:, 0] / t)
    return complex((C[0] * t) @ x + D[0, 0])


def _check_loop(loop):
    """Every finite margin of ``loop`` (at the actuator, and the sensor delay margin) is
    where the brute-force closed loop loses stability."""
    scale = _scale(loop)
    m = loop.margins()
    act = loop._open_matrices("actuator")
    if np.isfinite(m["gain_margin"]):
        g = m["gain_margin"]
        assert _growth(_with_gain(*act, 0.99 * g), scale) < 0 < \
            _growth(_with_gain(*act, 1.01 * g), scale)
    else:
        assert all(_growth(_with_gain(*act, k), scale) < 0 for k in (10.0, 1e3))
    assert m["lower_gain_margin"] == 0.0
    assert _growth(_with_gain(*act, 0.1), scale) < 0
    assert np.isfinite(m["delay_margin"]) and np.isfinite(m["phase_margin"])
    for delay, at in ((m["delay_margin"], "actuator"), (loop.delay_margin(), "sensor")):
        matrices = loop._open_matrices(at)
        assert _growth(_with_delay(*matrices, 0.99 * delay), scale) < 0 < \
            _growth(_with_delay(*matrices, 1.01 * delay), scale), at
    value = _response(*act, m["gain_crossover"])
    assert abs(value) == pytest.approx(1.0, abs=1e-7)
    assert np.degrees(np.angle(value)) + 180.0 == pytest.approx(m["phase_margin"], abs=1e-5)
    return m


def test_margins_of_the_paper_loop_are_certified_by_brute_force(vega):
    """The (delta, alpha1) loop of the Table 1 rocket: 11.98 deg at 20.1 rad/s, 10.4 ms."""
    m = _check_loop(_loop(vega))
    assert round(m["phase_margin"], 2) == 11.98
    assert round(m["delay_margin"] * 1e3, 1) == 10.4


def test_a_realistic_sensor_delay_leaves_a_finite_delay_margin(vega):
    """A 0.1 ms sensor delay: the sensor delay margin is finite (about 9.8 ms) and where the
    delayed loop loses stability."""
    loop = _loop(vega, sensor_delay=1e-4)
    assert 9.7e-3 < loop.delay_margin() < 9.9e-3
    _check_loop(loop)


def test_a_fast_actuator_lag_leaves_the_margins_of_the_ideal_loop(vega):
    """A 1e-12 s lag changes the phase at the 20 rad/s crossover by 2e-11 rad: the margins
    are those of the ideal loop (11.98 deg, 10.4 ms), certified on the lagged loop."""
    m = _check_loop(_loop(vega, actuator_lag=1e-12))
    ideal = _loop(vega).margins()
    for key in ("gain_margin", "phase_margin", "delay_margin", "gain_crossover"):
        assert m[key] == pytest.approx(ideal[key], rel=1e-9), key


DELAYS = [1e-15, 1e-9, 1e-4, 5e-3]
LAGS = [1e-15, 1e-9, 1e-4, 2e-2]
SLOW_DELAYS = [1e-12, 1e-6, 1e-3, 8e-3, 1e-2]
SLOW_LAGS = [1e-12, 1e-6, 1e-3, 1e-2, 0.05, 0.1]


def _check_or_refused(loop):
    """Margins agree with the brute force, or the loop is unstable and refused."""
    if _growth(loop.A, _scale(loop)) > 0:
        with pytest.raises(segrocket.TuningError, match="closed loop is unstable"):
            loop.margins()
    else:
        _check_loop(loop)


@pytest.mark.parametrize("delay", DELAYS)
def test_margins_with_sensor_delays_agree_with_brute_force(vega, delay):
    _check_or_refused(_loop(vega, sensor_delay=delay))


@pytest.mark.parametrize("lag", LAGS)
def test_margins_with_actuator_lags_agree_with_brute_force(vega, lag):
    _check_or_refused(_loop(vega, actuator_lag=lag))


@pytest.mark.slow
@pytest.mark.parametrize("pair", [("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3")])
@pytest.mark.parametrize("delay, lag", [(d, 0.0) for d in SLOW_DELAYS]
                         + [(0.0, lag) for lag in SLOW_LAGS]
                         + [(1e-15, 1e-15), (1e-3, 1e-2), (1e-12, 0.1)])
def test_margins_over_the_range_of_delays_and_lags(vega, pair, delay, lag):
    _check_or_refused(_loop(vega, pair, sensor_delay=delay, actuator_lag=lag))


def test_margins_at_64_segments_agree_with_brute_force():
    """The 30 m vehicle split into 64 segments (132 closed-loop states)."""
    m = _check_loop(_beam_loop(64))
    assert 10.0 < m["phase_margin"] < 11.0


@pytest.mark.slow
def test_margins_at_the_largest_chain_agree_with_brute_force():
    """130 segments, the largest split of the vehicle whose (delta, alpha1) chain builds."""
    _check_loop(_beam_loop(130))


@pytest.mark.slow
@pytest.mark.parametrize("n, options", [
    (130, {"actuator_lag": 1e-12}),
    (64, {"sensor_delay": 1e-7, "pade_sections": 20}),
    (24, {"sensor_delay": 1e-5, "pade_sections": 50, "actuator_lag": 1e-9})])
def test_margins_of_large_loops_with_fast_poles_agree_with_brute_force(n, options):
    """Large loops whose poles span the rigid body to 1e12 rad/s: 130 segments with a
    1e-12 s lag (265 states), 64 segments with a 1e-7 s delay in 20 Padé sections (172),
    24 segments with a 1e-5 s delay in 50 sections and a 1e-9 s lag (153)."""
    _check_loop(_beam_loop(n, **options))


@pytest.mark.parametrize("options", [{"actuator_lag": 1e-3}, {"sensor_delay": 1e-3},
                                     {"actuator_lag": 5e-3, "sensor_delay": 2e-3}])
def test_margins_agree_with_python_control(vega, options):
    """python-control's ``stability_margins`` (its polynomial method) on the exported open
    loop, where it works (3 segments)."""
    control = pytest.importorskip("control")
    loop = _loop(vega, **options)
    ours = loop.margins()
    with np.errstate(over="ignore"):
        gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(loop.open_loop())
    assert ours["gain_margin"] == pytest.approx(gm, rel=1e-7)
    assert ours["phase_crossover"] == pytest.approx(wpc, rel=1e-7)
    assert ours["phase_margin"] == pytest.approx(pm, rel=1e-7)
    assert ours["gain_crossover"] == pytest.approx(wgc, rel=1e-7)


def test_margins_of_textbook_loops_against_closed_forms():
    """L = 2/(s+1)^3: gain margin 8/2 = 4 at w = sqrt(3); gain crossover (1 + w^2)^(3/2) = 2,
    phase margin 180 - 3 atan(w) deg, delay margin pm/w (closed forms)."""
    m = margins_of(*tf2ss([2.0], [1.0, 3.0, 3.0, 1.0]), 1e-9)
    w_c = np.sqrt(2.0 ** (2.0 / 3.0) - 1.0)
    pm = 180.0 - 3.0 * np.degrees(np.arctan(w_c))
    assert m["gain_margin"] == pytest.approx(4.0, rel=1e-10)
    assert m["gain_margin_db"] == pytest.approx(20 * np.log10(4.0), rel=1e-10)
    assert m["phase_crossover"] == pytest.approx(np.sqrt(3.0), rel=1e-10)
    assert m["gain_crossover"] == pytest.approx(w_c, rel=1e-10)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-10)
    assert m["delay_margin"] == pytest.approx(np.radians(pm) / w_c, rel=1e-10)
    assert m["lower_gain_margin"] == 0.0


def test_lower_gain_margin_of_a_conditionally_stable_loop():
    """L = 3 (s+1)^2 / s^3 (Routh: stable for gains k > 1/2, i.e. above 1/6 of 3): lower gain
    margin 1/6 at w = 1, no upper one."""
    m = margins_of(*tf2ss([3.0, 6.0, 3.0], [1.0, 0.0, 0.0, 0.0]), 1e-9)
    assert m["lower_gain_margin"] == pytest.approx(1.0 / 6.0, rel=1e-10)
    assert m["lower_phase_crossover"] == pytest.approx(1.0, rel=1e-10)
    assert m["gain_margin"] == np.inf


def test_a_loop_below_unit_gain_has_infinite_margins():
    """L = 0.5 / (s + 1): |L| < 1 at every frequency and the phase stays above -90 deg, so
    no gain, phase or delay destabilises the loop."""
    m = margins_of(*tf2ss([0.5], [1.0, 1.0]), 1e-9)
    assert m["gain_margin"] == m["phase_margin"] == m["delay_margin"] == np.inf


def test_a_resonance_narrower_than_the_grid_is_found():
    """L = 0.5 / (s + 1) + 1e-3 w0 s / (s^2 + 2 zeta w0 s + w0^2), zeta = 1e-7: the resonance
    at w0 = 1e3 rad/s peaks at 1e-3 / (2 zeta) = 5e3 and is near ``j 5e-4 w0 / (w0 - w)``
    off it, so |L| = 1 at about w0 -+ 0.5 rad/s (phase +-90 deg): a band 200 times narrower
    than the spacing of the base grid there."""
    w0, zeta = 1e3, 1e-7
    num = np.polyadd(0.5 * np.array([1.0, 2 * zeta * w0, w0 * w0]),
                     np.polymul([1e-3 * w0, 0.0], [1.0, 1.0]))
    den = np.polymul([1.0, 1.0], [1.0, 2 * zeta * w0, w0 * w0])
    A, B, C, D = tf2ss(num, den)
    m = margins_of(A, B, C, D, 1e-9)
    assert np.isfinite(m["delay_margin"])
    w = m["gain_crossover"]
    assert abs(abs(w - w0) - 0.5) < 1e-2
    assert abs(m["phase_margin"]) == pytest.approx(90.0, abs=0.1)
    assert abs(_response(A, B, C, D, w)) == pytest.approx(1.0, abs=1e-8)


def test_margins_of_a_batch_of_loops_are_those_of_each_loop(vega):
    """``loop_margins_batch`` (the search run on many loops at once, as a Monte-Carlo chunk
    does): every margin equals ``loop_margins`` of that loop to 1e-10 (the crossovers are
    refined to a few ulp on either evaluation of ``L``), the sensor delay margins are where
    the brute-force delayed loop loses stability, a loop's margins do not depend on the
    other loops of the batch, bit for bit, and an unstable loop is its own TuningError."""
    from segrocket.wavecontrol._margins import BATCH_STATES, loop_margins, loop_margins_batch
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    other = segrocket.wbc(chain, omega=1.2 * segrocket.wbc(chain).omega)
    rockets = [segrocket.rocket_matrices(3, {"k": (6e7 * f, 5.5e7), "T": 2.3e6 * g})
               for f, g in ((0.9, 1.0), (1.1, 0.97), (1.0, 1.04))]
    delays = (0.0, 1e-3, 4e-3)
    loops = [segrocket.close_loop(segrocket.rocket_plant(r, chain), segrocket.wbc(chain),
                                  sensor_delay=d) for r, d in zip(rockets, delays, strict=True)]
    loops.append(segrocket.close_loop(segrocket.rocket_plant(rockets[0], chain), other,
                                      actuator_lag=2e-3))
    loops.append(segrocket.close_loop(segrocket.rocket_plant(vega, chain),
                                      segrocket.wbc(chain), sensor_delay=0.05))  # unstable
    for at, gains in (("actuator", True), ("sensor", False)):
        batch = loop_margins_batch(loops, at, gains=gains)
        assert isinstance(batch[-1], segrocket.TuningError)
        for loop, found in zip(loops[:-1], batch[:-1], strict=True):
            alone = loop_margins(loop, at, gains=gains)
            assert set(found) == set(alone)
            for key, value in alone.items():
                np.testing.assert_allclose(found[key], value, rtol=1e-10, err_msg=key)
        for i in (0, 2, 3):
            again = loop_margins_batch([loops[i]], at, gains=gains)[0]
            assert repr(sorted(again.items())) == repr(sorted(batch[i].items()))
    big = _beam_loop(21)  # a plant beyond BATCH_STATES: the loop's own search
    assert 2 * big.plant.n > BATCH_STATES
    found, = loop_margins_batch([big], "sensor", gains=False)
    assert repr(sorted(found.items())) == repr(sorted(loop_margins(big, "sensor",
                                                                   gains=False).items()))
    pair = loop_margins_batch(loops[1:3], "sensor", gains=False)
    for loop, found in zip(loops[1:3], pair, strict=True):
        delay, scale = found["delay_margin"], _scale(loop)
        matrices = loop._open_matrices("sensor")
        assert _growth(_with_delay(*matrices, 0.99 * delay), scale) < 0 < \
            _growth(_with_delay(*matrices, 1.01 * delay), scale)
