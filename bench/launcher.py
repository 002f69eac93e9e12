"""The launcher study: WBC, PD and LQG on the 30 m vehicle at N = 10, 20, 40, 80 segments.

The vehicle is ``beam_parameters(N, length=30, mass=1.5e5, EI=6e8, thrust=2.3e6)`` with
modal damping ``zeta = 0.005`` and the pair (delta, alpha1). The study:

1. **The paper's rule** (full chain, ``omega = sqrt(k1/m1)``, ``k0 = k1``, ideal actuator):
   omega, settling time of the slowest attitude and the margins of the loop, per N.
2. **Tuned on margins, ideal actuator** (``tune_wbc(..., modes=2)``, gain margin >= 2,
   phase margin >= 30 deg): omega, k0, settling and margins per N, and their change
   between consecutive N.
3. **The launcher's actuators**: a 50 rad/s, 0.7 gimbal servo with |delta| <= 0.1 rad and
   |delta'| <= 0.5 rad/s, a digital controller at 100 Hz (zero-order hold, one sample of
   delay): the tuned WBC, PD and LQG (``tuning_frontier``, ``modes=2``) for gain margin
   >= ``--gain-margin`` (2), phase margin >= 30 deg and delay margin >= 10 ms, per N:
   settling, overshoot, margins, peak gimbal and rate per unit step; where a family meets
   no design, the best margins it reached. The same at gain margin >= 1.5 (where WBC has
   designs).
4. **Flown**: the N = 10 WBC design (gain margin >= 1.5) flown by ``simulate`` with the
   servo's limits at 100 Hz on the design model and on the nonlinear N = 10 rocket (Kane's
   equations with joint dashpots that damp its first elastic mode by zeta; both
   integrated), and on the N = 80 model (the exact sampled linear response: too stiff to
   integrate, and the limits act only where its peaks reach them; over four design settling
   times, its samples bounded), for a 0.05 rad step: stable, settling, peak gimbal and rate.
5. **The frontier** at N = 10 (gain margin >= 1.5, phase margin >= 30 deg): settling against
   the required delay margin, 0 to 100 ms, for the three families.

Prints Markdown tables and the command. ``--write PATH`` writes every number as JSON (the
docs' launcher page and notebook 07 read ``notebooks/data/launcher_study.json``),
``--figure PATH`` the frontier figure (``docs/images/launcher_frontier.png``).

    python bench/launcher.py [--segments 10,20,40,80]
                             [--write notebooks/data/launcher_study.json]
                             [--figure docs/images/launcher_frontier.png]
"""

import argparse
import datetime
import itertools
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import segrocket

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
ZETA = 0.005
SERVO = {"bandwidth": 50.0, "damping": 0.7, "position_limit": 0.1, "rate_limit": 0.5}
SAMPLE_RATE = 100.0
PHASE_MARGIN = 30.0
DELAY_MARGIN = 0.010
RELAXED_GAIN_MARGIN = 1.5
STEP = 0.05
FRONTIER_DELAYS = (0.0, 0.01, 0.02, 0.05, 0.1)


def vehicle(n):
    """The damped 30 m vehicle in n segments."""
    return segrocket.rocket_matrices(n, {**segrocket.beam_parameters(n, **BEAM), "zeta": ZETA})


def dashpots(n):
    """The n-segment vehicle's parameters with joint dashpots ``c = 2 zeta k / w1``
    (stiffness-proportional damping: the first elastic mode damped by ``zeta``, mode i by
    about ``zeta w_i / w1``): the nonlinear model takes dashpots, not modal ratios."""
    params = segrocket.beam_parameters(n, **BEAM)
    w1 = math.sqrt(segrocket.modal_form(vehicle(n)).eigenvalues[1])
    return {**params, "c": 2.0 * ZETA * params["k"] / w1}


def slowest(response, outputs):
    return max(response.settling_time[name] for name in outputs)


def number(x):
    """A JSON number, or None for inf / nan."""
    return float(x) if math.isfinite(x) else None


