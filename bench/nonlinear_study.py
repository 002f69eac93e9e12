"""The validation study of the linear WBC design on the nonlinear rocket (notebook 04's data).

Runs :func:`segrocket.nonlinear_study` for the paper's three pairs, steps 0.001 ... 1 rad,
with and without the equal-authority actuator limits (gimbal +-0.1 rad, thrusters of the
same control moment about the mass centre), 120 s each, prints the table as Markdown and
writes the figure ``docs/images/nonlinear_validation.png``.

``--write FILE`` instead runs the small study of ``notebooks/04_nonlinear_validation.ipynb``
(the notebook's pairs, steps and duration) and stores its rows as JSON for the notebook to read.

    python bench/nonlinear_study.py [--t-end 120] [--figure docs/images/nonlinear_validation.png]
    python bench/nonlinear_study.py --write notebooks/data/nonlinear_study.json
"""

import argparse
import json
import time
from pathlib import Path

import segrocket

#: The study of notebook 04 (kept small: two pairs, a small and a large step, 20 s each).
NOTEBOOK_STUDY = {"pairs": [["delta", "alpha1"], ["-f3", "alpha3"]], "steps": [0.01, 0.5],
                  "t_end": 20.0}


def write_notebook_data(path):
    """Run the notebook's study and write its rows and limits to ``path`` (JSON; a settling
    time that does not exist is ``Infinity``, which Python's json reads back as inf)."""
    vega = segrocket.derive(3).numeric()
    plant = segrocket.derive_nonlinear(3).numeric()
    pairs = [tuple(p) for p in NOTEBOOK_STUDY["pairs"]]
    study = segrocket.nonlinear_study(vega, plant, pairs=pairs, steps=NOTEBOOK_STUDY["steps"],
                                      t_end=NOTEBOOK_STUDY["t_end"])
    data = {"command": "python bench/nonlinear_study.py --write " + Path(path).as_posix(),
            "study": NOTEBOOK_STUDY, "limits": dict(study.limits),
            "rows": [dict(row) for row in study.rows]}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    return data


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=120.0)
    parser.add_argument("--figure", default="docs/images/nonlinear_validation.png")
    parser.add_argument("--write", metavar="FILE", help="write the notebook's study and stop")
    args = parser.parse_args()
    if args.write:
        start = time.perf_counter()
        data = write_notebook_data(args.write)
        print(f"{len(data['rows'])} runs written to {args.write} "
              f"in {time.perf_counter() - start:.1f} s")
        return
    vega = segrocket.derive(3).numeric()
    plant = segrocket.derive_nonlinear(3).numeric()
    start = time.perf_counter()
    study = segrocket.nonlinear_study(vega, plant, t_end=args.t_end)
    took = time.perf_counter() - start
    print("limits:", {k: float(f"{v:.4g}") for k, v in study.limits.items()})
    print("| pair | step [rad] | limits | settling, slowest α [s] | overshoot [%] | peak input "
          "| deviation / r | final error / r |")
    print("|:---|---:|:---|---:|---:|---:|---:|---:|")
    for row in study.rows:
        print(f"| {row['pair']} | {row['step']:g} | {'yes' if row['limited'] else 'no'} "
              f"| {row['settling']:.2f} | {row['overshoot']:.1f} | {row['peak_input']:.3g} "
              f"| {row['deviation']:.2e} | {row['final_error']:.2e} |")
    print(f"\n{len(study.rows)} runs of {args.t_end:g} s in {took:.1f} s")
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from segrocket.plotting import plot_nonlinear, save
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
        linear = segrocket.simulate(vega, "delta", "alpha1", t_end=20.0)
        runs = {f"{r:g} rad": segrocket.simulate(vega, "delta", "alpha1", r=r, plant=plant,
                                                 t_end=20.0) for r in (0.01, 0.1, 0.5)}
        plot_nonlinear(runs, linear, ax=axes[0])
        axes[0].set_title("(δ, α₁) on the nonlinear rocket, no limits")
        limited = {f"{r:g} rad, |δ| ≤ 0.1": segrocket.simulate(
            vega, "delta", "alpha1", r=r, plant=plant, saturation={"delta": 0.1}, t_end=20.0)
            for r in (0.1, 0.5, 1.0)}
        plot_nonlinear(limited, linear, ax=axes[1])
        axes[1].set_title("with a ±0.1 rad gimbal limit")
        fig.tight_layout()
        print("figure:", save(fig, args.figure))


if __name__ == "__main__":
    main()
