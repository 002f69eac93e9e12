"""Exact step responses: metrics between samples against an
independent reference, final values over the whole delay and lag range, validation."""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import segrocket
from segrocket import close_loop, rocket_chain, rocket_plant, simulate, step_response, wbc
from segrocket.app._paper_data import PAIRS
from segrocket.wavecontrol._step import SETTLING_BAND


def _loop(vega, pair, **kw):
    chain = rocket_chain(vega, *pair)
    return close_loop(rocket_plant(vega, chain), wbc(chain), **kw)


class ModalReference:
    """y(t) = Yz V diag((exp(lambda t) - 1) / lambda) V^-1 B of the ideal (diagonalisable)
    loop: an independent formula (eigendecomposition, not expm propagation)."""

    def __init__(self, loop):
        lam, V = scipy.linalg.eig(loop.A)
        self.lam = lam
        self.left = loop.Yz @ V
        self.right = np.linalg.solve(V, loop.B)

    def __call__(self, t, i):
        lam = self.lam
        with np.errstate(invalid="ignore", divide="ignore"):
            phi = np.where(np.abs(lam) < 1e-12, t, np.expm1(lam * t) / lam)
        return float(np.real(self.left[i] @ (phi * self.right)))

    def values(self, t, i):
        """The same formula on an array of times at once."""
        lam = self.lam
        with np.errstate(invalid="ignore", divide="ignore"):
            tl = np.multiply.outer(t, lam)
            phi = np.where(np.abs(lam) < 1e-12, t[:, None], np.expm1(tl) / lam)
        return np.real(phi @ (self.left[i] * self.right))


def _reference_settling(ref, i, final, t_end):
    """Last crossing of the 2 % band: a 1e-4 s scan, then brentq to 1e-13 s."""
    band = SETTLING_BAND * abs(final)
    grid = np.arange(0.0, t_end, 1e-4)
    dev = np.abs(ref.values(grid, i) - final) - band
    k = int(np.flatnonzero(dev > 0)[-1])
    return scipy.optimize.brentq(lambda t: abs(ref(t, i) - final) - band, grid[k], grid[k + 1],
                                 xtol=1e-13)


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_settling_times_equal_a_1e_6_s_reference(vega, pair):
    """Every segment's 2 % settling time (within 12 s) equals the reference to 1e-6 s (a
    reading off the output grid would be up to 6 ms late: alpha1 of (delta, alpha1) 3.1369 s
    on the grid, 3.1306 s exact)."""
    loop = _loop(vega, pair)
    resp = step_response(loop)
    ref = ModalReference(loop)
    for i, name in enumerate(loop.names[:3]):
        ours = resp.settling_time[name]
        if ours > 12.0:
            continue
        expected = _reference_settling(ref, i, resp.final[name], 12.0)
        assert abs(ours - expected) <= 1e-6, (name, ours, expected)


def test_paper_settling_times_at_the_printed_precision(vega):
    """(delta, alpha1) settles in 3.13 / 2.11 / 2.06 s (alpha1..3, as `segrocket paper` prints
    them), exactly located."""
    resp = simulate(vega, "delta", "alpha1")
    assert [round(resp.settling_time[f"alpha{i}"], 2) for i in (1, 2, 3)] == [3.13, 2.11, 2.06]


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_overshoot_equals_the_reference_peak(vega, pair):
    loop = _loop(vega, pair)
    resp = step_response(loop)
    ref = ModalReference(loop)
    i = loop.names.index(pair[1])
    final = resp.final[pair[1]]
    grid = np.arange(0.0, 10.0, 1e-3)
    k = int(np.argmax(ref.values(grid, i)))
    peak = -scipy.optimize.minimize_scalar(lambda t: -ref(t, i), bounds=(grid[k - 1],
                                           grid[k + 1]), method="bounded",
                                           options={"xatol": 1e-12}).fun
    expected = max(0.0, peak - final) / final * 100
    assert resp.overshoot[pair[1]] == pytest.approx(expected, abs=1e-7)


def test_metrics_do_not_depend_on_the_grid(vega):
    """Located between samples: a grid 3x coarser gives the same settling time to 1e-8 s."""
    loop = _loop(vega, ("delta", "alpha1"))
    fine = step_response(loop, t_end=12.0, n_samples=6001)
    coarse = step_response(loop, t_end=12.0, n_samples=2001)
    for name in loop.names:
        assert coarse.settling_time[name] == pytest.approx(fine.settling_time[name], abs=1e-8)
        assert coarse.overshoot[name] == pytest.approx(fine.overshoot[name], abs=1e-8)


