"""Benchmark of ``critical_thrust``: this tree against a baseline revision, in the same run.

The baseline is a git revision (default ``66e0470``: the QZ route on the
scaled pencil), imported next to this checkout by ``bench/_baseline.py``.
Both run in this process, alternating N by N; the best of ``--repeat``
calls is reported per N, with the ratio of the times and both results side
by side: the kind, the modes, the thrust, the certified accuracies, and the
relative difference of the thrusts against the sum of the two accuracies
(the two results must agree within it).

The case is the 30 m, 1.5e5 kg Vega split into N segments
(``beam_parameters(N, length=30, mass=1.5e5, EI=6e8)``), or with ``--case
vega`` Table 1's values per segment. BLAS runs single-threaded unless
``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` say otherwise (on a shared
2-core machine, threads make the timings noisy rather than faster).

    python bench/stability.py [--sizes 3 10 50 200 500] [--case beam] [--repeat 1]
        [--baseline 66e0470]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "1"))

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import segrocket
from _baseline import import_revision


def measure(package, n: int, case: str, repeat: int) -> dict[str, object]:
    """Best time of ``critical_thrust`` of ``package`` at N = ``n`` and its result."""
    params = (None if case == "vega" else
              dict(package.beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0)))
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        crit = package.critical_thrust(n, params)
        best = min(best, time.perf_counter() - t)
    return {"n": n, "time": best, "kind": crit.kind, "modes": list(crit.modes),
            "thrust": crit.thrust, "accuracy": crit.accuracy}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 50, 200, 500])
    parser.add_argument("--case", choices=("beam", "vega"), default="beam")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--baseline", default="66e0470")
    args = parser.parse_args()
    old = import_revision(args.baseline)
    for package in (old, segrocket):
        package.critical_thrust(4)  # imports (scipy.optimize) outside the timings
    base, here = [], []
    for n in args.sizes:
        base.append(measure(old, n, args.case, args.repeat))
        here.append(measure(segrocket, n, args.case, args.repeat))
    threads = os.environ.get("OPENBLAS_NUM_THREADS", os.environ.get("OMP_NUM_THREADS", "1"))
    print(f"critical_thrust, case {args.case}, best of {args.repeat}, BLAS threads {threads}; "
          f"baseline {args.baseline} vs this tree")
    print(f"{'N':>4} {'base [s]':>9} {'this [s]':>9} {'ratio':>6}  {'kind':<10} {'modes':<6} "
          f"{'T base [N]':>20} {'T this [N]':>20} {'acc base':>8} {'acc this':>8} "
          f"{'|dT|/T':>8} {'agree':>5}")
    for b, h in zip(base, here, strict=True):
        same = b["kind"] == h["kind"] and b["modes"] == h["modes"]
        rel = abs(h["thrust"] - b["thrust"]) / b["thrust"]
        agree = same and rel <= b["accuracy"] + h["accuracy"]
        kind = h["kind"] if same else f"{b['kind']}/{h['kind']}"
        modes = ",".join(map(str, h["modes"]))
        print(f"{h['n']:>4} {b['time']:>9.3f} {h['time']:>9.3f} {b['time'] / h['time']:>6.1f}  "
              f"{kind:<10} {modes:<6} {b['thrust']:>20.12g} {h['thrust']:>20.12g} "
              f"{b['accuracy']:>8.0e} {h['accuracy']:>8.0e} {rel:>8.1e} "
              f"{'yes' if agree else 'NO':>5}")


if __name__ == "__main__":
    main()
