"""Benchmark of numeric evaluation in batches.

For uniform N = 3, 6, 10 (and non-uniform N = 3) and all parameters drawn
uniformly within +-20 % of Table 1, prints parameter sets per second for

* ``loop``: one ``rocket.numeric(mapping)`` call per set (the baseline);
* ``batch``: one vectorised ``rocket.numeric({name: array})`` call for the
  whole batch, validation included;
* ``raw``: ``rocket.lambdified(*arrays)`` alone (no validation): for a uniform
  model the monomial form (parameter monomials times constant coefficient
  matrices, C broadcast, not copied per set);
* ``trees``: the same compiled expression trees evaluated entry by entry (the
  form non-uniform models use),

and the ratios batch / loop and raw / trees measured in the same run. Best of
``--repeat``.

    python bench/numeric.py [--sizes 100 10000 100000] [--repeat 3]
"""

import argparse
import time

import numpy as np

from segrocket import VEGA, derive
from segrocket.model._compiled import CompiledMatrices


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def draws(rocket, size, rng):
    n = rocket.n_segments
    if rocket.uniform:
        return {k: VEGA[k] * rng.uniform(0.8, 1.2, size) for k in VEGA}
    lengths = {"m": n, "I": n, "h": n, "k": n - 1}
    out = {k: VEGA[k] * rng.uniform(0.8, 1.2, (size, lengths[k])) for k in lengths}
    out["T"] = VEGA["T"] * rng.uniform(0.8, 1.2, size)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 10_000, 100_000])
    parser.add_argument("--loop", type=int, default=2000, help="sets evaluated one by one")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print("| model | batch size | loop [sets/s] | batch [sets/s] | raw lambdified [sets/s] "
          "| trees [sets/s] | batch / loop | raw / trees | C copied per set |")
    print("|:---|---:|---:|---:|---:|---:|---:|---:|:---|")
    for n, uniform in ((3, True), (6, True), (10, True), (3, False)):
        rocket = derive(n, uniform=uniform)
        rocket.numeric()  # build the lambdified function outside the timings
        trees = CompiledMatrices(rocket.parameter_names,
                                 [(shape, t) for shape, t, _ in
                                  (rocket.trees[k] for k in "MKBC")], monomials=False)
        one = draws(rocket, args.loop, rng)
        sets = [{k: v[i] for k, v in one.items()} for i in range(args.loop)]
        loop_rate = args.loop / best(
            lambda rocket=rocket, sets=sets: [rocket.numeric(s) for s in sets], args.repeat)
        label = f"N={n} {'uniform' if uniform else 'non-uniform'}"
        for size in args.sizes:
            params = draws(rocket, size, rng)
            # the raw call signature takes the values in parameter order (private helper)
            values = rocket._evaluator()._ordered(rocket.numeric_batch(params).params)
            batch_rate = size / best(
                lambda rocket=rocket, params=params: rocket.numeric_batch(params), args.repeat)
            raw_rate = size / best(
                lambda rocket=rocket, values=values: rocket.lambdified(*values), args.repeat)
            tree_rate = size / best(lambda trees=trees, values=values: trees(*values),
                                    args.repeat)
            check = rocket.numeric_batch(params)[size // 2]
            ref = rocket.numeric({k: v[size // 2] for k, v in params.items()})
            assert np.allclose(check.K, ref.K, rtol=1e-14, atol=0), "batch != single"
            fast, slow = rocket.lambdified(*values), trees(*values)
            for x, y in zip(fast, slow, strict=True):
                assert np.abs(x - y).max() <= 1e-14 * np.abs(y).max(), "monomials != trees"
            copied = "no (broadcast)" if fast[3].strides[0] == 0 else "yes"
            print(f"| {label} | {size} | {loop_rate:.3g} | {batch_rate:.3g} | {raw_rate:.3g} "
                  f"| {tree_rate:.3g} | {batch_rate / loop_rate:.0f}x "
                  f"| {raw_rate / tree_rate:.1f}x | {copied} |", flush=True)


if __name__ == "__main__":
    main()