def margins_of(m):
    return {key: number(abs(m[key])) for key in ("gain_margin", "phase_margin", "delay_margin")}


def paper_rule(rocket):
    chain = segrocket.rocket_chain(rocket, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(rocket, chain), segrocket.wbc(chain))
    response = segrocket.step_response(loop)
    try:
        margins, error = margins_of(loop.margins()), None
    except segrocket.SegrocketError as exc:
        margins, error = None, type(exc).__name__
    return {"N": rocket.n_segments, "omega": float(loop.controller.omega),
            "settling": number(slowest(response, rocket.outputs)),
            "stable": bool(response.stable), "margins": margins, "error": error}


def tuned_ideal(rocket, gain_margin):
    start = time.perf_counter()
    design = segrocket.tune_wbc(rocket, "delta", "alpha1", modes=2, gain_margin=gain_margin,
                                phase_margin=PHASE_MARGIN)
    return {"N": rocket.n_segments, "omega": float(design.omega), "k0": float(design.k0),
            "settling": float(design.settling_time), "margins": margins_of(design.margins),
            "tunings": int(design.evaluations), "search_s": time.perf_counter() - start}


def comparison(rocket, servo, gain_margin, delays):
    """One tuning_frontier of the three families: its rows, one per family and delay."""
    front = segrocket.tuning_frontier(rocket, "delta", "alpha1", modes=2, actuator=servo,
                                      sample_rate=SAMPLE_RATE, delay_margins=list(delays),
                                      gain_margin=gain_margin, phase_margin=PHASE_MARGIN)
    rows = []
    for family in front.families:
        for j, need in enumerate(front.delay_margins):
            m = {key: getattr(front, key)[family][j]
                 for key in ("gain_margin", "phase_margin", "delay_margin")}
            ok = bool(front.feasible[family][j])
            rows.append({
                "N": rocket.n_segments, "family": family, "required_delay_margin": float(need),
                "feasible": ok, "stable_found": bool(max(m.values()) > 0),
                "settling": number(front.settling_time[family][j]) if ok else None,
                "overshoot": number(front.overshoot[family][j]) if ok else None,
                "margins": margins_of(m),
                "peak_gimbal": number(front.peak_actuator[family][j]) if ok else None,
                "peak_rate": number(front.peak_rate[family][j]) if ok else None})
    return front, rows


def flown(design_model, controller, truth, servo, label, t_end=None):
    """The design flown on ``truth``: integrated with the servo's limits on the design model
    and a nonlinear plant; the exact sampled linear response on a fine linear model (too
    stiff to integrate; the limits act only if its peaks reach them, reported)."""
    limited = not isinstance(truth, segrocket.NumericRocket) or truth is design_model
    actuator = servo if limited else segrocket.Servo(servo.bandwidth, servo.damping)
    response = segrocket.simulate(design_model, "delta", "alpha1", omega=controller.omega,
                                  k0=controller.k0, modes=2, plant=truth, actuator=actuator,
                                  sample_rate=SAMPLE_RATE, r=STEP, t_end=t_end)
    outputs = [name for name in response.settling_time if name.startswith("alpha")]
    return {"truth": label, "limits": "integrated" if limited else "linear",
            "stable": bool(response.stable), "settling": number(slowest(response, outputs)),
            "peak_gimbal": float(response.actuator_peaks["delta"]),
            "peak_rate": float(response.actuator_peak_rates["delta"])}


def row(cells):
    return "| " + " | ".join(str(c) for c in cells) + " |"


def fmt(x, spec=".4g"):
    return "-" if x is None else format(x, spec)


def margin_cells(m, prefix=""):
    if m is None:
        return ["-"] * 3
    return [prefix + fmt(m["gain_margin"], ".3g"), prefix + fmt(m["phase_margin"], ".3g"),
            prefix + fmt(None if m["delay_margin"] is None else 1e3 * m["delay_margin"],
                         ".3g")]


