"""`segrocket simulate`: the time series as JSON and CSV, the figure, and their failures."""

import csv
import json
import sys

import numpy as np
import pytest

from segrocket import simulate
from segrocket.app import _cli
from segrocket.app._cli import main


@pytest.fixture(scope="module")
def delta_alpha1(vega):
    """The paper's (delta, alpha1) step response through the API (Fig. 4a)."""
    return simulate(vega, "delta", "alpha1")


def test_json_holds_the_time_series(capsys, delta_alpha1):
    assert main(["simulate", "--input", "delta", "--output", "alpha1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_array_equal(data["t"], delta_alpha1.t)
    assert set(data["y"]) == set(delta_alpha1.y)
    assert list(data["actuators"]) == ["delta", "f0", "f_r"] == list(delta_alpha1.actuators)
    for name, values in delta_alpha1.actuators.items():
        np.testing.assert_array_equal(data["actuators"][name], values)
    for name, values in delta_alpha1.y.items():
        np.testing.assert_array_equal(data["y"][name], values)
    assert data["t_end"] == data["t"][-1]


def test_csv_holds_t_and_every_output(tmp_path, capsys, delta_alpha1):
    path = tmp_path / "step.csv"
    assert main(["simulate", "--input", "delta", "--output", "alpha1", "--csv", str(path),
                 "-q"]) == 0
    assert "settling" in capsys.readouterr().out
    with open(path, newline="", encoding="utf-8") as fh:
        header, *rows = list(csv.reader(fh))
    assert header == ["t", *delta_alpha1.y, *delta_alpha1.actuators]
    table = np.array(rows, dtype=float)  # full precision: the floats round trip exactly
    np.testing.assert_array_equal(table[:, 0], delta_alpha1.t)
    for j, name in enumerate(delta_alpha1.y, start=1):
        np.testing.assert_array_equal(table[:, j], delta_alpha1.y[name])


def test_csv_of_a_simulated_loop_holds_the_actuator_histories(tmp_path, capsys, vega):
    """A saturated gimbal (the time-stepped loop): the CSV has the actuator columns too, and
    the gimbal column stays within the limit."""
    path = tmp_path / "saturated.csv"
    argv = ["simulate", "--input", "delta", "--output", "alpha1", "--saturate", "delta=0.5",
            "--t-end", "20", "--csv", str(path), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    expected = simulate(vega, "delta", "alpha1", saturation={"delta": 0.5}, t_end=20.0)
    assert list(data["actuators"]) == list(expected.actuators) and expected.actuators
    with open(path, newline="", encoding="utf-8") as fh:
        header, *rows = list(csv.reader(fh))
    assert header == ["t", *expected.y, *expected.actuators]
    table = np.array(rows, dtype=float)
    gimbal = table[:, header.index("delta")]
    np.testing.assert_array_equal(gimbal, expected.actuators["delta"])
    assert np.abs(gimbal).max() <= 0.5 * (1 + 1e-12)


def test_plot_writes_the_figure(tmp_path, capsys):
    matplotlib_image = pytest.importorskip("matplotlib.image")
    path = tmp_path / "step.png"
    assert main(["simulate", "--input", "delta", "--output", "alpha1", "--plot", str(path)]) == 0
    assert f"wrote the figure to {path}" in capsys.readouterr().err
    image = matplotlib_image.imread(path)
    assert image.shape[0] >= 450 and image.shape[1] >= 800  # 7 x 4.2 in at 120 dpi


def test_plot_without_matplotlib_is_one_line_before_any_work(tmp_path, monkeypatch):
    """sys.modules[name] = None makes the import fail; the model is never loaded."""
    import contextlib
    import io
    monkeypatch.setitem(sys.modules, "matplotlib", None)

    def never(*args, **kwargs):
        raise AssertionError("the model was loaded")
    monkeypatch.setattr(_cli, "_model", never)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["simulate", "--input", "delta", "--output", "alpha1",
                     "--plot", str(tmp_path / "s.png")])
    assert code == 2 and err.getvalue() == (
        "segrocket: error: the figures need matplotlib: pip install 'segrocket[plot]', or "
        "leave out --plot (--csv writes the time series)\n")
    assert not (tmp_path / "s.png").exists()
