"""Figures (optional extra ``segrocket[plot]``): Fig. 3, Fig. 4 and the robustness study.

No function here selects a matplotlib backend or changes any other global
setting: each draws into the axes it is given (``ax=``), or into a new
figure made with :func:`matplotlib.pyplot.subplots`, and returns the figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import ArgumentTypeError
from ..core._chain import EquivalentChain
from ..core._stability import StabilityMap
from ..wavecontrol._simulation import RobustnessStudy
from ..wavecontrol._step import SETTLING_BAND, StepResponse
from ._convergence import ConvergenceStudy
from ._figures import _as_mapping, _axes, _blend_text, _math, _pyplot, _unit, _value

__all__ = ["plot_step_responses", "plot_chains", "plot_robustness", "plot_stability_map",
           "plot_convergence", "plot_nonlinear", "save"]


def plot_step_responses(responses: StepResponse | Mapping[str, StepResponse],
                        outputs: Sequence[str] | None = None, *, t_max: float | None = None,
                        inset: bool = True, ax: Any = None) -> Any:
    """Fig. 4: one panel per pair, the step responses of every segment attitude.

    Each panel shows the 2 % settling band around the reference, marks every
    output's settling time, and runs long enough to show the slowest output
    settle (e.g. α₁ of (−f₂, α₂) at about 73 s). When that is much longer than
    the sensor's settling, an inset shows the first seconds.

    Parameters
    ----------
    responses : StepResponse or mapping of str to StepResponse
        One response, or several keyed by the panel title (rocket names in the
        title, e.g. ``"(-f2, alpha2)"``, are set as math: (−f₂, α₂)).
    outputs : sequence of str, optional
        Default: the ``alpha*`` outputs.
    t_max : float, optional
        Time axis limit [s]. Default: 1.15 times the latest settling time of
        the drawn outputs (at least 5 s), or the simulated time if shorter.
    inset : bool, default True
        Draw the first seconds in an inset when the axis is more than five
        times longer than the sensor's settling time.
    ax : matplotlib Axes or sequence of Axes, optional
        One axes per response; default: a new figure with one row of panels.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        Responses of the wrong kind, or as many axes as responses not given.

    See Also
    --------
    segrocket.simulate, save

    Examples
    --------
    >>> from segrocket import derive, simulate
    >>> from segrocket.plotting import plot_step_responses
    >>> fig = plot_step_responses(simulate(derive(3).numeric(), "delta", "alpha1"))
    >>> len(fig.axes)
    1
    """
    panels = _as_mapping(responses, StepResponse, "step response")
    fig, axes = _axes(ax, len(panels), (4.6 * len(panels), 3.8), ncols=len(panels))
    for axis, (label, resp) in zip(axes, panels.items(), strict=True):
        names = list(outputs or [n for n in resp.y if n.startswith("alpha")])
        settle = [resp.settling_time[n] for n in names if np.isfinite(resp.settling_time[n])]
        end = float(resp.t[-1])
        limit = t_max or max(5.0, 1.15 * max(settle, default=end))
        limit = min(limit, end)
        t_sensor = resp.settling_time.get(resp.sensor, np.inf)
        zoomed = inset and np.isfinite(t_sensor) and limit > 5 * max(t_sensor, 1.0)
        _draw_responses(axis, resp, names, limit, legend="upper left" if zoomed else "best")
        axis.set_title(_math(label))
        axis.set_xlabel("time $t$ [s]")
        axis.set_ylabel("attitude [rad]")
        if zoomed:  # room above the curves for the legend and the inset
            low, high = axis.get_ylim()
            axis.set_ylim(low, high + 0.9 * (high - low))
            zoom = axis.inset_axes((0.5, 0.6, 0.48, 0.36))
            _draw_responses(zoom, resp, names, min(1.5 * max(t_sensor, 1.0), limit),
                            legend="")
            zoom.set_title("first seconds", fontsize=7, pad=2)
            zoom.tick_params(labelsize=7)
    if ax is None:
        fig.suptitle("WBC step responses of the three-segment rocket (paper Fig. 4)")
        fig.tight_layout()
    return fig


def _draw_responses(axis: Any, resp: StepResponse, names: Sequence[str], limit: float,
                    legend: str) -> None:
    """The responses up to ``limit`` seconds, the 2 % band and the settling marks."""
    r = resp.reference
    band = SETTLING_BAND * abs(r)
    axis.axhspan(r - band, r + band, color="0.85", lw=0, zorder=0,
                 label=f"{SETTLING_BAND:.0%} band")
    axis.axhline(r, color="0.45", lw=0.8, zorder=1)
    keep = resp.t <= limit * 1.0001
    for i, name in enumerate(names):
        sensor = name == resp.sensor
        t_s = resp.settling_time[name]
        text = _math(name) + (" (sensor)" if sensor else "")
        if np.isfinite(t_s):
            text += f", $t_s$ = {t_s:.3g} s"
        line, = axis.plot(resp.t[keep], resp.y[name][keep], "-" if sensor else "--",
                          lw=1.6 if sensor else 1.2, color=f"C{i}", label=text, zorder=3)
        if np.isfinite(t_s) and t_s <= limit:
            axis.plot([t_s], [np.interp(t_s, resp.t, resp.y[name])], "o", ms=4,
                      color=line.get_color(), zorder=4)
    axis.set_xlim(0, limit)
    axis.grid(alpha=0.3)
    if legend:
        axis.legend(fontsize=7, loc=legend)


def plot_chains(chains: EquivalentChain | Mapping[str, EquivalentChain], *,
                ax: Any = None) -> Any:
    """Fig. 3: each equivalent chain drawn as boxes of area ∝ mass joined by springs.

    Boxes are squares with side ∝ √(mass) (so area ∝ mass, within each chain;
    the axes have equal aspect), centred on the chain's axis; each spring runs
    from the right face of one box to the left face of the next. Masses and
    springs are labelled in one scientific format with their units (from
    :attr:`EquivalentChain.units`, e.g. N s²/rad and N/rad for a force input).

    Parameters
    ----------
    chains : EquivalentChain or mapping of str to EquivalentChain
        One chain, or several keyed by the panel title (rocket names in the
        title are set as math).
    ax : matplotlib Axes or sequence of Axes, optional
        One axes per chain; default: a new figure with one row per chain.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        Chains of the wrong kind, or as many axes as chains not given.

    See Also
    --------
    segrocket.rocket_chain, save

    Examples
    --------
    >>> from segrocket import derive, rocket_chain
    >>> from segrocket.plotting import plot_chains
    >>> fig = plot_chains(rocket_chain(derive(3).numeric(), "delta", "alpha1"))
    >>> len(fig.axes)
    1
    """
    panels = _as_mapping(chains, EquivalentChain, "equivalent chain")
    fig, axes = _axes(ax, len(panels), (7.5, 2.0 * len(panels)), nrows=len(panels))
    for axis, (label, chain) in zip(axes, panels.items(), strict=True):
        _draw_chain(axis, chain)
        kind = "grounded" if chain.grounded else "free-free"
        axis.set_title(f"{_math(label)}: {kind}, {chain.n} masses", fontsize=10, loc="left")
    if ax is None:
        fig.suptitle("Equivalent mass-spring chains (paper Fig. 3; box area ∝ mass)")
        fig.tight_layout()
    return fig


def _spring(axis: Any, x0: float, x1: float, y: float, height: float, turns: int = 6) -> None:
    """A zig-zag spring from ``x0`` to ``x1`` at height ``y`` (short straight ends)."""
    lead = 0.12 * (x1 - x0)
    xs = np.linspace(x0 + lead, x1 - lead, 2 * turns + 1)
    ys = y + height * np.array([0.0, *(1 if i % 2 else -1 for i in range(1, 2 * turns)), 0.0])
    axis.plot([x0, *xs, x1], [y, *ys, y], color="0.25", lw=1.1, solid_joinstyle="miter")


def _draw_chain(axis: Any, chain: EquivalentChain) -> None:
    plt = _pyplot()
    mass_unit, spring_unit = chain.units
    sides = np.sqrt(chain.masses / chain.masses.max())  # area ∝ mass; largest box side 1
    gap = 1.3
    left = np.concatenate([[0.0], np.cumsum(sides[:-1] + gap)])
    for i, side in enumerate(sides):
        axis.add_patch(plt.Rectangle((left[i], -side / 2), side, side, facecolor="C0",
                                     edgecolor="C0", alpha=0.85, zorder=3))
        axis.text(left[i] + side / 2, -0.62, f"$m_{{{i + 1}}}$ = {_value(chain.masses[i])}",
                  ha="center", va="top", fontsize=8)
    sensor = (f"sensor $x_1$ = {_blend_text(chain.output_weights)}" if chain.output
              else "sensor $x_1$")
    units = (f"; masses in {_unit(mass_unit)}, springs in {_unit(spring_unit)}"
             if mass_unit or spring_unit else "")
    axis.text(left[-1] + sides[-1], -1.0, sensor + units, ha="right", va="top", fontsize=7,
              color="0.35")
    for i, k in enumerate(chain.springs):
        x0, x1 = left[i] + sides[i], left[i + 1]
        _spring(axis, x0, x1, 0.0, 0.09)
        axis.text((x0 + x1) / 2, 0.2, f"$k_{{{i + 1}}}$ = {_value(k)}", ha="center",
                  va="bottom", fontsize=8)
    start = -1.3
    if chain.grounded:
        axis.plot([start, start], [-0.35, 0.35], color="0.25", lw=2)
        _spring(axis, start, 0.0, 0.0, 0.09)
        axis.text(start / 2, 0.2, f"$k_0$ = {_value(chain.ground_spring)}", ha="center",
                  va="bottom", fontsize=8)
        arrow_y = 0.42 * sides[0]
    else:
        arrow_y = 0.0
    axis.annotate("", xy=(0.0, arrow_y), xytext=(-1.0, arrow_y), zorder=4,
                  arrowprops={"arrowstyle": "-|>", "color": "C3", "lw": 1.4})
    source = _blend_text(chain.input_weights, chain.sign) if chain.input else ""
    if len(chain.input_weights) > 1:  # a blend: its formula above the chain, the arrow f0
        axis.text(-1.5, 0.68, f"$f_0$ = {source}", fontsize=7, color="C3", va="bottom")
        source = ""
    axis.text(-1.5, arrow_y + 0.1, "$f_0$" + (f" = {source}" if source else ""),
              fontsize=8, color="C3", va="bottom")
    axis.set_xlim(-1.6, left[-1] + sides[-1] + 0.3)
    axis.set_ylim(-1.2, 0.75 if len(chain.input_weights) <= 1 else 0.9)
    axis.set_aspect("equal")
    axis.axis("off")


def plot_robustness(study: RobustnessStudy, *, ax: Any = None) -> Any:
    """Settling time vs sensor delay and vs stiffness error, for the sensor and the far segment.

    Parameters
    ----------
    study : RobustnessStudy
    ax : pair of matplotlib Axes, optional
        The delay panel and the stiffness panel; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        A study of the wrong kind, or not two axes.

    See Also
    --------
    segrocket.robustness_study, save

    Examples
    --------
    >>> from segrocket import derive, robustness_study
    >>> from segrocket.plotting import plot_robustness
    >>> study = robustness_study(derive(3), "delta", "alpha1", delays=[0.0, 0.002],
    ...                          stiffness_errors=[-0.1, 0.1])
    >>> len(plot_robustness(study).axes)
    2
    """
    if not isinstance(study, RobustnessStudy):
        raise ArgumentTypeError(f"study must be a RobustnessStudy, got {type(study).__name__}")
    fig, (a, b) = _axes(ax, 2, (9, 3.4), ncols=2)
    a.plot(study.delays * 1e3, study.delay_sensor, "o-", label=f"{_math(study.output)} (sensor)")
    a.plot(study.delays * 1e3, study.delay_far, "s--", label=f"{_math(study.far)} (far)")
    a.set_xlabel("sensor delay [ms]")
    b.plot(study.stiffness_errors * 100, study.stiffness_sensor, "o-",
           label=f"{_math(study.output)} (sensor)")
    b.plot(study.stiffness_errors * 100, study.stiffness_far, "s--",
           label=f"{_math(study.far)} (far)")
    b.set_xlabel("plant stiffness error [%]")
    for axis in (a, b):
        axis.set_ylabel("2 % settling time [s]")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    if ax is None:
        fig.suptitle(_math(f"Robustness of WBC for ({study.input}, {study.output}); "
                           f"missing points: unstable"))
        fig.tight_layout()
    return fig


def plot_stability_map(smap: StabilityMap, *, modes: int | None = None, ax: Any = None) -> Any:
    """The stability map: real and imaginary parts of the lowest eigenvalues against thrust.

    For a damped rocket (``smap.critical.damped``) the eigenvalues ``lambda`` [1/s] of the
    damped system, one of each conjugate pair, by frequency: the real part crosses 0 at
    the critical thrust.

    Parameters
    ----------
    smap : StabilityMap
    modes : int, optional
        Number of elastic eigenvalues drawn (the lowest). Default: up to one
        above the modes that lose stability; the real-part axis is scaled to
        those modes.
    ax : pair of matplotlib Axes, optional
        The real-part and the imaginary-part panels; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        A map of the wrong kind, or not two axes.

    See Also
    --------
    segrocket.stability_map, segrocket.critical_thrust, save

    Examples
    --------
    >>> from segrocket import stability_map
    >>> from segrocket.plotting import plot_stability_map
    >>> fig = plot_stability_map(stability_map(4, n_thrusts=41))
    >>> len(fig.axes)
    2
    >>> damped = plot_stability_map(stability_map(4, {"zeta": 0.02}, n_thrusts=41))
    >>> "(damped)" in damped.axes[0].get_ylabel()
    True
    """
    if not isinstance(smap, StabilityMap):
        raise ArgumentTypeError(f"smap must be a StabilityMap, got {type(smap).__name__}")
    fig, (a, b) = _axes(ax, 2, (9, 3.6), ncols=2, sharex=True)
    crit = smap.critical
    involved = max(crit.modes) - 1            # elastic modes up to the last one involved
    if crit.damped:   # lambda [1/s]: one of each conjugate pair, by frequency |Im lambda|
        values = smap.eigenvalues[:, 2:]
        order = np.array([np.lexsort((v.imag, np.abs(v.imag))) for v in values])
        elastic = np.take_along_axis(values, order, axis=1)[:, 1::2]
    else:
        elastic = smap.eigenvalues[:, 1:]
    k = min(int(modes) if modes is not None else involved + 1, elastic.shape[1])
    lam = elastic[:, :k]
    mega = smap.thrusts / 1e6  # the thrust axis in MN
    for i in range(k):
        a.plot(mega, lam[:, i].real, lw=1.4, label=f"mode {i + 2}")
        b.plot(mega, np.abs(lam[:, i].imag), lw=1.4)
    if modes is None:
        top = float(np.abs(lam[:, :involved].real).max())
        a.set_ylim(-0.3 * top, 1.3 * top)
    for axis in (a, b):
        axis.axvline(crit.thrust / 1e6, color="C3", ls="--", lw=1)
        axis.set_xlabel("thrust $T$ [MN]")
        axis.grid(alpha=0.3)
    a.axhline(0.0, color="0.5", lw=0.8)
    if crit.damped:
        a.set_ylabel(r"Re $\lambda$ [1/s] (damped)")
        b.set_ylabel(r"|Im $\lambda$| = $\omega$ [rad/s]")
    else:
        a.set_ylabel(r"Re $\lambda$ = Re $\omega^2$ [1/s$^2$]")
        b.set_ylabel(r"|Im $\lambda$| [1/s$^2$]")
    a.legend(fontsize=8)
    b.text(crit.thrust / 1e6, b.get_ylim()[1] * 0.9,
           f" {crit.kind}\n $T$ = {_value(crit.thrust, 'N')}", color="C3", fontsize=8, va="top")
    if ax is None:
        fig.suptitle(f"Stability map, $N$ = {smap.n_segments}: {crit.kind} at "
                     f"$T$ = {_value(crit.thrust, 'N')} (modes {', '.join(map(str, crit.modes))})")
        fig.tight_layout()
    return fig


def plot_convergence(study: ConvergenceStudy, *, ax: Any = None) -> Any:
    """The convergence study: relative errors against N (log-log) and the settling times.

    The errors are measured against the finite-element beam when the study
    has one, else against the extrapolated values.

    Parameters
    ----------
    study : ConvergenceStudy
    ax : pair of matplotlib Axes, optional
        The error panel and the settling-time panel; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError, ShapeError
        A study of the wrong kind, or not two axes.

    See Also
    --------
    segrocket.convergence, save

    Examples
    --------
    >>> from segrocket import convergence
    >>> from segrocket.plotting import plot_convergence
    >>> study = convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6, segments=[4, 8, 16],
    ...                     settling=False, reference=False)
    >>> len(plot_convergence(study).axes)
    2
    """
    if not isinstance(study, ConvergenceStudy):
        raise ArgumentTypeError(f"study must be a ConvergenceStudy, got {type(study).__name__}")
    fig, (a, b) = _axes(ax, 2, (9, 3.6), ncols=2)
    ns = np.array(study.segments, dtype=float)
    ref = study.reference
    series = {"lambda1 at T": ([r.eigenvalues[0] for r in study.rows],
                               ref.eigenvalues[0] if ref else study.extrapolated["lambda1"].value)}
    for i in range(min(3, study.rows[0].free_eigenvalues.size)):
        target = ref.free_eigenvalues[i] if ref else study.extrapolated[f"free_lambda{i + 1}"].value
        series[f"lambda{i + 1} at T = 0"] = ([r.free_eigenvalues[i] for r in study.rows], target)
    series["critical thrust"] = ([r.critical_thrust for r in study.rows],
                                 ref.critical_thrust if ref
                                 else study.extrapolated["critical_thrust"].value)
    for label, (values, target) in series.items():
        err = np.abs(np.asarray(values, dtype=float) - target) / abs(target)
        ok = np.isfinite(err) & (err > 0)
        a.loglog(ns[ok], err[ok], "o-", ms=4, lw=1.2,
                 label=_math(label).replace(" T ", " $T$ ").replace("at T", "at $T$"))
    for p, style in ((2, ":"), (4, "-.")):
        a.loglog(ns, 0.5 * (ns / ns[0]) ** -p, style, color="0.5", lw=0.8,
                 label=f"$N^{{-{p}}}$")
    _integer_ticks(a, ns)
    a.set_xlabel("segments $N$")
    a.set_ylabel("relative error" + (" (vs finite elements)" if ref else " (vs extrapolated)"))
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7)
    settle = np.array([r.settling_time for r in study.rows])
    ok = np.isfinite(settle)
    b.plot(ns[ok], settle[ok], "o-", ms=4, label=_math(f"({study.pair[0]}, {study.pair[1]})"))
    limit = study.extrapolated["settling_time"].value
    if np.isfinite(limit):
        b.axhline(limit, color="C3", ls="--", lw=1, label=f"extrapolated {limit:.3f} s")
    b.set_xscale("log")
    _integer_ticks(b, ns)
    b.set_xlabel("segments $N$")
    b.set_ylabel("WBC 2 % settling time [s]")
    b.grid(alpha=0.3, which="both")
    b.legend(fontsize=8)
    if ax is None:
        fig.suptitle(f"The same {study.length:g} m rocket split into $N$ segments")
        fig.tight_layout()
    return fig


def _integer_ticks(axis: Any, values: Any) -> None:
    """The given N as the only (plain) ticks of a logarithmic x axis."""
    from matplotlib.ticker import NullLocator
    axis.set_xticks(values, [str(int(v)) for v in values])
    axis.xaxis.set_minor_locator(NullLocator())


def plot_nonlinear(responses: Mapping[str, StepResponse], linear: StepResponse | None = None,
                   output: str | None = None, *, ax: Any = None) -> Any:
    """Linear vs nonlinear step responses, normalised by the step: ``y / r`` against time.

    Parameters
    ----------
    responses : mapping of str to StepResponse
        Labelled responses (e.g. the nonlinear plant at several step sizes, with and
        without actuator limits).
    linear : StepResponse, optional
        The linear design's response, drawn dashed for reference.
    output : str, optional
        The output to draw (default: each response's sensor).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentTypeError
        Responses of the wrong kind.

    See Also
    --------
    segrocket.simulate, plot_step_responses

    Examples
    --------
    >>> from segrocket import derive, derive_nonlinear, simulate
    >>> from segrocket.plotting import plot_nonlinear
    >>> vega = derive(3).numeric()
    >>> big = simulate(vega, "delta", "alpha1", r=0.3, plant=derive_nonlinear(3).numeric(),
    ...                t_end=8.0)
    >>> len(plot_nonlinear({"0.3 rad": big}, simulate(vega, "delta", "alpha1")).axes)
    1
    """
    panels = _as_mapping(responses, StepResponse, "response")
    fig, (axis,) = _axes(ax, 1, (6.0, 3.6))
    for label, resp in panels.items():
        name = output or resp.sensor
        axis.plot(resp.t, resp.y[name] / resp.reference, lw=1.3,
                  label=_math(f"{label}: {name}"))
    if linear is not None:
        name = output or linear.sensor
        axis.plot(linear.t, linear.y[name] / linear.reference, "k--", lw=1.0,
                  label=_math(f"linear design: {name}"))
    axis.axhline(1.0, color="0.6", lw=0.8)
    t_max = max(float(resp.t[-1]) for resp in panels.values())
    axis.set_xlim(0, t_max)
    axis.set_xlabel("time $t$ [s]")
    axis.set_ylabel("attitude / step $r$ [rad/rad]")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    if ax is None:
        axis.set_title("WBC designed on the linear model, on the nonlinear rocket")
        fig.tight_layout()
    return fig


def save(fig: Any, path: str | Path, dpi: int = 120) -> Path:
    """Save a figure as PNG (creating the folder) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or pathlib.Path
        The PNG file; missing folders are created.
    dpi : int, default 120

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written.

    See Also
    --------
    plot_step_responses, plot_chains, plot_robustness, plot_stability_map, plot_convergence

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from segrocket import derive, rocket_chain
    >>> from segrocket.plotting import plot_chains, save
    >>> fig = plot_chains(rocket_chain(derive(3).numeric(), "delta", "alpha1"))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     save(fig, pathlib.Path(folder) / "chain.png").stat().st_size > 1000
    True
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    _pyplot().close(fig)
    return out
