"""Benchmark of simulate: the blocked exact step response against the old time loop.

The baseline is the step response as it was before (kept here verbatim, only renamed):
``z_(k+1) = Phi z_k + Gamma`` stepped in a Python loop over every sample (20 per period
of the fastest mode), metrics read off the grid. The new ``step_response`` computes the
same exact samples blockwise (no time loop) on a grid of 4 samples per period and
locates the metrics between samples. Rockets of N = 3, 24 and 40 segments: Table 1 for
N = 3, for N = 24 and 40 the Table 1 vehicle split into N segments (m = M/N, h = L/N,
k = EI/h, I = m h^2/12; derived with method="closed-form"). Best of ``--repeat`` rounds
in one process, old and new alternating within each round.

    python bench/simulate.py [--repeat 3]

On a shared machine set ``OPENBLAS_NUM_THREADS=1``: a threaded BLAS whose threads wait
for busy cores makes both timings erratic (2-10x).

Columns: the whole ``simulate`` call (chain, controller, loop, response) with the old
loop and with the new scheme, their ratio; the new scheme on the old grid (same number
of samples) isolates the blocked propagation; the settling time of the sensor output
from both (the old one is read off the grid).
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np
import scipy.linalg

import segrocket
from segrocket._errors import TuningError
from segrocket._validation import FloatArray, check_type, real_number
from segrocket.wavecontrol import _simulation, _step
from segrocket.wavecontrol._closed_loop import ClosedLoop
from segrocket.wavecontrol._step import SETTLING_BAND, StepResponse


def split(N: int) -> dict[str, float]:
    m, h = 1.5e5 / N, 30.0 / N
    return {"m": m, "h": h, "k": 6e8 / h, "I": m * h * h / 12}


def old_step_response(loop, r=1.0, *, t_end=None, n_samples=None):
    """The step response before the blocked scheme (the baseline), verbatim."""
    check_type("loop", loop, ClosedLoop, " (see close_loop)")
    r = real_number("r", r, error=TuningError)
    if r == 0:
        raise TuningError("r must be a non-zero step, got 0.0")
    A, B = loop.A, loop.B * r
    N = A.shape[0]
    # Balance (a diagonal similarity) so that eigenvectors of the badly scaled delay
    # states stay accurate: A_b = T^-1 A T, B_b = T^-1 B.
    A_b, T = scipy.linalg.matrix_balance(A, permute=False)
    B_b = B / np.diag(T)
    lam, left = scipy.linalg.eig(A_b, left=True, right=False)
    scale = max(np.abs(lam).max(), 1e-300)
    is_zero = np.abs(lam) <= 1e-9 * scale
    n_zero = int(is_zero.sum())
    L = np.real(left[:, is_zero])
    if L.size:
        L, _ = np.linalg.qr(L)
    excited = bool(L.size and np.abs(L.T @ B_b).max() > 1e-6 * np.abs(B_b).max())
    others = lam[~is_zero]
    stable = bool(np.all(others.real < 0)) and not excited
    if t_end is None:
        sigma = -others.real.max() if others.size and stable else 1.0
        t_end = float(np.clip(10.0 / sigma, 10.0, 1e5))
    if n_samples is None:
        fastest = np.abs(others).max() if others.size else 1.0
        n_samples = int(np.clip(t_end * fastest / (2 * np.pi) * 20, 2001, 400001))
    t = np.linspace(0.0, t_end, n_samples)
    dt = t[1] - t[0]
    aug = np.zeros((N + 1, N + 1))
    aug[:N, :N], aug[:N, N] = A * dt, B * dt
    Phi = scipy.linalg.expm(aug)
    Ad, Bd = Phi[:N, :N], Phi[:N, N]
    Z = np.empty((n_samples, N))
    z = np.zeros(N)
    for k in range(n_samples):
        Z[k] = z
        z = Ad @ z + Bd
    Y = Z @ loop.Yz.T
    V = Z @ loop.Vz.T

    if stable:
        lhs = np.vstack([A_b, L.T]) if L.size else A_b
        rhs = np.concatenate([-B_b, np.zeros(L.shape[1])]) if L.size else -B_b
        z_inf = np.diag(T) * np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        finals = loop.Yz @ z_inf
    else:
        finals = np.full(len(loop.names), np.nan)
    y: dict[str, FloatArray] = {}
    final: dict[str, float] = {}
    settle: dict[str, float] = {}
    over: dict[str, float] = {}
    for i, name in enumerate(loop.names):
        yi = Y[:, i]
        y[name] = yi
        final[name] = float(finals[i])
        if not stable or final[name] == 0 or not np.isfinite(final[name]):
            settle[name], over[name] = np.inf, np.nan
            continue
        outside = np.flatnonzero(np.abs(yi - final[name]) > SETTLING_BAND * abs(final[name]))
        if outside.size == 0:
            settle[name] = 0.0
        elif outside[-1] == n_samples - 1:
            settle[name] = np.inf
        else:
            settle[name] = float(t[outside[-1] + 1])
        over[name] = float(max(0.0, (np.sign(final[name]) * yi).max() - abs(final[name]))
                           / abs(final[name]) * 100.0)
    peak = np.abs(V).max()
    residual = float(np.abs(V[-1]).max() / peak) if peak > 0 else 0.0
    return StepResponse(t, y, final, settle, over, stable and residual < 1e-3, stable, n_zero,
                        excited, lam, loop.names[loop.sensor_index], float(r))


def best(fns, repeat):
    """Best time of each of ``fns`` over ``repeat`` rounds, the functions interleaved within
    a round (so that a slow spell of a shared machine hits all of them alike) and the
    garbage collector off while timing (as timeit does: a collection of the SymPy objects
    left by the derivation would otherwise land in some calls). Returns (times, outputs)."""
    outs = [None] * len(fns)
    times = [np.inf] * len(fns)
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeat):
            for i, fn in enumerate(fns):
                t = time.perf_counter()
                outs[i] = fn()
                times[i] = min(times[i], time.perf_counter() - t)
    finally:
        gc.enable()
    return times, outs


def _old_simulate(rocket):
    """simulate with the old step response swapped in for one call."""
    original = _simulation.step_response
    _simulation.step_response = old_step_response
    try:
        return segrocket.simulate(rocket, *PAIR)
    finally:
        _simulation.step_response = original


PAIR = ("delta", "alpha1")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{'N':>3} {'states':>6} | {'old simulate s':>14} {'samples':>8} | "
          f"{'new simulate s':>14} {'samples':>8} | {'old/new':>7} | "
          f"{'new, old grid s':>15} {'old/new same grid':>17} | settling old / new [s]")
    for N in (3, 24, 40):
        rocket = (segrocket.derive(3).numeric() if N == 3
                  else segrocket.derive(N, method="closed-form", cache=False).numeric(split(N)))
        (t_new, t_old), (new, old) = best(
            [lambda rocket=rocket: segrocket.simulate(rocket, *PAIR),
             lambda rocket=rocket: _old_simulate(rocket)], args.repeat)
        grid = old.t.size
        loop = _loop(rocket, PAIR)
        t_end = float(old.t[-1])
        (t_grid, t_loop_only), _ = best(
            [lambda loop=loop, t_end=t_end, grid=grid: _step.step_response(
                loop, t_end=t_end, n_samples=grid),
             lambda loop=loop: old_step_response(loop)], args.repeat)
        n_states = loop.n_states
        print(f"{N:>3} {n_states:>6} | {t_old:14.3f} {grid:>8} | {t_new:14.3f} "
              f"{new.t.size:>8} | {t_old / t_new:7.1f} | {t_grid:15.3f} "
              f"{t_loop_only / t_grid:17.1f} | {old.settling_time['alpha1']:.6f} / "
              f"{new.settling_time['alpha1']:.6f}", flush=True)


def _loop(rocket, pair):
    chain = segrocket.rocket_chain(rocket, *pair)
    return segrocket.close_loop(segrocket.rocket_plant(rocket, chain), segrocket.wbc(chain))


if __name__ == "__main__":
    main()
