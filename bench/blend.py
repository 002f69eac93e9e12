"""Benchmark of optimise_blend on the paper's 3-segment rocket (budget: under 60 s).

Baseline, measured in the same run: the search by hand, every single
actuator/sensor pair through the public ``simulate`` (the 3 feasible ones of Section 5
simulated, the 9 others rejected by Eq. 30/31). Then ``optimise_blend`` with its defaults
(settling objective, every actuator and sensor, seed 0), and with ``tune=True`` and with
the thruster positions searched. Prints seconds, the ratio to the baseline and the number
of objective evaluations.

    python bench/blend.py [--repeat 1]
"""

import argparse
import time

import segrocket


def _baseline(vega):
    best = float("inf")
    for u in vega.inputs:
        for y in vega.outputs:
            try:
                resp = segrocket.simulate(vega, u, y)
            except segrocket.SignConditionError:
                continue
            best = min(best, max(resp.settling_time[a] for a in vega.outputs))
    return best


def _timed(repeat, call):
    best, value = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        value = call()
        best = min(best, time.perf_counter() - start)
    return best, value


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    vega = segrocket.derive(3).numeric()
    base_t, base_value = _timed(max(args.repeat, 3), lambda: _baseline(vega))
    print(f"baseline: 12 single pairs by hand: {base_t:.3f} s, best slowest settling "
          f"{base_value:.4f} s")
    print("| run | time [s] | / baseline | evaluations | slowest settling [s] |")
    print("|:---|---:|---:|---:|---:|")
    runs = {"optimise_blend(vega)": {},
            "optimise_blend(vega, tune=True)": {"tune": True},
            "optimise_blend(vega, positions=True)": {"positions": True}}
    for label, kwargs in runs.items():
        took, best = _timed(args.repeat, lambda kw=kwargs: segrocket.optimise_blend(vega, **kw))
        print(f"| `{label}` | {took:.1f} | {took / base_t:.0f} | {best.evaluations} "
              f"| {best.settling_time:.4f} |")


if __name__ == "__main__":
    main()
