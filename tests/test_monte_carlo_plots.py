"""Figures of Monte-Carlo campaigns and the rank correlations they rank parameters by."""

import subprocess
import sys

import numpy as np
import pytest

import segrocket
from segrocket import Uniform
from segrocket.app._monte_carlo import success_bounds

pytest.importorskip("matplotlib")


def _total_mass(rocket, params):
    """A metric known in closed form: the total mass (the sum of the drawn m)."""
    return float(np.sum(params["m"]))


@pytest.fixture(scope="module")
def masses():
    """k and m dispersed; the metric depends on m only."""
    return segrocket.monte_carlo(segrocket.rocket_matrices(3),
                                 {"k": Uniform(rel=0.1), "m": Uniform(rel=0.3)}, 40,
                                 metrics={"mass": _total_mass}, seed=4)


@pytest.fixture(scope="module")
def loops():
    """The acceptance campaign's dispersions, a few samples with loop metrics."""
    return segrocket.monte_carlo(
        segrocket.rocket_matrices(3),
        {"k": Uniform(rel=0.1), "T": Uniform(rel=0.05), "sensor_delay": Uniform(0.0, 0.005)},
        8, metrics=["settling_time", "delay_margin"], seed=2)


def _spearman(x, y):
    """Spearman's rho for untied samples: 1 - 6 sum d^2 / (n (n^2 - 1)) (Spearman 1904)."""
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    n = len(x)
    return 1 - 6 * np.sum((rx - ry) ** 2.0) / (n * (n * n - 1))


def test_rank_correlations_are_spearmans_rho_largest_first(masses):
    """Each column's rho equals the rank-difference formula; the masses (which make the
    metric) come before the springs (which do not enter it)."""
    ranked = masses.rank_correlations("mass")
    y = masses.metrics["mass"]
    columns = {f"k[{j + 1}]": masses.parameters["k"][:, j] for j in range(2)}
    columns |= {f"m[{j + 1}]": masses.parameters["m"][:, j] for j in range(3)}
    assert sorted(e["parameter"] for e in ranked) == sorted(columns)
    for entry in ranked:
        assert entry["rho"] == pytest.approx(_spearman(columns[entry["parameter"]], y),
                                             abs=1e-12)
    magnitudes = [abs(e["rho"]) for e in ranked]
    assert magnitudes == sorted(magnitudes, reverse=True)
    assert {e["parameter"] for e in ranked[:3]} == {"m[1]", "m[2]", "m[3]"}
    assert all(e["rho"] > 0.3 for e in ranked[:3])


def test_histogram_draws_the_requirement_and_its_binomial_bound(loops):
    import matplotlib.figure

    from segrocket.plotting import plot_metric_histogram
    fig = matplotlib.figure.Figure()
    ax = fig.subplots()
    values = loops.metrics["settling_time"]
    limit = float(np.median(values))
    assert plot_metric_histogram(loops, "settling_time", below=limit, bins=7, ax=ax) is fig
    assert len(ax.patches) == 7
    assert sum(p.get_height() for p in ax.patches) == np.isfinite(values).sum()
    lines = [line for line in ax.lines if line.get_label().startswith("requirement")]
    assert len(lines) == 1 and lines[0].get_xdata()[0] == limit
    k = int(np.sum(values <= limit))
    lower = success_bounds(k, values.size, 0.9)[0]
    assert f"{k}/{values.size} meet it, p >= {lower:.4f}" in ax.get_title()


def test_scatter_shows_the_most_influential_parameters(masses):
    import matplotlib.figure

    from segrocket.plotting import plot_metric_scatter
    fig = matplotlib.figure.Figure()
    axes = fig.subplots(1, 2)
    assert plot_metric_scatter(masses, "mass", count=2, ax=axes) is fig
    ranked = masses.rank_correlations("mass")
    for axis, entry in zip(axes, ranked, strict=False):
        j = int(entry["parameter"][2]) - 1
        np.testing.assert_array_equal(axis.lines[0].get_xdata(), masses.parameters["m"][:, j])
        assert f"{entry['rho']:+.2f}" in axis.get_title()
    with pytest.raises(segrocket.ShapeError, match="ax must hold 2 axes"):
        plot_metric_scatter(masses, "mass", count=2, ax=fig.subplots())


def test_worst_cases_table_lists_seeds_that_rerun(loops):
    import matplotlib.figure

    from segrocket.plotting import plot_worst_cases
    fig = matplotlib.figure.Figure()
    ax = fig.subplots()
    assert plot_worst_cases(loops, "delay_margin", 3, largest=False, ax=ax) is fig
    cells = ax.tables[0].get_celld()
    order = np.argsort(loops.metrics["delay_margin"])[:3]
    for row, index in enumerate(order, start=1):
        assert cells[row, 0].get_text().get_text() == str(index)
        assert cells[row, 3].get_text().get_text() == f"SeedSequence(2, spawn_key=({index},))"
    again = loops.rerun(int(order[0]))
    assert again["metrics"]["delay_margin"] == loops.metrics["delay_margin"][order[0]]


@pytest.mark.parametrize("call, error, match", [
    (lambda p, r: p.plot_metric_histogram("result", "mass"), segrocket.ArgumentTypeError,
     "MonteCarloResult"),
    (lambda p, r: p.plot_metric_histogram(r, "speed"), segrocket.OptionError, "'speed'"),
    (lambda p, r: p.plot_metric_histogram(r, "mass", bins=0), segrocket.OptionError, "bins"),
    (lambda p, r: p.plot_metric_scatter(r, "mass", count=0), segrocket.OptionError, "count"),
    (lambda p, r: p.plot_worst_cases(r, "mass", 0), segrocket.OptionError, "count"),
])
def test_campaign_figures_refuse_bad_arguments(masses, call, error, match):
    from segrocket import plotting
    with pytest.raises(error, match=match):
        call(plotting, masses)


@pytest.mark.subprocess
def test_campaign_figures_leave_the_backend_unchanged():
    code = """
import matplotlib
matplotlib.use("svg")
import segrocket
from segrocket.plotting import plot_metric_histogram, plot_metric_scatter, plot_worst_cases
r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {"T": segrocket.Uniform(rel=0.05)}, 4,
                          metrics=["settling_time"])
plot_metric_histogram(r, "settling_time", below=5.0)
plot_metric_scatter(r, "settling_time")
plot_worst_cases(r, "settling_time")
print(matplotlib.get_backend(), matplotlib.rcParams["backend"])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["svg", "svg"]
