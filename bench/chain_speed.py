"""Benchmark of the equivalent chain: this checkout against a git revision, same process.

``segrocket.rocket_chain(rocket, "delta", "alpha1", modal=modal)`` (the modal form
computed once, outside the timing) for N = 3 (Table 1), and for N = 24 and 40 the Table 1
vehicle split into N segments (``split`` of bench/simulate.py, built by each package's
``rocket_matrices``). The baseline is the package at ``--baseline`` (default ``66e0470``:
batched kernels, long-double chain assembly, every chain fully certified), imported next
to this checkout by ``bench/_baseline.py``. Columns: best of ``--repeat``
calls each, interleaved, of the baseline, of this checkout's default check and of its
full certificate (``certify=True``), the ratios baseline / now, and how the chains
compare: the largest relative difference of the masses and springs, whether it is within
the baseline's ``error_bound``, and whether ``condition`` and ``error_bound`` of
``certify=True`` equal the baseline's.

    python bench/chain_speed.py [--repeat 7] [--baseline 66e0470] [--sizes 3 24 40]
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

import segrocket
from segrocket.core._modal import modal_form

sys.path.insert(0, str(Path(__file__).parent))
from _baseline import import_revision, short_revision
from simulate import split


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--baseline", default="66e0470")
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 24, 40])
    args = parser.parse_args()
    old = import_revision(args.baseline)
    print(f"baseline {short_revision(args.baseline)}; times in ms, best of {args.repeat}")
    print(f"{'N':>3} | {'baseline':>8} | {'default':>8} | {'certify':>8} | "
          f"{'base/default':>12} | {'base/certify':>12} | masses, springs: max rel. diff "
          f"(baseline bound); condition, error_bound of certify=True")
    for N in args.sizes:
        if N == 3:
            rocket, old_rocket = segrocket.derive(3).numeric(), old.derive(3).numeric()
        else:
            rocket = segrocket.rocket_matrices(N, split(N))
            old_rocket = old.rocket_matrices(N, split(N))
        modal, old_modal = modal_form(rocket), old.modal_form(old_rocket)
        calls = {
            "baseline": partial(old.rocket_chain, old_rocket, "delta", "alpha1", modal=old_modal),
            "default": partial(segrocket.rocket_chain, rocket, "delta", "alpha1", modal=modal),
            "certify": partial(segrocket.rocket_chain, rocket, "delta", "alpha1", modal=modal,
                               certify=True)}
        out = {k: f() for k, f in calls.items()}
        best = dict.fromkeys(calls, np.inf)
        for _ in range(args.repeat):
            for k, f in calls.items():
                t = time.perf_counter()
                f()
                best[k] = min(best[k], time.perf_counter() - t)
        base, full = out["baseline"], out["certify"]
        diff = max(float(np.max(np.abs(full.masses - base.masses) / base.masses)),
                   float(np.max(np.abs(full.springs - base.springs) / base.springs)))
        within = "within" if diff <= base.error_bound else "BEYOND"
        same = ("same" if (full.condition, full.error_bound) == (base.condition,
                                                                 base.error_bound)
                else f"{full.condition:.4g} vs {base.condition:.4g}")
        print(f"{N:>3} | {best['baseline'] * 1e3:>8.2f} | {best['default'] * 1e3:>8.2f} | "
              f"{best['certify'] * 1e3:>8.2f} | {best['baseline'] / best['default']:>12.2f} | "
              f"{best['baseline'] / best['certify']:>12.2f} | {diff:.1e} ({within} "
              f"{base.error_bound:.1e}); {same}", flush=True)


if __name__ == "__main__":
    main()
