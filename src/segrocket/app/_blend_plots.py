"""Figures of blended actuators and sensors: the feasible region and the comparison
of a single pair with a blend (chains and step responses side by side)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._errors import ArgumentTypeError
from ..core._blend import BlendMap
from ..core._chain import EquivalentChain
from ..wavecontrol._step import StepResponse
from ._figures import _axes, _math
from ._plotting import _draw_chain, _draw_responses

__all__ = ["plot_blend_map", "plot_blends"]


def plot_blend_map(bmap: BlendMap, *, ax: Any = None) -> Any:
    """The margin ``min|b_i c_i| / max|b_i c_i|`` of two-actuator blends against the angle.

    One curve per sensor (log scale; blends that fail Eq. 30/31 are gaps), the single
    actuators at 0° and 90° marked.

    Parameters
    ----------
    bmap : BlendMap
        From :func:`segrocket.blend_map`.
    ax : matplotlib Axes, optional
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        ``bmap`` is not a BlendMap.

    See Also
    --------
    segrocket.blend_map, segrocket.feasible_blend

    Examples
    --------
    >>> from segrocket import blend_map, derive
    >>> from segrocket.plotting import plot_blend_map
    >>> fig = plot_blend_map(blend_map(derive(3).numeric(), ["f2", "f3"], n_angles=90))
    >>> len(fig.axes)
    1
    """
    if not isinstance(bmap, BlendMap):
        raise ArgumentTypeError(f"bmap must be a BlendMap (see blend_map), got "
                                f"{type(bmap).__name__}")
    fig, (axis,) = _axes(ax, 1, (6.4, 3.6))
    for i, label in enumerate(bmap.outputs):
        margin = np.where(bmap.margin[i] > 0, bmap.margin[i], np.nan)
        axis.semilogy(bmap.angles, margin, color=f"C{i}", lw=1.6,
                      label=f"sensor {_math(label)}")
    for angle, name in ((0.0, bmap.inputs[0]), (90.0, bmap.inputs[1])):
        axis.axvline(angle, color="0.6", lw=0.8, ls=":")
        axis.text(angle + 1.5, 0.02, f"{_math(name)} alone", transform=axis.get_xaxis_transform(),
                  fontsize=7, color="0.4")
    a, b = (_math(x) for x in bmap.inputs)
    axis.set_xlabel(rf"blend angle $\phi$ [deg]: u = {a} cos $\phi$ + {b} sin $\phi$")
    axis.set_ylabel(r"margin min$|b_i c_i|$ / max$|b_i c_i|$")
    axis.set_xlim(0, 180)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8, loc="best")
    if ax is None:
        axis.set_title("Feasible two-actuator blends (Eq. 30/31); gaps: no chain")
        fig.tight_layout()
    return fig


def plot_blends(panels: Mapping[str, tuple[EquivalentChain, StepResponse]], *,
                t_max: float | None = None, ax: Any = None) -> Any:
    """Chains (top row) and step responses (bottom row) side by side, e.g. a pair and a blend.

    Parameters
    ----------
    panels : mapping of str to (EquivalentChain, StepResponse)
        Column title -> the chain and its closed-loop step response.
    t_max : float, optional
        Common time axis [s] (default: 1.15 times the latest settling time drawn).
    ax : sequence of matplotlib Axes, optional
        ``2 * len(panels)`` axes: the chains, then the responses.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        Panels of the wrong kind, or the wrong number of axes.

    See Also
    --------
    segrocket.optimise_blend, plot_chains, plot_step_responses

    Examples
    --------
    >>> from segrocket import derive, rocket_chain, simulate
    >>> from segrocket.plotting import plot_blends
    >>> vega = derive(3).numeric()
    >>> pair = ("delta", {"alpha1": 0.5, "alpha3": 0.5})
    >>> fig = plot_blends({"blend": (rocket_chain(vega, *pair), simulate(vega, *pair))})
    >>> len(fig.axes)
    2
    """
    if not isinstance(panels, Mapping) or not panels or not all(
            isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], EquivalentChain)
            and isinstance(v[1], StepResponse) for v in panels.values()):
        raise ArgumentTypeError("panels must map titles to (EquivalentChain, StepResponse) "
                                "pairs")
    count = len(panels)
    fig, axes = _axes(ax, 2 * count, (5.2 * count, 6.2), nrows=2, ncols=count)
    if ax is None:  # subplots orders row by row: chains first, then responses
        axes = [axes[c] for c in range(count)] + [axes[count + c] for c in range(count)]
    latest = [t for _, resp in panels.values() for y, t in resp.settling_time.items()
              if y.startswith("alpha") and np.isfinite(t)]
    limit = t_max or max(5.0, 1.15 * max(latest, default=5.0))
    for c, (title, (chain, resp)) in enumerate(panels.items()):
        _draw_chain(axes[c], chain)
        axes[c].set_title(_math(title), fontsize=10, loc="left")
        names = [n for n in resp.y if n.startswith("alpha")]
        _draw_responses(axes[count + c], resp, names, min(limit, float(resp.t[-1])),
                        legend="best")
        axes[count + c].set_xlabel("time $t$ [s]")
        axes[count + c].set_ylabel("attitude [rad]")
    if ax is None:
        fig.tight_layout()
    return fig