def comparison_table(rows, required=False):
    """The rows of :func:`comparison`; with ``required``, the required delay margin too."""
    head = ["N", "controller", *(["required delay margin [ms]"] if required else []),
            "settling [s]", "overshoot [%]", "gain margin", "phase margin [deg]",
            "delay margin [ms]", "peak gimbal [rad/rad]", "peak rate [1/s per rad]"]
    lines = [row(head), row(["---"] * len(head))]
    for r in rows:
        if r["feasible"]:
            cells = [fmt(r["settling"]), fmt(r["overshoot"], ".3g"), *margin_cells(r["margins"]),
                     fmt(r["peak_gimbal"], ".3g"), fmt(r["peak_rate"], ".3g")]
        elif r["stable_found"]:
            cells = ["infeasible", "-", *margin_cells(r["margins"], "best "), "-", "-"]
        else:
            cells = ["no stable loop", "-", "-", "-", "-", "-", "-"]
        need = [fmt(1e3 * r["required_delay_margin"], "g")] if required else []
        lines.append(row([r["N"], r["family"].upper(), *need, *cells]))
    return "\n".join(lines)


def tables(record):
    """The study's Markdown tables, from its record (the docs page renders the same)."""
    out = ["The paper's rule (full chain, omega = sqrt(k1/m1), k0 = k1, ideal actuator):", "",
           row(["N", "omega [rad/s]", "settling [s]", "stable", "gain margin",
                "phase margin [deg]", "delay margin [ms]"]), row(["---"] * 7)]
    for r in record["paper_rule"]:
        cells = margin_cells(r["margins"]) if r["margins"] else [r["error"]] * 3
        out.append(row([r["N"], fmt(r["omega"]), fmt(r["settling"], ".3f"), r["stable"],
                        *cells]))
    req = record["requirements"]
    out += ["", (f"Tuned on margins (tune_wbc, modes=2, ideal actuator; gain margin >= "
                f"{req['gain_margin']:g}, phase margin >= {req['phase_margin']:g} deg):"), "",
            row(["N", "omega [rad/s]", "k0", "settling [s]", "gain margin",
                 "phase margin [deg]", "delay margin [ms]", "tunings"]), row(["---"] * 8)]
    for r in record["tuned_ideal"]:
        out.append(row([r["N"], fmt(r["omega"], ".5g"), fmt(r["k0"], ".5g"),
                        fmt(r["settling"]), *margin_cells(r["margins"]), r["tunings"]]))
    out += ["", "Change of the tuned design between consecutive N:", "",
            row(["N", "omega change [%]", "settling change [%]"]), row(["---"] * 3)]
    for a, b in itertools.pairwise(record["tuned_ideal"]):
        out.append(row([f"{a['N']} -> {b['N']}", f"{100 * (b['omega'] / a['omega'] - 1):+.2f}",
                        f"{100 * (b['settling'] / a['settling'] - 1):+.2f}"]))
    for key, gm in (("launcher", req["gain_margin"]), ("launcher_relaxed",
                                                         req["relaxed_gain_margin"])):
        out += ["", (f"The launcher's actuators (servo {SERVO['bandwidth']:g} rad/s, damping "
                    f"{SERVO['damping']:g}, {SAMPLE_RATE:g} Hz; gain margin >= {gm:g}, phase "
                    f"margin >= {req['phase_margin']:g} deg, delay margin >= "
                    f"{1e3 * req['delay_margin']:g} ms):"), "", comparison_table(record[key])]
    out += ["", (f"The N = 10 WBC design (gain margin >= {req['relaxed_gain_margin']:g}) flown "
                f"with the servo's limits at {SAMPLE_RATE:g} Hz, a {STEP:g} rad step:"), "",
            row(["truth model", "limits", "stable", "settling [s]", "peak gimbal [rad]",
                 "peak rate [rad/s]"]), row(["---"] * 6)]
    for r in record["flown"]:
        out.append(row([r["truth"], r["limits"], r["stable"], fmt(r["settling"]),
                        fmt(r["peak_gimbal"], ".3g"), fmt(r["peak_rate"], ".3g")]))
    out += ["", (f"The frontier at N = 10 (gain margin >= {req['relaxed_gain_margin']:g}, phase "
                f"margin >= {req['phase_margin']:g} deg):"), "",
            comparison_table(record["frontier"], required=True)]
    return "\n".join(out)


