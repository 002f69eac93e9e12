"""segrocket converge: the convergence study from the command line."""

import json
import subprocess
import sys

import pytest

from segrocket.app._cli import CLIError, _segment_list, main


@pytest.mark.parametrize("text, expected", [
    ("2,4,8", [2, 4, 8]),
    ("2,4,...,64", [2, 4, 8, 16, 32, 64]),
    ("3,6,...,24", [3, 6, 12, 24]),
    ("2,4,...,10", [2, 4, 6, 8, 10]),
    ("5,10,...,25", [5, 10, 15, 20, 25]),
])
def test_segment_lists(text, expected):
    assert _segment_list(text) == expected


@pytest.mark.parametrize("text", ["2,x", "2,...,8", "4,2,...,8", "2,5,...,9"])
def test_bad_segment_lists(text):
    with pytest.raises(CLIError):
        _segment_list(text)


@pytest.mark.subprocess
def test_json_output():
    out = subprocess.run([sys.executable, "-m", "segrocket", "converge", "--segments", "4,8,16",
                          "--no-settling", "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert [r["n_segments"] for r in data["rows"]] == [4, 8, 16]
    assert data["rows"][0]["critical_kind"] == "flutter"
    assert out.stderr == ""


def test_text_output(capsys):
    assert main(["converge", "--segments", "4,8,16", "--no-settling", "--no-reference",
                 "-q"]) == 0
    out = capsys.readouterr().out
    assert "extrapolated" in out and "critical_thrust" in out


@pytest.mark.parametrize("args", [["--segments", "4,8"], ["--mass", "-1"],
                                  ["--input", " "], ["--segments", "2,y"]])
def test_errors_are_one_line(args, capsys):
    assert main(["converge", "--no-settling", "--no-reference", "-q", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("segrocket: error:") and err.count("\n") == 1


def test_the_pair_is_input_and_output(capsys):
    """--input/--output as everywhere else: the study's chains are those of the pair given,
    equal to rocket_chain of the same model (beam_parameters + rocket_matrices)."""
    from segrocket import beam_parameters, rocket_chain, rocket_matrices
    assert main(["converge", "--segments", "4,8,16", "--no-settling", "--no-reference",
                 "--input=-f4", "--output", "alpha4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["pair"] == ["-f4", "alpha4"]
    model = rocket_matrices(4, beam_parameters(4, length=30.0, mass=1.5e5, EI=6e8,
                                               thrust=2.3e6))
    chain = rocket_chain(model, "-f4", "alpha4")  # the top thruster and sensor at N = 4
    assert data["rows"][0]["chain"]["masses"] == pytest.approx(chain.masses.tolist(), rel=1e-12)
