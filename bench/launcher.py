"""The launcher study: WBC on the 30 m vehicle at N = 10, 20, 40, 80 segments.

The vehicle is ``beam_parameters(N, length=30, mass=1.5e5, EI=6e8, thrust=2.3e6)`` with
modal damping ``zeta = 0.005``, the pair (delta, alpha1) and a first-order actuator lag
(``--lag``, default 0: ideal). For each N:

* the paper's tuning on the full chain: omega, settling time of the slowest attitude and
  the margins (gain, phase, delay) of the loop around the same model;
* ``tune_wbc(..., modes=2)``: the design on the rigid mode and two elastic modes, tuned
  on the margins (``--gain-margin``, ``--phase-margin``, ``--delay-margin``) of the loop
  around the model itself: omega, k0, settling and margins, and the time the search took;

then the design on N = 10 flown on the N = 80 model (stable? settling against the design
model's); then, with a second-order gimbal servo (``--servo``, default 50 rad/s and damping
0.7) and, with ``--sample-rate``, digital control, the tuned WBC against the PD and LQG
baselines designed on the same reduced model (``tuning_frontier``: settling, overshoot,
margins, peak gimbal and rate per N; ``--servo 0`` skips it). Prints Markdown tables and
the command that produced them.

    python bench/launcher.py [--segments 10,20,40,80] [--lag 0.0] [--servo 50,0.7]
                             [--sample-rate 100]
"""

import argparse
import itertools
import math
import sys
import time

import segrocket

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
ZETA = 0.005


def vehicle(n):
    """The damped 30 m vehicle in n segments."""
    return segrocket.rocket_matrices(n, {**segrocket.beam_parameters(n, **BEAM), "zeta": ZETA})


def slowest(response, rocket):
    return max(response.settling_time[name] for name in rocket.outputs)


def row(cells):
    return "| " + " | ".join(cells) + " |"


def paper_tuning(rocket, lag):
    chain = segrocket.rocket_chain(rocket, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(rocket, chain), segrocket.wbc(chain),
                                actuator_lag=lag)
    response = segrocket.step_response(loop)
    try:
        m = loop.margins()
    except segrocket.SegrocketError as exc:
        m = {"error": type(exc).__name__}
    return loop.controller.omega, slowest(response, rocket), response.stable, m


