"""Figures of Monte-Carlo campaigns: a metric's histogram against its requirement, the
metric against the most influential dispersed parameters, and the worst cases."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._errors import ArgumentTypeError, OptionError
from .._validation import integer, real_number
from ._figures import _axes, _math
from ._monte_carlo import MonteCarloResult

__all__ = ["plot_metric_histogram", "plot_metric_scatter", "plot_worst_cases"]


def _check(result: object) -> MonteCarloResult:
    if not isinstance(result, MonteCarloResult):
        raise ArgumentTypeError(f"result must be a MonteCarloResult (see segrocket.monte_carlo), "
                                f"got {type(result).__name__}")
    return result


def plot_metric_histogram(result: MonteCarloResult, metric: str, *,
                          below: float | None = None, above: float | None = None,
                          bins: int = 30, confidence: float = 0.9, ax: Any = None) -> Any:
    """Histogram of a metric over the samples, with the requirement and its confidence bound.

    The finite values of the samples that have run are binned; the requirement
    (``below=``, ``above=``) is drawn as vertical lines and the title gives the fraction
    of samples meeting it with its one-sided Clopper-Pearson lower bound
    (:meth:`MonteCarloResult.fraction`); failed samples (NaN) are counted in the legend.

    Parameters
    ----------
    result : MonteCarloResult
    metric : str
        A scalar metric of ``result``.
    below, above : float, optional
        The requirement ``above <= value <= below`` (either or both; none: no line).
    bins : int, default 30
        Number of bins, >= 1.
    confidence : float, default 0.9
        Confidence of the lower bound, in (0, 1).
    ax : matplotlib Axes, optional
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        ``result`` is not a MonteCarloResult.
    OptionError
        Unknown or vector metric, ``bins`` not a positive integer, no sample run.

    See Also
    --------
    MonteCarloResult.fraction, plot_metric_scatter, plot_worst_cases

    References
    ----------
    C. J. Clopper and E. S. Pearson, Biometrika 26 (1934) 404-413; J. M. Hanson and
    B. B. Beard, NASA/TP-2010-216447 (2010).

    Examples
    --------
    >>> import segrocket
    >>> from segrocket.plotting import plot_metric_histogram
    >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
    ...                           {"k": segrocket.Uniform(rel=0.1)}, 6,
    ...                           metrics=["settling_time"])
    >>> fig = plot_metric_histogram(r, "settling_time", below=6.0)
    >>> len(fig.axes[0].patches)
    30
    """
    r = _check(result)
    values = r._values(metric)
    count = integer("bins", bins, low=1, error=OptionError)
    fig, (axis,) = _axes(ax, 1, (6, 3.6))
    finite = values[np.isfinite(values)]
    failed = values.size - finite.size
    label = f"{finite.size} samples" + (f" ({failed} failed, not shown)" if failed else "")
    axis.hist(finite, bins=count, color="C0", alpha=0.75, label=label)
    title = f"{metric}: {values.size} samples"
    if below is not None or above is not None:
        met = r.fraction(metric, below=below, above=above, confidence=confidence)
        for bound, name in ((below, "below"), (above, "above")):
            if bound is not None:
                axis.axvline(real_number(name, bound, error=OptionError), color="C3", ls="--",
                             label=f"requirement ({name} {bound:g})")
        title += (f"; {met['k']}/{met['n']} meet it, p >= {met['lower']:.4f} at "
                  f"{100 * confidence:g} %")
    nominal = r.nominal.get(metric)
    if nominal is not None and nominal.size == 1 and np.isfinite(nominal[0]):
        axis.axvline(float(nominal[0]), color="k", lw=1, label="nominal vehicle")
    axis.set_xlabel(metric)
    axis.set_ylabel("samples")
    axis.set_title(title, fontsize=9)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    if ax is None:
        fig.tight_layout()
    return fig


def plot_metric_scatter(result: MonteCarloResult, metric: str, *, count: int = 3,
                        ax: Any = None) -> Any:
    """A metric against the dispersed parameters that influence it most.

    The parameters (one column per segment value) are ranked by the magnitude of their
    Spearman rank correlation with the metric (:meth:`MonteCarloResult.rank_correlations`);
    the ``count`` strongest get a panel each, titled with the coefficient.

    Parameters
    ----------
    result : MonteCarloResult
    metric : str
        A scalar metric of ``result``.
    count : int, default 3
        Panels (at most the number of dispersed columns), >= 1.
    ax : sequence of matplotlib Axes, optional
        One per panel; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        ``result`` is not a MonteCarloResult.
    OptionError
        Unknown or vector metric, ``count`` not a positive integer, no dispersed
        parameter, fewer than 3 finite samples.
    ShapeError
        ``ax`` does not hold one axes per panel.

    See Also
    --------
    MonteCarloResult.rank_correlations, plot_metric_histogram

    References
    ----------
    C. Spearman, "The proof and measurement of association between two things", Amer. J.
    Psychol. 15 (1904) 72-101; A. Saltelli et al., *Global Sensitivity Analysis: The
    Primer*, Wiley (2008), Sec. 1.2.3 (rank correlation as a sensitivity measure).

    Examples
    --------
    >>> import segrocket
    >>> from segrocket.plotting import plot_metric_scatter
    >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
    ...                           {"k": segrocket.Uniform(rel=0.1),
    ...                            "T": segrocket.Uniform(rel=0.05)}, 6,
    ...                           metrics=["settling_time"])
    >>> len(plot_metric_scatter(r, "settling_time", count=2).axes)
    2
    """
    r = _check(result)
    ranked = r.rank_correlations(metric)
    panels = min(integer("count", count, low=1, error=OptionError), len(ranked))
    fig, axes = _axes(ax, panels, (3.2 * panels, 3.2), ncols=panels, sharey=True)
    columns = r._parameter_columns()
    y = r.metrics[metric]
    for axis, entry in zip(axes, ranked[:panels], strict=False):
        x = columns[entry["parameter"]]
        good = r.done & np.isfinite(y)
        axis.plot(x[good], y[good], ".", ms=4, alpha=0.7)
        bad = r.done & ~np.isfinite(y)
        if bad.any():
            axis.plot(x[bad], np.full(int(bad.sum()), np.nanmax(y[good]) if good.any() else 0),
                      "x", color="C3", label="failed")
            axis.legend(fontsize=8)
        axis.set_xlabel(_math(entry["parameter"]))
        axis.set_title(f"Spearman rho = {entry['rho']:+.2f}", fontsize=9)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel(metric)
    if ax is None:
        fig.suptitle(f"{metric} against the most influential dispersed parameters", fontsize=10)
        fig.tight_layout()
    return fig


def plot_worst_cases(result: MonteCarloResult, metric: str, count: int = 5, *,
                     largest: bool = True, ax: Any = None) -> Any:
    """The worst samples of a metric as a table: index, value, status and seed.

    Each row is one of :meth:`MonteCarloResult.worst` (failed samples first) with its
    ``spawn_key``: ``numpy.random.SeedSequence(result.seed, spawn_key=key)`` draws it
    again, and ``result.rerun(index)`` runs it again.

    Parameters
    ----------
    result : MonteCarloResult
    metric : str
        A scalar metric of ``result``.
    count : int, default 5
        Rows, >= 1.
    largest : bool, default True
        Whether large values are bad (settling time) or small ones (margins).
    ax : matplotlib Axes, optional
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        ``result`` is not a MonteCarloResult.
    OptionError
        Unknown or vector metric, ``count`` not a positive integer.

    See Also
    --------
    MonteCarloResult.worst, MonteCarloResult.rerun

    Examples
    --------
    >>> import segrocket
    >>> from segrocket.plotting import plot_worst_cases
    >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
    ...                           {"k": segrocket.Uniform(rel=0.1)}, 4,
    ...                           metrics=["settling_time"])
    >>> fig = plot_worst_cases(r, "settling_time", 2)
    >>> len(fig.axes[0].tables)
    1
    """
    r = _check(result)
    rows = r.worst(metric, count, largest=largest)
    fig, (axis,) = _axes(ax, 1, (6, 0.6 + 0.3 * len(rows)))
    cells = [[str(w["index"]), f"{w['value']:.6g}", w["status"],
              f"SeedSequence({r.seed}, spawn_key={w['spawn_key']})"] for w in rows]
    table = axis.table(cellText=cells, colLabels=["sample", metric, "status", "seed"],
                       loc="center", cellLoc="left")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.auto_set_column_width(list(range(4)))
    axis.axis("off")
    axis.set_title(f"worst {len(rows)} of {int(r.done.sum())} samples "
                   f"({'largest' if largest else 'smallest'} {metric}); rerun(sample) "
                   f"runs one again", fontsize=9)
    return fig
