"""`segrocket montecarlo`: a campaign file (TOML or JSON) run as by the API, its summary,
requirements, campaign file, and the failures refused before any work."""

import json

import numpy as np
import pytest

import segrocket
from segrocket import Uniform
from segrocket.app._cli import main

TOML = """
n = 5
seed = 3
metrics = ["feasible_pairs", "settling_time", "delay_margin"]

[model]
segments = 3

[dispersions]
k = {kind = "Uniform", rel = 0.1}
T = {kind = "Uniform", rel = 0.05}
sensor_delay = {kind = "Uniform", low = 0.0, high = 0.005}

[requirements]
settling_time = {below = 4.5}
delay_margin = {above = 0.006, confidence = 0.95}
"""

DISPERSIONS = {"k": Uniform(rel=0.1), "T": Uniform(rel=0.05),
               "sensor_delay": Uniform(0.0, 0.005)}


@pytest.fixture(scope="module")
def expected():
    """The same campaign through the API."""
    return segrocket.monte_carlo(segrocket.rocket_matrices(3), DISPERSIONS, 5,
                                 metrics=["feasible_pairs", "settling_time", "delay_margin"],
                                 seed=3)


def test_toml_campaign_is_the_api_campaign(tmp_path, capsys, expected):
    """Summary quantiles, requirement fractions (with their Clopper-Pearson bounds) and
    the worst cases are those of the API's result; the campaign file holds its arrays."""
    campaign = tmp_path / "c.toml"
    campaign.write_text(TOML)
    out = tmp_path / "run.npz"
    assert main(["montecarlo", str(campaign), "--npz", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["outcomes"] == expected.outcomes() and data["n"] == 5
    ts = expected.metrics["settling_time"]
    assert data["summary"]["settling_time"]["median"] == float(np.median(ts))
    assert data["summary"]["settling_time"]["max"] == float(ts.max())
    met = expected.fraction("settling_time", below=4.5)
    assert data["requirements"]["settling_time"]["k"] == met["k"]
    assert data["requirements"]["settling_time"]["lower"] == met["lower"]
    margin = expected.fraction("delay_margin", above=0.006, confidence=0.95)
    assert data["requirements"]["delay_margin"]["lower"] == margin["lower"]
    assert [w["index"] for w in data["worst"]["delay_margin"]] == \
        [w["index"] for w in expected.worst("delay_margin", 3, largest=False)]
    saved = segrocket.MonteCarloResult.load(out)
    for name in expected.metrics:
        assert saved.metrics[name].tobytes() == expected.metrics[name].tobytes()


def test_json_campaign_file_and_text_output(tmp_path, capsys):
    campaign = tmp_path / "c.json"
    campaign.write_text(json.dumps({"n": 3, "metrics": ["feasible_pairs"],
                                    "dispersions": {"m": {"kind": "Normal", "rel": 0.05}},
                                    "requirements": {"feasible_pairs": {"above": 3}}}))
    assert main(["montecarlo", str(campaign), "-q"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("MonteCarloResult(3 samples, seed 0")
    assert "feasible_pairs >= 3: 3/3 samples, p >= 0.4642 at 90 % confidence" in text
    assert "worst feasible_pairs: #0" in text


@pytest.mark.parametrize("content, match", [
    ("n = 5\nspeed = 3\n", "unknown key"),
    ("seed = 1\n", "must give n"),
    ("n = 2\n[dispersions]\nk = {kind = 'Beta', rel = 0.1}\n", "kind = one of"),
    ("n = 2\n[dispersions]\nk = {kind = 'Uniform', width = 0.1}\n", "no field"),
    ("n = 2\n[dispersions]\nk = {kind = 'Uniform', low = 2.0, high = 1.0}\n", "low <= high"),
    ("n = 2\n[requirements]\novershoot = {below = 5}\n", "not one of the metrics"),
    ("n = 2\nmetrics = ['settling_time']\n[requirements]\nsettling_time = {under = 5}\n",
     "below and/or above"),
    ("n = 2\nbackend = 'threads'\n", "'none' or 'processes'"),
    ("n = 'many'\n", "must be int"),
    ("n = 2\n[model]\nsegments = 3\ncolour = 'red'\n", "unknown key"),
    ("n = 2\npath = 'out.csv'\n", "must end in .npz"),
    ("n = [\n", "not valid TOML"),
])
def test_bad_campaign_files_are_one_line_errors(tmp_path, capsys, content, match):
    campaign = tmp_path / "bad.toml"
    campaign.write_text(content)
    assert main(["montecarlo", str(campaign)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("segrocket: error:") and match in err and err.count("\n") == 1


def test_unwritable_output_and_bad_options_are_refused_up_front(tmp_path, capsys):
    campaign = tmp_path / "c.toml"
    campaign.write_text("n = 2\n")
    assert main(["montecarlo", str(campaign), "--npz",
                 str(tmp_path / "missing" / "r.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["montecarlo", str(campaign), "--worst", "0"]) == 2
    assert "--worst must be at least 1" in capsys.readouterr().err
    assert main(["montecarlo", str(tmp_path / "none.toml")]) == 2
    assert "cannot read campaign file" in capsys.readouterr().err
    assert not (tmp_path / "missing").exists()


def test_help_lists_the_campaign_keys(capsys):
    with pytest.raises(SystemExit):
        main(["montecarlo", "--help"])
    text = capsys.readouterr().out
    for key in ("n", "dispersions", "requirements", "backend", "path"):
        assert f"  {key} " in text
