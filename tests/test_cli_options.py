"""One command line: the global -q and --json before or after every subcommand, one name per
option, required options checked before any work (fast, one line, exit 2), one progress
channel (a bar on a terminal, lines otherwise)."""

import contextlib
import io
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from segrocket.app import _cli
from segrocket.app._cli import build_parser, main

#: Every subcommand with the options it needs to parse.
COMMANDS = {
    "derive": [], "paper": [], "screen": [], "records": [], "cache": [], "converge": [],
    "optimise": [], "chain": ["--input", "delta", "--output", "alpha1"],
    "simulate": ["--input", "delta", "--output", "alpha1"], "montecarlo": ["campaign.toml"],
}


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse (usage errors)
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_every_subcommand_is_listed():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    assert set(sub.choices) == set(COMMANDS)


@pytest.mark.parametrize("name", sorted(COMMANDS))
@pytest.mark.parametrize("flags", [["-q"], ["--quiet"], ["--json"], ["-q", "--json"]])
def test_global_options_before_or_after_the_command(name, flags):
    parser = build_parser()
    rest = COMMANDS[name]
    plain = parser.parse_args([name, *rest])
    assert plain.quiet is False and plain.json is False
    for argv in ([*flags, name, *rest], [name, *rest, *flags], [name, *flags, *rest]):
        args = parser.parse_args(argv)
        assert args.quiet is ("-q" in flags or "--quiet" in flags), argv
        assert args.json is ("--json" in flags), argv


def test_quiet_before_the_command_silences_it(capsys):
    for argv in (["-q", "derive", "-N", "2"], ["derive", "-N", "2", "-q"]):
        assert main(argv) == 0
        out, err = capsys.readouterr()
        assert "NumericRocket(N=2" in out and err == ""
    assert main(["derive", "-N", "2"]) == 0
    assert "[segrocket] deriving" in capsys.readouterr().err


