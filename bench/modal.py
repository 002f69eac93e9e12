"""Benchmark of ``modal_form``: against ``scipy.linalg.eig(K, M)``, against a Cholesky
reduction followed by ``scipy.linalg.eig``, and against a baseline revision, in one run.

The case is the 30 m, 1.5e5 kg vehicle split into N segments under 2.3 MN of thrust
(``beam_parameters(N, length=30, mass=1.5e5, EI=6e8, thrust=2.3e6)``). For each N the
best of ``--repeat`` calls of each is reported, with the ratios, whether each
``modal_form`` succeeded (the baseline refuses the spectrum from about N = 200), and
the largest ratio of this tree's eigenvalue bound to its eigenvalue. BLAS runs
single-threaded unless ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` say otherwise.

    python bench/modal.py [--sizes 24 100 200 500 1000] [--repeat 3] [--baseline ff4e191]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "1"))

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parent))

import segrocket
from _baseline import import_revision, short_revision


def best(f, repeat):
    """Best time of ``repeat`` calls of ``f`` and its last result (or the exception)."""
    top, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        try:
            out = f()
        except segrocket.SegrocketError as exc:
            out = exc
        except Exception as exc:  # the baseline's own error classes
            out = exc
        top = min(top, time.perf_counter() - t)
    return top, out


def cholesky_eig(M, K):
    L = np.linalg.cholesky(M)
    S = scipy.linalg.solve_triangular(L, K, lower=True)
    A = scipy.linalg.solve_triangular(L, S.T, lower=True).T
    return scipy.linalg.eig(A)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[24, 100, 200, 500, 1000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default="ff4e191")
    args = parser.parse_args()
    old = import_revision(args.baseline)
    print(f"baseline {short_revision(args.baseline)}, OPENBLAS_NUM_THREADS="
          f"{os.environ['OPENBLAS_NUM_THREADS']}")
    print(f"{'N':>5} {'modal_form':>10} {'eig(K,M)':>9} {'chol+eig':>9} {'baseline':>9} "
          f"{'/eig':>6} {'/chol':>6} {'/base':>6}  this / baseline  max bound/lambda")
    for n in args.sizes:
        params = segrocket.beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
        rocket = segrocket.rocket_matrices(n, params)
        rocket_old = old.rocket_matrices(n, dict(params))
        t_new, new = best(lambda r=rocket: segrocket.modal_form(r), args.repeat)
        t_qz, _ = best(lambda r=rocket: scipy.linalg.eig(r.K, r.M), args.repeat)
        t_ch, _ = best(lambda r=rocket: cholesky_eig(r.M, r.K), args.repeat)
        t_old, base = best(lambda r=rocket_old: old.modal_form(r), args.repeat)
        ok = lambda m: "ok" if not isinstance(m, Exception) else type(m).__name__  # noqa: E731
        rel = (float(np.max(new.eigenvalue_bound[1:] / new.eigenvalues[1:]))
               if not isinstance(new, Exception) else float("nan"))
        print(f"{n:5d} {t_new:10.4f} {t_qz:9.4f} {t_ch:9.4f} {t_old:9.4f} "
              f"{t_new / t_qz:6.2f} {t_new / t_ch:6.2f} {t_new / t_old:6.2f}  "
              f"{ok(new):>4} / {ok(base):<14} {rel:.2e}", flush=True)


if __name__ == "__main__":
    main()
