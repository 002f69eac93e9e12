"""Throughput of a Monte-Carlo campaign: samples/s per backend, and where a sample's time goes.

The campaign of the acceptance check: the Table 1 rocket (N = 3), k, m, I per segment
+-10 %, T +-5 %, sensor delay 0-5 ms; metrics feasible pairs, settling time and delay margin
of (delta, alpha1).

    python bench/montecarlo.py                 # 200 samples per backend, then a profile
    python bench/montecarlo.py --n 10000 --backends processes
    python bench/montecarlo.py --dask          # also a LocalCluster of 2 workers

The per-call profile times one sample's public calls (one BLAS thread, as in a campaign).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import segrocket
from segrocket import Uniform

DISPERSIONS = {"k": Uniform(rel=0.1), "m": Uniform(rel=0.1), "I": Uniform(rel=0.1),
               "T": Uniform(rel=0.05), "sensor_delay": Uniform(0.0, 0.005)}
METRICS = ("feasible_pairs", "settling_time", "delay_margin")


def campaign(n: int, backend: object) -> tuple[float, segrocket.MonteCarloResult]:
    start = time.perf_counter()
    result = segrocket.monte_carlo(segrocket.rocket_matrices(3), DISPERSIONS, n,
                                   metrics=METRICS, backend=backend)
    return time.perf_counter() - start, result


def _same(a: segrocket.MonteCarloResult, b: segrocket.MonteCarloResult) -> bool:
    return all(np.array_equal(a.metrics[k], b.metrics[k], equal_nan=True) for k in a.metrics)


def profile(repeats: int = 30) -> None:
    from threadpoolctl import threadpool_limits

    params = {"k": (6.3e7, 5.7e7), "m": (5.2e4, 4.9e4, 5.0e4), "T": 2.35e6}
    nominal = segrocket.rocket_matrices(3)
    chain0 = segrocket.rocket_chain(nominal, "delta", "alpha1")
    steps = {}
    with threadpool_limits(1, "blas"):
        for _ in range(repeats):
            marks = [time.perf_counter()]
            rocket = segrocket.rocket_matrices(3, params)
            marks.append(time.perf_counter())
            modal = segrocket.modal_form(rocket)
            marks.append(time.perf_counter())
            segrocket.screen(modal)
            marks.append(time.perf_counter())
            loop = segrocket.close_loop(segrocket.rocket_plant(rocket, chain0),
                                        segrocket.wbc(chain0), sensor_delay=0.003)
            marks.append(time.perf_counter())
            segrocket.step_response(loop)
            marks.append(time.perf_counter())
            loop.delay_margin()
            marks.append(time.perf_counter())
            for name, a, b in zip(["rocket_matrices", "modal_form", "screen", "close_loop",
                                   "step_response", "delay_margin"], marks, marks[1:],
                                  strict=False):
                steps.setdefault(name, []).append(b - a)
    total = sum(np.median(v) for v in steps.values())
    print(f"one sample, median of {repeats} (ms):")
    for name, values in steps.items():
        print(f"  {name:16s} {1e3 * np.median(values):7.2f}")
    print(f"  {'total':16s} {1e3 * total:7.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--backends", nargs="*", default=["none", "processes"])
    parser.add_argument("--dask", action="store_true")
    args = parser.parse_args()
    reference = None
    for name in args.backends:
        seconds, result = campaign(args.n, None if name == "none" else name)
        same = "" if reference is None else f", identical to the first: {_same(reference, result)}"
        reference = reference or result
        print(f"{name:10s} {args.n} samples in {seconds:6.1f} s: {args.n / seconds:6.1f} "
              f"samples/s{same}")
    if args.dask:
        from distributed import Client, LocalCluster
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
                Client(cluster) as client:
            seconds, result = campaign(args.n, client)
            print(f"{'dask':10s} {args.n} samples in {seconds:6.1f} s: "
                  f"{args.n / seconds:6.1f} samples/s")
    profile()


if __name__ == "__main__":
    main()
