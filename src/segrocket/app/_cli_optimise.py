"""The ``segrocket optimise`` command: optimised blends of actuators and sensors."""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Callable

__all__ = ["add_optimise_parser"]

EXAMPLE = ("prints the best single pair beside the best blend; JSON: BlendOptimum.to_dict()\n"
           "example:\n"
           "  segrocket optimise --segments 3\n"
           "  segrocket optimise --input f1,f2,f3 --output alpha2 --objective uniformity\n"
           "  segrocket optimise --objective robustness --positions f1,f2,f3 --json")


def _names(text: str | None) -> list[str] | None:
    return None if text is None else [x.strip() for x in text.split(",") if x.strip()]


def _cmd_optimise(args: argparse.Namespace) -> int:
    from ._cli import CLIError, _bars, _model, _print_json, _progress
    positions: list[str] | bool = False
    if args.positions:
        positions = True if args.positions == "all" else (_names(args.positions) or [])
        if positions == []:
            raise CLIError("--positions needs thruster names such as f1,f2 or 'all'")
    from ._optimise import optimise_blend
    report = _progress(args)
    _, numeric = _model(args, report)
    report(f"optimising the {args.objective} of blended pairs (seed {args.seed})")
    best = optimise_blend(numeric, inputs=_names(args.input), outputs=_names(args.output),
                          objective=args.objective, seed=args.seed, tune=args.tune,
                          positions=positions, negative_outputs=args.negative_outputs,
                          max_overshoot=args.max_overshoot,
                          maxiter=args.maxiter, popsize=args.popsize,
                          progress=_bars(args))
    if args.json:
        _print_json(best.to_dict())
    else:
        print(repr(best))
        sign = best.chain.sign
        given = ",".join(f"{k}={sign * v:.17g}" for k, v in best.input.items())
        output = ",".join(f"{k}={v:.17g}" for k, v in best.output.items())
        model = " --nonuniform" * args.nonuniform + (
            f" --params {shlex.quote(args.params)}" if args.params else "")
        print(f"re-simulate: segrocket simulate --segments {args.segments}{model} "
              f"--input={given} --output={output}")
    return 0


def add_optimise_parser(command: Callable[[str, str], argparse.ArgumentParser]) -> None:
    """Add ``segrocket optimise`` to the sub-commands."""
    from ._cli import _add_model_options
    from ._objectives import OBJECTIVES
    p = command("optimise", "optimised blend of actuators and sensors (the paper's future work)")
    p.epilog = EXAMPLE
    _add_model_options(p)
    p.add_argument("--input", metavar="NAME[,...]", help="actuators to blend (default all)")
    p.add_argument("--output", metavar="NAME[,...]", help="sensors to blend (default all)")
    p.add_argument("--objective", choices=OBJECTIVES, default="settling",
                   help="settling (slowest attitude, default), uniformity (of the chain) or "
                        "robustness (sensor-delay margin)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--tune", action="store_true", help="also search the WBC bandwidth omega")
    p.add_argument("--positions", metavar="f1,f2,...|all",
                   help="also search these thrusters' positions s in [0, 1]")
    p.add_argument("--max-overshoot", type=float, metavar="PERCENT",
                   help="only blends whose attitudes overshoot at most this much")
    p.add_argument("--negative-outputs", action="store_true",
                   help="allow negative sensor weights (differential sensing)")
    p.add_argument("--maxiter", type=int, default=25, help="generations (default 25)")
    p.add_argument("--popsize", type=int, default=6, help="population per variable (default 6)")
    p.set_defaults(func=_cmd_optimise)
