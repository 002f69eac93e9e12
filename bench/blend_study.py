"""The blending study (the guide page on blends, notebook 05).

For the paper's 3-segment Vega (Table 1) and the 30 m Vega split into 8 segments
(``beam_parameters``: M = 1.5e5 kg, EI = 6e8 N m^2, T = 2.3e6 N), for each objective of
``optimise_blend`` (settling, uniformity, robustness): the best single pair against the best
blend, with the settling time of the slowest segment attitude, the chain's uniformity, the
sensor-delay margin and the actuator effort (peak of each physical input for a 1 rad step
in the first 10 s, from the integrated loop). Then the wave trapping of (-f2, alpha2):
blends that keep f2 or alpha2 and add the other actuators or sensors. Prints Markdown
tables, writes the figures ``docs/images/blend_*.png``.

``--write FILE`` instead runs the searches of ``notebooks/05_blending.ipynb`` (its small
budgets) and stores each result (``BlendOptimum.to_dict()`` with the call's arguments) as
JSON for the notebook to read.

    python bench/blend_study.py [--segments 3,8] [--figures docs/images]
    python bench/blend_study.py --write notebooks/data/blend_study.json
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

import segrocket
from segrocket.app._objectives import OBJECTIVES

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}


#: The searches of notebook 05 on the 3-segment Vega: name -> optimise_blend arguments.
NOTEBOOK_SEARCHES = {
    "trap": {"outputs": ["alpha2"], "maxiter": 8, "popsize": 4, "seed": 0},
    "settling": {"objective": "settling", "maxiter": 6, "popsize": 4},
    "uniformity": {"objective": "uniformity", "maxiter": 6, "popsize": 4},
    "robustness": {"objective": "robustness", "maxiter": 6, "popsize": 4},
    "positions": {"inputs": ["f1", "f2", "f3"], "outputs": ["alpha3"], "positions": True,
                  "maxiter": 4, "popsize": 4},
}


def write_notebook_data(path):
    """Run the notebook's searches and write ``{name: {"arguments", "result"}}`` to ``path``."""
    vega = segrocket.derive(3).numeric()
    data = {"command": "python bench/blend_study.py --write " + Path(path).as_posix(),
            "searches": {name: {"arguments": kwargs,
                                "result": segrocket.optimise_blend(vega, **kwargs).to_dict()}
                         for name, kwargs in NOTEBOOK_SEARCHES.items()}}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return data


def _rocket(n):
    if n == 3:
        return "3-segment Vega (Table 1)", segrocket.derive(3).numeric()
    return (f"30 m Vega in {n} segments",
            segrocket.rocket_matrices(n, segrocket.beam_parameters(n, **BEAM)))


def _effort(rocket, chain):
    """Peak |input| of every driven input for a 1 rad step over the first 10 s (where the
    peak is: the step's first swing), from the integrated linear loop (limits never hit)."""
    huge = dict.fromkeys(chain.input_weights, 1e+300)
    resp = segrocket.simulate(rocket, dict(chain.input_weights), dict(chain.output_weights),
                              saturation=huge, t_end=10.0)
    units = {"delta": "rad"}
    peaks = {k: float(np.abs(v).max()) for k, v in resp.actuators.items()
             if k not in ("f0", "f_r")}
    return ", ".join(f"{k.lstrip('-')} {v:.3g} {units.get(k.lstrip('-'), 'N')}"
                     for k, v in peaks.items())


def _measures(rocket, chain):
    from segrocket.app._optimise import uniformity
    resp = segrocket.simulate(rocket, dict(chain.input_weights), dict(chain.output_weights))
    loop = segrocket.close_loop(segrocket.rocket_plant(rocket, chain), segrocket.wbc(chain))
    slowest = max(resp.settling_time[y] for y in rocket.outputs)
    return resp, slowest, uniformity(chain), loop.delay_margin("sensor"), _effort(rocket, chain)


