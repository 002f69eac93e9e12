"""Bode and Nyquist diagrams of WBC loops: thin wrappers over python-control's.

Both need matplotlib (``segrocket[plot]``) and python-control
(``segrocket[control]``); neither selects a backend or changes a global
setting.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .._errors import ArgumentTypeError, OptionError, ShapeError
from ..wavecontrol._closed_loop import ClosedLoop
from ..wavecontrol._frontier import TuningFrontier
from ..wavecontrol._step import StepResponse
from ._figures import _axes, _math, _pyplot

__all__ = ["plot_bode", "plot_nyquist", "plot_tuning_frontier"]

_WHERE = ("actuator", "closed")


def _control(function: str) -> Any:
    try:
        import control
    except ImportError as exc:
        raise ImportError(f"{function} needs python-control: pip install "
                          f"'segrocket[control]'  (or: pip install control)") from exc
    return control


def _system(loop: Any, at: str, function: str) -> Any:
    """The python-control system to draw: an export of a loop, or the system given."""
    control = _control(function)
    if isinstance(loop, StepResponse):
        if loop.loop is None:
            raise ArgumentTypeError(f"{function}: this StepResponse has no linear loop "
                                    f"(a simulated nonlinear response); pass a ClosedLoop")
        loop = loop.loop
    if isinstance(loop, ClosedLoop):
        if at not in _WHERE:
            raise OptionError(f"{function}: at must be one of {', '.join(_WHERE)}, got {at!r}")
        return loop.open_loop() if at == "actuator" else loop.to_control()
    if isinstance(loop, control.LTI):
        return loop
    raise ArgumentTypeError(f"{function}: expected a ClosedLoop, a StepResponse or a "
                            f"python-control system, got {type(loop).__name__}")


def _figure(plot: Any) -> Any:
    """The figure of python-control's ``ControlPlot``."""
    return plot.figure


def plot_bode(loop: Any, *, at: str = "actuator", omega: Any = None, ax: Any = None,
              options: Mapping[str, Any] | None = None) -> Any:
    """Bode diagram of a loop: python-control's ``bode_plot`` of its export.

    Parameters
    ----------
    loop : ClosedLoop, StepResponse or control.LTI
        A loop (or a linear step response's loop), drawn as its open loop
        ``L = -f_r / u`` (``at="actuator"``, :meth:`ClosedLoop.open_loop`)
        or its closed loop from ``r`` to every reported position
        (``at="closed"``, :meth:`ClosedLoop.to_control`); or any
        python-control system, drawn as it is.
    at : {"actuator", "closed"}, default "actuator"
    omega : array_like of float, optional
        Frequencies [rad/s]; python-control's choice by default.
    ax : array of matplotlib Axes, optional
        Passed to ``bode_plot`` (magnitude and phase rows per output).
    options : mapping of str to object, optional
        Further keywords of ``control.bode_plot`` (e.g.
        ``{"display_margins": True}``).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        If python-control or matplotlib is missing.
    ArgumentTypeError
        ``loop`` of another kind, or a nonlinear response.
    OptionError
        ``at`` not one of the two.

    See Also
    --------
    plot_nyquist, segrocket.ClosedLoop.frequency_response, segrocket.ClosedLoop.margins

    References
    ----------
    H. W. Bode, *Network Analysis and Feedback Amplifier Design*, Van Nostrand 1945
    (the diagram); python-control 0.10, ``control.bode_plot``.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive, simulate
    >>> from segrocket.plotting import plot_bode
    >>> resp = simulate(derive(3).numeric(), "delta", "alpha1")
    >>> fig = plot_bode(resp, omega=np.logspace(-1, 2, 50))
    >>> len(fig.axes)  # magnitude and phase
    2
    """
    _pyplot()
    control = _control("plot_bode")
    system = _system(loop, at, "plot_bode")
    return _figure(control.bode_plot(system, omega, ax=ax, **dict(options or {})))


