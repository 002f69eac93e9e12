"""`segrocket paper`, `screen`, `chain`, `simulate` and the figures."""

import json

import numpy as np
import pytest

from segrocket import derive, rocket_chain, simulate
from segrocket.app._cli import main


@pytest.fixture(scope="module")
def paper_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["paper", "--json", "--out", str(out)])
    return code, json.loads(buf.getvalue())


def test_paper_json_passes_every_check(paper_json):
    code, data = paper_json
    assert code == 0 and data["passed"]
    assert len(data["checks"]) >= 74  # 4 symbolic, 3 + 21 modal, 1 screening, 3 x (5 + 9 + 1)
    assert all(c["passed"] for c in data["checks"])
    misprint = [c for c in data["checks"] if c.get("misprint")]
    assert len(misprint) == 1 and misprint[0]["paper"] == "309.0"


def test_paper_json_matches_python_api(paper_json, vega):
    _, data = paper_json
    rocket = vega
    for entry in data["chains"]:
        name = ("-" if entry["sign"] < 0 else "") + entry["input"]
        chain = rocket_chain(rocket, name, entry["output"])
        np.testing.assert_allclose(entry["masses"], chain.masses, rtol=1e-12)
        np.testing.assert_allclose(entry["P"], chain.P, rtol=1e-12, atol=1e-14)
        resp = simulate(rocket, name, entry["output"])
        settling = entry["step"]["settling_time"]["alpha1"]
        assert settling == pytest.approx(resp.settling_time["alpha1"])
    assert [p["feasible"] for p in data["pairs"]].count(True) == 3


def test_paper_writes_figures_of_sensible_size(paper_json):
    """Fig. 3 and Fig. 4 rendered to PNG in a temporary folder; image sizes checked."""
    import matplotlib.image as mpimg
    _, data = paper_json
    assert len(data["figures"]) == 2
    for path in data["figures"]:
        img = mpimg.imread(path)
        assert img.shape[0] >= 300 and img.shape[1] >= 800, (path, img.shape)


def test_paper_text_report(tmp_path, capsys):
    assert main(["paper", "--no-figures", "-q"]) == 0
    out = capsys.readouterr().out
    assert "74 of 74 checks passed" in out and "309.0 is a misprint" in out


def test_robustness_plot(tmp_path):
    import matplotlib.image as mpimg

    from segrocket import robustness_study
    from segrocket.plotting import plot_robustness, save
    study = robustness_study(derive(3), "-f3", "alpha3", delays=[0.0, 0.003],
                             stiffness_errors=[-0.3, 0.0, 0.3])
    path = save(plot_robustness(study), tmp_path / "robust.png")
    assert mpimg.imread(path).shape[1] >= 800


def test_screen_json(capsys):
    assert main(["screen", "--segments", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data) == 12 and sum(p["feasible"] for p in data) == 3


def test_chain_and_simulate_json(capsys):
    assert main(["chain", "--input=-f2", "--output", "alpha2", "--json"]) == 0
    chain = json.loads(capsys.readouterr().out)
    assert chain["sign"] == -1 and len(chain["masses"]) == 3
    assert main(["simulate", "--input", "delta", "--output", "alpha1", "--json"]) == 0
    resp = json.loads(capsys.readouterr().out)
    assert resp["stable"] and abs(resp["final"]["alpha3"] - 1) < 1e-9


@pytest.mark.parametrize("argv, message", [
    (["chain", "--input", "f1", "--output", "alpha1"],
     "pair (f1, alpha1): sign of b_i c_i differs"),
    (["chain", "--input", "f9", "--output", "alpha1"], "unknown input 'f9'"),
    (["simulate", "--input", "delta", "--output", "alpha7"], "unknown output 'alpha7'"),
    (["simulate", "--input", "delta", "--output", "alpha1", "--omega", "-1"],
     "omega must be positive"),
    (["screen", "--params", "/nonexistent.json"], "cannot read parameter file"),
    (["screen", "--segments", "3", "--params", "BAD"], "cannot read parameter file"),
])
def test_cli_errors_are_one_line_exit_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("segrocket: error:") and message in err[-1]
    assert not any("Traceback" in line for line in err)


def test_unknown_parameter_in_file(tmp_path, capsys):
    path = tmp_path / "p.json"
    path.write_text('{"mass": 3}')
    assert main(["screen", "--params", str(path)]) == 2
    assert "unknown parameter(s) 'mass'" in capsys.readouterr().err


def test_help_shows_an_example(capsys):
    for command in ("paper", "screen", "chain", "simulate", "derive"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert "example:" in capsys.readouterr().out
