"""The ``segrocket simulate`` command: the closed-loop step response of one pair, with its
time series as JSON, CSV or a figure."""

from __future__ import annotations

import argparse
import csv
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["add_simulate_parser"]

EXAMPLE = ("JSON: the summary and the time series (t, every output, the actuator histories of a\n"
           "simulated loop); a settling time that does not exist (no settling) is null.\n"
           "--csv: the same time series, one column each. Exit code 4 if the closed loop is\n"
           "unstable.\n"
           "example:\n"
           "  segrocket simulate --segments 3 --input delta --output alpha1 --delay 0.002\n"
           "  segrocket simulate --input delta --output alpha1 --csv step.csv --plot step.png\n"
           "  segrocket simulate --input delta --output alpha1 --nonlinear --step 0.5 "
           "--saturate delta=0.1")


def _time_series(resp: Any) -> dict[str, Any]:
    """The time series of a :class:`segrocket.StepResponse`: ``t`` [s], every reported
    position ``y`` [rad] and the actuator histories (empty for the exact linear response),
    as lists of floats in the column order of the CSV."""
    return {"t": resp.t.tolist(), "y": {k: v.tolist() for k, v in resp.y.items()},
            "actuators": {k: v.tolist() for k, v in resp.actuators.items()}}


def _limits(text: str | None) -> dict[str, float] | None:
    """``"delta=0.1,f3=2e5"`` -> ``{"delta": 0.1, "f3": 2e5}``."""
    from ._cli import CLIError
    if text is None:
        return None
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise CLIError(f"limits must read NAME=VALUE[,NAME=VALUE], e.g. delta=0.1,f3=2e5; "
                           f"got {item!r}") from None
        if not sep:
            raise CLIError(f"limits must read NAME=VALUE, got {item!r}")
    return out


def _write_csv(path: Path, resp: Any) -> None:
    """``t`` and every output and actuator history, one column each, full precision."""
    from ._cli import CLIError
    columns = {"t": resp.t, **resp.y, **resp.actuators}
    try:
        with open(path, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(columns)
            for row in zip(*columns.values(), strict=True):
                writer.writerow([repr(float(x)) for x in row])
    except OSError as exc:
        raise CLIError(f"cannot write --csv {str(path)!r}: {exc.strerror or exc}") from None


def _check_plot(path: str | None) -> Path | None:
    """The ``--plot`` file, checked before any work: matplotlib is installed, the format
    (the file's suffix) is one matplotlib writes, the folder is writable."""
    if path is None:
        return None
    from ._cli import CLIError, _headless_matplotlib, _output_file
    out = _output_file(path, "--plot")
    _headless_matplotlib("leave out --plot (--csv writes the time series)")
    from matplotlib.backend_bases import FigureCanvasBase
    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in formats:
        raise CLIError(f"--plot {path!r}: the file name must end in one of "
                       f"{', '.join('.' + f for f in sorted(formats))} (the figure's format)")
    return out


def _write_plot(path: Path, resp: Any, title: str, n_segments: int) -> None:
    """The step response of every attitude (the panel of Fig. 4) as a figure file."""
    import matplotlib.pyplot as plt

    from ._cli import CLIError
    from ._plotting import plot_step_responses, save
    fig, axis = plt.subplots(figsize=(7.0, 4.2))
    plot_step_responses({title: resp}, ax=axis)
    fig.suptitle(f"WBC step response of the {n_segments}-segment rocket ({resp.plant} plant)")
    fig.tight_layout()
    try:
        save(fig, path)
    except OSError as exc:
        raise CLIError(f"cannot write --plot {str(path)!r}: {exc.strerror or exc}") from None


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ._cli import (
        EXIT_OK,
        EXIT_UNSTABLE,
        _json_safe,
        _model,
        _output_file,
        _print_json,
        _progress,
    )
    saturation, rate_limit = _limits(args.saturate), _limits(args.rate_limit)
    csv_path = None if args.csv is None else _output_file(args.csv, "--csv")
    plot_path = _check_plot(args.plot)
    from ..core._rocket_chain import rocket_chain
    from ..wavecontrol._simulation import simulate
    report = _progress(args)
    _, numeric = _model(args, report)
    plant = None
    if args.nonlinear:
        report(f"building the nonlinear N = {args.segments} rocket (the multibody engine)")
        plant = numeric.description.nonlinear()
    report("closing the WBC loop and simulating the step response")
    resp = simulate(numeric, args.input, args.output, omega=args.omega, k0=args.k0,
                    actuator_lag=args.lag, sensor_delay=args.delay, r=args.step,
                    t_end=args.t_end, plant=plant, saturation=saturation,
                    rate_limit=rate_limit)
    chain = rocket_chain(numeric, args.input, args.output) if args.json or plot_path else None
    if csv_path is not None:
        _write_csv(csv_path, resp)
        report(f"wrote the time series to {csv_path}")
    if plot_path is not None and chain is not None:
        _write_plot(plot_path, resp, f"({chain.signed_input}, {resp.sensor})", args.segments)
        report(f"wrote the figure to {plot_path}")
    if args.json and chain is not None:  # a settling time that does not exist (inf) is null
        _print_json(_json_safe({"input": chain.signed_input,
                                "input_weights": dict(chain.input_weights),
                                "output_weights": dict(chain.output_weights),
                                "sensor": resp.sensor, "stable": resp.stable,
                                "at_rest": resp.at_rest, "final": resp.final,
                                "settling_time": resp.settling_time,
                                "overshoot": resp.overshoot, "t_end": float(resp.t[-1]),
                                "plant": resp.plant,
                                "peak_input": {k: float(abs(v).max()) for k, v in
                                               resp.actuators.items()},
                                **_time_series(resp)}))
    else:
        print(resp.summary())
        for name, values in resp.actuators.items():
            print(f"peak |{name}| = {abs(values).max():.4g}")
    if not resp.stable:
        report("the closed loop is unstable")
        return EXIT_UNSTABLE
    return EXIT_OK


def add_simulate_parser(command: Callable[[str, str], argparse.ArgumentParser]) -> None:
    """Add ``segrocket simulate`` to the sub-commands."""
    from ._cli import _add_model_options, _add_pair_options
    p = command("simulate", "WBC closed-loop step response of one pair")
    p.epilog = EXAMPLE
    _add_model_options(p)
    _add_pair_options(p, required=True)
    p.add_argument("--omega", type=float, help="WBC bandwidth (default sqrt(k1/m1))")
    p.add_argument("--k0", type=float, help="WBC virtual spring (default k1)")
    p.add_argument("--lag", type=float, default=0.0, help="actuator lag time constant [s]")
    p.add_argument("--delay", type=float, default=0.0, help="sensor delay [s]")
    p.add_argument("--step", type=float, default=1.0, help="reference step r [rad]")
    p.add_argument("--t-end", type=float, help="simulated time [s]")
    p.add_argument("--nonlinear", action="store_true",
                   help="close the loop around the nonlinear rocket (exact kinematics)")
    p.add_argument("--saturate", metavar="NAME=LIMIT[,...]",
                   help="input limits, e.g. delta=0.1 (rad) or f3=2e5 (N)")
    p.add_argument("--rate-limit", metavar="NAME=RATE[,...]",
                   help="input rate limits [units/s] (needs --lag)")
    p.add_argument("--csv", metavar="FILE.csv",
                   help="write the time series: t and every output and actuator history")
    p.add_argument("--plot", metavar="FILE.png",
                   help="write the figure of the response (needs matplotlib; the format "
                        "follows the suffix: .png, .svg, .pdf, ...)")
    p.set_defaults(func=_cmd_simulate)
