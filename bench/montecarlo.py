"""Throughput of a Monte-Carlo campaign: samples/s per backend, and where a sample's time goes.

The campaign of the acceptance check: the Table 1 rocket (N = 3), k, m, I per segment
+-10 %, T +-5 %, sensor delay 0-5 ms; metrics feasible pairs, settling time and delay margin
of (delta, alpha1).

    python bench/montecarlo.py                 # 200 samples per backend, then a profile
    python bench/montecarlo.py --n 10000 --backends processes
    python bench/montecarlo.py --dask          # also a LocalCluster of 2 workers

The per-call profile times one sample's public calls (one BLAS thread, as in a campaign),
and the delay margin as a campaign's chunk searches it (``loop_margins_batch`` over the
profile's loops, per loop); "none" also reports the CPU time a sample takes (less dependent
on other load on the machine than the wall time).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import segrocket
from segrocket import Uniform
from segrocket.wavecontrol._margins import loop_margins_batch

DISPERSIONS = {"k": Uniform(rel=0.1), "m": Uniform(rel=0.1), "I": Uniform(rel=0.1),
               "T": Uniform(rel=0.05), "sensor_delay": Uniform(0.0, 0.005)}
METRICS = ("feasible_pairs", "settling_time", "delay_margin")


def campaign(n: int, backend: object) -> tuple[float, float, segrocket.MonteCarloResult]:
    """Wall time, this process's CPU time and the result of ``n`` samples."""
    start, cpu = time.perf_counter(), time.process_time()
    result = segrocket.monte_carlo(segrocket.rocket_matrices(3), DISPERSIONS, n,
                                   metrics=METRICS, backend=backend)
    return time.perf_counter() - start, time.process_time() - cpu, result


def _same(a: segrocket.MonteCarloResult, b: segrocket.MonteCarloResult) -> bool:
    return all(np.array_equal(a.metrics[k], b.metrics[k], equal_nan=True) for k in a.metrics)


def profile(repeats: int = 30) -> None:
    from threadpoolctl import threadpool_limits

    params = {"k": (6.3e7, 5.7e7), "m": (5.2e4, 4.9e4, 5.0e4), "T": 2.35e6}
    nominal = segrocket.rocket_matrices(3)
    chain0 = segrocket.rocket_chain(nominal, "delta", "alpha1")
    steps = {}
    ideal = []
    shared = segrocket.wbc(chain0)  # a campaign's chunk flies one controller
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
            loop.dc_loop.delay_margin()  # the campaign's: the loop without its delay
            marks.append(time.perf_counter())
            ideal.append(segrocket.close_loop(segrocket.rocket_plant(rocket, chain0), shared,
                                              sensor_delay=0.003).dc_loop)
            for name, a, b in zip(["rocket_matrices", "modal_form", "screen", "close_loop",
                                   "step_response", "delay_margin"], marks, marks[1:],
                                  strict=False):
                steps.setdefault(name, []).append(b - a)
        start = time.perf_counter()
        loop_margins_batch(ideal, "sensor", gains=False)
        batched = (time.perf_counter() - start) / len(ideal)
    total = sum(np.median(v) for v in steps.values())
    print(f"one sample, median of {repeats} (ms):")
    for name, values in steps.items():
        print(f"  {name:16s} {1e3 * np.median(values):7.2f}")
    print(f"  {'total':16s} {1e3 * total:7.2f}")
    print(f"  {'delay_margin in a chunk of ' + str(len(ideal)):16s} {1e3 * batched:7.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--backends", nargs="*", default=["none", "processes"])
    parser.add_argument("--dask", action="store_true")
    args = parser.parse_args()
    reference = None

    def report(name: str, seconds: float, cpu: float, result: segrocket.MonteCarloResult
               ) -> None:
        nonlocal reference
        same = "" if reference is None else f", identical to the first: {_same(reference, result)}"
        reference = reference or result
        # the CPU time is this process's: per sample for the in-process run only
        per = f", {1e3 * cpu / args.n:5.2f} ms CPU a sample" if name == "none" else ""
        print(f"{name:10s} {args.n} samples in {seconds:6.1f} s: {args.n / seconds:6.1f} "
              f"samples/s{per}{same}", flush=True)

    for name in args.backends:
        report(name, *campaign(args.n, None if name == "none" else name))
    if args.dask:
        from distributed import Client, LocalCluster
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            report("dask", *campaign(args.n, client))
    profile()


if __name__ == "__main__":
    main()
