"""Blends on the command line : --input/--output blends, screen of a blend,
segrocket optimise, and one-line errors."""

import json

import pytest

from segrocket import simulate
from segrocket.app._cli import main


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_chain_of_a_blend_as_json(capsys):
    code, out, _ = _run(capsys, ["chain", "--input=f2=-1,f3=-0.25", "--output", "alpha2",
                                 "--json"])
    data = json.loads(out)
    assert code == 0 and data["input_weights"] == {"f2": 1.0, "f3": 0.25}
    assert data["sign"] == -1 and data["signed_input"] == "f2=-1,f3=-0.25"


def test_screen_of_one_blend(capsys):
    code, out, _ = _run(capsys, ["screen", "--input", "f2=1,f3=0.25", "--output", "alpha2",
                                 "--json"])
    (verdict,) = json.loads(out)
    assert code == 0 and verdict["feasible"] and verdict["signed_input"] == "f2=-1,f3=-0.25"


def test_simulate_of_a_blended_sensor_reports_the_weights(capsys):
    code, out, _ = _run(capsys, ["simulate", "--input", "delta",
                                 "--output", "alpha1=3,alpha3=1", "--json"])
    data = json.loads(out)
    assert code == 0 and data["output_weights"] == {"alpha1": 0.75, "alpha3": 0.25}
    assert data["sensor"] == "x1" and data["stable"]


@pytest.mark.parametrize("argv, words", [
    (["chain", "--input", "f2=1,f9=2", "--output", "alpha2"], "unknown input 'f9'"),
    (["chain", "--input", "f2=x", "--output", "alpha2"], "must be a number"),
    (["chain", "--input", "delta", "--output", "alpha1=1,alpha2=-1"], "sum to 0"),
    (["screen", "--input", "delta"], "--input and --output go together"),
    (["optimise", "--input", "f1", "--output", "alpha1", "--maxiter", "1"], "no blend"),
    (["optimise", "--positions", "delta", "--maxiter", "1"], "not a blended thruster"),
])
def test_bad_blends_are_one_line_errors(capsys, argv, words):
    code, _, err = _run(capsys, [*argv, "-q"])
    assert code == 2 and words in err and err.count("\n") == 1 and "Traceback" not in err


def test_unknown_objective_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["optimise", "--objective", "fast"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "invalid choice" in err and err.count("\n") == 1


def test_optimise_json_resimulates_through_the_api(capsys, vega):
    code, out, _ = _run(capsys, ["optimise", "--input", "delta,f3", "--output",
                                 "alpha1,alpha3", "--maxiter", "2", "--popsize", "3", "--json"])
    data = json.loads(out)
    assert code == 0 and data["objective"] == "settling"
    assert data["settling_time"] <= data["single"]["value"]
    again = simulate(vega, data["input"], data["output"])
    assert max(again.settling_time[y] for y in vega.outputs) == data["settling_time"]


@pytest.mark.slow
def test_optimise_text_prints_the_command_that_resimulates(capsys):
    code, out, _ = _run(capsys, ["optimise", "--input", "delta,f3", "--output", "alpha1",
                                 "--maxiter", "2", "--popsize", "3", "-q"])
    assert code == 0 and "best single pair" in out and "re-simulate: segrocket simulate" in out
    line = next(x for x in out.splitlines() if x.startswith("re-simulate:"))
    argv = line.split("segrocket ", 1)[1].split()
    code, again, _ = _run(capsys, [*argv, "--json"])
    assert code == 0 and json.loads(again)["stable"]


def test_optimise_progress_ends_on_the_result(capsys, vega):
    """Off a terminal, one line per generation and a last one after the Nelder-Mead polish;
    the last line's value is the settling time of the blend printed, re-simulated here
    through the API (the polish improves on the last generation's best member)."""
    code, out, err = _run(capsys, ["optimise", "--input", "delta,f3", "--output",
                                   "alpha1,alpha3", "--maxiter", "2", "--popsize", "3"])
    assert code == 0
    steps = [line for line in err.splitlines() if line.startswith("[segrocket] best settling")]
    assert len(steps) == 3 and steps[-1].endswith(" (polished)")
    shown = float(steps[-1].split()[3])
    line = next(x for x in out.splitlines() if x.startswith("re-simulate:"))
    given = dict(arg.removeprefix("--").split("=", 1) for arg in line.split()[5:])
    again = simulate(vega, given["input"], given["output"])
    assert shown == float(f"{max(again.settling_time[y] for y in vega.outputs):.5g}")
    assert "\r" not in err  # lines, no bar
