"""Benchmark of ``simulate``: this checkout against a baseline git revision, same process.

``simulate(rocket, "delta", "alpha1")`` (chain, controller, loop and exact step response)
for rockets of N = 3, 24 and 40 segments: Table 1 for N = 3, for N = 24 and 40 the
Table 1 vehicle split into N segments (m = M/N, h = L/N, k = EI/h, I = m h^2/12; derived
with ``rocket_matrices``). The baseline is the package at ``--baseline`` (a git
revision, checked out with ``git worktree`` and imported as ``segrocket_baseline``, see
``bench/_baseline.py``), timed in the same process, the two alternating within each of
``--repeat`` rounds (best of the rounds, garbage collector off while timing).

    python bench/simulate.py [--repeat 3] [--baseline 66e0470] [--scale 24,64,100]
                             [--chain 100,200] [--skip-small]

Columns: N, the closed loop's number of states, the baseline's time and number of samples,
this checkout's, their ratio, and the settling time of the sensor output from both.

``--scale`` adds the large-N section: the Table 1 vehicle as one 30 m beam,
``beam_parameters(N, length=30, mass=1.5e5, EI=6e8, thrust=2.3e6)`` through
``rocket_matrices``, ``simulate(rocket, "delta", "alpha1")`` by the baseline and this
checkout, ``control.step_response`` of the exported loop (``resp.loop.to_control()``) on
the same time grid, and the one-GEMM limit: a single product of a (samples x states)
by a (states x outputs) matrix, the work of producing every output sample once. Ratios
are against this checkout (> 1: this checkout is faster), and this checkout's time over
the GEMM's. A baseline that refuses a case (e.g. the N = 200 beam, whose fastest mode
needed more samples than its default grid) prints ``refused``; ``control.step_response``
runs where the grid's samples times states are at most ``CONTROL_WORK``. ``--chain``
does the same for the WBC loop around a uniform free-free chain of N unit masses
(``step_response`` of the loop).

Every timing runs with one BLAS thread (``threadpoolctl``; every BLAS the libraries use is
loaded before the limit is set): on a shared 2-core machine a threaded BLAS whose threads
wait for busy cores makes the timings erratic.
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.integrate
import scipy.linalg
from threadpoolctl import threadpool_limits

import segrocket
from _baseline import import_revision

PAIR = ("delta", "alpha1")


def split(N: int) -> dict[str, float]:
    """The Table 1 vehicle (30 m, 1.5e5 kg, EI = 6e8 N m^2) split into N segments."""
    m, h = 1.5e5 / N, 30.0 / N
    return {"m": m, "h": h, "k": 6e8 / h, "I": m * h * h / 12}


def best(fns: list[Callable[[], Any]], repeat: int) -> tuple[list[float], list[Any]]:
    """Best time of each of ``fns`` over ``repeat`` rounds, the functions interleaved within
    a round (so that a slow spell of a shared machine hits all of them alike) and the
    garbage collector off while timing (as timeit does). Returns (times, outputs)."""
    outs: list[Any] = [None] * len(fns)
    times = [np.inf] * len(fns)
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeat):
            for i, fn in enumerate(fns):
                t = time.perf_counter()
                outs[i] = fn()
                times[i] = min(times[i], time.perf_counter() - t)
    finally:
        gc.enable()
    return times, outs


def rocket(package: Any, N: int) -> Any:
    """The N-segment rocket of ``package`` (this checkout or the baseline)."""
    if N == 3:
        return package.derive(3, cache=False).numeric()
    return package.rocket_matrices(N, split(N))


def beam(package: Any, N: int) -> Any:
    """The 30 m vehicle as an N-segment beam, from ``package``'s engine."""
    return package.rocket_matrices(N, package.beam_parameters(
        N, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))


def gemm_limit(samples: int, states: int, outputs: int) -> Callable[[], Any]:
    """One product of a (samples x states) by a (states x outputs) matrix."""
    rng = np.random.default_rng(0)
    left, right = rng.random((samples, states)), rng.random((states, outputs))
    return lambda: left @ right


#: control.step_response is timed when the grid's samples times states are at most this
#: (beyond it its state history alone takes gigabytes).
CONTROL_WORK = 5e7


def attempt(fn: Callable[[], Any]) -> Callable[[], Any]:
    """``fn``, returning the exception it raises instead of raising it (a refused case)."""
    def run() -> Any:
        try:
            return fn()
        except Exception as exc:  # (a refusal of the baseline is a result to print)
            return exc
    return run


def _time(t: float, ok: bool, missing: str = "refused") -> str:
    return f"{t:.3f}" if ok else missing


