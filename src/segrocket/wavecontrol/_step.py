"""Exact step responses of closed loops, and their metrics (Fig. 4)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from .._display import html_table, text_table
from .._errors import IllConditionedError, TuningError
from .._io import Tables
from .._threads import blas_threads
from .._validation import (
    FloatArray,
    FrozenDict,
    check_type,
    check_work,
    freeze,
    integer,
    positive_number,
    readonly,
    real_number,
)
from ._closed_loop import ClosedLoop
from ._metrics import SETTLING_BAND, locate
from ._propagate import balance, fast_modes, propagate
from ._shaping import SmoothStep, check_shaping, shaped

__all__ = ["StepResponse", "step_response", "checked_step_response", "SETTLING_BAND", "analyse",
           "default_duration"]

#: Reprs and HTML of responses with more outputs show this many (sensor and slowest).
_ROWS = 12
#: Lag and delay poles this many times faster than every other closed-loop mode are
#: negligible: the ideal loop is propagated (``step_response`` Notes).
_NEGLIGIBLE = 1e8
#: The most samples of a step response.
MAX_SAMPLES = 2_000_001
#: The most pieces a sample interval is cut into for the modes the samples do not resolve
#: (an explicit grid coarser than that is refused by the sampling rule).
MAX_PIECES = 16
#: The pieces of the default grid of a loop whose fastest mode needs more than
#: _DEFAULT_SAMPLES samples.
_DEFAULT_PIECES = 4
#: With modes the samples do not resolve, overshoots are certified to this fraction of
#: |final| (their ripple on a settled tail would make every tail interval a candidate).
PEAK_TOL_FAST = 1e-4
#: The most samples chosen by default (a model whose fastest mode needs more is sampled
#: for the modes up to 1/_DEFAULT_PIECES of its frequency).
_DEFAULT_SAMPLES = 400_001
#: The fewest samples chosen by default.
_MIN_DEFAULT = 2001


@dataclass(frozen=True, eq=False)
class StepResponse(Tables):
    """Response of every reported position to a step of the reference r.

    Made by :func:`step_response` and :func:`simulate`. Arrays are read-only.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
    y : mapping of str to ndarray, shape (n_t,)
    final : mapping of str to float
        Exact steady state (from the closed-loop matrices of the ideal loop,
        not the last sample; cross-checked against the last sample).
    settling_time : mapping of str to float
        Last time outside the 2 % band around ``final``, located between the
        samples on the analytic response; ``inf`` if the output never settles
        within the simulated time or drifts.
    overshoot : mapping of str to float
        Percent beyond ``final`` in the direction of the step (the peak
        located between samples).
    at_rest : bool
        Whether every plant velocity has decayed (below 1e-3 of its peak) at
        the end; False when the loop drifts or is unstable.
    stable : bool
        All closed-loop eigenvalues except the structural zeros have
        negative real parts.
    structural_zeros : int
        Number of zero eigenvalues (rigid drift modes) of the closed loop (of
        multipliers at 1 for a sampled loop).
    drift_excited : bool
        Whether the reference excites a zero-eigenvalue mode (the loop then
        drifts without bound).
    eigenvalues : ndarray
        Closed-loop eigenvalues; for a sampled loop the multipliers of its
        one-period map (stable inside the unit circle).
    sensor : str
        The name of the measured output.
    reference : float
        The step size r.
    actuators : mapping of str to ndarray, shape (n_t,)
        Actuator histories: the commanded chain force ``f_r`` (the controller's
        output) and the applied ``f0`` (after the actuator model), and for a
        simulated (nonlinear or saturated) loop the physical input (named with
        its sign). For the exact linear response they are output rows of the
        closed loop, at ``t = 0+`` (after the reference's step).
    plant : str
        ``"linear"`` (exact), ``"nonlinear"`` or ``"linear, saturated"``.
    loop : ClosedLoop or None
        The linear closed loop this response is the exact step response of
        (``loop.to_control()`` exports it to python-control); ``None`` for the
        simulated nonlinear or saturated loops.

    See Also
    --------
    step_response, simulate

    Examples
    --------
    >>> from segrocket import derive, simulate
    >>> resp = simulate(derive(3).numeric(), "-f3", "alpha3")
    >>> resp.sensor, round(resp.settling_time["alpha3"], 2)
    ('alpha3', 2.81)
    >>> list(resp.actuators)  # the physical input, the applied and the commanded force
    ['-f3', 'f0', 'f_r']
    >>> bool(resp.actuator_peaks["f_r"] == abs(resp.actuators["f_r"]).max())
    True
    """

    t: FloatArray
    y: Mapping[str, FloatArray]
    final: Mapping[str, float]
    settling_time: Mapping[str, float]
    overshoot: Mapping[str, float]
    at_rest: bool
    stable: bool
    structural_zeros: int
    drift_excited: bool
    eigenvalues: np.ndarray
    sensor: str
    reference: float = 1.0
    actuators: Mapping[str, FloatArray] = field(default_factory=FrozenDict)
    plant: str = "linear"
    loop: ClosedLoop | None = None

    def __post_init__(self) -> None:
        freeze(self, arrays=("t",), mappings=("final", "settling_time", "overshoot"))
        object.__setattr__(self, "actuators",
                           FrozenDict({k: readonly(v) for k, v in self.actuators.items()}))
        object.__setattr__(self, "eigenvalues", self.eigenvalues.copy())
        self.eigenvalues.flags.writeable = False
        object.__setattr__(self, "y", FrozenDict({k: readonly(v) for k, v in self.y.items()}))

    @property
    def actuator_peaks(self) -> dict[str, float]:
        """``max |u(t)|`` of each actuator history (in its own units)."""
        return {k: float(np.abs(v).max()) for k, v in self.actuators.items()}

    @property
    def actuator_peak_rates(self) -> dict[str, float]:
        """``max |du/dt|`` of each actuator history over ``t > 0``, from its samples
        (second-order differences, ``numpy.gradient``); the jump at ``t = 0`` itself
        is the history's first value."""
        if self.t.size < 2:
            return dict.fromkeys(self.actuators, 0.0)
        return {k: float(np.abs(np.gradient(v, self.t)).max())
                for k, v in self.actuators.items()}

    def _shown(self) -> list[str]:
        """Every output, or for many outputs the sensor and the slowest to settle."""
        names = list(self.y)
        if len(names) <= _ROWS:
            return names
        slow = sorted(names, key=lambda n: -self.settling_time[n])[:_ROWS - 1]
        keep = {self.sensor, *slow}
        return [n for n in names if n in keep]

    def _rows(self) -> list[list[str]]:
        rows = [["output", "settling 2% [s]", "overshoot [%]", "final"]]
        for name in self._shown():
            rows.append([name + (" (sensor)" if name == self.sensor else ""),
                         f"{self.settling_time[name]:.3f}", f"{self.overshoot[name]:.2f}",
                         f"{self.final[name]:.6g}"])
        return rows

    def _status(self) -> str:
        shown = len(self._shown())
        more = (f"\n({shown} of {len(self.y)} outputs shown: the sensor and the slowest)"
                if shown < len(self.y) else "")
        return (f"stable: {self.stable}, at rest: {self.at_rest}, structural zero "
                f"eigenvalues: {self.structural_zeros} (excited: {self.drift_excited}){more}")

    def to_pandas(self) -> Any:
        """One row per sample (index ``t`` [s]), one column per output and actuator history.

        The metrics are in ``attrs``: ``final``, ``settling_time``, ``overshoot``
        (mappings per output), ``sensor``, ``reference``, ``plant``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> from segrocket import derive, simulate
        >>> frame = simulate(derive(3).numeric(), "delta", "alpha1").to_pandas()
        >>> frame.index.name, list(frame.columns)[:3], frame.attrs["sensor"]
        ('t', ['alpha1', 'alpha2', 'alpha3'], 'alpha1')
        """
        from .._io import step_frame
        return step_frame(self)

    def summary(self) -> str:
        """Aligned text table of the metrics, then the stability verdict."""
        return text_table(self._rows(), "lrrr") + "\n" + self._status()

    def __repr__(self) -> str:
        return f"StepResponse(t_end={self.t[-1]:.3g} s, {len(self.t)} samples)\n{self.summary()}"

    def _repr_html_(self) -> str:
        plant = "" if self.plant == "linear" else f" ({self.plant} plant, simulated)"
        return html_table(self._rows(), f"Step response{plant} of r = {self.reference:g} "
                                        f"(outputs in the units of r: rad for rocket "
                                        f"attitudes), t_end = {self.t[-1]:.3g} s, "
                                        f"{len(self.t)} samples; {self._status()}")


def step_response(loop: ClosedLoop, r: float = 1.0, *, t_end: float | None = None,
                  n_samples: int | None = None,
                  shaping: SmoothStep | None = None) -> StepResponse:
    """Exact step response of a linear closed loop (zero-order hold is exact for a step).

    Parameters
    ----------
    loop : ClosedLoop
    r : float, default 1
        Step size of the reference.
    t_end : float, optional
        Simulated time [s], positive and finite; by default 10 time constants
        of the slowest decaying closed-loop mode (at least 10 s, at most
        1e5 s).
    n_samples : int, optional
        Number of samples, 2 .. 2 000 001. By default 4 per period of the
        fastest closed-loop mode of the plant and controller (modes of the
        lag and delay models, which are damped, are not resolved), at least
        2001; when that is more than 400 001, 3 per period of 1/4 of that mode's
        frequency (at most 400 001; the faster modes are then not resolved by the
        samples, see Notes). A response whose histories would take more than 4 GiB,
        16 bytes per sample and output, is refused before it starts. The
        sampling must give at least 3 samples per period of 1/16 of the fastest
        mode's frequency (metrics are located between samples, on the analytic
        response, so they do not depend on the grid).
    shaping : SmoothStep, optional
        Shape the step: the reference passes through the binomial filter of
        :class:`SmoothStep` (outside the loop: the loop, its eigenvalues and final
        values are unchanged; the default ``t_end`` grows by twice its duration).
        By default the step is the paper's.

    Returns
    -------
    StepResponse
        Settling times and overshoots are located between the samples, on the
        analytic response (to far below 1e-6 s when the response itself is
        accurate to ~1e-9 of the step; see Notes for stiff loops). With modes the
        samples do not resolve, overshoots are certified to ``PEAK_TOL_FAST`` =
        1e-4 of ``|final|`` (reported at most that much below the peak).

    Raises
    ------
    ArgumentTypeError
        If ``loop`` is not a :class:`ClosedLoop`.
    TuningError
        If ``r`` is zero or not a finite real number, ``t_end`` is not a
        positive finite number, ``n_samples`` not an integer in range, or the
        sampling is too coarse for the fastest closed-loop mode (the message gives
        the bound of the modes it leaves unresolved).
    IllConditionedError
        If the final values disagree with the end of the simulated response
        although the loop is at rest, or the eigenvectors are too ill-conditioned
        to bound the modes the samples do not resolve.

    See Also
    --------
    simulate, close_loop

    Notes
    -----
    The WBC loop has one structural zero eigenvalue (the chain's rigid mode
    against the integrating wave filters) that the reference does not
    excite: ``l^T B = 0`` for its left null vector ``l``. Structural zeros
    and final values are computed on :attr:`ClosedLoop.dc_loop`, the loop
    with the ideal actuator and sensor: Padé sections and lags have unit DC
    gain, so at an equilibrium their outputs equal their inputs and the
    equilibria, the null space and ``l`` coincide with those of the ideal
    loop; the conserved quantity ``l^T z`` of the full loop has no
    component on the lag and delay states when ``l^T`` annihilates the
    columns through which those states act (checked; otherwise the full
    system is solved). This keeps the final values exact for delays and lags
    down to 1e-12 s, where the full matrix has entries ~1e24. Zero
    eigenvalues are singular values of the balanced ideal matrix below
    ``1e3 n eps sigma_max``; the reference excites one when ``|l^T B| >
    1e3 n eps ||B||``. The same number of eigenvalues of the full loop
    closest to 0 are the structural zeros; stability is decided on the
    others. When the lag and Padé poles are more than 1e8 times faster than
    every other mode (a lag or delay below ~1e-9 s for the Vega loop), they
    change the responses by ``O(|lambda| / fast pole) <= 1e-8`` of the step,
    less than the rounding they cause in the full matrix (entries ~1e16 and
    beyond), and the ideal loop's response is propagated; the eigenvalues,
    stability verdict and :attr:`StepResponse.loop` remain the full loop's.
    A sampled loop (``close_loop(..., sample_rate=)``) is propagated by its
    one-period map at the sample instants and by the continuous flow under the
    held command between them (:mod:`segrocket.wavecontrol._sampled`), on a
    grid of ``p`` equal steps per sample period: ``t_end`` is rounded up to a
    whole number of periods, ``p`` is at least 4 and resolves the plant's modes
    (4 samples per period of the fastest; the lag, servo and delay poles aside) with
    at least 2001 samples in all by default; a given ``n_samples`` is rounded
    up to ``periods * p + 1`` and must give 3 samples per period of the
    fastest mode. Its stability is the spectral radius of the one-period map
    (the structural multipliers at 1 aside), its final values its fixed
    point; the metrics are located by the same locator.
    The response is computed for a unit step and scaled by ``r`` (so any
    ``r`` whose responses are representable works, e.g. 1e300). The samples
    are computed blockwise without a time loop
    (:mod:`segrocket.wavecontrol._propagate`); settling times and overshoots
    are located by the shared metric locator (:mod:`segrocket.wavecontrol._metrics`).

    A grid of step ``dt`` resolves the modes up to ``w_r = 2 pi / (3 dt)``. When
    a faster mode (up to ``w_max``) remains, every evaluated sample interval is cut
    into ``p = ceil(w_max / w_r)`` pieces (at most 16) whose nodes resolve every
    mode, and the screening of the samples treats the faster modes as a bounded
    perturbation: with ``c = Y V``, ``beta = V^-1 B`` from the eigenvectors of the
    balanced matrix, their oscillating part is at most ``sum |c_oi beta_i /
    lambda_i| exp(Re lambda_i t)`` (plus the eigenvectors' rounding, ``n eps
    kappa(V)`` of every mode's amplitude), which widens the curvature bound of the
    samples by 4 times that bound (:mod:`segrocket.wavecontrol._metrics`). These
    modes are not negligible in general: in the 30 m beam at N = 200 the bound of
    the modes above 1e4 rad/s is ~6e-3 of the final value at 0.1 s and ~1e-7 at
    10 s. Such a stiff loop (eigenvector condition number ~3e6 there) also limits
    the samples themselves: their rounding grows with the number of steps (~1e-6
    of the step at 2 s on a 40 001-sample grid of that beam); its settling time on
    the default grid is within ~7e-7 s of a long-double reference, and a ripple
    peak 5.5e-7 inside the band edge one period later can be counted outside.

    Examples
    --------
    >>> from segrocket import chain_plant, close_loop, derive, rocket_chain, step_response, wbc
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> resp = step_response(close_loop(chain_plant(chain), wbc(chain)), r=0.1)
    >>> resp.stable, round(resp.final["x3"], 9)
    (True, 0.1)
    """
    check_type("loop", loop, ClosedLoop, " (see close_loop)")
    r = real_number("r", r, error=TuningError)
    if r == 0:
        raise TuningError("r must be a non-zero step, got 0.0")
    if t_end is not None:
        t_end = positive_number("t_end", t_end, error=TuningError, unit="s")
    if n_samples is not None:
        n_samples = integer("n_samples", n_samples, low=2, high=MAX_SAMPLES, error=TuningError)
    shape = check_shaping(shaping)
    return checked_step_response(loop, r, t_end, n_samples, shape)


def checked_step_response(loop: ClosedLoop, r: float, t_end: float | None,
                          n_samples: int | None, shape: SmoothStep | None, *,
                          overshoot: bool = True) -> StepResponse:
    """:func:`step_response` on checked arguments; without ``overshoot`` the overshoots of
    a continuous loop are not located (NaN), for callers that need only the settling
    times."""
    an = analyse(loop, 1.0)
    if loop.sample_rate is not None:
        return _sampled_step(loop, r, an, t_end, n_samples, shape)
    slow = an.others[np.abs(an.others) < 0.5 * loop.fast_pole]
    if t_end is None:
        t_end = _default_t_end(an) + (0.0 if shape is None else 2.0 * shape.duration)
    fastest = float(np.abs(slow).max()) if slow.size else 1.0
    # the output and actuator histories and their unit-step copy: 16 bytes per sample and row
    per_sample = 16.0 * (loop.Yz.shape[0] + (0 if loop.Uz is None else loop.Uz.shape[0]))
    if n_samples is None:
        periods = t_end * fastest / (2 * np.pi)
        n_samples = int(max(2001, periods * 4))
        if n_samples > _DEFAULT_SAMPLES:
            # too many to resolve every mode: resolve the modes up to 1/_DEFAULT_PIECES of
            # the fastest; the faster ones are bounded, and evaluated on pieces (Notes)
            n_samples = int(np.clip(np.ceil(periods * 3 / _DEFAULT_PIECES) + 1, 2001,
                                    _DEFAULT_SAMPLES))
    check_work(f"a step response of {n_samples} samples of {loop.Yz.shape[0]} outputs",
               n_samples * per_sample, error=TuningError,
               hint="lower t_end, or reduce the model (its fastest mode sets the sampling)")
    dt = t_end / (n_samples - 1)
    # lag and delay blocks more than _NEGLIGIBLE times faster than every resolved mode
    # move the responses by less than their rounding in the full (stiff) matrix does
    # (Notes): the ideal loop is propagated instead
    fast_blocks = (loop.dc_loop is not None and slow.size > 0
                   and loop.fast_pole > _NEGLIGIBLE * float(np.abs(slow).max()))
    run = loop.dc_loop if fast_blocks and loop.dc_loop is not None else loop
    # the samples resolve the modes up to `resolved` (3 samples per period); faster ones are
    # bounded and every evaluated interval is cut into pieces that resolve them (Notes)
    resolved = 2 * np.pi / (3 * dt)
    pieces = max(1, int(np.ceil(fastest / resolved)))
    # the response to a unit step, scaled by r at the end (metrics do not depend on r);
    # one BLAS thread for these dense products of moderate order (_threads)
    rows_out = run.Yz.shape[0]
    rows_all = run.Yz if run.Uz is None else np.vstack([run.Yz, run.Uz[:, :-1]])
    A, B, Vz = run.A, run.B, run.Vz
    feedthrough = 0.0 if run.Uz is None else run.Uz[:, -1:]
    if shape is not None:
        # the filter's states in front of the reference; the commands' direct term in r
        # becomes a row on the filter's output
        direct = None if run.Uz is None else np.concatenate([np.zeros(rows_out),
                                                             run.Uz[:, -1]])
        A, B, rows_all = shaped(A, B, rows_all, direct, shape)
        Vz = np.hstack([Vz, np.zeros((Vz.shape[0], shape.order))])
        feedthrough = 0.0
    with blas_threads(A.shape[0]):
        if pieces > MAX_PIECES:
            raise TuningError(
                f"t_end = {t_end:g} s with {n_samples} samples gives a step of {dt:.3g} s, "
                f"coarser than a third of the fastest closed-loop period "
                f"{2 * np.pi / fastest:.3g} s by more than {MAX_PIECES} times: "
                f"{_unresolved(run, an, resolved, t_end)}; lower t_end, or give "
                f"step_response n_samples of at least "
                f"{int(np.ceil(t_end * fastest / (2 * np.pi) * 3 / MAX_PIECES)) + 1}")
        fast = fast_modes(A, B, rows_all[:rows_out], resolved) if pieces > 1 else None
        prop = propagate(A, B, rows_all, t_end, n_samples, pieces)
        unit = prop.y[:rows_out]
        drive = prop.y[rows_out:] + feedthrough
        # velocities at every block start and at the end (enough for the at-rest verdict)
        V = prop.velocities(Vz)
        finals = an.finals
        settle: dict[str, float] = {}
        over: dict[str, float] = {}
        ok = an.stable & np.isfinite(finals) & (finals != 0)
        if np.any(ok):
            rows = np.flatnonzero(ok)
            bound = None if fast is None else (
                lambda times, f=fast: f.bound(times, rows))
            times, peaks = locate(prop.t, unit if ok.all() else unit[rows], finals[rows],
                                  lambda ks, sel: prop.node_values(ks, rows[sel]), sampled=True,
                                  pieces=pieces, fast=bound,
                                  peak_tol=0.0 if fast is None else PEAK_TOL_FAST,
                                  overshoot=overshoot)
            for j, i in enumerate(rows):
                settle[loop.names[i]] = float(times[j])
                over[loop.names[i]] = float(peaks[j])
    return _finish(loop, r, an, prop.t, unit, drive, V, settle, over)


def _finish(loop: ClosedLoop, r: float, an: _Analysis, t: FloatArray, unit: FloatArray,
            drive: FloatArray, V: FloatArray, settle: dict[str, float],
            over: dict[str, float]) -> StepResponse:
    """The :class:`StepResponse` of the unit-step histories: the at-rest verdict, the check
    of the final values against the last sample, the scaling by ``r``."""
    finals = an.finals
    for name in loop.names:
        if name not in settle:
            settle[name], over[name] = np.inf, np.nan
    peak = np.abs(V).max()
    residual = float(np.abs(V[:, -1]).max() / peak) if peak > 0 else 0.0
    # at rest: the velocities decayed and so did the slowest mode (a slow creep after a
    # fast transient has small velocities long before its offset is gone)
    sigma = -float(an.others.real.max()) if an.others.size else math.inf
    at_rest = an.stable and residual < 1e-3 and sigma * float(t[-1]) > _REST_DECAYS
    if at_rest:
        end_error = float(np.abs(unit[:, -1] - finals).max())
        if end_error > 1e-3:
            raise IllConditionedError(
                f"step_response: the final values disagree with the end of the simulated "
                f"response by {end_error:.3g} of the step (more than 1e-3) although every "
                f"velocity has decayed: the closed loop is too ill-conditioned for its "
                f"final values")
    if abs(r) > 1.0:
        largest = max(float(unit.max()), -float(unit.min()))
        if largest * abs(r) > np.finfo(float).max:  # (False for NaN)
            raise TuningError(f"r = {r:g} overflows the responses (they reach {largest:.3g} "
                              f"r): |r| must be below {np.finfo(float).max / largest:.3g}")
    Y = unit
    if r != 1.0:
        Y *= r  # (in place: the propagation's own samples)
    y = {name: Y[i] for i, name in enumerate(loop.names)}
    final = {name: float(r * finals[i]) for i, name in enumerate(loop.names)}
    actuators = {"f0": r * drive[1], "f_r": r * drive[0]} if drive.shape[0] else {}
    return StepResponse(t, y, final, settle, over, at_rest, an.stable, an.n_zero,
                        an.excited, an.eigenvalues, loop.names[loop.sensor_index], float(r),
                        actuators=actuators, loop=loop)


def _sampled_step(loop: ClosedLoop, r: float, an: _Analysis, t_end: float | None,
                  n_samples: int | None, shape: SmoothStep | None) -> StepResponse:
    """:func:`step_response` of a sampled loop (its Notes)."""
    from ._sampled import SampledPropagation, hybrid
    T = 1.0 / float(loop.sample_rate)  # type: ignore[arg-type]
    if t_end is None:
        t_end = _default_t_end(an) + (0.0 if shape is None else 2.0 * shape.duration)
    periods = max(1, math.ceil(t_end / T * (1.0 - 1e-12)))
    h = hybrid(loop, shape)
    # the plant's modes flow between the samples (the actuator and delay blocks, damped, are
    # not resolved, as for the continuous loop), the staircase's up to the Nyquist frequency
    n2 = 2 * loop.plant.n
    lam = scipy.linalg.eigvals(balance(h.Af[:n2, :n2])[0])
    fastest = max(float(np.abs(lam).max(initial=0.0)), math.pi / T)
    need = math.ceil(4.0 * T * fastest / (2.0 * math.pi))
    if n_samples is None:
        p = max(4, need, math.ceil((_MIN_DEFAULT - 1) / periods))
    else:
        p = max(1, math.ceil((n_samples - 1) / periods))
        if fastest * T / p > 2.0 * math.pi / 3.0:
            raise TuningError(
                f"n_samples = {n_samples} gives {p} samples per sample period {T:.3g} s, "
                f"fewer than 3 per period of the fastest mode between the samples "
                f"({2 * math.pi / fastest:.3g} s): give n_samples of at least "
                f"{periods * math.ceil(3.0 * T * fastest / (2.0 * math.pi)) + 1}")
    n = periods * p + 1
    if n > MAX_SAMPLES:
        raise TuningError(f"a step response of {periods} sample periods with {p} samples each "
                          f"({n} samples) exceeds {MAX_SAMPLES} samples: lower t_end")
    rows_out = h.Yw.shape[0]
    check_work(f"a step response of {n} samples of {rows_out} outputs",
               n * 16.0 * (rows_out + 2) + 8.0 * (periods + 1) * h.Phi.shape[0],
               error=TuningError, hint="lower t_end")
    with blas_threads(h.Phi.shape[0]):
        prop = SampledPropagation(h, np.vstack([h.Yw, h.Uw]), periods, p)
        unit, drive = prop.y[:rows_out], prop.y[rows_out:]
        V = prop.velocities(h.Vw)
        settle: dict[str, float] = {}
        over: dict[str, float] = {}
        ok = an.stable & np.isfinite(an.finals) & (an.finals != 0)
        if np.any(ok):
            rows = np.flatnonzero(ok)
            times, peaks = locate(prop.t, unit[rows], an.finals[rows],
                                  lambda ks, sel: prop.node_values(ks, rows[sel]), sampled=True)
            for j, i in enumerate(rows):
                settle[loop.names[i]] = float(times[j])
                over[loop.names[i]] = float(peaks[j])
    return _finish(loop, r, an, prop.t, unit, drive, V, settle, over)


def _unresolved(run: ClosedLoop, an: _Analysis, resolved: float, t_end: float) -> str:
    """The modes faster than ``resolved`` and their bound at 0 and t_end, in words."""
    try:
        fast = fast_modes(run.A, run.B, run.Yz, resolved)
    except IllConditionedError:
        return f"the modes faster than {resolved:.4g} rad/s are not resolved by the samples"
    scale = np.where(np.isfinite(an.finals) & (an.finals != 0), np.abs(an.finals), 1.0)
    share = fast.bound(np.array([0.0, t_end])) / scale[:, None]
    return (f"the {fast.count} modes faster than {resolved:.4g} rad/s (not resolved by the "
            f"samples) reach {share[:, 0].max():.3g} of the final value at t = 0 and "
            f"{share[:, 1].max():.3g} at t_end (bound)")


#: A response is at rest when its slowest mode has decayed by exp(-this) = 1e-3 (and its
#: velocities to 1e-3 of their peak).
_REST_DECAYS = math.log(1e3)


@dataclass(frozen=True)
class _Analysis:
    eigenvalues: np.ndarray
    others: np.ndarray
    n_zero: int
    excited: bool
    stable: bool
    finals: FloatArray


def analyse(loop: ClosedLoop, r: float) -> _Analysis:
    """Eigenvalues, structural zeros, stability and final values of a loop (see Notes above)."""
    if loop.sample_rate is not None:
        return _analyse_sampled(loop, r)
    eps = float(np.finfo(float).eps)
    ideal = loop.dc_loop if loop.dc_loop is not None else loop
    N0 = ideal.n_states
    A0b, t0 = balance(ideal.A)
    B0b = ideal.B * r / t0
    n_zero, Lb = _left_null_space(A0b)
    excited = bool(n_zero and np.abs(Lb.T @ B0b).max() > 1e3 * N0 * eps * np.abs(B0b).max())
    lam = _eigenvalues(loop, A0b)
    near = np.argsort(np.abs(lam), kind="stable")
    others = lam[np.sort(near[n_zero:])]
    stable = bool(np.all(others.real < 0)) and not excited
    finals = np.full(len(loop.names), np.nan)
    if stable:
        lhs = np.vstack([A0b, Lb.T]) if n_zero else A0b
        rhs = np.concatenate([-B0b, np.zeros(n_zero)]) if n_zero else -B0b
        z0 = t0 * np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        coupled = False
        if loop.dc_loop is not None and n_zero:
            L = Lb / t0[:, None]  # left null vectors of the unbalanced ideal matrix
            cols = loop.A[:N0, N0:]
            coupled = bool(np.abs(L.T @ cols).max()
                           > 1e3 * N0 * eps * np.abs(L).max() * np.abs(cols).max())
        finals = (_full_finals(loop, r) if coupled else ideal.Yz @ z0)
    return _Analysis(lam, others, n_zero, excited, stable, finals)


def _analyse_sampled(loop: ClosedLoop, r: float) -> _Analysis:
    """:func:`analyse` of a sampled loop, on its one-period map ``d_(k + 1) = Phi d_k +
    Gamma r`` (:mod:`segrocket.wavecontrol._sampled`): the structural multipliers at 1 are
    the rank deficiency of ``Phi - I`` (balanced; the drift mode of the continuous loop),
    excited when ``|l^T Gamma| > 1e3 n eps ||Gamma||``; the loop is stable when every other
    multiplier lies inside the unit circle. ``eigenvalues`` are the multipliers, ``others``
    their exponents ``log(mu) / T``; the final values solve ``(Phi - I) d = -Gamma r``,
    ``l^T d = 0``."""
    from ._sampled import hybrid
    eps = float(np.finfo(float).eps)
    h = hybrid(loop)
    N = h.Phi.shape[0]
    Pb, s = balance(h.Phi)
    Gb = h.Gamma * r / s
    shifted = Pb - np.eye(N)
    n_one, Lb = _left_null_space(shifted)
    excited = bool(n_one and np.abs(Lb.T @ Gb).max() > 1e3 * N * eps * np.abs(Gb).max())
    mu = np.asarray(scipy.linalg.eigvals(Pb))
    near = np.argsort(np.abs(mu - 1.0), kind="stable")
    rest = mu[np.sort(near[n_one:])]
    with np.errstate(divide="ignore"):
        others = np.log(rest.astype(complex)) / h.T
    stable = bool(np.all(np.abs(rest) < 1.0)) and not excited
    finals = np.full(len(loop.names), np.nan)
    if stable:
        lhs = np.vstack([shifted, Lb.T]) if n_one else shifted
        rhs = np.concatenate([-Gb, np.zeros(n_one)]) if n_one else -Gb
        d = s * np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        finals = h.Yw @ d[h.flow]
    return _Analysis(mu, others, n_one, excited, stable, finals)


def _eigenvalues(loop: ClosedLoop, A0b: FloatArray) -> np.ndarray:
    """Closed-loop eigenvalues, accurate also when the lag and delay are very fast.

    When the lag and Padé poles are more than 1e4 times faster than every
    mode of the ideal loop, the eigensolver on the full matrix (entries up to
    ~1e24 for 1e-12 s) can put slow eigenvalues off by O(1) and into the
    right half-plane. The slow eigenvalues are then those of the ideal loop,
    moved by at most ``|lambda| kappa / 1e4`` (``kappa`` their condition
    number; the fast blocks act like ``1 - s tau``); if every one of them is
    farther than that from the imaginary axis they are used, with the known
    block poles. Otherwise the balanced full matrix is used. The ideal loop's eigenvectors
    are computed only when the block poles may be that fast: ``|trace| / n`` is at most the
    largest ``|lambda|``, so block poles within ``0.5e4 |trace| / n`` are not (the half a
    margin for the eigenvalues' rounding).
    """
    n0 = A0b.shape[0]
    if loop.dc_loop is not None and loop.fast_pole > 0.5e4 * abs(float(np.trace(A0b))) / n0:
        lam0, left, right = scipy.linalg.eig(A0b, left=True, right=True)
        big = float(np.abs(lam0).max())
        if loop.fast_pole > 1e4 * big:
            kappa = (np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0)
                     / np.maximum(np.abs(np.einsum("ij,ij->j", left.conj(), right)),
                                  np.finfo(float).tiny))
            shift = np.abs(lam0) * kappa * big / loop.fast_pole
            zero = np.abs(lam0) <= 1e3 * A0b.shape[0] * float(np.finfo(float).eps) * big
            if np.all(zero | (np.abs(lam0.real) > shift)):
                return np.concatenate([lam0, np.array(loop.block_poles, dtype=complex)])
    return np.asarray(scipy.linalg.eigvals(balance(loop.A)[0]))


