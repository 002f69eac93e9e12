"""Benchmark of the inverse eigenvalue solvers and of the levels of their check.

For n from 10 to 5000 on two data sets, prints for ``jacobi_from_spectrum``:

* the error max(|d - d*|, |e - e*|) / ||J*|| of RKPW (and of the paper's Lanczos and the
  dense O(n^3) Householder oracle, up to ``--dense-max``);
* the times of RKPW raw (``check=False``), with the default check, and with the full
  certificate (``certify=True``), and the ratios default / raw (the target: at most 2 at
  n = 5000) and certify / raw, all measured in the same run (best of a few);
* what the default check says of each method's result ("ok" / "refused");
* whether the full certificate's numbers (residuals, bounds, indices) are those of the
  baseline revision's check (``--baseline``, imported by bench/_baseline.py), up to
  ``--compare-max``.

Data: ``legendre``, the Gauss-Legendre rule, whose Jacobi matrix J* is known exactly;
``equispaced``, equispaced nodes in [0, 1] with equal weights (hard for the plain
recursion), J* the dense oracle's (up to ``--dense-max``; none above).

    python bench/core.py [--max-n 5000] [--dense-max 2000] [--baseline 66e0470]
"""

import argparse
import importlib
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
from scipy.linalg import eigh_tridiagonal

from segrocket import IllConditionedError, jacobi_from_spectrum
from segrocket.core._certify import jacobi_check
from segrocket.core._jacobi import solve_scaled

sys.path.insert(0, str(Path(__file__).parent))
from _baseline import import_revision, short_revision


def legendre(n):
    k = np.arange(1, n)
    return np.zeros(n), k / np.sqrt(4.0 * k * k - 1.0)


def best_time(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def verdict(lam, w, method):
    try:
        jacobi_from_spectrum(lam, w, method=method)
    except IllConditionedError:
        return "refused"
    return "ok"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-n", type=int, default=5000)
    parser.add_argument("--dense-max", type=int, default=2000,
                        help="largest n for the O(n^3) oracle")
    parser.add_argument("--baseline", default="66e0470")
    parser.add_argument("--compare-max", type=int, default=2000,
                        help="largest n whose certificate is compared with the baseline's")
    args = parser.parse_args()
    import_revision(args.baseline)
    old_check = importlib.import_module("segrocket_baseline.core._certify").jacobi_check
    sizes = [n for n in (10, 30, 100, 300, 1000, 2000, 5000) if n <= args.max_n]
    print(f"times in s; certificate compared with {short_revision(args.baseline)}")
    print(f"{'case':>10} {'n':>5} | {'rkpw err':>8} {'lanczos':>8} {'dense':>8} | "
          f"{'raw':>7} {'default':>7} {'certify':>7} | {'default/raw':>11} "
          f"{'certify/raw':>11} | default check lanczos/rkpw/dense | certificate")
    for case, n in [(c, n) for c in ("legendre", "equispaced") for n in sizes]:
        dense = n <= args.dense_max
        if case == "legendre":
            d0, e0 = legendre(n)
            lam, U = eigh_tridiagonal(d0, -e0)
            w = U[0] ** 2
        else:
            lam, w = np.linspace(0.0, 1.0, n), np.full(n, 1.0 / n)
            d0, e0 = (jacobi_from_spectrum(lam, w, method="dense", check=False) if dense
                      else (None, None))
        repeat = 5 if n <= 1000 else 2
        errors = {}
        for method in ("rkpw", "lanczos", "dense"):
            if d0 is None or (method == "dense" and not dense):
                errors[method] = "-"
                continue
            d, e = jacobi_from_spectrum(lam, w, method=method, check=False)
            norm = np.abs(d0).max() + 2 * np.abs(e0).max()
            errors[method] = f"{max(np.abs(d - d0).max(), np.abs(e - e0).max()) / norm:.1e}"
        times = {}
        for level, kw in (("raw", {"check": False}), ("default", {}),
                          ("certify", {"certify": True})):
            times[level] = best_time(partial(jacobi_from_spectrum, lam, w, **kw),
                                     1 if level == "certify" and n > 1000 else repeat)[0]
        says = "/".join(verdict(lam, w, m) if m != "dense" or dense else "-"
                        for m in ("lanczos", "rkpw", "dense"))
        same = "-"
        if n <= args.compare_max:
            s = solve_scaled(lam, w, "rkpw")
            ours = jacobi_check(s.x, s.p, s.d, s.e, certify=True)
            theirs = old_check(s.x, s.p, s.d, s.e)
            same = "same" if ours == theirs else f"differs: {ours} vs {theirs}"
        print(f"{case:>10} {n:>5} | {errors['rkpw']:>8} {errors['lanczos']:>8} "
              f"{errors['dense']:>8} | {times['raw']:7.3f} {times['default']:7.3f} "
              f"{times['certify']:7.3f} | {times['default'] / times['raw']:11.2f} "
              f"{times['certify'] / times['raw']:11.2f} | {says:>33} | {same}", flush=True)


if __name__ == "__main__":
    main()
