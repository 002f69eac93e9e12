"""Benchmark of ``ClosedLoop.margins``: this checkout against a baseline git revision.

The (delta, alpha1) WBC loop of the Table 1 vehicle as one 30 m rocket split into N
segments (``beam_parameters(N, length=30, mass=1.5e5, EI=6e8, thrust=2.3e6)`` ->
``rocket_matrices`` -> ``rocket_chain`` -> ``close_loop``), at N = 24, 64, 100, 200 (a
size whose chain cannot be built is reported as such) and 130 (the largest that builds
here), plus N = 64 with a 1e-7 s sensor delay in 20 Padé sections and N = 130 with a
1e-12 s actuator lag (poles up to 1e12 rad/s). The baseline is the package at
``--baseline`` (checked out with ``git worktree`` and imported as ``segrocket_baseline``,
see ``bench/_baseline.py``), timed in the same process, the two alternating within each
of ``--repeat`` rounds (best of the rounds). Each side builds its own loop (untimed); only
``loop.margins()`` is timed.

    OPENBLAS_NUM_THREADS=1 python bench/margins.py [--repeat 3] [--baseline ff4e191]

Columns: N, closed-loop states, baseline time (or the error it raised), this checkout's
time, their ratio, and both phase margins [deg] and delay margins [s].
"""

from __future__ import annotations

import argparse
import gc
import time
from typing import Any

import segrocket
from _baseline import import_revision, short_revision

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}


def build(pkg: Any, n: int, **options: Any) -> Any:
    """The (delta, alpha1) loop of the vehicle split into ``n`` segments, made by ``pkg``."""
    rocket = pkg.rocket_matrices(n, pkg.beam_parameters(n, **BEAM))
    chain = pkg.rocket_chain(rocket, "delta", "alpha1")
    return pkg.close_loop(pkg.rocket_plant(rocket, chain), pkg.wbc(chain), **options)


def timed(loop: Any) -> tuple[float, Any]:
    """Time and result of ``loop.margins()`` (the exception instead of a result)."""
    gc.collect()
    gc.disable()
    t = time.perf_counter()
    try:
        out: Any = loop.margins()
    except Exception as exc:
        out = exc
    finally:
        elapsed = time.perf_counter() - t
        gc.enable()
    return elapsed, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default="ff4e191")
    parser.add_argument("--sizes", type=int, nargs="+", default=[24, 64, 100, 130, 200])
    args = parser.parse_args()
    old = import_revision(args.baseline)
    print(f"baseline {short_revision(args.baseline)}, this checkout "
          f"{short_revision('HEAD')}; best of {args.repeat}")
    print(f"{'N':>5} {'states':>6} {'baseline s':>12} {'this s':>8} {'ratio':>7}  "
          f"{'pm old':>9} {'pm new':>9} {'delay old':>10} {'delay new':>10}")
    cases: list[tuple[int, dict[str, Any], str]] = [(n, {}, "") for n in args.sizes]
    cases += [(64, {"sensor_delay": 1e-7, "pade_sections": 20}, "d"),
              (130, {"actuator_lag": 1e-12}, "l")]
    for n, options, tag in cases:
        try:
            new_loop = build(segrocket, n, **options)
        except segrocket.SegrocketError as exc:
            print(f"{n:>5}  no chain: {type(exc).__name__}: {str(exc)[:90]}")
            continue
        old_loop = build(old, n, **options)
        best_old, best_new = float("inf"), float("inf")
        out_old: Any = None
        out_new: Any = None
        for _ in range(args.repeat):
            t, out_old = timed(old_loop)
            best_old = min(best_old, t)
            t, out_new = timed(new_loop)
            best_new = min(best_new, t)
        label = f"{n}{tag}"

        def cell(out: Any, key: str, fmt: str) -> str:
            return type(out).__name__[:10] if isinstance(out, Exception) else \
                format(out[key], fmt)

        print(f"{label:>5} {new_loop.n_states:>6} {best_old:>12.3f} {best_new:>8.3f} "
              f"{best_old / best_new:>7.2f}  {cell(out_old, 'phase_margin', '9.4f'):>9} "
              f"{cell(out_new, 'phase_margin', '9.4f'):>9} "
              f"{cell(out_old, 'delay_margin', '10.4g'):>10} "
              f"{cell(out_new, 'delay_margin', '10.4g'):>10}")
    print("d: with a 1e-7 s sensor delay (20 Padé sections); l: with a 1e-12 s actuator lag")


if __name__ == "__main__":
    main()
