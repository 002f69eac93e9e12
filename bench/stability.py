"""Benchmark of ``critical_thrust``: this tree against a baseline revision, in the same run.

The baseline is a git revision (default ``66e0470``: the QZ route on the
scaled pencil) checked out with ``git worktree add --detach`` into a
temporary directory (kept for the next run) and imported from there. Each
implementation runs in its own subprocess (both are the package
``segrocket``); the best of ``--repeat`` calls is reported per N, with the
ratio of the times and both results side by side: the kind, the modes, the
thrust, the certified accuracies, and the relative difference of the
thrusts against the sum of the two accuracies (the two results must agree
within it).

The case is the 30 m, 1.5e5 kg Vega split into N segments
(``beam_parameters(N, length=30, mass=1.5e5, EI=6e8)``), or with ``--case
vega`` Table 1's values per segment. BLAS runs single-threaded unless
``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` say otherwise (on a shared
2-core machine, threads make the timings noisy rather than faster).

    python bench/stability.py [--sizes 3 10 50 200 500] [--case beam] [--repeat 1]
        [--baseline 66e0470]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = r"""
import json, sys, time
from segrocket import beam_parameters, critical_thrust
sizes, case, repeat = json.loads(sys.argv[1]), sys.argv[2], int(sys.argv[3])
critical_thrust(4)   # imports (scipy.optimize) outside the timings
out = []
for n in sizes:
    params = (None if case == "vega" else
              dict(beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0)))
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        crit = critical_thrust(n, params)
        best = min(best, time.perf_counter() - t)
    out.append({"n": n, "time": best, "kind": crit.kind, "modes": list(crit.modes),
                "thrust": crit.thrust, "accuracy": crit.accuracy,
                "evaluations": int(crit.path_thrusts.size)})
print(json.dumps(out))
"""


def baseline_tree(revision: str) -> Path:
    """A detached worktree of ``revision`` under the temporary directory (made once)."""
    path = Path(tempfile.gettempdir()) / f"segrocket-bench-{revision}"
    if not (path / "src" / "segrocket").is_dir():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path),
                        revision], check=True, capture_output=True)
    return path


def run(src: Path, sizes: list[int], case: str, repeat: int) -> list[dict[str, object]]:
    env = dict(os.environ, PYTHONPATH=str(src))
    env.setdefault("OPENBLAS_NUM_THREADS", env.get("OMP_NUM_THREADS", "1"))
    done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(sizes), case, str(repeat)],
                          env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 50, 200, 500])
    parser.add_argument("--case", choices=("beam", "vega"), default="beam")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--baseline", default="66e0470")
    args = parser.parse_args()
    base = run(baseline_tree(args.baseline) / "src", args.sizes, args.case, args.repeat)
    here = run(ROOT / "src", args.sizes, args.case, args.repeat)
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
