"""Hostile command lines: every failure is one line on stderr with exit 2, never a
traceback; JSON output is strict; documented exit codes for an unstable simulation and a failed
paper check."""

import contextlib
import io
import json
import os
import subprocess
import sys

import pytest

from segrocket.app import _cli
from segrocket.app._cli import EXIT_CODES, main


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse (usage errors, --help)
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    made = {
        "bad-utf8": b'{"m": 5e4, "k": "\xff"}',
        "deep": b"[" * 100_000 + b"]" * 100_000,
        "deep-value": b'{"m": ' + b"[" * 500 + b"1" + b"]" * 500 + b"}",
        "big-int": b'{"m": 1' + b"0" * 5000 + b"}",
        "list": b"[1, 2]",
        "overflow": b'{"m": 1e300, "h": 1e10}',
        "coasting": b'{"T": 0}',
        "nan": b'{"k": NaN}',
    }
    paths = {}
    for name, content in made.items():
        paths[name] = str(folder / f"{name}.json")
        (folder / f"{name}.json").write_bytes(content)
    paths["a-file"] = paths["list"]
    paths["folder"] = str(folder)
    return paths


@pytest.mark.parametrize("argv, message", [
    (["derive", "--params", "{bad-utf8}"], "is not UTF-8 text (invalid byte at position 17)"),
    (["derive", "--params", "{deep}"], "is nested too deeply"),
    (["derive", "--nonuniform", "--params", "{deep-value}"],
     "parameter 'm' must have length 3 (N segments, N = 3), got a ragged or too deeply nested"),
    (["derive", "--params", "{big-int}"], "is not valid JSON: Exceeds the limit"),
    (["derive", "--params", "{list}"], "must hold a JSON object"),
    (["derive", "--params", "/dev/zero"], "is larger than 1048576 bytes"),
    (["derive", "--params", "{folder}"], "cannot read parameter file"),
    (["derive", "--params", "{nan}"], "parameter 'k' must be finite, got nan"),
    (["derive", "--json", "--params", "{overflow}"],
     "the parameters overflow the double range: M[0, 0] is inf"),
    (["screen", "--params", "{overflow}"], "overflow the double range"),
    (["derive", "-N", "1000000"], ("rocket_matrices(N = 1000000) would need about 116 TiB of "
                                   "memory")),
    (["derive", "-N", "201", "--latex"], "--latex needs the symbolic model"),
    (["derive", "-N", "0"], "n_segments must be >= 1"),
    (["derive", "-N", "abc"], ("argument --segments/-N: invalid int value: 'abc' (see "
                               "'segrocket derive --help')")),
    (["derive", "--format", "json"], "unrecognized arguments: --format json"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    ([], "the following arguments are required: COMMAND"),
    (["paper", "--out", "{a-file}"], "is a file, not a folder"),
    (["paper", "--out", "/proc/segrocket-figures"], "cannot write into the folder"),
    (["paper", "--out", "/proc/self"], "cannot write into the folder '/proc/self'"),
    (["records", "--out", "{a-file}"], "is a file, not a folder"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--params", "{coasting}"],
     "b_i c_i = 0 exactly for every mode: the input has no effect"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--delay", "nan"],
     "sensor_delay must be finite, got nan"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--lag", "-1"],
     "actuator_lag must be >= 0 (s), got -1.0"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--omega", "1e200"],
     "the controller (omega = 1e+200, k0 = 7.89) would overflow the double range"),
    (["chain", "--input", "delta"], "the following arguments are required: --output"),
    (["simulate", "--output", "alpha1"], "the following arguments are required: --input"),
    (["screen", "--output", "alpha1"], "--input and --output go together"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--csv", "{folder}"],
     "is a folder, not a file"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--csv", "/nonexistent/s.csv"],
     "the folder '/nonexistent' does not exist"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--plot", "/proc/self/s.png"],
     "cannot write into the folder '/proc/self'"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--saturate", "delta"],
     "limits must read NAME=VALUE"),
])
def test_failure_is_one_line_exit_2(files, argv, message):
    argv = [a.format(**files) if a.startswith("{") else a for a in argv]
    code, out, err = _run(argv)
    assert code == 2
    assert out == ""
    failure = [line for line in err.splitlines() if not line.startswith("[segrocket] ")]
    assert len(failure) == 1 and failure[0].startswith("segrocket: error: "), err
    assert message in failure[0], err
    assert err.endswith(failure[0] + "\n") and "Traceback" not in err
    if argv:  # -q, after or before the command: the one line
        assert _run([*argv, "-q"])[2] == err.splitlines()[-1] + "\n"
        assert _run(["-q", *argv])[2] == err.splitlines()[-1] + "\n"


def test_huge_n_fails_fast_on_the_command_line(monkeypatch):
    """N = 1e20 is beyond the symbolic limit: the numeric route's memory check refuses it
    before any derivation or allocation starts."""
    from segrocket.symbolic import _derive

    def never(*args, **kwargs):
        raise AssertionError("the derivation was started")
    monkeypatch.setattr(_derive, "_derive_uncached", never)
    monkeypatch.setattr(_derive, "_derive_cached", never)
    code, _, err = _run(["derive", "-N", "100000000000000000000", "-q"])
    assert code == 2 and err.startswith("segrocket: error: rocket_matrices(N = "
                                        "100000000000000000000) would need about 1.28e+42 bytes")
    assert err.count("\n") == 1


def test_unwritable_out_folder(tmp_path, monkeypatch):
    """An unwritable folder (as root, permissions do not stop writes: the refusal is
    simulated at the probe write)."""
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(_cli.tempfile, "TemporaryFile", refuse)
    code, _, err = _run(["paper", "--out", str(tmp_path)])
    assert code == 2 and err == (f"segrocket: error: cannot write into the folder "
                                 f"{str(tmp_path)!r}: Permission denied\n")


def test_paper_without_matplotlib_is_one_line(tmp_path, monkeypatch):
    """Figures without matplotlib: one line and exit 2 (sys.modules[name] = None makes import
    fail)."""
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, out, err = _run(["paper", "--out", str(tmp_path / "figs")])
    assert code == 2 and out == ""
    assert err == ("segrocket: error: the figures need matplotlib: pip install "
                   "'segrocket[plot]', or pass --no-figures\n")
    assert not (tmp_path / "figs").exists()


def test_unstable_simulation_exits_4_with_strict_json():
    code, out, err = _run(["simulate", "--input", "delta", "--output", "alpha1",
                           "--delay", "0.05", "--json"])
    assert code == 4 == next(c for c, text in EXIT_CODES.items() if "unstable" in text)
    data = _strict_json(out)
    assert data["stable"] is False
    assert all(v is None for v in data["settling_time"].values())  # inf is null, documented
    code, out, err = _run(["simulate", "--input", "delta", "--output", "alpha1",
                           "--delay", "0.05"])
    assert code == 4 and err.endswith("[segrocket] the closed loop is unstable\n")
    assert "stable: False" in out


def test_failed_paper_check_exits_3(monkeypatch):
    from segrocket.app import _paper
    monkeypatch.setattr(_paper, "reproduce_paper",
                        lambda *a, **k: {"passed": False, "checks": [], "_responses": {}})
    code, out, _ = _run(["paper", "--no-figures", "--json"])
    assert code == 3 and _strict_json(out) == {"passed": False, "checks": []}


def test_help_documents_the_exit_codes():
    code, out, _ = _run(["--help"])
    assert code == 0
    for number, text in EXIT_CODES.items():
        assert f"  {number:<4} {text}" in out
    assert {0, 2, 3, 4} <= set(EXIT_CODES)


def test_json_outputs_are_strict_json(files):
    for argv in (["derive", "--json"], ["screen", "--json"], ["cache", "--json"],
                 ["chain", "--input=-f2", "--output", "alpha2", "--json"],
                 ["screen", "--json", "--params", files["coasting"]]):
        code, out, _ = _run(argv)
        assert code == 0
        _strict_json(out)
    with pytest.raises(_cli.CLIError, match="NaN or infinity, which JSON cannot represent"):
        _cli._print_json({"residual": float("nan")})


def test_internal_error_is_still_one_line(monkeypatch):
    def broken(args):
        raise ZeroDivisionError("division by zero")
    monkeypatch.setattr(_cli, "_cmd_derive", broken)
    code, _, err = _run(["derive"])
    assert code == 2 and err == ("segrocket: error: internal error, please report it: "
                                 "ZeroDivisionError: division by zero\n")
    monkeypatch.setenv("SEGROCKET_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["derive"])


def test_interrupt_exits_130(monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(_cli, "_cmd_derive", interrupted)
    code, _, err = _run(["derive"])
    assert code == 130 and err == "segrocket: interrupted\n"


@pytest.mark.subprocess
def test_no_traceback_in_a_real_process(files):
    """The installed entry point, in new processes: one line, exit 2."""
    for argv in (["derive", "--params", files["bad-utf8"]], ["derive", "-N", "10**6"],
                 ["paper", "--out", files["a-file"]]):
        done = subprocess.run([sys.executable, "-m", "segrocket", *argv], capture_output=True,
                              text=True, env={**os.environ, "PYTHONWARNINGS": ""}, timeout=120)
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr.count("\n") == 1 and done.stderr.startswith("segrocket: error:")