def _full_finals(loop: ClosedLoop, r: float) -> FloatArray:
    """Final values from the full loop (lag and delay states kept), balanced."""
    Ab, t = balance(loop.A)
    Bb = loop.B * r / t
    k, L = _left_null_space(Ab)
    lhs = np.vstack([Ab, L.T]) if k else Ab
    rhs = np.concatenate([-Bb, np.zeros(k)]) if k else -Bb
    return np.asarray(loop.Yz @ (t * np.linalg.lstsq(lhs, rhs, rcond=None)[0]))


def _left_null_space(A: FloatArray) -> tuple[int, FloatArray]:
    """``(k, L)``: rank deficiency by a column-pivoted QR (``|R_ii| <= 1e3 n eps |R_11|``)
    and an orthonormal basis ``L`` of the left null space, shape (n, k)."""
    n = A.shape[0]
    Q, R, _p = scipy.linalg.qr(A, pivoting=True)
    diag = np.abs(np.diag(R))
    k = int(np.sum(diag <= 1e3 * n * float(np.finfo(float).eps) * diag[0]))
    return k, Q[:, n - k:]


def _default_t_end(an: _Analysis) -> float:
    """10 time constants of the slowest decaying mode, at least 10 s, at most 1e5 s."""
    sigma = -an.others.real.max() if an.others.size and an.stable else 1.0
    return float(np.clip(10.0 / sigma, 10.0, 1e5))


def default_duration(loop: ClosedLoop) -> float:
    """The simulated time :func:`step_response` chooses for ``loop`` by default [s]."""
    return _default_t_end(analyse(check_type("loop", loop, ClosedLoop), 1.0))