def scale(old: Any, sizes: list[int], repeat: int) -> None:
    import control  # (the comparison only)

    print(f"\nthe 30 m beam, simulate(rocket, {PAIR[0]!r}, {PAIR[1]!r}); best of {repeat}")
    print(f"{'N':>4} {'states':>6} {'samples':>8} | {'baseline s':>10} {'this s':>8} "
          f"{'control s':>9} {'GEMM s':>7} | {'baseline/this':>13} {'control/this':>12} "
          f"{'this/GEMM':>9} | settling baseline / this [s]")
    for N in sizes:
        now_rocket, old_rocket = beam(segrocket, N), beam(old, N)
        now = segrocket.simulate(now_rocket, *PAIR)
        assert now.loop is not None
        sys = now.loop.to_control()
        gemm = gemm_limit(now.t.size, now.loop.n_states + 1, len(now.y))
        fns = [lambda r=now_rocket: segrocket.simulate(r, *PAIR),
               attempt(lambda r=old_rocket: old.simulate(r, *PAIR)), gemm]
        feasible = now.t.size * now.loop.n_states <= CONTROL_WORK
        if feasible:
            fns.append(lambda s=sys, t=now.t: control.step_response(s, T=t))
        times, outs = best(fns, repeat)
        t_now, t_old, t_gemm = times[:3]
        t_ctl = times[3] if feasible else float("nan")
        now, then = outs[0], outs[1]
        ok = not isinstance(then, Exception)
        ratio = f"{t_old / t_now:13.2f}" if ok else f"{'-':>13}"
        settle = f"{then.settling_time['alpha1']:.9f}" if ok else "refused"
        ctl = f"{t_ctl / t_now:12.2f}" if feasible else f"{'-':>12}"
        print(f"{N:>4} {now.loop.n_states:>6} {now.t.size:>8} | {_time(t_old, ok):>10} "
              f"{t_now:8.3f} {_time(t_ctl, feasible, 'skipped'):>9} {t_gemm:7.3f} | {ratio} {ctl} "
              f"{t_now / t_gemm:9.2f} | {settle} / {now.settling_time['alpha1']:.9f}",
              flush=True)


def chain_loop(package: Any, N: int) -> Any:
    """The WBC loop around the uniform free-free chain of N unit masses and unit springs
    (its chain from the exact spectrum of the tridiagonal stiffness matrix)."""
    K = (np.diag(np.r_[1.0, np.full(N - 2, 2.0), 1.0]) - np.diag(np.ones(N - 1), 1)
         - np.diag(np.ones(N - 1), -1))
    lam, V = scipy.linalg.eigh(K)
    lam[0] = 0.0
    chain = package.equivalent_chain(lam, V[0], V[0])
    return package.close_loop(package.chain_plant(chain), package.wbc(chain))


def chains(old: Any, sizes: list[int], repeat: int) -> None:
    import control  # (the comparison only)

    print(f"\nthe WBC loop around a uniform N-mass chain, step_response(loop); best of {repeat}")
    print(f"{'N':>4} {'states':>6} {'samples':>8} | {'baseline s':>10} {'this s':>8} "
          f"{'control s':>9} {'GEMM s':>7} | {'baseline/this':>13} {'control/this':>12} "
          f"{'this/GEMM':>9} | settling of x1 baseline / this [s]")
    for N in sizes:
        now_loop, old_loop = chain_loop(segrocket, N), chain_loop(old, N)
        now = segrocket.step_response(now_loop)
        sys = now_loop.to_control()
        gemm = gemm_limit(now.t.size, now_loop.n_states + 1, len(now.y))
        times, outs = best(
            [lambda lp=now_loop: segrocket.step_response(lp),
             attempt(lambda lp=old_loop: old.step_response(lp)),
             lambda s=sys, t=now.t: control.step_response(s, T=t), gemm], repeat)
        t_now, t_old, t_ctl, t_gemm = times
        now, then = outs[0], outs[1]
        ok = not isinstance(then, Exception)
        ratio = f"{t_old / t_now:13.2f}" if ok else f"{'-':>13}"
        settle = f"{then.settling_time['x1']:.9f}" if ok else "refused"
        print(f"{N:>4} {now_loop.n_states:>6} {now.t.size:>8} | {_time(t_old, ok):>10} "
              f"{t_now:8.3f} {t_ctl:9.3f} {t_gemm:7.3f} | {ratio} {t_ctl / t_now:12.2f} "
              f"{t_now / t_gemm:9.2f} | {settle} / {now.settling_time['x1']:.9f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default="66e0470", help="git revision of the baseline")
    parser.add_argument("--scale", default="", help="comma-separated N of the large-N "
                                                    "section, e.g. 24,64,100,200")
    parser.add_argument("--chain", default="", help="comma-separated N of the uniform-chain "
                                                    "section, e.g. 100,200")
    parser.add_argument("--skip-small", action="store_true",
                        help="only the large-N section")
    args = parser.parse_args()
    old = import_revision(args.baseline)
    # load every BLAS the calls use before limiting their threads (a library loaded later
    # keeps its default thread count)
    scipy.linalg.expm(np.eye(2))
    scipy.integrate.solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0])
    with threadpool_limits(1):
        print(f"baseline: {args.baseline}; one BLAS thread")
        if not args.skip_small:
            small(old, args.repeat)
        if args.scale:
            scale(old, [int(v) for v in args.scale.split(",")], args.repeat)
        if args.chain:
            chains(old, [int(v) for v in args.chain.split(",")], args.repeat)


def small(old: Any, repeat: int) -> None:
    print(f"times are the whole simulate call, best of {repeat}")
    print(f"{'N':>3} {'states':>6} | {'baseline s':>10} {'samples':>8} | "
          f"{'this s':>8} {'samples':>8} | {'baseline/this':>13} | settling baseline / this [s]")
    for N in (3, 24, 40):
        now_rocket, old_rocket = rocket(segrocket, N), rocket(old, N)
        (t_now, t_old), (now, then) = best(
            [lambda r=now_rocket: segrocket.simulate(r, *PAIR),
             lambda r=old_rocket: old.simulate(r, *PAIR)], repeat)
        states = now.loop.A.shape[0] if now.loop is not None else -1
        print(f"{N:>3} {states:>6} | {t_old:10.3f} {then.t.size:>8} | {t_now:8.3f} "
              f"{now.t.size:>8} | {t_old / t_now:13.2f} | "
              f"{then.settling_time['alpha1']:.6f} / {now.settling_time['alpha1']:.6f}",
              flush=True)


if __name__ == "__main__":
    main()
