"""Benchmark of the whole pipeline at large N, against the general tools in the same run.

The Table 1 vehicle as one 30 m rocket in N segments (``beam_parameters(N, length=30,
mass=1.5e5, EI=6e8, thrust=2.3e6)``), for each N:

* ``rocket_matrices``: the linear model (no reference: the assembly itself);
* ``modal_form`` against ``scipy.linalg.eig(K, M)`` (QZ) and against a Cholesky reduction
  ``M = L L^T`` followed by ``scipy.linalg.eig(L^-1 K L^-T)``;
* ``rocket_chain(model, "delta", "alpha1")`` (no reference);
* ``simulate(model, "delta", "alpha1")`` against ``control.step_response`` of the exported
  loop (``resp.loop.to_control()``) on the same time grid (python-control optional);
* ``ClosedLoop.margins()`` against ``control.stability_margins`` of the exported open loop
  (its result is printed beside segrocket's: python-control's answer can be wrong);
* ``critical_thrust`` against one ``scipy.linalg.eigvals(K, M)`` call (the ratio is the cost
  in QZ calls).

Each row is the best of ``--repeat`` interleaved runs with one BLAS thread (threadpoolctl),
the garbage collector off while timing. A stage that raises prints its error class. With
``--write FILE`` the table is also written as JSON (machine, date, command) for the docs;
a record already there from the same machine and version keeps its other sizes, so the
sizes can be run one process at a time. The record of the documentation
(``docs/dev/scale.json``, shown in the developer notes, "Benchmarks") is made by

    for N in 24 64 100 200 500 1000; do
        python bench/scale.py --sizes $N --write docs/dev/scale.json; done

    python bench/scale.py [--sizes 24 64 100 200] [--repeat 3] [--write FILE]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as sla

import segrocket

#: The largest N of each stage by default (beyond it the stage is skipped).
CAPS = {"matrices": 1000, "modal": 1000, "chain": 1000, "simulate": 200, "margins": 200,
        "critical": 500}


def best(fns: list[Callable[[], Any]], repeat: int) -> tuple[list[float], list[Any]]:
    """Best time of each of ``fns`` over ``repeat`` rounds, interleaved within a round,
    after one untimed round (imports, caches)."""
    outs: list[Any] = [None] * len(fns)
    times = [np.inf] * len(fns)
    gc.collect()
    gc.disable()
    try:
        for k in range(repeat + 1):
            for i, fn in enumerate(fns):
                t = time.perf_counter()
                try:
                    outs[i] = fn()
                except Exception as error:   # reported as the stage's outcome
                    outs[i] = error
                if k:
                    times[i] = min(times[i], time.perf_counter() - t)
    finally:
        gc.enable()
    return times, outs


def cholesky_eig(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    L = sla.cholesky(M, lower=True)
    A = sla.solve_triangular(L, sla.solve_triangular(L, K, lower=True).T, lower=True).T
    return sla.eig(A, right=True)[0]


def margin(result: Any, phase: Callable[[Any], float]) -> str:
    """A phase margin for the note: ``phase(result)`` in degrees, or the error raised."""
    if isinstance(result, Exception):
        return f"{type(result).__name__}: {result}"
    return f"{float(phase(result)):.3f} deg"


def rows_for(N: int, repeat: int, control: Any) -> list[dict[str, Any]]:
    params = segrocket.beam_parameters(N, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    rows: list[dict[str, Any]] = []

    def runs(stage: str) -> bool:
        return CAPS[stage] >= N

    def row(stage: str, ours: float, result: Any, reference: str = "", ref: float = np.nan,
            note: str = "") -> None:
        failed = isinstance(result, Exception)
        rows.append({"N": N, "stage": stage, "time": ours, "reference": reference,
                     "reference_time": ref, "ratio": ours / ref if ref == ref else np.nan,
                     "outcome": type(result).__name__ if failed else "ok", "note": note})

    (t,), (model,) = best([lambda: segrocket.rocket_matrices(N, params)], repeat)
    row("rocket_matrices", t, model)
    if runs("modal"):
        times, outs = best([lambda: segrocket.modal_form(model),
                            lambda: sla.eig(model.K, model.M, right=False),
                            lambda: cholesky_eig(model.M, model.K)], repeat)
        row("modal_form", times[0], outs[0], "eig(K, M)", times[1])
        row("modal_form", times[0], outs[0], "Cholesky + eig", times[2])
    if runs("chain"):
        (t,), (chain,) = best([lambda: segrocket.rocket_chain(model, "delta", "alpha1")],
                              repeat)
        row("rocket_chain", t, chain)
    if runs("simulate"):
        (t,), (resp,) = best([lambda: segrocket.simulate(model, "delta", "alpha1")], repeat)
        if control is not None and not isinstance(resp, Exception):
            sys_c = resp.loop.to_control()
            grid = resp.t
            (ref,), _ = best([lambda: control.step_response(sys_c, T=grid)], repeat)
            row("simulate", t, resp, "control.step_response", ref,
                note=f"{grid.size} samples")
        else:
            row("simulate", t, resp)
    if runs("margins") and runs("simulate") and not isinstance(resp, Exception):
        loop = resp.loop
        (t,), (ours,) = best([loop.margins], repeat)
        if control is not None:
            (ref,), (theirs,) = best([lambda: control.stability_margins(loop.open_loop())],
                                     repeat)
            row("margins", t, ours, "control.stability_margins", ref,
                note=f"phase margin {margin(ours, lambda m: m['phase_margin'])}, "
                     f"python-control {margin(theirs, lambda m: m[1])}")
        else:
            row("margins", t, ours)
    if runs("critical"):
        times, outs = best([lambda: segrocket.critical_thrust(model),
                            lambda: sla.eigvals(model.K, model.M)], repeat)
        row("critical_thrust", times[0], outs[0], "one eigvals(K, M)", times[1])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[24, 64, 100, 200])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--write", metavar="FILE")
    args = parser.parse_args()
    warnings.simplefilter("ignore")   # python-control's and NumPy's, in the references
    try:
        import control
    except ImportError:
        control = None
    try:
        from threadpoolctl import threadpool_limits
        limit: Any = threadpool_limits(1)
    except ImportError:
        limit = None
    rows = []
    print("| N | stage | time [s] | reference | reference [s] | ratio | outcome | note |")
    print("|---|---|---|---|---|---|---|---|")
    for N in args.sizes:
        for r in rows_for(N, args.repeat, control):
            rows.append(r)
            ref = f"{r['reference_time']:.4g}" if r["reference"] else ""
            ratio = f"{r['ratio']:.2f}" if r["reference"] else ""
            print(f"| {N} | {r['stage']} | {r['time']:.4g} | {r['reference']} | {ref} | "
                  f"{ratio} | {r['outcome']} | {r['note']} |", flush=True)
    if limit is not None:
        limit.unregister() if hasattr(limit, "unregister") else None
    if args.write:
        write_record(args.write, args.sizes, rows)


def write_record(path: str, sizes: list[int], rows: list[dict[str, Any]]) -> None:
    """Write the rows as JSON (machine; date, command, git revision and the 1-minute load
    average of the run) to ``path``. A record there from the
    same machine and segrocket version keeps its rows of the other sizes, so that the sizes
    can be run one process at a time; its commands are listed with this one."""
    machine = {"machine": platform.platform(), "processor": platform.processor(),
               "cores": os.cpu_count(), "python": platform.python_version(),
               "segrocket": segrocket.__version__}
    git = ["git", "-C", str(Path(__file__).resolve().parent)]
    revision = subprocess.run([*git, "describe", "--always", "--dirty"], capture_output=True,
                              text=True).stdout.strip()
    run = {"command": "python bench/scale.py " + " ".join(sys.argv[1:]),
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "sizes": sizes,
           "revision": revision, "load_average": round(os.getloadavg()[0], 1)}
    target = Path(path)
    kept: list[dict[str, Any]] = []
    runs = [run]
    if target.exists():
        old = json.loads(target.read_text(encoding="utf-8"))
        if all(old.get(k) == v for k, v in machine.items()):
            kept = [r for r in old["rows"] if r["N"] not in sizes]
            runs = [r for r in old["runs"] if set(r["sizes"]) - set(sizes)] + runs
    clean = [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()}
             for r in rows]
    record = {**machine, "runs": runs,
              "rows": sorted(kept + clean, key=lambda r: r["N"])}
    target.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
