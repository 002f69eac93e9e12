"""Benchmark of ``simulate``: this checkout against a baseline git revision, same process.

``simulate(rocket, "delta", "alpha1")`` (chain, controller, loop and exact step response)
for rockets of N = 3, 24 and 40 segments: Table 1 for N = 3, for N = 24 and 40 the
Table 1 vehicle split into N segments (m = M/N, h = L/N, k = EI/h, I = m h^2/12; derived
with ``method="closed-form"``). The baseline is the package at ``--baseline`` (a git
revision, checked out with ``git worktree`` and imported as ``segrocket_baseline``, see
``bench/_baseline.py``), timed in the same process, the two alternating within each of
``--repeat`` rounds (best of the rounds, garbage collector off while timing).

    python bench/simulate.py [--repeat 3] [--baseline 66e0470]

On a shared machine set ``OPENBLAS_NUM_THREADS=1``: a threaded BLAS whose threads wait
for busy cores makes both timings erratic.

Columns: N, the closed loop's number of states, the baseline's time and number of samples,
this checkout's, their ratio, and the settling time of the sensor output from both.
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np

import segrocket
from _baseline import import_revision

PAIR = ("delta", "alpha1")


def split(N: int) -> dict[str, float]:
    """The Table 1 vehicle (30 m, 1.5e5 kg, EI = 6e8 N m^2) split into N segments."""
    m, h = 1.5e5 / N, 30.0 / N
    return {"m": m, "h": h, "k": 6e8 / h, "I": m * h * h / 12}


def best(fns: list[Callable[[], Any]], repeat: int) -> tuple[list[float], list[Any]]:
    """Best time of each of ``fns`` over ``repeat`` rounds, the functions interleaved within
    a round (so that a slow spell of a shared machine hits all of them alike) and the
    garbage collector off while timing (as timeit does). Returns (times, outputs)."""
    outs: list[Any] = [None] * len(fns)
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


def rocket(package: Any, N: int) -> Any:
    """The N-segment rocket of ``package`` (this checkout or the baseline)."""
    if N == 3:
        return package.derive(3, cache=False).numeric()
    return package.derive(N, method="closed-form", cache=False).numeric(split(N))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default="66e0470", help="git revision of the baseline")
    args = parser.parse_args()
    old = import_revision(args.baseline)
    print(f"baseline: {args.baseline}; times are the whole simulate call, best of "
          f"{args.repeat}")
    print(f"{'N':>3} {'states':>6} | {'baseline s':>10} {'samples':>8} | "
          f"{'this s':>8} {'samples':>8} | {'baseline/this':>13} | settling baseline / this [s]")
    for N in (3, 24, 40):
        now_rocket, old_rocket = rocket(segrocket, N), rocket(old, N)
        (t_now, t_old), (now, then) = best(
            [lambda r=now_rocket: segrocket.simulate(r, *PAIR),
             lambda r=old_rocket: old.simulate(r, *PAIR)], args.repeat)
        states = now.loop.A.shape[0] if now.loop is not None else -1
        print(f"{N:>3} {states:>6} | {t_old:10.3f} {then.t.size:>8} | {t_now:8.3f} "
              f"{now.t.size:>8} | {t_old / t_now:13.2f} | "
              f"{then.settling_time['alpha1']:.6f} / {now.settling_time['alpha1']:.6f}",
              flush=True)


if __name__ == "__main__":
    main()