def test_samples_equal_the_stepped_recurrence(vega):
    """The blocked propagation gives the samples of z_(k+1) = Phi z_k + Gamma (the exact
    zero-order hold of a step), stepped here one by one."""
    loop = _loop(vega, ("-f3", "alpha3"), sensor_delay=0.002)
    resp = step_response(loop, t_end=5.0, n_samples=2001)
    dt = resp.t[1] - resp.t[0]
    N = loop.n_states
    aug = np.zeros((N + 1, N + 1))
    aug[:N, :N], aug[:N, N] = loop.A * dt, loop.B * dt
    Phi = scipy.linalg.expm(aug)
    z, ys = np.zeros(N), []
    for _ in range(resp.t.size):
        ys.append(loop.Yz @ z)
        z = Phi[:N, :N] @ z + Phi[:N, N]
    ys = np.array(ys).T
    for i, name in enumerate(loop.names):
        np.testing.assert_allclose(resp.y[name], ys[i], atol=1e-9)


DELAYS = [1e-12, 1e-10, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 2e-3]
LAGS = [1e-12, 1e-10, 1e-9, 1e-7, 1e-5, 1e-3, 1e-2, 0.05]


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_final_values_over_the_delay_and_lag_range(vega, pair):
    """Sensor delays 1e-12 s .. 2 ms and lags 1e-12 .. 0.05 s: whenever the loop is stable
    every final value is 1 to 1e-9 (it was -121.6 at 1e-6 s), one structural zero at every
    delay (it was "10 structural zeros" at 1e-9 s), and the simulated end agrees."""
    stable = 0
    for kw in [{"sensor_delay": d} for d in DELAYS] + [{"actuator_lag": g} for g in LAGS]:
        resp = simulate(vega, *pair, **kw)
        assert resp.structural_zeros == 1 and not resp.drift_excited, kw
        if resp.stable:
            stable += 1
            for name, value in resp.final.items():
                assert abs(value - 1.0) <= 1e-9, (kw, name, value)
                assert abs(resp.y[name][-1] - 1.0) <= 1e-3, (kw, name)
        else:
            assert all(np.isnan(v) for v in resp.final.values())
            assert all(v == np.inf for v in resp.settling_time.values())
    assert stable >= len(DELAYS) + len(LAGS) - 1  # the 0.05 s lag destabilises every pair


def test_tiny_delay_gives_the_ideal_response(vega):
    """1e-12 s of delay: the same settling time as the ideal loop (to 1e-4 s: the Padé
    states are 1e12 times faster than the loop)."""
    ideal = simulate(vega, "delta", "alpha1")
    tiny = simulate(vega, "delta", "alpha1", sensor_delay=1e-12)
    assert tiny.stable and tiny.settling_time["alpha1"] == pytest.approx(
        ideal.settling_time["alpha1"], abs=1e-4)


@pytest.mark.parametrize("t_end, match", [
    (-1.0, "t_end must be positive"), (0.0, "t_end must be positive"),
    (np.nan, "t_end must be finite"), (np.inf, "t_end must be finite"),
    ("3", "t_end must be a real number"), (True, "t_end must be a real number"),
])
def test_t_end_validated(vega, t_end, match):
    with pytest.raises(segrocket.TuningError, match=match):
        step_response(_loop(vega, ("delta", "alpha1")), t_end=t_end)


def test_t_end_too_long_for_the_samples(vega):
    """1e9 s cannot be resolved by 400 001 samples (was: settling 2500 s, read off the grid)."""
    with pytest.raises(segrocket.TuningError, match="coarser than a third of the fastest"):
        step_response(_loop(vega, ("delta", "alpha1")), t_end=1e9)


@pytest.mark.parametrize("n", [1, 0, 2.5, True, "100", 10**8])
def test_n_samples_validated(vega, n):
    with pytest.raises(segrocket.TuningError, match="n_samples must be an integer"):
        step_response(_loop(vega, ("delta", "alpha1")), n_samples=n)