def margin_cells(m):
    if "error" in m:
        return [m["error"]] * 3
    return [f"{m['gain_margin']:.3g}", f"{m['phase_margin']:.3g}",
            f"{1e3 * m['delay_margin']:.3g}"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", default="10,20,40,80")
    parser.add_argument("--lag", type=float, default=0.0, help="actuator time constant [s]")
    parser.add_argument("--gain-margin", type=float, default=2.0)
    parser.add_argument("--phase-margin", type=float, default=30.0)
    parser.add_argument("--delay-margin", type=float, default=0.0)
    parser.add_argument("--servo", default="50,0.7",
                        help="bandwidth [rad/s],damping of the gimbal servo of the WBC / PD / "
                             "LQG comparison (0: skip it)")
    parser.add_argument("--sample-rate", type=float, default=0.0,
                        help="[Hz] digital control in the WBC / PD / LQG comparison "
                             "(0: continuous)")
    args = parser.parse_args(argv)
    sizes = [int(n) for n in args.segments.split(",")]
    print("command: python bench/launcher.py " + " ".join(sys.argv[1:] if argv is None
                                                           else argv))
    print(f"segrocket {segrocket.__version__}; 30 m vehicle, zeta = {ZETA}, pair (delta, "
          f"alpha1), actuator lag {args.lag:g} s\n")
    print("The paper's tuning (full chain, omega = sqrt(k1/m1), k0 = k1):\n")
    print(row(["N", "omega [rad/s]", "settling [s]", "stable", "gain margin",
               "phase margin [deg]", "delay margin [ms]"]))
    print(row(["---"] * 7))
    models = {n: vehicle(n) for n in sizes}
    for n, rocket in models.items():
        omega, settle, stable, m = paper_tuning(rocket, args.lag)
        print(row([str(n), f"{omega:.4g}", f"{settle:.3f}", str(stable), *margin_cells(m)]))
    print(f"\nTuned on margins (tune_wbc, modes=2; gain margin >= {args.gain_margin:g}, phase "
          f"margin >= {args.phase_margin:g} deg, delay margin >= "
          f"{1e3 * args.delay_margin:g} ms):\n")
    print(row(["N", "omega [rad/s]", "k0", "settling [s]", "gain margin",
               "phase margin [deg]", "delay margin [ms]", "tunings", "search [s]"]))
    print(row(["---"] * 9))
    designs = {}
    for n, rocket in models.items():
        start = time.perf_counter()
        try:
            design = segrocket.tune_wbc(rocket, "delta", "alpha1", modes=2,
                                        actuator=args.lag or None,
                                        gain_margin=args.gain_margin,
                                        phase_margin=args.phase_margin,
                                        delay_margin=args.delay_margin)
        except segrocket.TuningError as exc:
            print(row([str(n), f"refused: {exc}"] + [""] * 7))
            continue
        took = time.perf_counter() - start
        designs[n] = design
        print(row([str(n), f"{design.omega:.5g}", f"{design.k0:.5g}",
                   f"{design.settling_time:.4f}", *margin_cells(design.margins),
                   str(design.evaluations), f"{took:.1f}"]))
    pairs = [(a, b) for a, b in itertools.pairwise(sizes) if a in designs and b in designs]
    if pairs:
        print("\nChange of the tuned design between consecutive N:\n")
        print(row(["N", "omega change [%]", "settling change [%]"]))
        print(row(["---"] * 3))
        for a, b in pairs:
            da = 100 * (designs[b].omega / designs[a].omega - 1)
            ds = 100 * (designs[b].settling_time / designs[a].settling_time - 1)
            print(row([f"{a} -> {b}", f"{da:+.2f}", f"{ds:+.2f}"]))
    small, big = min(sizes), max(sizes)
    if small in designs and small != big:
        design = designs[small]
        flown = segrocket.simulate(models[small], "delta", "alpha1", omega=design.omega,
                                   k0=design.k0, modes=2, plant=models[big],
                                   actuator_lag=args.lag)
        own = design.settling_time
        settle = slowest(flown, models[big])
        change = 100 * (settle / own - 1) if math.isfinite(settle) else math.inf
        print(f"\nThe N = {small} design flown on the N = {big} model: stable "
              f"{flown.stable}, slowest attitude settles in {settle:.4f} s "
              f"({change:+.2f} % against the design model's {own:.4f} s).")

    if args.servo.strip() != "0":
        bandwidth, damping = (float(x) for x in args.servo.split(","))
        baselines(models, segrocket.Servo(bandwidth, damping), args)


def baselines(models, servo, args):
    """Tuned WBC, PD and LQG (modes=2) with the servo, per N: one tuning_frontier point."""
    rate = args.sample_rate or None
    sampled = f", sampled at {rate:g} Hz" if rate else ""
    print(f"\nTuned WBC vs PD vs LQG (tuning_frontier, modes=2, {servo.describe()}{sampled}; gain "
          f"margin >= {args.gain_margin:g}, phase margin >= {args.phase_margin:g} deg, delay "
          f"margin >= {1e3 * args.delay_margin:g} ms; peak gimbal and rate per rad of "
          f"step; infeasible: the best margins reached):\n")
    print(row(["N", "controller", "settling [s]", "overshoot [%]", "gain margin",
               "phase margin [deg]", "delay margin [ms]", "peak gimbal [rad/rad]",
               "peak rate [1/s]", "search, all three [s]"]))
    print(row(["---"] * 10))
    for n, rocket in models.items():
        start = time.perf_counter()
        front = segrocket.tuning_frontier(rocket, "delta", "alpha1", modes=2, actuator=servo,
                                          sample_rate=rate, delay_margins=[args.delay_margin],
                                          gain_margin=args.gain_margin,
                                          phase_margin=args.phase_margin)
        took = time.perf_counter() - start
        for family in front.families:
            m = {key: getattr(front, key)[family][0]
                 for key in ("gain_margin", "phase_margin", "delay_margin")}
            if front.feasible[family][0]:
                cells = [f"{front.settling_time[family][0]:.4f}",
                         f"{front.overshoot[family][0]:.3g}", *margin_cells(m),
                         f"{front.peak_actuator[family][0]:.3g}",
                         f"{front.peak_rate[family][0]:.3g}"]
            elif max(m.values()) > 0:
                cells = ["infeasible", "", *(f"best {c}" for c in margin_cells(m)), "", ""]
            else:
                cells = ["infeasible", "", "no stable loop", "", "", "", ""]
            print(row([str(n), family.upper(), *cells, f"{took:.1f}" if family == "wbc" else ""]))


if __name__ == "__main__":
    main()