def test_json_before_the_command(capsys):
    assert main(["--json", "derive", "-N", "2"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["coordinates"] == ["theta", "phi1"] and err == ""


def test_cache_json_lists_the_folder(tmp_path, monkeypatch, capsys):
    """cache --json: the folder and its files, as the text listing shows them."""
    monkeypatch.setenv("SEGROCKET_CACHE_DIR", str(tmp_path))
    (tmp_path / "rocket-N2-uniform-x.json").write_text("{}")
    (tmp_path / "rocket-N3-uniform-y.json.123.tmp").write_text("{")
    assert main(["cache", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["folder"] == str(tmp_path) and data["models"] == ["rocket-N2-uniform-x.json"]
    assert data["temporary"] == ["rocket-N3-uniform-y.json.123.tmp"] and data["bytes"] == 3
    assert main(["--json", "cache", "--clear"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["removed"] == ["rocket-N2-uniform-x.json"]
    assert data["removed_temporary"] == ["rocket-N3-uniform-y.json.123.tmp"]
    assert list(tmp_path.iterdir()) == []


def test_records_json_lists_the_files(tmp_path, monkeypatch, capsys):
    import segrocket.symbolic._records as records
    monkeypatch.setattr(records, "RECORD_SET", ((2, True),))
    assert main(["records", "--out", str(tmp_path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == [str(tmp_path / "uniform_N2.md")]


@pytest.mark.parametrize("old", [["derive", "--format", "json"],
                                 ["converge", "--pair", "delta,alpha1"],
                                 ["optimise", "--inputs", "delta"],
                                 ["optimise", "--outputs", "alpha1"]])
def test_one_name_per_concept(old):
    """--json and --input/--output everywhere: the other spellings are refused."""
    code, out, err = _run(old)
    assert code == 2 and out == "" and "unrecognized arguments" in err
    assert err.count("\n") == 1


@pytest.fixture
def no_work(monkeypatch):
    """Loading a model (symbolic or numeric) fails the test."""
    def never(*args, **kwargs):
        raise AssertionError("the model was loaded before the options were checked")
    monkeypatch.setattr(_cli, "_model", never)


REFUSALS = [
    (["chain", "--input", "delta"], "the following arguments are required: --output"),
    (["chain", "--output", "alpha1"], "the following arguments are required: --input"),
    (["simulate"], "the following arguments are required: --input, --output"),
    (["simulate", "--input", "delta"], "the following arguments are required: --output"),
    (["screen", "--input", "delta"], "--input and --output go together"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--saturate", "delta=x"],
     "limits must read NAME=VALUE"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--rate-limit", "f3"],
     "limits must read NAME=VALUE"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--plot", "step.xyz"],
     "--plot 'step.xyz': the file name must end in one of"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--csv", "/nonexistent/a.csv"],
     "--csv '/nonexistent/a.csv': the folder '/nonexistent' does not exist"),
    (["optimise", "--positions", ","], "--positions needs thruster names"),
    (["derive", "--latex", "--json"], "--latex and --json exclude each other"),
    (["converge", "--segments", "4,x"], "--segments must be a comma-separated list"),
    (["converge", "--input", ""], "--input and --output must name an actuator"),
]


@pytest.mark.parametrize("argv, words", REFUSALS)
def test_options_are_checked_before_any_work(no_work, argv, words):
    """Each refusal comes before the model is loaded: one line, exit 2, in less than 0.2 s
    of CPU time (the work done, whatever else the machine runs; the --plot check imports
    matplotlib to know its formats: not timed)."""
    for given in (argv, [*argv, "-q"], ["--json", *argv]):
        start = time.process_time()
        code, out, err = _run(given)
        took = time.process_time() - start
        assert code == 2 and out == "" and err.count("\n") == 1, (given, err)
        assert err.startswith("segrocket: error: ") and words in err, err
        assert took < 0.2 or "--plot" in argv, (given, took)


@pytest.mark.subprocess
def test_refusals_load_no_numerics():
    """In a fresh interpreter, every refusal above but --plot's (matplotlib) leaves NumPy,
    SciPy and SymPy unimported: nothing of the work has started."""
    cases = [argv for argv, _ in REFUSALS if "--plot" not in argv]
    code = ("import sys, contextlib, io\n"
            "from segrocket.app._cli import main\n"
            f"for argv in {cases!r}:\n"
            "    with contextlib.redirect_stderr(io.StringIO()):\n"
            "        try:\n"
            "            assert main(argv) == 2, argv\n"
            "        except SystemExit as exc:\n"
            "            assert exc.code == 2, argv\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'sympy') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert done.stdout.strip() == "[]"


def _wall_time(argv):
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "segrocket", *argv], capture_output=True,
                          text=True, env={**os.environ, "PYTHONWARNINGS": ""}, timeout=60)
    return time.perf_counter() - start, done


@pytest.mark.subprocess
def test_missing_required_option_fails_fast_in_a_real_process():
    """`segrocket chain --input delta` in a new process: one line, exit 2, and no longer than
    the interpreter's start-up (`segrocket --version`, the same imports) plus 0.2 s: no model
    is loaded (the best of 3 runs each, on a machine shared with other jobs)."""
    runs = [_wall_time(["chain", "--input", "delta"]) for _ in range(3)]
    for _, done in runs:
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr == ("segrocket: error: the following arguments are required: "
                               "--output (see 'segrocket chain --help')\n")
    start_up = min(_wall_time(["--version"])[0] for _ in range(3))
    assert min(took for took, _ in runs) < start_up + 0.2


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self):
        return True


def test_one_progress_channel_on_a_terminal(monkeypatch):
    """On a terminal (with tqdm): the study's bar, and the command's own messages above it,
    but no line per step."""
    pytest.importorskip("tqdm")
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["converge", "--segments", "3,6,12", "--no-settling", "--no-reference"]) == 0
    text = terminal.getvalue()
    assert "convergence" in text and "3/3" in text  # the bar
    assert "[segrocket] splitting the 30 m" in text
    assert "[segrocket] N = 3" not in text and "[segrocket] N = 6" not in text


def test_one_progress_channel_off_a_terminal(capsys):
    """Off a terminal: one line per step, no bar."""
    assert main(["converge", "--segments", "3,6,12", "--no-settling", "--no-reference"]) == 0
    err = capsys.readouterr().err
    steps = [line for line in err.splitlines() if line.startswith("[segrocket] N = ")]
    assert len(steps) == 3 and "\r" not in err and "3/3" not in err


def test_lines_on_a_terminal_without_tqdm(monkeypatch):
    """A terminal without tqdm draws no bar: the steps are lines."""
    monkeypatch.setitem(sys.modules, "tqdm", None)
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["converge", "--segments", "3,6,12", "--no-settling", "--no-reference"]) == 0
    steps = [line for line in terminal.getvalue().splitlines()
             if line.startswith("[segrocket] N = ")]
    assert len(steps) == 3


@pytest.mark.parametrize("argv", [
    ["screen", "-N", "201", "--input", "delta", "--output", "alpha1", "--json"],
    ["chain", "-N", "201", "--input", "delta", "--output", "alpha1", "--json"],
])
def test_numeric_route_beyond_the_symbolic_limit(tmp_path, monkeypatch, argv, capsys):
    """Every subcommand that takes -N builds N > 200 with rocket_matrices: the same answer
    as the API on that model (with little thrust: the Vega thrust on a 2 km stack flutters)."""
    from segrocket import rocket_chain, rocket_matrices, screen
    from segrocket.core import modal_form
    from segrocket.symbolic import _derive

    def never(*args, **kwargs):
        raise AssertionError("the symbolic derivation was started")
    monkeypatch.setattr(_derive, "derive", never)
    path = tmp_path / "p.json"
    path.write_text('{"T": 1e3}')
    assert main([*argv, "--params", str(path)]) == 0
    data = json.loads(capsys.readouterr().out)
    model = rocket_matrices(201, {"T": 1e3})
    if argv[0] == "screen":
        (verdict,) = screen(modal_form(model), pairs=[("delta", "alpha1")])
        assert data == [{"input": "delta", "output": "alpha1", "feasible": verdict.feasible,
                         "sign": verdict.sign, "signed_input": verdict.signed_input,
                         "input_weights": dict(verdict.input_weights),
                         "reason": verdict.reason}]
    else:
        chain = rocket_chain(model, "delta", "alpha1")
        assert data["masses"] == chain.masses.tolist() and len(data["masses"]) == 201


@pytest.mark.parametrize("argv", [
    ["derive", "--json"],
    ["simulate", "--input", "delta", "--output", "alpha1", "--json"],
    ["optimise", "--input", "delta,f3", "--output", "alpha1", "--maxiter", "1",
     "--popsize", "3", "--json"],
])
def test_the_route_follows_the_limit(monkeypatch, argv, capsys, vega):
    """With the symbolic limit lowered to N = 2, N = 3 takes the numeric route on the other
    subcommands with -N too: no derivation, the Vega model of Table 1 all the same."""
    from segrocket import simulate
    from segrocket.symbolic import _derive, _limits

    def never(*args, **kwargs):
        raise AssertionError("the symbolic derivation was started")
    monkeypatch.setattr(_derive, "derive", never)
    monkeypatch.setattr(_limits, "MAX_SEGMENTS", 2)
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    if argv[0] == "derive":  # rocket_matrices agrees with the derivation to 1e-12
        np.testing.assert_allclose(data["M"], vega.M, rtol=1e-12)
        np.testing.assert_allclose(data["B"], vega.B, rtol=1e-12, atol=1e-9)
    elif argv[0] == "simulate":
        expected = simulate(vega, "delta", "alpha1").settling_time
        assert data["settling_time"] == pytest.approx(dict(expected), rel=1e-9)
    else:
        again = simulate(vega, data["input"], data["output"])
        slowest = max(again.settling_time[y] for y in vega.outputs)
        assert data["settling_time"] == pytest.approx(slowest, rel=1e-9)


def test_every_subcommand_with_n_is_covered():
    """The subcommands that take -N are those the numeric route is tested on above."""
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    with_n = {name for name, p in sub.choices.items()
              if any("-N" in a.option_strings for a in p._actions)}
    assert with_n == {"derive", "screen", "chain", "simulate", "optimise"}
