"""Step responses whose samples do not resolve every closed-loop mode: the bound on the
fast modes, the metrics located on pieces of the sample intervals, the sampling rule."""

import numpy as np
import pytest
import scipy.linalg

import segrocket
from segrocket import close_loop, rocket_chain, rocket_plant, simulate, step_response, wbc
from segrocket.wavecontrol._propagate import fast_modes
from segrocket.wavecontrol._step import PEAK_TOL_FAST, SETTLING_BAND, analyse


def _beam_loop(N):
    rocket = segrocket.rocket_matrices(N, segrocket.beam_parameters(
        N, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))
    chain = rocket_chain(rocket, "delta", "alpha1")
    return close_loop(rocket_plant(rocket, chain), wbc(chain))


def _vega_loop(vega):
    chain = rocket_chain(vega, "delta", "alpha1")
    return close_loop(rocket_plant(vega, chain), wbc(chain))


def _fast_part(loop, cutoff, times):
    """The oscillating part of the modes above ``cutoff`` by a second method: the ordered
    complex Schur form ``T = [[T11, T12], [0, T22]]`` of the balanced matrix (slow modes
    first), block-diagonalised by the Sylvester solve ``T11 X - X T22 = -T12``; the fast
    block's step response is ``c_f (exp(T22 t) - I) T22^-1 b_f`` and its oscillating part
    ``c_f exp(T22 t) T22^-1 b_f``, evaluated by expm steps. Shape (n_out, len(times))."""
    Ab, T = scipy.linalg.matrix_balance(loop.A, permute=False)
    t = np.diag(T)
    Bb, Yb = loop.B / t, loop.Yz * t[None, :]
    S, Z, k = scipy.linalg.schur(Ab.astype(complex), output="complex",
                                 sort=lambda x: abs(x) <= cutoff)
    X = scipy.linalg.solve_sylvester(S[:k, :k], -S[k:, k:], -S[:k, k:])
    b_f = (Z.conj().T @ Bb)[k:]
    c_f = Yb @ (Z[:, :k] @ X + Z[:, k:])
    w = np.linalg.solve(S[k:, k:], b_f)
    out = np.empty((Yb.shape[0], times.size))
    now, steps = 0.0, {}
    for j, tj in enumerate(times):
        h = round(tj - now, 15)
        if h not in steps:
            steps[h] = scipy.linalg.expm(S[k:, k:] * h)
        w = steps[h] @ w
        now = tj
        out[:, j] = np.real(c_f @ w)
    return out


def test_fast_mode_bound_holds_against_a_schur_sylvester_evaluation():
    """The bound of FastModes (eigenvector amplitudes, Golub and Van Loan Sec. 7.2) holds
    at 400 times in [0, 2 s] against the fast part evaluated by an ordered Schur form and
    a Sylvester block-diagonalisation, for the N = 24 beam loop split at 300 rad/s, where
    the fast modes carry more than 1e-4 of the final value (so the check can fail); and
    the bound is within 100x of the evaluated part somewhere (not vacuous)."""
    loop = _beam_loop(24)
    cutoff = 300.0
    times = np.r_[np.linspace(0.0, 0.05, 200), np.linspace(0.06, 2.0, 200)]
    fast = fast_modes(loop.A, loop.B, loop.Yz, cutoff)
    bound = fast.bound(times)
    part = _fast_part(loop, cutoff, times)
    scale = np.abs(analyse(loop, 1.0).finals)
    assert fast.count > 5
    assert np.abs(part).max(axis=1).max() / scale.max() > 1e-4
    assert np.all(np.abs(part) <= bound)
    assert np.max(np.abs(part) / bound) > 1e-2