def _every_interval(loop, resp):
    """Brute force: the interpolant of every sample interval of every output, and its maximum
    and minimum (no screening), from a fresh propagation of the same loop and grid."""
    from segrocket.wavecontrol._metrics import FIT, batch_maximum
    from segrocket.wavecontrol._propagate import propagate
    prop = propagate(loop.A, loop.B * resp.reference, loop.Yz, float(resp.t[-1]), resp.t.size)
    n, n_out = resp.t.size, len(loop.names)
    ks = np.tile(np.arange(n - 1), n_out)
    rows = np.repeat(np.arange(n_out), n - 1)
    coef = prop.node_values(ks, rows) @ FIT.T
    ones = np.ones(ks.size)
    top = batch_maximum(coef, ones).reshape(n_out, n - 1)
    bottom = -batch_maximum(coef, -ones).reshape(n_out, n - 1)
    return prop, top, bottom


@pytest.mark.parametrize("case", ["N=3 (-f2, alpha2), 2 ms delay", "N=8 beam (delta, alpha1)"])
def test_screened_metrics_equal_a_search_of_every_interval(vega, case):
    """The block screening of step_response (only intervals that can matter are refined)
    finds the same peaks and last band crossings as refining every interval of every
    output: overshoots to 1e-9 %, settling times to 1e-9 s."""
    from segrocket.wavecontrol._metrics import FIT, batch_last_crossing
    if case.startswith("N=3"):
        loop = _loop(vega, ("-f2", "alpha2"), sensor_delay=0.002)
        resp = step_response(loop, t_end=8.0, n_samples=3001)
    else:
        rocket = segrocket.rocket_matrices(8, segrocket.beam_parameters(
            8, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))
        loop = _loop(rocket, ("delta", "alpha1"))
        resp = step_response(loop)
    prop, top, bottom = _every_interval(loop, resp)
    overshooting = 0
    for i, name in enumerate(loop.names):
        final = resp.final[name]
        peak = top[i].max() if final > 0 else -bottom[i].min()
        expected = max(0.0, peak - abs(final)) / abs(final) * 100
        overshooting += expected > 1e-3
        assert resp.overshoot[name] == pytest.approx(expected, abs=1e-9), name
        band = SETTLING_BAND * abs(final)
        out = np.flatnonzero((top[i] > final + band) | (bottom[i] < final - band))
        if out.size == 0:
            assert resp.settling_time[name] == 0.0, name
            continue
        if abs(resp.y[name][-1] - final) > band:  # outside at the end (alpha1 and alpha3 of
            assert resp.settling_time[name] == np.inf, name  # (-f2, alpha2): 73 s)
            continue
        k = int(out[-1])
        coef = prop.node_values(np.array([k, k]), np.array([i, i])) @ FIT.T
        x = np.nanmax(batch_last_crossing(coef, np.array([final + band, final - band])))
        expected_t = resp.t[k] + 0.5 * (resp.t[1] - resp.t[0]) * (x + 1.0)
        assert resp.settling_time[name] == pytest.approx(expected_t, abs=1e-9), name
    if case.startswith("N=3"):  # the peak search was exercised (the beam's (delta, alpha1)
        assert overshooting >= 1  # overshoots by < 1e-9 %, a rounding-level peak)


@pytest.mark.parametrize("delay", [1e-12, 1e-9, 1e-6, 1e-4, 3e-3])
@pytest.mark.parametrize("lag", [0.0, 1e-10, 0.02])
def test_eigenvalues_skip_the_ideal_eigenvectors_only_where_unused(delay, lag):
    """The closed-loop eigenvalues are the same, bit for bit, as with the ideal loop's
    eigen-decomposition always computed (the rule of ``_eigenvalues``: the ideal loop's
    eigenvalues and the block poles when those are 1e4 times faster than every mode and
    well separated, else the full balanced matrix's)."""
    from segrocket.wavecontrol._propagate import balance
    from segrocket.wavecontrol._step import _eigenvalues
    vega = segrocket.derive(3).numeric()
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                sensor_delay=delay, actuator_lag=lag)
    A0b = balance(loop.dc_loop.A)[0]
    lam0, left, right = scipy.linalg.eig(A0b, left=True, right=True)
    big = float(np.abs(lam0).max())
    expected = np.asarray(scipy.linalg.eigvals(balance(loop.A)[0]))
    if loop.fast_pole > 1e4 * big:
        kappa = (np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0)
                 / np.abs(np.einsum("ij,ij->j", left.conj(), right)))
        shift = np.abs(lam0) * kappa * big / loop.fast_pole
        zero = np.abs(lam0) <= 1e3 * A0b.shape[0] * np.finfo(float).eps * big
        if np.all(zero | (np.abs(lam0.real) > shift)):
            expected = np.concatenate([lam0, np.array(loop.block_poles, dtype=complex)])
    got = _eigenvalues(loop, A0b)
    assert got.tobytes() == expected.tobytes()