def revision():
    """The git revision of this tree, ``+changes`` when its sources differ from it."""
    here = Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, cwd=here).stdout.strip()
        changed = subprocess.run(["git", "status", "--porcelain", "--", "src", "bench"],
                                 capture_output=True, text=True, check=True, cwd=here).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+changes" if changed.strip() else "")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", default="10,20,40,80")
    parser.add_argument("--gain-margin", type=float, default=2.0)
    parser.add_argument("--write", type=Path, help="write the numbers as JSON here")
    parser.add_argument("--figure", type=Path, help="write the frontier figure (PNG) here")
    args = parser.parse_args(argv)
    sizes = [int(n) for n in args.segments.split(",")]
    command = "python bench/launcher.py " + " ".join(sys.argv[1:] if argv is None else argv)
    start = time.perf_counter()
    models = {n: vehicle(n) for n in sizes}
    servo = segrocket.Servo(**SERVO)
    record = {
        "segrocket": segrocket.__version__, "python": platform.python_version(),
        "command": command.strip(), "date": datetime.date.today().isoformat(),
        "revision": revision(), "load_average": round(os.getloadavg()[0], 2),
        "requirements": {"gain_margin": args.gain_margin, "phase_margin": PHASE_MARGIN,
                         "delay_margin": DELAY_MARGIN,
                         "relaxed_gain_margin": RELAXED_GAIN_MARGIN},
        "servo": SERVO, "sample_rate": SAMPLE_RATE, "zeta": ZETA, "beam": BEAM,
        "paper_rule": [paper_rule(r) for r in models.values()],
        "tuned_ideal": [tuned_ideal(r, args.gain_margin) for r in models.values()],
        "launcher": [], "launcher_relaxed": []}
    for rocket in models.values():
        record["launcher"] += comparison(rocket, servo, args.gain_margin, [DELAY_MARGIN])[1]
        record["launcher_relaxed"] += comparison(rocket, servo, RELAXED_GAIN_MARGIN,
                                                 [DELAY_MARGIN])[1]
    small, big = min(sizes), max(sizes)
    design = segrocket.tune_wbc(models[small], "delta", "alpha1", modes=2, actuator=servo,
                                sample_rate=SAMPLE_RATE, gain_margin=RELAXED_GAIN_MARGIN,
                                phase_margin=PHASE_MARGIN, delay_margin=DELAY_MARGIN)
    nonlinear = segrocket.derive_nonlinear(small).numeric(dashpots(small))
    record["flown"] = [flown(models[small], design.controller, models[small], servo,
                             f"N = {small} (the design model)"),
                       flown(models[small], design.controller, models[big], servo,
                             f"N = {big}", t_end=4.0 * design.settling_time),
                       flown(models[small], design.controller, nonlinear, servo,
                             f"nonlinear N = {small}, joint dashpots")]
    front, record["frontier"] = comparison(models[small], servo, RELAXED_GAIN_MARGIN,
                                           FRONTIER_DELAYS)
    record["seconds"] = round(time.perf_counter() - start, 1)
    print(f"command: {record['command']}\nsegrocket {record['segrocket']}, revision "
          f"{record['revision']}, {record['date']}, {record['seconds']} s\n")
    text = json.dumps(record, indent=1) + "\n"
    print(tables(record))
    if args.write:
        args.write.write_text(text, encoding="utf-8")
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        from segrocket.plotting import plot_tuning_frontier
        fig = plot_tuning_frontier(front)
        fig.savefig(args.figure, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
