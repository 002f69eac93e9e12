"""Benchmark of the symbolic derivation.

Every measurement runs in a fresh Python process with the cache off
(``derive(..., cache=False)``), timing the ``derive`` call itself (the
lazy import of ``sympy.physics.mechanics`` included, interpreter start-up and
``import segrocket`` excluded). For each N it prints:

* ``derive`` (Kane's method from kinematics linearised to the order needed);
* the straightforward Kane route (``KanesMethod.linearize``, the test oracle of
  ``tests/symbolic_oracles.py``), only while it stays under ``--cap`` seconds
  (a run that hits the cap is killed and reported as ``> cap``; larger N are
  then skipped);
* the ratio straightforward / ``derive``, measured in the same run;
* the closed-form oracle's time, and whether each oracle's canonical matrices
  are *identical* to ``derive``'s (SHA-256 of ``srepr`` of M, K, B, C).

Then the CLI in new processes: ``segrocket derive --segments N -q`` with an
empty cache, then again (cache hit), wall-clock, median of ``--repeat``.
Last, the budgets ``derive`` is held to, against its measured times: uniform
N = 40 <= 15 s and N = 64 <= 60 s, non-uniform N = 10 <= 10 s, each with
matrices identical to the closed form.

    python bench/derive.py [--max-n 12] [--extra 16 20 40 64] [--cap 120] [--nonuniform 10]
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The oracles live with the tests (``tests/symbolic_oracles.py``).
TESTS = str(Path(__file__).resolve().parents[1] / "tests")

CHILD = r"""
import hashlib, json, sys, time
import sympy as sp
from segrocket import derive
n, uniform, route = int(sys.argv[1]), sys.argv[2] == "uniform", sys.argv[3]
if route == "derive":
    build = lambda: derive(n, uniform=uniform, cache=False)
else:  # imported before the clock starts, as derive's own modules are not
    sys.path.insert(0, sys.argv[4])
    from symbolic_oracles import oracle_rocket
    build = lambda: oracle_rocket(n, uniform, route=route)
t = time.perf_counter()
r = build()
elapsed = time.perf_counter() - t
digest = hashlib.sha256("|".join(sp.srepr(getattr(r, x)) for x in "MKBC").encode()).hexdigest()
print(json.dumps({"seconds": elapsed, "sha256": digest}))
"""


def run_child(n, uniform, route, cap):
    cmd = [sys.executable, "-c", CHILD, str(n), "uniform" if uniform else "nonuniform", route,
           TESTS]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=cap, check=True)
    except subprocess.TimeoutExpired:
        return None
    return json.loads(out.stdout)


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import sympy
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"SymPy {sympy.__version__}, {platform.system()}")


def derive_table(sizes, uniform, cap):
    kind = "uniform" if uniform else "non-uniform"
    print(f"\n### derive(N, uniform={uniform}) in a fresh process, cache off ({kind})\n")
    print("| N | derive [s] | straightforward [s] | straightforward / derive | closed form [s] "
          "| identical (straightforward, closed form) |")
    print("|---:|---:|---:|---:|---:|:---|")
    straightforward_alive = True
    rows = []
    for n in sizes:
        fast = run_child(n, uniform, "derive", None)
        oracle = run_child(n, uniform, "closed-form", None)
        slow = run_child(n, uniform, "straightforward", cap) if straightforward_alive else None
        if slow is None:
            slow_txt = f"> {cap:.0f}" if straightforward_alive else "skipped"
            ratio_txt, same_slow = "", "-"
            straightforward_alive = False
        else:
            slow_txt = f"{slow['seconds']:.2f}"
            ratio_txt = f"{slow['seconds'] / fast['seconds']:.1f}x"
            same_slow = "yes" if slow["sha256"] == fast["sha256"] else "NO"
        same_oracle = "yes" if oracle["sha256"] == fast["sha256"] else "NO"
        print(f"| {n} | {fast['seconds']:.2f} | {slow_txt} | {ratio_txt} | "
              f"{oracle['seconds']:.2f} | {same_slow}, {same_oracle} |", flush=True)
        rows.append({"n": n, "uniform": uniform, "fast": fast["seconds"],
                     "straightforward": None if slow is None else slow["seconds"],
                     "closed_form": oracle["seconds"],
                     "identical_closed_form": same_oracle == "yes",
                     "identical_straightforward": None if slow is None else same_slow == "yes"})
    return rows


def cli_table(sizes, repeat):
    print(f"\n### `segrocket derive --segments N -q` as a new process (wall clock, median of "
          f"{repeat})\n")
    print("| N | empty cache [s] | cache hit [s] | hit, slowest run [s] |")
    print("|---:|---:|---:|---:|")
    exe = [sys.executable, "-m", "segrocket", "derive", "-q", "--segments"]
    rows = []
    for n in sizes:
        cold, warm = [], []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as folder:
                env = {**os.environ, "SEGROCKET_CACHE_DIR": folder}
                for times in (cold, warm):
                    t = time.perf_counter()
                    subprocess.run(exe + [str(n)], env=env, check=True, stdout=subprocess.DEVNULL)
                    times.append(time.perf_counter() - t)
        print(f"| {n} | {statistics.median(cold):.2f} | {statistics.median(warm):.2f} | "
              f"{max(warm):.2f} |", flush=True)
        rows.append({"n": n, "cold": statistics.median(cold), "hit": statistics.median(warm),
                     "hit_max": max(warm)})
    return rows


#: Budgets: (uniform, N, seconds) for derive, fresh process, cache off.
TARGETS = ((True, 40, 15.0), (True, 64, 60.0), (False, 10, 10.0))


def targets(result):
    print("\n### Budgets (derive, fresh process, cache off)\n")
    print("| model | N | derive [s] | budget [s] | identical to closed form | met |")
    print("|:---|---:|---:|---:|:---|:---|")
    for uniform, n, limit in TARGETS:
        rows = [r for r in result.get("uniform" if uniform else "nonuniform", ())
                if r["n"] == n]
        if not rows:
            print(f"| {'uniform' if uniform else 'non-uniform'} | {n} | not run | {limit:g} "
                  f"| - | - |")
            continue
        row = rows[0]
        same = row["identical_closed_form"]
        met = "yes" if row["fast"] <= limit and same else "NO"
        print(f"| {'uniform' if uniform else 'non-uniform'} | {n} | {row['fast']:.2f} "
              f"| {limit:g} | {'yes' if same else 'NO'} | {met} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-n", type=int, default=12)
    parser.add_argument("--extra", type=int, nargs="*", default=[16, 20, 40, 64],
                        help="further N for derive and the closed form")
    parser.add_argument("--cap", type=float, default=120.0,
                        help="time cap [s] of one straightforward derivation")
    parser.add_argument("--nonuniform", type=int, default=10, metavar="N",
                        help="also time non-uniform models up to N (0: skip)")
    parser.add_argument("--cli", type=int, nargs="*", default=[3, 10],
                        help="N for the CLI cache-hit timing")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    sizes = list(range(2, args.max_n + 1)) + [n for n in args.extra if n > args.max_n]
    result = {"machine": machine(), "uniform": derive_table(sizes, True, args.cap)}
    if args.nonuniform:
        result["nonuniform"] = derive_table(list(range(2, args.nonuniform + 1)), False, args.cap)
    if args.cli:
        result["cli"] = cli_table(args.cli, args.repeat)
    targets(result)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
