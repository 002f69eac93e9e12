"""Figures of segrocket (optional extra ``segrocket[plot]``: matplotlib).

Every function draws into the axes it is given (``ax=``) or into a new
figure, returns the figure, and never changes matplotlib's backend or any
other global setting.
"""

from .app._blend_plots import plot_blend_map, plot_blends
from .app._control_plots import plot_bode, plot_nyquist, plot_tuning_frontier
from .app._monte_carlo_plots import plot_metric_histogram, plot_metric_scatter, plot_worst_cases
from .app._plotting import (
    plot_chains,
    plot_convergence,
    plot_nonlinear,
    plot_robustness,
    plot_stability_map,
    plot_step_responses,
    save,
)

__all__ = ["plot_step_responses", "plot_chains", "plot_robustness", "plot_stability_map",
           "plot_convergence", "plot_nonlinear", "plot_blend_map", "plot_blends", "plot_bode",
           "plot_nyquist", "plot_metric_histogram", "plot_metric_scatter", "plot_worst_cases",
           "plot_tuning_frontier", "save"]