@pytest.mark.parametrize("case, n", [("vega", 21), ("beam24", 1001)])
def test_metrics_on_pieces_equal_the_resolved_grid(vega, case, n):
    """A grid of n samples that resolves only the slower modes (the fastest sampled 6-8
    times less often than 3 per period: the evaluated intervals are cut into pieces and
    the faster modes screened by their bound) gives the settling times of the default
    grid, which resolves every mode, to 1e-8 s, and their overshoots to the documented
    PEAK_TOL_FAST of |final| (as percent) for every output."""
    loop = _vega_loop(vega) if case == "vega" else _beam_loop(24)
    resolved = step_response(loop, t_end=10.0)
    coarse = step_response(loop, t_end=10.0, n_samples=n)
    fastest = np.abs(analyse(loop, 1.0).others).max()
    dt = 10.0 / (n - 1)
    assert fastest * dt > 4 * 2 * np.pi / 3  # (the coarse grid leaves modes unresolved)
    assert fastest * 10.0 / (resolved.t.size - 1) <= 2 * np.pi / 3
    for name in loop.names:
        assert coarse.settling_time[name] == pytest.approx(resolved.settling_time[name],
                                                           abs=1e-8), name
        assert coarse.overshoot[name] == pytest.approx(resolved.overshoot[name],
                                                       abs=100 * PEAK_TOL_FAST), name
        assert np.array_equal(coarse.final[name], resolved.final[name])


def test_sampling_rule_names_the_fast_modes_bound(vega):
    """A grid that would need more than MAX_PIECES pieces per interval is refused; the
    message gives the fast modes' cut-off and their bound at t = 0 and t_end."""
    with pytest.raises(segrocket.TuningError,
                       match=r"coarser than a third of the fastest closed-loop period .* "
                             r"modes faster than .* rad/s .* of the final value at t = 0"):
        step_response(_vega_loop(vega), t_end=1e9)


def _local_settling(loop, name, around, half=5e-4, h=1e-7):
    """Last band crossing near ``around``: the exact state at ``around - half`` (expm of the
    augmented balanced matrix), then exact steps of h over the window, the crossing
    interpolated linearly between the steps (a second method: no samples, no locator)."""
    Ab, T = scipy.linalg.matrix_balance(loop.A, permute=False)
    t = np.diag(T)
    n = Ab.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = Ab, loop.B / t
    row = loop.Yz[loop.names.index(name)] * t
    final = analyse(loop, 1.0).finals[loop.names.index(name)]
    start = around - half
    u = scipy.linalg.expm(aug * start)[:, n]
    step = scipy.linalg.expm(aug * h)
    count = round(2 * half / h)
    values = np.empty(count)
    for j in range(count):
        values[j] = row @ u[:n]
        u = step @ u
    d = np.abs(values - final) - SETTLING_BAND * abs(final)
    j = int(np.flatnonzero(d > 0)[-1])
    return start + h * (j + d[j] / (d[j] - d[j + 1]))


@pytest.mark.slow
def test_the_30_m_beam_at_N_200_simulates():
    """The scale requirement: simulate of the 30 m beam at N = 200 (modes up to 1.07e5
    rad/s) succeeds on the default grid, which resolves the modes up to 1/4 of the
    fastest; the sensor's settling time equals the last band crossing of an exact 1e-7 s
    stepping around it (1.8193103 s; a long-double propagation gives 1.81931033 s) to
    1e-4 s, and is within 1e-3 s of the N = 100 beam's. (Not to 1e-6 s: the fast ripple
    of this loop has a peak 5.5e-7 inside the band edge one period (5.3e-5 s) after the
    crossing, and the double-precision samples of this stiff loop, eigenvector condition
    number ~3e6, are accurate to ~1e-6: which side of the edge that peak lands on
    depends on the BLAS kernel's rounding.)"""
    N = 200
    rocket = segrocket.rocket_matrices(N, segrocket.beam_parameters(
        N, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))
    resp = simulate(rocket, "delta", "alpha1")
    assert resp.stable and resp.at_rest
    assert resp.t.size <= 400_001
    assert resp.loop is not None
    settle = resp.settling_time["alpha1"]
    assert settle == pytest.approx(_local_settling(resp.loop, "alpha1", settle), abs=1e-4)
    coarse = simulate(segrocket.rocket_matrices(100, segrocket.beam_parameters(
        100, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)), "delta", "alpha1")
    assert settle == pytest.approx(coarse.settling_time["alpha1"], abs=1e-3)