def _label(weights, sign=1):
    return ", ".join(f"{sign * v:+.3g} {k}" for k, v in weights.items())


def _row(rocket_label, objective, design, rocket, chain):
    resp, slowest, uni, margin, effort = _measures(rocket, chain)
    print(f"| {rocket_label} | {objective} | {design} | {_label(chain.input_weights, chain.sign)} "
          f"| {_label(chain.output_weights)} | {slowest:.3f} | {uni:.3f} | {margin * 1e3:.2f} "
          f"| {effort} |")
    return resp


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", default="3,8")
    parser.add_argument("--figures", default="docs/images")
    parser.add_argument("--write", metavar="FILE", help="write the notebook's searches and stop")
    args = parser.parse_args()
    if args.write:
        start = time.perf_counter()
        data = write_notebook_data(args.write)
        print(f"{len(data['searches'])} searches written to {args.write} "
              f"in {time.perf_counter() - start:.1f} s")
        return
    figures = {}
    print("| rocket | objective | design | input (signed weights) | output (weights) "
          "| slowest α settles [s] | uniformity | sensor-delay margin [ms] "
          "| peak input, 1 rad step |")
    print("|:---|:---|:---|:---|:---|---:|---:|---:|:---|")
    for n in (int(x) for x in args.segments.split(",")):
        label, rocket = _rocket(n)
        for objective in OBJECTIVES:
            start = time.perf_counter()
            best = segrocket.optimise_blend(rocket, objective=objective)
            took = time.perf_counter() - start
            single_in, single_out, _ = best.single
            single = segrocket.rocket_chain(rocket, single_in, single_out)
            r_single = _row(label, objective, f"single ({single_in}, {single_out})", rocket,
                            single)
            r_blend = _row(label, objective, f"blend ({best.evaluations} evaluations, "
                                             f"{took:.0f} s)", rocket, best.chain)
            if objective == "settling":
                figures[f"blend_settling_N{n}"] = {
                    f"best single pair ({single_in}, {single_out})": (single, r_single),
                    "best blend (settling)": (best.chain, r_blend)}
    # the wave trapping of (-f2, alpha2) (paper Section 5)
    print("\n| (-f2, alpha2) and its blends | input (signed weights) | output (weights) "
          "| masses (chain) | slowest α settles [s] | settling of α1, α2, α3 [s] |")
    print("|:---|:---|:---|:---|---:|:---|")
    vega = segrocket.derive(3).numeric()
    trap = segrocket.rocket_chain(vega, "-f2", "alpha2")
    cases = {"(-f2, alpha2), Section 5": trap,
             "f2 with f1, f3, delta; sensor alpha2": segrocket.optimise_blend(
                 vega, outputs=["alpha2"]).chain,
             "f2 alone; alpha2 with alpha1, alpha3": segrocket.optimise_blend(
                 vega, inputs=["f2"]).chain}
    panels = {}
    for name, chain in cases.items():
        resp = segrocket.simulate(vega, dict(chain.input_weights), dict(chain.output_weights))
        settle = [resp.settling_time[y] for y in vega.outputs]
        print(f"| {name} | {_label(chain.input_weights, chain.sign)} "
              f"| {_label(chain.output_weights)} | {', '.join(f'{m:.3g}' for m in chain.masses)} "
              f"| {max(settle):.3f} | {', '.join(f'{t:.2f}' for t in settle)} |")
        panels[name] = (chain, resp)
    figures["blend_trapping"] = panels
    if args.figures:
        import matplotlib
        matplotlib.use("Agg")

        from segrocket.plotting import plot_blend_map, plot_blends, save
        folder = Path(args.figures)
        for name, content in figures.items():
            save(plot_blends(content), folder / f"{name}.png")
        save(plot_blend_map(segrocket.blend_map(vega, ["f2", "f3"])),
             folder / "blend_map.png")
        print(f"\nfigures in {folder}: {', '.join(sorted(figures))}, blend_map")


if __name__ == "__main__":
    main()