def plot_nyquist(loop: Any, *, omega: Any = None, ax: Any = None,
                 options: Mapping[str, Any] | None = None) -> Any:
    """Nyquist diagram of a loop gain: python-control's ``nyquist_plot`` of its open loop.

    A :class:`~segrocket.ClosedLoop` (or a linear step response) is drawn as
    :meth:`~segrocket.ClosedLoop.open_loop`, whose poles on the imaginary
    axis (the rigid double pole at 0, the undamped flexible pairs) are
    exactly there, so python-control indents around them and its count of
    encirclements of -1 is the Nyquist criterion's (0 for a stable loop).

    Parameters
    ----------
    loop : ClosedLoop, StepResponse or control.LTI
        The loop, or a single-input single-output python-control system.
    omega : array_like of float, optional
        Frequencies [rad/s]; python-control's choice (with its indentations)
        by default.
    ax : matplotlib Axes, optional
    options : mapping of str to object, optional
        Further keywords of ``control.nyquist_plot``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        If python-control or matplotlib is missing.
    ArgumentTypeError
        ``loop`` of another kind, or a nonlinear response.
    ShapeError
        A system with more than one input or output (no loop gain).

    See Also
    --------
    plot_bode, segrocket.ClosedLoop.open_loop

    References
    ----------
    H. Nyquist, Bell Syst. Tech. J. 11 (1932) 126-147 (the criterion);
    python-control 0.10, ``control.nyquist_plot``.

    Examples
    --------
    >>> from segrocket import derive, simulate
    >>> from segrocket.plotting import plot_nyquist
    >>> fig = plot_nyquist(simulate(derive(3).numeric(), "delta", "alpha1"))
    >>> len(fig.axes)
    1
    """
    _pyplot()
    control = _control("plot_nyquist")
    system = _system(loop, "actuator", "plot_nyquist")
    if system.ninputs != 1 or system.noutputs != 1:
        raise ShapeError(f"plot_nyquist needs a loop gain with one input and one output, got "
                         f"{system.ninputs} inputs and {system.noutputs} outputs")
    return _figure(control.nyquist_plot(system, omega, ax=ax, **dict(options or {})))


#: Line styles of the frontier's families.
_FAMILY_STYLE = {"wbc": ("o-", "WBC (tune_wbc)"), "pd": ("s--", "PD"), "lqg": ("^-.", "LQG")}


def plot_tuning_frontier(frontier: TuningFrontier, *, ax: Any = None) -> Any:
    """Settling time against required delay margin: one line per controller family.

    Each point is the fastest design of its family that meets the delay margin on the
    abscissa (and the frontier's gain and phase margins); a requirement no design met
    has no point (the families' lines stop there).

    Parameters
    ----------
    frontier : TuningFrontier
    ax : matplotlib Axes, optional
        Default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        ``frontier`` of another kind.
    ImportError
        If matplotlib is missing.

    See Also
    --------
    segrocket.tuning_frontier

    Examples
    --------
    >>> from segrocket import derive, tuning_frontier
    >>> from segrocket.plotting import plot_tuning_frontier
    >>> front = tuning_frontier(derive(3).numeric(), "delta", "alpha1", delay_margins=[0.01],
    ...                         phase_margin=20.0, families=("pd",))
    >>> fig = plot_tuning_frontier(front)
    >>> [line.get_label() for line in fig.axes[0].lines]
    ['PD']
    """
    if not isinstance(frontier, TuningFrontier):
        raise ArgumentTypeError(f"frontier must be a TuningFrontier, got "
                                f"{type(frontier).__name__}")
    fig, (axis,) = _axes(ax, 1, (5.5, 3.8))
    x = frontier.delay_margins * 1e3
    for family in frontier.families:
        style, label = _FAMILY_STYLE[family]
        ok = frontier.feasible[family]
        axis.plot(x[ok], frontier.settling_time[family][ok], style, label=label)
    axis.set_xlabel("required delay margin [ms]")
    axis.set_ylabel("2 % settling time [s]")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    need = frontier.requirements
    axis.set_title(_math(f"({frontier.input}, {frontier.output}): gain margin >= "
                         f"{need['gain_margin']:g}, phase margin >= "
                         f"{need['phase_margin']:g} deg"), fontsize=9)
    if ax is None:
        fig.tight_layout()
    return fig
