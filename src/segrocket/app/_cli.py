"""Command-line interface: ``segrocket <command> ...``.

Every subcommand takes the global options ``-q``/``--quiet`` and ``--json``, before or
after its name (``segrocket -q paper`` = ``segrocket paper -q``). Required options and
option values are checked before any work starts. Every failure is printed as one line on
stderr (``segrocket: error: ...``) with exit code 2, never as a traceback; warnings (e.g. a
corrupt cache file) are one line too, silent with ``--quiet``. Progress goes to stderr on
one channel: a bar on a terminal (with tqdm), ``[segrocket] ...`` lines otherwise. JSON
output is strict JSON. The exit codes are in :data:`EXIT_CODES` (and ``segrocket --help``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from .._errors import SegrocketError
from .._progress import cli_messages

__all__ = ["main", "build_parser", "EXIT_CODES"]

EXIT_OK, EXIT_ERROR, EXIT_PAPER_FAILED, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 2, 3, 4, 130

#: Exit code -> meaning (shown by ``segrocket --help``).
EXIT_CODES = {
    EXIT_OK: "success",
    EXIT_ERROR: "error: bad input or option, unreadable or unwritable file, cache failure "
                "(one line on stderr)",
    EXIT_PAPER_FAILED: "paper: a reproduced value disagrees with the paper",
    EXIT_UNSTABLE: "simulate: the closed loop is unstable",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
}

#: Largest --params file read [bytes].
MAX_PARAMS_BYTES = 2**20

Reporter = Callable[[str], None]


class CLIError(Exception):
    """A user error detected by the CLI itself (bad file, bad option)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block)."""

    def error(self, message: str) -> NoReturn:
        print(f"segrocket: error: {_one_line(message)} (see '{self.prog} --help')",
              file=sys.stderr)
        raise SystemExit(EXIT_ERROR)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_text(path: str, kind: str, limit: int) -> str:
    """The UTF-8 text of the ``kind`` file at ``path`` (a pipe works too), read up to
    ``limit`` bytes; a one-line CLIError if it cannot be read, is larger or is not UTF-8."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise CLIError(f"cannot read {kind} file {path!r}: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise CLIError(f"{kind} file {path!r} is larger than {limit} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CLIError(f"{kind} file {path!r} is not UTF-8 text (invalid byte at "
                       f"position {exc.start})") from None


def _load_params(path: str | None) -> dict[str, Any] | None:
    if path is None:
        return None
    # a pipe works too: --params <(echo '{"T": 0}')
    text = read_text(path, "parameter", MAX_PARAMS_BYTES)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(f"parameter file {path!r} is not valid JSON: {exc.msg} "
                       f"(line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise CLIError(f"parameter file {path!r} is nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise CLIError(f"parameter file {path!r} is not valid JSON: "
                       f"{_one_line(str(exc))}") from None
    if not isinstance(data, dict):
        raise CLIError(f"parameter file {path!r} must hold a JSON object such as "
                       f'{{"m": 5e4, "k": 6e7}}, got {type(data).__name__}')
    return data


def _quiet(args: argparse.Namespace) -> bool:
    """No messages and no progress bars: ``--quiet`` or JSON output."""
    return bool(getattr(args, "quiet", False) or getattr(args, "json", False))


def _bars(args: argparse.Namespace) -> bool:
    """Whether progress is a bar: not quiet, stderr a terminal (or a Jupyter kernel's
    stream) and tqdm installed. Else it is one ``[segrocket] ...`` line per step."""
    from .. import _progress
    return (not _quiet(args) and _progress._stderr_shows_bars()
            and _progress._tqdm_class() is not None)


def _progress(args: argparse.Namespace) -> Reporter:
    """The command's own messages: one line ``[segrocket] ...`` on stderr (above the
    bar when one is drawn); nothing when quiet."""
    from .._progress import write_line
    quiet = _quiet(args)

    def report(message: str) -> None:
        if not quiet:
            write_line(f"[segrocket] {message}")
    return report


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--segments", "-N", type=int, default=3, metavar="N",
                   help="number of segments (default 3); beyond the symbolic derivation's "
                        "limit (N > 200) the model is built numerically "
                        "(segrocket.rocket_matrices)")
    p.add_argument("--nonuniform", action="store_true",
                   help="per-segment parameters m_i, I_i, h_i, k_j")
    p.add_argument("--params", metavar="FILE.json",
                   help='JSON object of parameters, e.g. {"m": 5e4, "k": [6e7, 5e7]}; '
                        "missing keys take the Vega values of Table 1")


def _symbolic(args: argparse.Namespace) -> bool:
    """Whether the model is within the symbolic derivation's limits (N and the estimated
    memory; integer arithmetic only). ``args.segments`` is a checked N >= 1."""
    from .._errors import SegmentCountError
    from ..symbolic._limits import check_model_size
    try:
        check_model_size(args.segments, not args.nonuniform)
    except SegmentCountError:
        return False
    return True


def _model(args: argparse.Namespace, report: Reporter) -> tuple[Any, Any]:
    """``(symbolic model or None, numeric model)`` of the model options.

    Within the symbolic limits: :func:`segrocket.derive` (from the model cache when there);
    beyond them: the SymPy-free :func:`segrocket.rocket_matrices` (``None`` as the symbolic
    model).
    """
    from ..model._parameters import check_segments
    params = _load_params(args.params)
    n = check_segments(args.segments)
    kind = "" if not args.nonuniform else "non-uniform "
    start = time.perf_counter()
    if not _symbolic(args):
        from ..model._matrices import rocket_matrices
        from ..symbolic._limits import MAX_SEGMENTS
        report(f"N = {n} {kind}segments is beyond the symbolic derivation (N <= "
               f"{MAX_SEGMENTS}, bounded memory): building the numbers with "
               f"segrocket.rocket_matrices")
        numeric = rocket_matrices(n, params)
        report(f"built in {time.perf_counter() - start:.2f} s")
        return None, numeric
    from ..symbolic._derive import derive
    report(f"deriving the N = {n} {kind}rocket with Kane's method "
           f"(or loading it from the model cache)")
    rocket = derive(n, uniform=not args.nonuniform, progress=_bars(args))
    took = time.perf_counter() - start
    if rocket.loaded_from is not None:
        report(f"loaded from the cache {rocket.loaded_from} in {took:.2f} s")
    else:
        report(f"derived in {took:.2f} s")
    return rocket, rocket.numeric(params)


def _print_json(value: Any) -> None:
    """Strict JSON (no NaN or Infinity: those are an error, or ``None`` via _json_safe)."""
    try:
        text = json.dumps(value, allow_nan=False)
    except ValueError:
        raise CLIError("the result holds NaN or infinity, which JSON cannot represent") \
            from None
    print(text)


def _output_folder(out: str) -> Path:
    """``out`` as a folder that exists and can be written to; a CLIError otherwise."""
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise CLIError(f"--out {out!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"cannot write into the folder {out!r}: {exc.strerror or exc}") \
            from None
    _probe_write(folder)
    return folder


def _probe_write(folder: Path) -> None:
    """A CLIError unless a file can be created in ``folder`` (probed with a temporary
    file, which also works as root, where permission bits do not stop writes)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise CLIError(f"cannot write into the folder {str(folder)!r}: "
                       f"{exc.strerror or exc}") from None


def _output_file(path: str, option: str) -> Path:
    """``path`` as a file that can be written (its folder exists and is writable, it is not
    a folder); checked before any work. A CLIError otherwise."""
    out = Path(path)
    if out.is_dir():
        raise CLIError(f"{option} {path!r} is a folder, not a file")
    folder = out.parent
    if not folder.is_dir():
        raise CLIError(f"{option} {path!r}: the folder {str(folder)!r} does not exist")
    _probe_write(folder)
    return out


def _cmd_derive(args: argparse.Namespace) -> int:
    if args.latex and args.json:
        raise CLIError("--latex and --json exclude each other: --latex prints the symbolic "
                       "equations, --json the numeric matrices")
    if args.latex and args.segments >= 1 and not _symbolic(args):
        from ..symbolic._limits import check_model_size
        try:
            check_model_size(args.segments, not args.nonuniform)
        except SegrocketError as exc:
            raise CLIError(f"--latex needs the symbolic model: {exc}") from None
    report = _progress(args)
    rocket, numeric = _model(args, report)
    if args.json:
        _print_json(numeric.to_dict())
    elif args.latex:
        print(rocket.latex())
    else:
        if rocket is not None:
            print(repr(rocket))
            print()
        print(repr(numeric))
    return 0


def _cmd_cache(args: argparse.Namespace) -> int:
    from ..model import _cache as cache
    folder = cache.cache_dir()
    models, temporaries = cache.list_files()
    if args.clear:
        removed = cache.clear()
        n_temp = sum(p.name.endswith(".tmp") for p in removed)
        if args.json:
            _print_json({"folder": str(folder),
                         "removed": [p.name for p in removed if not p.name.endswith(".tmp")],
                         "removed_temporary": [p.name for p in removed
                                               if p.name.endswith(".tmp")]})
            return 0
        extra = f" and {n_temp} orphaned temporary file(s)" if n_temp else ""
        print(f"removed {len(removed) - n_temp} cached model(s){extra} from {folder}")
        return 0
    size = sum(f.lstat().st_size for f in models + temporaries)
    if args.json:
        _print_json({"folder": str(folder), "models": [f.name for f in models],
                     "temporary": [f.name for f in temporaries], "bytes": size})
        return 0
    print(f"model cache: {folder} ({len(models)} file(s), {size / 1e6:.2f} MB)")
    for f in models:
        print(f"  {f.name}")
    if temporaries:
        print(f"orphaned temporary files of interrupted writes ({len(temporaries)}; "
              f"removed by --clear):")
        for f in temporaries:
            print(f"  {f.name}")
    return 0


def _cmd_records(args: argparse.Namespace) -> int:
    from ..symbolic._records import write_records
    paths = write_records(_output_folder(args.out), progress=_bars(args))
    if args.json:
        _print_json([str(path) for path in paths])
    else:
        for path in paths:
            print(path)
    return 0


def _json_safe(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _json_safe(v) for k, v in value.items() if not k.startswith("_")}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, float) and value in (float("inf"), float("-inf")):
        return None
    return value


def _cmd_paper(args: argparse.Namespace) -> int:
    out: Path | str = args.out
    if not args.no_figures:
        _headless_matplotlib()
        out = _output_folder(args.out)
    from ._paper import format_report, reproduce_paper
    result = reproduce_paper(out, figures=not args.no_figures, progress=_progress(args))
    if args.json:
        _print_json(_json_safe(result))
    else:
        print(format_report(result))
    return EXIT_OK if result["passed"] else EXIT_PAPER_FAILED


def _cmd_screen(args: argparse.Namespace) -> int:
    if bool(args.input) != bool(args.output):
        raise CLIError("--input and --output go together (screen one pair), e.g. --input delta "
                       "--output alpha1; without both, every pair is screened")
    from ..core._modal import modal_form
    from ..core._screening import screen
    given = [(args.input, args.output)] if args.input else None
    report = _progress(args)
    _, numeric = _model(args, report)
    pairs = screen(modal_form(numeric), pairs=given)
    if args.json:
        _print_json([{"input": p.input, "output": p.output, "feasible": p.feasible,
                      "sign": p.sign, "signed_input": p.signed_input if p.feasible else None,
                      "input_weights": dict(p.input_weights), "reason": p.reason}
                     for p in pairs])
    else:
        print(pairs.table())
    return 0


def _cmd_chain(args: argparse.Namespace) -> int:
    from ..core._rocket_chain import rocket_chain
    report = _progress(args)
    _, numeric = _model(args, report)
    chain = rocket_chain(numeric, args.input, args.output, certify=args.certify)
    if args.json:
        _print_json({"input": chain.input, "output": chain.output, "sign": chain.sign,
                     "signed_input": chain.signed_input,
                     "input_weights": dict(chain.input_weights),
                     "output_weights": dict(chain.output_weights),
                     "masses": chain.masses.tolist(), "springs": chain.springs.tolist(),
                     "ground_spring": chain.ground_spring, "P": chain.P.tolist(),
                     "coordinates": list(chain.coordinates), "residual": chain.residual})
    else:
        print(repr(chain))
    return 0


# --- segrocket converge (the continuum limit) ----------------------------------------------
def _segment_list(text: str) -> list[int]:
    """``"2,4,8"`` -> [2, 4, 8]; ``"a,b,...,z"`` -> powers of b/a from a to z when they reach
    z exactly (``2,4,...,64`` -> 2, 4, 8, 16, 32, 64), else the arithmetic progression."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    try:
        if "..." not in parts:
            return [int(p) for p in parts]
        if len(parts) != 4 or parts[2] != "...":
            raise ValueError
        a, b, z = int(parts[0]), int(parts[1]), int(parts[3])
    except ValueError:
        raise CLIError(f"--segments must be a comma-separated list of integers such as "
                       f"2,4,8,16 or a progression a,b,...,z such as 2,4,...,64; got {text!r}") \
            from None
    if not 0 < a < b <= z:
        raise CLIError(f"--segments {text!r}: need 0 < a < b <= z in a,b,...,z")
    if b % a == 0:
        geometric = [a * (b // a) ** k for k in range(64) if a * (b // a) ** k <= z]
        if geometric[-1] == z:
            return geometric
    if (z - a) % (b - a):
        raise CLIError(f"--segments {text!r}: {z} is not reached from {a} in steps of {b - a}")
    return list(range(a, z + 1, b - a))


def _cmd_converge(args: argparse.Namespace) -> int:
    segments = _segment_list(args.segments)
    pair = (args.input.strip(), args.output.strip())
    if not all(pair):
        raise CLIError(f"--input and --output must name an actuator and a sensor such as "
                       f"delta and alpha1; got {args.input!r} and {args.output!r}")
    from ._convergence import convergence
    report = _progress(args)
    report(f"splitting the {args.length:g} m, {args.mass:g} kg rocket (EI = {args.EI:g} N m^2, "
           f"T = {args.thrust:g} N) into N = {', '.join(map(str, segments))} segments")
    study = convergence(length=args.length, mass=args.mass, EI=args.EI, thrust=args.thrust,
                        segments=segments, pair=(pair[0], pair[1]),
                        settling=not args.no_settling, reference=not args.no_reference,
                        progress=_bars(args))
    if args.json:
        _print_json(_json_safe(study.to_dict()))
        return 0
    print(study.table(markdown=args.markdown))
    print()
    rows = [["quantity", "extrapolated", "order", "finite elements", "rel. diff",
             "published", "rel. diff"]]
    for c in study.comparison():
        def cell(x: float, fmt: str = ".8g") -> str:
            return "-" if x != x else format(x, fmt)
        rows.append([c["quantity"], cell(c["extrapolated"]), cell(c["order"], ".2f"),
                     cell(c["finite_elements"]), cell(c["rel_diff_fe"], ".1e"),
                     cell(c["published"]), cell(c["rel_diff_published"], ".1e")])
    from .._display import text_table
    print(text_table(rows))
    return 0


def _add_converge_parser(command: Callable[[str, str], argparse.ArgumentParser]) -> None:
    p = command("converge", "the same rocket split into N segments: convergence to the beam")
    p.add_argument("--length", type=float, default=30.0, help="length L [m] (default 30)")
    p.add_argument("--mass", type=float, default=1.5e5, help="total mass [kg] (default 1.5e5)")
    p.add_argument("--EI", type=float, default=6e8,
                   help="bending stiffness [N m^2] (default 6e8 = k h of Table 1)")
    p.add_argument("--thrust", type=float, default=2.3e6, help="thrust [N] (default 2.3e6)")
    p.add_argument("--segments", default="2,4,...,64", metavar="N1,N2,...",
                   help="the N, e.g. 2,4,8,16 or 2,4,...,64 (doubling; default)")
    p.add_argument("--input", default="delta", help="actuator of the chains (default delta)")
    p.add_argument("--output", default="alpha1", help="sensor of the chains (default alpha1)")
    p.add_argument("--no-settling", action="store_true", help="skip the WBC step responses")
    p.add_argument("--no-reference", action="store_true", help="skip the finite-element beam")
    p.add_argument("--markdown", action="store_true", help="the table as Markdown")
    p.set_defaults(func=_cmd_converge)


EXAMPLES = {
    "derive": ("example:\n  segrocket derive --segments 3 --json | python -m json.tool\n"
               "  segrocket derive -N 2 --latex"),
    "records": "example:\n  segrocket records --out derivation/records",
    "cache": ("the folder is $SEGROCKET_CACHE_DIR if set, else the per-user cache folder\n"
              "example:\n  segrocket cache\n  segrocket cache --clear --json"),
    "paper": ("example:\n  segrocket paper --out segrocket-paper\n"
              "  segrocket paper --json | python -m json.tool"),
    "screen": ("example:\n  segrocket screen --segments 4 --json\n"
               "  segrocket screen --input f2=1,f3=0.25 --output alpha2\n"
               "  segrocket screen -N 250   (beyond N = 200: the numeric model)"),
    "chain": ("example:\n  segrocket chain --segments 3 --input=-f2 --output alpha2\n"
              "  segrocket chain --input f2=-1,f3=-0.25 --output alpha2   (a blended actuator)"),
    "converge": ("example:\n  segrocket converge --length 30 --mass 1.5e5 --EI 6e8 --thrust 2.3e6 "
                 "--segments 2,4,...,64\n  segrocket converge --segments 4,8,16 --input=-f2 "
                 "--output alpha2 --json"),
}


def _exit_code_help() -> str:
    return "exit codes:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES.items())


def _global_options(parser: argparse.ArgumentParser, *, suppress: bool) -> None:
    """``-q/--quiet`` and ``--json``, on the main parser (default ``False``) and on every
    subcommand (default not set, so that ``segrocket -q paper`` keeps the main parser's
    value)."""
    default: Any = argparse.SUPPRESS if suppress else False
    parser.add_argument("-q", "--quiet", action="store_true", default=default,
                        help="no progress messages on stderr (errors are still shown)")
    parser.add_argument("--json", action="store_true", default=default,
                        help="machine-readable output on stdout (strict JSON); no progress")


def build_parser() -> argparse.ArgumentParser:
    """The ``segrocket`` argument parser (one sub-command per stage)."""
    from .._version import __version__
    parser = _Parser(
        prog="segrocket",
        description="Equivalent mass-spring models of multibody spacecraft for wave-based "
                    "control. -q and --json work before or after the command.",
        epilog=_exit_code_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"segrocket {__version__}")
    _global_options(parser, suppress=False)
    common = _Parser(add_help=False)
    _global_options(common, suppress=True)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help_: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=help_, description=help_, epilog=EXAMPLES.get(name),
                              parents=[common],
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    p = command("derive", "derive the linearised N-segment rocket (Kane's method)")
    _add_model_options(p)
    p.add_argument("--latex", action="store_true",
                   help="the symbolic equations as LaTeX (--json: the numeric matrices)")
    p.set_defaults(func=_cmd_derive)

    p = command("paper", "reproduce the paper end to end on the Vega defaults (Table 1)")
    p.add_argument("--out", default="segrocket-paper", help="folder for the PNG figures")
    p.add_argument("--no-figures", action="store_true",
                   help="skip the figures (no matplotlib needed)")
    p.set_defaults(func=_cmd_paper)

    for name, help_, func in (("screen", "check every actuator/sensor pair (Eq. 30/31)",
                               _cmd_screen),
                              ("chain", "equivalent mass-spring chain of one pair", _cmd_chain)):
        p = command(name, help_)
        _add_model_options(p)
        _add_pair_options(p, required=name != "screen")
        if name == "chain":
            p.add_argument("--certify", action="store_true",
                           help="the full a-posteriori certificate (every weight of the chain's "
                           "Jacobi matrix and of its dual), not only the default check")
        p.set_defaults(func=func)

    from ._cli_simulate import add_simulate_parser
    add_simulate_parser(command)
    _add_converge_parser(command)
    from ._cli_optimise import add_optimise_parser
    add_optimise_parser(command)
    from ._cli_montecarlo import add_montecarlo_parser
    add_montecarlo_parser(command)

    p = command("cache", "show (or --clear) the cache of derived symbolic models")
    p.add_argument("--clear", action="store_true", help="delete every cached model")
    p.set_defaults(func=_cmd_cache)

    p = command("records", "regenerate the Markdown derivation records")
    p.add_argument("--out", default="derivation/records", help="output folder")
    p.set_defaults(func=_cmd_records)
    return parser


def _add_pair_options(p: argparse.ArgumentParser, *, required: bool) -> None:
    """``--input`` and ``--output`` of one actuator/sensor pair (or blend)."""
    p.add_argument("--input", required=required,
                   help="actuator: delta, f1, ... (a leading - negates it: --input=-f2), "
                        "or a blend NAME=WEIGHT[,...] such as delta=1,f3=-0.2"
                        + ("" if required else " (with --output: screen this pair only)"))
    p.add_argument("--output", required=required,
                   help="sensor: alpha1, ..., or a blend such as "
                        "alpha1=0.5,alpha3=0.5 (weights normalised to sum 1)")


def _headless_matplotlib(without: str = "pass --no-figures") -> None:
    """The CLI only writes files: select the non-interactive Agg backend for this process;
    a CLIError naming the extra (and ``without``, what to do instead) without matplotlib."""
    try:
        import matplotlib
    except ImportError:
        raise CLIError(f"the figures need matplotlib: pip install 'segrocket[plot]', or "
                       f"{without}") from None
    matplotlib.use("Agg")


def _one_line_warnings(quiet: bool) -> Callable[..., None]:
    """A ``warnings.showwarning`` printing ``segrocket: warning: ...`` (nothing if quiet)."""
    from .._errors import CacheWarning

    def show(message: Warning | str, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if not quiet:
            kind = "" if issubclass(category, CacheWarning) else f"{category.__name__}: "
            print(f"segrocket: warning: {kind}{_one_line(str(message))}", file=sys.stderr)
    return show


def _error(message: str) -> int:
    print(f"segrocket: error: {_one_line(message)}", file=sys.stderr)
    return EXIT_ERROR


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``segrocket`` command line; returns the exit code (see :data:`EXIT_CODES`)."""
    from .._errors import CacheWarning
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.filterwarnings("always", category=CacheWarning)
        warnings.showwarning = _one_line_warnings(bool(getattr(args, "quiet", False)))
        try:  # one progress channel: the bars, or else one line per step
            with cli_messages(not _quiet(args) and not _bars(args)):
                return int(args.func(args))
        except (SegrocketError, CLIError) as exc:
            return _error(str(exc))
        except BrokenPipeError:  # e.g. piped into `head`: stop quietly
            try:  # no second "Broken pipe" when Python flushes stdout at exit
                with open(os.devnull, "w") as null:
                    os.dup2(null.fileno(), sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            return EXIT_OK
        except OSError as exc:  # e.g. the cache folder cannot be listed or cleared
            where = f"{exc.filename}: " if exc.filename else ""
            return _error(f"{where}{exc.strerror or exc}")
        except KeyboardInterrupt:
            print("segrocket: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except MemoryError:
            return _error("out of memory")
        except Exception as exc:  # a bug: still one line (SEGROCKET_DEBUG=1 shows the traceback)
            if os.environ.get("SEGROCKET_DEBUG"):
                raise
            return _error(f"internal error, please report it: {type(exc).__name__}: {exc}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
