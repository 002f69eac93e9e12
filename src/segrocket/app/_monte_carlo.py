"""Monte-Carlo dispersion campaigns: :func:`monte_carlo` and :class:`MonteCarloResult`.

A campaign flies the controller designed on the nominal vehicle over ``n`` dispersed
vehicles. Sample ``i`` draws its parameters from its own generator,
``numpy.random.default_rng(numpy.random.SeedSequence(seed, spawn_key=(i,)))`` (the ``i``-th
child of ``SeedSequence(seed).spawn``), and its metrics depend on nothing else: the
results are the same, bit for bit, whatever the backend (in-process, a local process pool,
a Dask cluster), the chunk size or the order in which chunks complete. Every sample runs
with one BLAS thread (with threadpoolctl installed), as the same arithmetic on every backend.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .._display import html_table, text_table
from .._errors import (
    ArgumentTypeError,
    OptionError,
    ParameterError,
    SegrocketError,
    ShapeError,
)
from .._io import Tables
from .._progress import ProgressArg, check_progress, track
from .._threads import THREADED_SIZE, blas_threads
from .._validation import (
    FloatArray,
    FrozenDict,
    check_choice,
    check_work,
    integer,
    readonly,
    real_number,
)
from ..core._modal import modal_form
from ..core._rocket_chain import rocket_chain
from ..core._screening import feasible_count
from ..core._stability import critical_thrust
from ..model._matrices import rocket_matrices
from ..model._numeric import NumericRocket, rocket_names
from ..wavecontrol._closed_loop import close_loop
from ..wavecontrol._controller import wbc
from ..wavecontrol._plant import rocket_plant
from ..wavecontrol._step import checked_step_response
from ._campaign_store import FORMAT, read_archive, write_archive
from ._dispersions import Distribution

__all__ = ["monte_carlo", "MonteCarloResult", "METRICS", "LOOP_PARAMETERS",
           "success_bounds", "quantile_rank"]

#: The built-in metrics, per sample, for the pair ``(input, output)``.
METRICS = ("feasible_pairs", "masses", "springs", "settling_time", "overshoot", "gain_margin",
           "phase_margin", "delay_margin", "critical_thrust", "peak_actuator", "stable")

#: Dispersible parameters of the loop and their nominal values (``omega``, ``k0``: the
#: nominal design's tuning).
LOOP_PARAMETERS = ("sensor_delay", "actuator_lag", "omega", "k0")

_ROCKET_PARAMETERS = ("m", "I", "h", "k", "T", "s")
_MESSAGE_LENGTH = 200
_SAVE_EVERY = 2.0  # [s] between writes of the campaign file


# -- statistics --------------------------------------------------------------------------------
def success_bounds(k: int, n: int, confidence: float = 0.9) -> tuple[float, float]:
    """One-sided Clopper-Pearson bounds of a success probability from ``k`` of ``n`` samples.

    ``lower`` is the smallest ``p`` with ``P(X >= k | p) >= 1 - confidence`` and ``upper``
    the largest with ``P(X <= k | p) >= 1 - confidence`` (``X ~ Binomial(n, p)``): each
    holds at the confidence level on its own. 0 failures in 852 samples show ``p >=
    0.9973`` at 90 % confidence (``0.1 ** (1 / 852)``).

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Samples, >= 1.
    confidence : float, default 0.9
        In (0, 1).

    Returns
    -------
    (float, float)
        ``(lower, upper)``; ``lower = 0`` for ``k = 0``, ``upper = 1`` for ``k = n``.

    Raises
    ------
    OptionError
        ``k`` or ``n`` out of range, ``confidence`` not in (0, 1).

    See Also
    --------
    MonteCarloResult.fraction, quantile_rank

    References
    ----------
    C. J. Clopper and E. S. Pearson, "The use of confidence or fiducial limits illustrated
    in the case of the binomial", Biometrika 26 (1934) 404-413; Hanson and Beard, "Applying
    Monte Carlo simulation to launch vehicle design and requirements analysis",
    NASA/TP-2010-216447, Section 3.

    Examples
    --------
    >>> from segrocket.app._monte_carlo import success_bounds
    >>> lower, upper = success_bounds(852, 852, 0.9)
    >>> round(lower, 4), upper
    (0.9973, 1.0)
    """
    from scipy.stats import beta
    n = integer("n", n, low=1)
    k = integer("k", k, low=0, high=n)
    c = _confidence(confidence)
    lower = 0.0 if k == 0 else float(beta.ppf(1 - c, k, n - k + 1))
    upper = 1.0 if k == n else float(beta.ppf(c, k + 1, n - k))
    return lower, upper


def quantile_rank(n: int, p: float, confidence: float = 0.9) -> int | None:
    """The rank ``r`` (1-based) of the order statistic that bounds the ``p``-quantile from
    above with the given confidence: ``P(X_(r) >= x_p) = P(Binomial(n, p) <= r - 1) >=
    confidence``, the smallest such ``r``; ``None`` if even the largest sample does not.

    Parameters
    ----------
    n : int
        Samples, >= 1.
    p : float
        The quantile, in (0, 1).
    confidence : float, default 0.9
        In (0, 1).

    Returns
    -------
    int or None

    Raises
    ------
    OptionError
        Arguments out of range.

    See Also
    --------
    MonteCarloResult.quantile_bound, success_bounds

    References
    ----------
    H. A. David and H. N. Nagaraja, "Order Statistics", 3rd ed. (2003), Section 7.2
    (distribution-free confidence bounds for quantiles); Hanson and Beard (NASA/TP-2010-216447).

    Examples
    --------
    >>> from segrocket.app._monte_carlo import quantile_rank
    >>> quantile_rank(22, 0.9, 0.9), quantile_rank(21, 0.9, 0.9)  # the maximum of 22 samples
    (22, None)
    """
    from scipy.stats import binom
    n = integer("n", n, low=1)
    q = real_number("p", p, error=OptionError)
    if not 0 < q < 1:
        raise OptionError(f"p must be in (0, 1), got {q!r}")
    c = _confidence(confidence)
    r = int(binom.ppf(c, n, q)) + 1
    while r > 1 and binom.cdf(r - 2, n, q) >= c:  # ppf's search, made exact
        r -= 1
    while r <= n and binom.cdf(r - 1, n, q) < c:
        r += 1
    return r if r <= n else None


def _confidence(value: object) -> float:
    c = real_number("confidence", value, error=OptionError)
    if not 0 < c < 1:
        raise OptionError(f"confidence must be in (0, 1), got {c!r}")
    return c


# -- the campaign, as sent to the workers --------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Campaign:
    """Everything one sample needs (picklable: sent to processes and Dask workers)."""

    model: Any  # NumericRocket of the paper's rocket, or a callable building a model
    n_segments: int | None  # the rocket's N (None for a callable model)
    base: Mapping[str, Any]  # the rocket parameters every sample starts from
    nominal: Mapping[str, FloatArray | None]  # nominal value of each dispersed parameter
    draws: tuple[tuple[str, Distribution, tuple[int, ...]], ...]
    metrics: tuple[tuple[str, str | Callable[..., Any]], ...]
    widths: tuple[int, ...]
    input: str
    output: str
    design: str
    chain: Any  # the nominal design's EquivalentChain (design="nominal")
    seed: int

    def generator(self, index: int) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(index,)))

    def draw(self, index: int) -> dict[str, FloatArray]:
        rng = self.generator(index)
        return {name: dist.draw(rng, self.nominal[name], shape)
                for name, dist, shape in self.draws}

    @cached_property
    def controller(self) -> Any:
        """The nominal design's controller, built once (``design="nominal"``)."""
        return wbc(self.chain)


class _UnstableError(Exception):
    """The flown loop is unstable (recorded as the status ``"unstable"``)."""


class _Sample:
    """One dispersed vehicle and its loop, each piece built once when a metric needs it."""

    def __init__(self, campaign: _Campaign, values: Mapping[str, FloatArray]) -> None:
        self.campaign = campaign
        self.values = values

    @cached_property
    def model_values(self) -> dict[str, Any]:
        return {k: (float(v) if v.ndim == 0 else tuple(float(x) for x in v))
                for k, v in self.values.items() if k not in LOOP_PARAMETERS}

    def loop_value(self, name: str, default: float | None) -> float | None:
        value = self.values.get(name)
        return default if value is None else float(value)

    @cached_property
    def rocket(self) -> NumericRocket:
        c = self.campaign
        if c.n_segments is None:
            built = c.model(dict(self.model_values))
            if not isinstance(built, NumericRocket):
                raise ArgumentTypeError(f"the model callable must return a NumericRocket, "
                                        f"got {type(built).__name__}")
            return built
        return rocket_matrices(c.n_segments, {**c.base, **self.model_values})

    @cached_property
    def modal(self) -> Any:
        return modal_form(self.rocket)

    @cached_property
    def chain(self) -> Any:
        c = self.campaign
        return rocket_chain(self.rocket, c.input, c.output, modal=self.modal)

    @cached_property
    def loop(self) -> Any:
        c = self.campaign
        flown = c.chain if c.design == "nominal" else self.chain
        omega, k0 = self.loop_value("omega", None), self.loop_value("k0", None)
        if c.design == "nominal" and omega is None and k0 is None:
            controller = c.controller
        else:
            controller = wbc(flown, omega=omega, k0=k0)
        return close_loop(rocket_plant(self.rocket, flown), controller,
                          actuator_lag=self.loop_value("actuator_lag", 0.0) or 0.0,
                          sensor_delay=self.loop_value("sensor_delay", 0.0) or 0.0)

    @cached_property
    def ideal_sensor_loop(self) -> Any:
        """The flown loop without its sensor delay (the same loop when it has none; its
        ideal loop when it has no actuator lag either)."""
        loop = self.loop
        if not loop.sensor_delay:
            return loop
        if not loop.actuator_lag and loop.dc_loop is not None:
            return loop.dc_loop
        return close_loop(loop.plant, loop.controller, actuator_lag=loop.actuator_lag)

    def delay_margin(self, ideal_margin: float | None = None) -> float:
        """The sensor-delay margin of the flown loop: the margin of the loop without its
        sensor delay (``ideal_margin``, if already searched) less that delay (delays add;
        the pure delay, not its Padé model)."""
        delay = float(self.loop.sensor_delay)
        if ideal_margin is None:
            ideal_margin = float(self.ideal_sensor_loop.delay_margin())
        margin = ideal_margin - delay
        if not margin > 0:
            raise _UnstableError(f"the sensor delay {delay:.4g} s exceeds the loop's delay "
                                 f"margin {ideal_margin:.4g} s")
        return margin

    @cached_property
    def response(self) -> Any:
        """The step response of the flown loop reporting the attitudes (and the sensor)
        only: the metrics need no other output (nor the overshoots, unless asked for)."""
        wanted = any(metric == "overshoot" for _, metric in self.campaign.metrics)
        return checked_step_response(_reporting(self.loop, self.rocket.outputs), 1.0, None,
                                     None, None, overshoot=wanted)

    def stable_response(self) -> Any:
        if not self.response.stable:
            raise _UnstableError("the closed loop is unstable")
        return self.response

    def stable_loop(self) -> Any:
        self.stable_response()
        return self.loop

    @cached_property
    def margins(self) -> dict[str, float]:
        return dict(self.stable_loop().margins())

    def attitudes(self) -> list[str]:
        names = self.stable_response().settling_time
        return [name for name in self.rocket.outputs if name in names]


def _reporting(loop: Any, names: Sequence[str]) -> Any:
    """``loop`` (and its ideal loop) reporting only the positions ``names`` and the sensor,
    and no actuator histories."""
    from dataclasses import replace
    sensor = loop.names[loop.sensor_index]
    kept = tuple(n for n in loop.names if n in names or n == sensor)
    rows = [loop.names.index(n) for n in kept]

    def cut(part: Any) -> Any:
        return replace(part, Yz=part.Yz[rows], names=kept, sensor_index=kept.index(sensor),
                       Uz=None)

    ideal = loop.dc_loop
    return replace(cut(loop), dc_loop=None if ideal is None else cut(ideal))


def _peak_actuator(s: _Sample) -> float:
    """Peak of the applied chain force ``f0`` over the step response's samples (r = 1).

    ``f0 = b (M q'' + D q' + K q) / (b b)`` from the plant's equation, with ``q'' = d/dt
    (Vz z)``; ``z`` on the response's time grid from the exact discretisation (doubling).
    """
    resp = s.stable_response()
    loop = s.loop
    plant = loop.plant
    import scipy.linalg
    A, B, Vz = loop.A, loop.B, loop.Vz
    N, n = A.shape[0], plant.n
    t = resp.t
    dt = float(t[1] - t[0])
    aug = np.zeros((N + 1, N + 1))
    aug[:N, :N], aug[:N, N] = A * dt, B * dt
    E = scipy.linalg.expm(aug)
    Phi, Gam = E[:N, :N], E[:N, N]
    bb = float(plant.b @ plant.b)
    Q = np.eye(N)[:n]
    g = plant.b @ (plant.M @ Vz @ A + plant.D @ Vz + plant.K @ Q) / bb
    h = float(plant.b @ plant.M @ (Vz @ B)) / bb
    Z = np.zeros((N, 1))
    zm, P = Gam, Phi
    while Z.shape[1] < t.size:
        Z = np.hstack([Z, P @ Z + zm[:, None]])
        zm, P = P @ zm + zm, P @ P
    force = g @ Z[:, :t.size] + h
    return float(np.abs(force).max())


_BUILTIN: dict[str, Callable[[_Sample], Any]] = {
    "feasible_pairs": lambda s: feasible_count(s.modal),
    "masses": lambda s: s.chain.masses,
    "springs": lambda s: s.chain.springs,
    "settling_time": lambda s: max(s.stable_response().settling_time[a]
                                   for a in s.attitudes()),
    "overshoot": lambda s: max(s.stable_response().overshoot[a] for a in s.attitudes()),
    "gain_margin": lambda s: s.margins["gain_margin"],
    "phase_margin": lambda s: s.margins["phase_margin"],
    "delay_margin": lambda s: s.delay_margin(),
    "critical_thrust": lambda s: critical_thrust(s.rocket).thrust,
    "peak_actuator": _peak_actuator,
    "stable": lambda s: float(s.response.stable),
}


def _width(name: str, n_segments: int) -> int:
    return {"masses": n_segments, "springs": max(n_segments - 1, 0)}.get(name, 1)


def _outcome(campaign: _Campaign, sample: _Sample, name: str,
             metric: str | Callable[..., Any], width: int) -> FloatArray | Exception:
    """One metric of one vehicle: its values, or the error that stopped it."""
    try:
        if isinstance(metric, str):
            value = _BUILTIN[metric](sample)
        else:
            value = metric(sample.rocket, FrozenDict(sample.values))
        arr = np.asarray(value, dtype=float).ravel()
        if arr.size != width:
            raise ParameterError(f"metric {name!r} gave {arr.size} values, the nominal "
                                 f"vehicle {width}")
        return arr
    except (_UnstableError, SegrocketError, np.linalg.LinAlgError) as exc:
        return exc


def _record(campaign: _Campaign, outcomes: Sequence[FloatArray | Exception]
            ) -> tuple[str, str, FloatArray]:
    """``(status, message, metric values)`` of one vehicle; ``status`` is ``"ok"``, the
    class of the first SegrocketError (or LinAlgError), or ``"unstable"``."""
    out = np.full(sum(campaign.widths), np.nan)
    status, message = "ok", ""
    start = 0
    for (name, _), width, outcome in zip(campaign.metrics, campaign.widths, outcomes,
                                         strict=True):
        if not isinstance(outcome, Exception):
            out[start:start + width] = outcome
        elif status != "ok":
            pass
        elif isinstance(outcome, _UnstableError):
            status, message = "unstable", str(outcome)
        else:
            status, message = type(outcome).__name__, f"{name}: {outcome}"[:_MESSAGE_LENGTH]
        start += width
    return status, message, out


def _run_chunk(campaign: _Campaign, indices: Sequence[int]
               ) -> tuple[list[int], list[str], list[str], FloatArray, FloatArray]:
    """The samples ``indices``: their statuses, messages, parameters and metrics.

    Each vehicle's metrics are evaluated in turn, but when every sample flies the one
    nominal controller the delay margins of the chunk's loops are searched together
    (:func:`loop_margins_batch`: a loop's margin does not depend on the other loops of the
    chunk, bit for bit); with a controller per sample each loop's own search."""
    from ..wavecontrol._margins import loop_margins_batch
    width_p = sum(int(np.prod(shape)) for _, _, shape in campaign.draws)
    params = np.empty((len(indices), width_p))
    metrics = np.empty((len(indices), sum(campaign.widths)))
    outcomes: list[list[FloatArray | Exception]] = []
    pending: list[tuple[int, int, _Sample, Any]] = []  # (row, metric, sample, ideal loop)
    tuned = {name for name, _, _ in campaign.draws} & {"omega", "k0"}
    batched = campaign.design == "nominal" and not tuned
    # one BLAS thread whatever the model's size: a campaign is many small kernels
    with blas_threads(THREADED_SIZE):
        for row, index in enumerate(indices):
            values = campaign.draw(index)
            params[row] = np.concatenate([np.ravel(v) for v in values.values()]) \
                if values else np.empty(0)
            sample = _Sample(campaign, values)
            found: list[FloatArray | Exception] = []
            for position, ((name, metric), width) in enumerate(
                    zip(campaign.metrics, campaign.widths, strict=True)):
                if metric == "delay_margin" and batched:
                    try:
                        pending.append((row, position, sample, sample.ideal_sensor_loop))
                        found.append(np.empty(0))  # (the batch's, below)
                    except (SegrocketError, np.linalg.LinAlgError) as exc:
                        found.append(exc)
                else:
                    found.append(_outcome(campaign, sample, name, metric, width))
            outcomes.append(found)
        searched = loop_margins_batch([loop for *_, loop in pending], "sensor", gains=False)
        for (row, position, sample, _), margins in zip(pending, searched, strict=True):
            if isinstance(margins, Exception):
                outcomes[row][position] = margins
                continue
            try:
                outcomes[row][position] = np.array([sample.delay_margin(
                    float(margins["delay_margin"]))])
            except _UnstableError as exc:
                outcomes[row][position] = exc
    statuses, messages = [], []
    for row, found in enumerate(outcomes):
        status, message, metrics[row] = _record(campaign, found)
        statuses.append(status)
        messages.append(message)
    return list(indices), statuses, messages, params, metrics


def _worker_setup() -> None:
    """Process-pool initializer: one BLAS thread for the worker's whole life."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(limits=1, user_api="blas")


# -- the result ------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MonteCarloResult(Tables):
    """The samples of a campaign: parameters, metrics, outcome; order-statistic summaries.

    Made by :func:`monte_carlo` (or :meth:`load`). Arrays are read-only; a sample that
    failed has NaN metrics from the metric that failed on (the status names why).

    Attributes
    ----------
    parameters : mapping of str to ndarray
        The drawn values per dispersed parameter, shape ``(n,)`` or ``(n, width)``
        (per-segment values on the last axis).
    metrics : mapping of str to ndarray
        Per metric, shape ``(n,)`` or ``(n, width)`` (``masses``, ``springs``).
    status : ndarray of str, shape (n,)
        ``"ok"``, ``"unstable"`` (the flown loop), the class of the error that stopped a
        metric (``"SignConditionError"``, ``"TuningError"``, ...), or ``""`` for a sample
        not run yet (a partial file).
    messages : ndarray of str, shape (n,)
        The error's message (``""`` for ``"ok"``).
    done : ndarray of bool, shape (n,)
        Which samples have run.
    seed : int
        The campaign's seed: sample ``i`` draws from ``SeedSequence(seed, spawn_key=(i,))``.
    input, output : str
        The pair of the loop metrics.
    dispersions : mapping of str to str
        Each dispersed parameter's distribution, as text.
    nominal : mapping of str to ndarray
        The metrics of the nominal vehicle (the distributions' centres).

    See Also
    --------
    monte_carlo

    Examples
    --------
    >>> import segrocket
    >>> result = segrocket.monte_carlo(segrocket.rocket_matrices(3),
    ...                                {"k": segrocket.Uniform(rel=0.1)}, 4,
    ...                                metrics=["feasible_pairs"])
    >>> result.n, result.metrics["feasible_pairs"].tolist()
    (4, [3.0, 3.0, 3.0, 3.0])
    """

    parameters: Mapping[str, FloatArray]
    metrics: Mapping[str, FloatArray]
    status: np.ndarray
    messages: np.ndarray
    done: np.ndarray
    seed: int
    input: str
    output: str
    dispersions: Mapping[str, str]
    nominal: Mapping[str, FloatArray]
    _campaign: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in ("parameters", "metrics", "nominal"):
            object.__setattr__(self, name, FrozenDict(
                {k: readonly(v) for k, v in getattr(self, name).items()}))
        object.__setattr__(self, "dispersions", FrozenDict(self.dispersions))
        for name in ("status", "messages", "done"):
            arr = np.array(getattr(self, name))
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @property
    def n(self) -> int:
        """Number of samples of the campaign."""
        return int(self.done.size)

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the samples whose every metric was computed."""
        return np.asarray(self.status == "ok")

    def outcomes(self) -> dict[str, int]:
        """Count of the samples per status, ``"ok"`` first.

        Returns
        -------
        dict of str to int

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 2,
        ...                           metrics=["feasible_pairs"])
        >>> r.outcomes()
        {'ok': 2}
        """
        names, counts = np.unique(self.status[self.done], return_counts=True)
        out = {str(k): int(v) for k, v in zip(names, counts, strict=True)}
        return dict(sorted(out.items(), key=lambda item: (item[0] != "ok", item[0])))

    def _values(self, metric: str) -> FloatArray:
        if metric not in self.metrics:
            raise OptionError(f"metric must be one of {', '.join(map(repr, self.metrics))}, "
                              f"got {metric!r}")
        values = self.metrics[metric]
        if values.ndim != 1:
            raise OptionError(f"metric {metric!r} has {values.shape[1]} values per sample; "
                              f"summaries take a scalar metric")
        return np.asarray(values[self.done], dtype=float)

    def fraction(self, metric: str, *, below: float | None = None,
                 above: float | None = None, confidence: float = 0.9) -> dict[str, float]:
        """The fraction of the samples meeting a requirement, with one-sided bounds.

        A sample meets it when its value is finite, ``<= below`` and ``>= above`` (the
        bounds given); a failed sample (NaN) does not.

        Parameters
        ----------
        metric : str
        below, above : float, optional
            The requirement (at least one).
        confidence : float, default 0.9

        Returns
        -------
        dict
            ``k`` (samples meeting it), ``n`` (samples run), ``fraction``, ``lower`` and
            ``upper`` (Clopper-Pearson one-sided bounds, :func:`success_bounds`).

        Raises
        ------
        OptionError
            Unknown or vector metric, no bound, ``confidence`` out of range.

        See Also
        --------
        quantile_bound

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 3,
        ...                           metrics=["feasible_pairs"])
        >>> f = r.fraction("feasible_pairs", above=3)
        >>> f["k"], f["n"], round(f["lower"], 4)
        (3, 3, 0.4642)
        """
        if below is None and above is None:
            raise OptionError("fraction needs a requirement: below=, above= or both")
        values = self._values(metric)
        meets = np.isfinite(values)
        if below is not None:
            meets &= values <= real_number("below", below, error=OptionError)
        if above is not None:
            meets &= values >= real_number("above", above, error=OptionError)
        k, n = int(meets.sum()), int(values.size)
        if n == 0:
            raise OptionError("no sample has run: nothing to summarise")
        lower, upper = success_bounds(k, n, confidence)
        return {"k": k, "n": n, "fraction": k / n, "lower": lower, "upper": upper}

    def quantile_bound(self, metric: str, p: float, *, confidence: float = 0.9,
                       side: str = "upper") -> dict[str, Any]:
        """A distribution-free confidence bound of a quantile from the order statistics.

        ``side="upper"``: the value ``u`` such that, with the given confidence, at least
        ``p`` of the vehicles have ``metric <= u`` (the ``r``-th smallest sample,
        :func:`quantile_rank`); failed samples count as ``+inf``. ``side="lower"``: at
        least ``p`` have ``metric >= u`` (failed samples as ``-inf``).

        Parameters
        ----------
        metric : str
        p : float
            In (0, 1), e.g. 0.99.
        confidence : float, default 0.9
        side : {"upper", "lower"}, default "upper"

        Returns
        -------
        dict
            ``value`` (``inf``/``-inf`` when ``n`` is too small), ``rank`` (1-based, in
            the sort order of ``side``; ``None`` when too small), ``n``, ``index`` (the
            sample, ``None`` when too small).

        Raises
        ------
        OptionError
            Unknown or vector metric, arguments out of range.

        See Also
        --------
        fraction, quantile_rank

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 4,
        ...                           metrics=["feasible_pairs"])
        >>> r.quantile_bound("feasible_pairs", 0.5)["rank"]  # the largest of 4 samples
        4
        """
        where = check_choice("side", side, ("upper", "lower"))
        values = self._values(metric)
        index = np.flatnonzero(self.done)
        sign = 1.0 if where == "upper" else -1.0
        keys = np.where(np.isfinite(values), sign * values, np.inf)
        order = np.argsort(keys, kind="stable")
        rank = quantile_rank(values.size, p, confidence)
        if rank is None:
            return {"value": sign * math.inf, "rank": None, "n": int(values.size),
                    "index": None}
        pick = order[rank - 1]
        return {"value": float(sign * keys[pick]), "rank": rank, "n": int(values.size),
                "index": int(index[pick])}

    def worst(self, metric: str, count: int = 5, *, largest: bool = True
              ) -> list[dict[str, Any]]:
        """The worst samples of a metric (failed ones first), to re-run one by one.

        Parameters
        ----------
        metric : str
        count : int, default 5
        largest : bool, default True
            Whether large values are bad (settling time) or small ones (margins).

        Returns
        -------
        list of dict
            ``index``, ``value``, ``status`` and ``spawn_key`` (the sample's generator is
            ``default_rng(SeedSequence(seed, spawn_key=spawn_key))``).

        Raises
        ------
        OptionError
            Unknown or vector metric, ``count`` not a positive integer.

        See Also
        --------
        rerun

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
        ...                           {"k": segrocket.Uniform(rel=0.1)}, 4,
        ...                           metrics=["feasible_pairs"])
        >>> [w["index"] for w in r.worst("feasible_pairs", 2)]
        [0, 1]
        """
        count = integer("count", count, low=1)
        values = self._values(metric)
        index = np.flatnonzero(self.done)
        sign = -1.0 if largest else 1.0
        keys = np.where(np.isfinite(values), sign * values, -np.inf)
        order = np.argsort(keys, kind="stable")[:count]
        return [{"index": int(index[j]), "value": float(values[j]),
                 "status": str(self.status[index[j]]), "spawn_key": (int(index[j]),)}
                for j in order]

    def _parameter_columns(self) -> dict[str, FloatArray]:
        """Every dispersed value as a column: ``k[1]``, ``k[2]``, ... for per-segment ones."""
        columns: dict[str, FloatArray] = {}
        for name, values in self.parameters.items():
            if values.ndim == 1:
                columns[name] = values
            else:
                for j in range(values.shape[1]):
                    columns[f"{name}[{j + 1}]"] = values[:, j]
        return columns

    def rank_correlations(self, metric: str) -> list[dict[str, Any]]:
        """The dispersed parameters ranked by their Spearman rank correlation with a metric.

        Over the samples that have run with a finite value of the metric; one entry per
        dispersed column (``k[1]``, ``k[2]``, ... for per-segment parameters), the
        largest ``|rho|`` first; a column that does not vary (``Fixed``) has ``rho`` NaN
        and comes last.

        Parameters
        ----------
        metric : str
            A scalar metric.

        Returns
        -------
        list of dict
            ``parameter`` (the column), ``rho`` (in [-1, 1]) and ``p_value`` (of the
            test of no correlation, :func:`scipy.stats.spearmanr`).

        Raises
        ------
        OptionError
            Unknown or vector metric, no dispersed parameter, fewer than 3 samples with
            a finite value.

        See Also
        --------
        segrocket.plotting.plot_metric_scatter, worst

        References
        ----------
        C. Spearman, Amer. J. Psychol. 15 (1904) 72-101; A. Saltelli et al., *Global
        Sensitivity Analysis: The Primer*, Wiley (2008), Sec. 1.2.3.

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
        ...                           {"T": segrocket.Uniform(rel=0.05)}, 5,
        ...                           metrics=["settling_time"])
        >>> [(e["parameter"], round(e["rho"], 12)) for e in r.rank_correlations("settling_time")]
        [('T', -1.0)]
        """
        import warnings

        from scipy.stats import spearmanr
        values = self._values(metric)
        columns = self._parameter_columns()
        if not columns:
            raise OptionError("the campaign has no dispersed parameter to correlate with")
        finite = np.isfinite(values)
        if int(finite.sum()) < 3:
            raise OptionError(f"metric {metric!r} has {int(finite.sum())} finite samples; rank "
                              f"correlations need at least 3")
        y = values[finite]
        out = []
        for name, column in columns.items():
            x = column[self.done][finite]
            if np.ptp(x) == 0 or np.ptp(y) == 0:
                rho, p_value = math.nan, math.nan
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # a near-constant column: nan, kept
                    res = spearmanr(x, y)
                rho, p_value = float(res.statistic), float(res.pvalue)
            out.append({"parameter": name, "rho": rho, "p_value": p_value})
        return sorted(out, key=lambda e: -abs(e["rho"]) if np.isfinite(e["rho"]) else 1.0)

    def rerun(self, index: int) -> dict[str, Any]:
        """Run sample ``index`` again, in this process: the same draw, the same metrics.

        Parameters
        ----------
        index : int
            The sample, ``0 <= index < n``.

        Returns
        -------
        dict
            ``parameters`` (the drawn values), ``status``, ``message``, ``metrics`` and
            ``rocket`` (the dispersed :class:`NumericRocket`, ``None`` if it could not be
            built), to inspect the case.

        Raises
        ------
        OptionError
            ``index`` out of range, or a result loaded from a file (it has no model: run
            :func:`monte_carlo` with the same arguments and ``path=``, which loads it).

        See Also
        --------
        worst

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
        ...                           {"k": segrocket.Uniform(rel=0.1)}, 2,
        ...                           metrics=["feasible_pairs"])
        >>> again = r.rerun(1)
        >>> bool(again["metrics"]["feasible_pairs"] == r.metrics["feasible_pairs"][1])
        True
        """
        i = integer("index", index, low=0, high=self.n - 1)
        c = self._campaign
        if c is None:
            raise OptionError("rerun needs the campaign's model: this result was loaded from "
                              "a file; call monte_carlo with the same arguments and path= "
                              "(it loads the file) and rerun on that result")
        _, (status,), (message,), _, (flat,) = _run_chunk(c, [i])
        with blas_threads(THREADED_SIZE):
            values = c.draw(i)
            sample = _Sample(c, values)
            try:
                rocket: NumericRocket | None = sample.rocket
            except SegrocketError:
                rocket = None
        return {"parameters": values, "status": status, "message": message,
                "metrics": _split_columns(flat, [(m, w) for (m, _), w in
                                                 zip(c.metrics, c.widths, strict=True)]),
                "rocket": rocket}

    def to_pandas(self) -> Any:
        """One row per sample: ``sample``, ``status``, the parameters and the metrics
        (per-segment columns as ``k[1]``, ``k[2]``, ...).

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3),
        ...                           {"T": segrocket.Uniform(rel=0.05)}, 2,
        ...                           metrics=["feasible_pairs"])
        >>> list(r.to_pandas().columns)
        ['sample', 'status', 'T', 'feasible_pairs']
        """
        import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        columns: dict[str, Any] = {"sample": np.arange(self.n), "status": self.status,
                                   **self._parameter_columns()}
        for name, values in self.metrics.items():
            if values.ndim == 1:
                columns[name] = values
            else:
                for j in range(values.shape[1]):
                    columns[f"{name}[{j + 1}]"] = values[:, j]
        return pd.DataFrame(columns)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (NaN and inf as ``None``).

        Returns
        -------
        dict

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 1,
        ...                           metrics=["feasible_pairs"])
        >>> r.to_dict()["metrics"]
        {'feasible_pairs': [3.0]}
        """
        def clean(a: np.ndarray) -> Any:
            return [clean(x) for x in a] if a.ndim else (
                float(a) if np.isfinite(a) else None)
        return {"seed": self.seed, "n": self.n, "input": self.input, "output": self.output,
                "dispersions": dict(self.dispersions),
                "parameters": {k: clean(v) for k, v in self.parameters.items()},
                "metrics": {k: clean(v) for k, v in self.metrics.items()},
                "status": self.status.tolist(), "messages": self.messages.tolist(),
                "done": self.done.tolist()}

    # -- files -----------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the result to ``path`` (a ``.npz`` archive that ``numpy.load`` reads).

        The same result gives the same bytes (no dates, fixed order); the write is atomic.

        Parameters
        ----------
        path : str or path-like

        Returns
        -------
        None

        Raises
        ------
        OSError
            If the file cannot be written.

        See Also
        --------
        load, monte_carlo

        Examples
        --------
        >>> import os, tempfile, segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 2,
        ...                           metrics=["feasible_pairs"])
        >>> path = os.path.join(tempfile.mkdtemp(), "campaign.npz")
        >>> r.save(path)
        >>> segrocket.MonteCarloResult.load(path).metrics["feasible_pairs"].tolist()
        [3.0, 3.0]
        """
        c = self._campaign
        fingerprint = _fingerprint(c, self.n) if c is not None else self._meta_fingerprint
        write_archive(path, self._meta(fingerprint), self._arrays())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> MonteCarloResult:
        """Read a result written by :meth:`save` (or by a campaign with ``path=``).

        Parameters
        ----------
        path : str or path-like

        Returns
        -------
        MonteCarloResult
            Without the model (:meth:`rerun` needs :func:`monte_carlo`); a partial
            campaign has ``done`` False for the samples not run.

        Raises
        ------
        DataError
            If the file is not a campaign file.

        See Also
        --------
        save

        Examples
        --------
        >>> import os, tempfile, segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 1,
        ...                           metrics=["stable"])
        >>> path = os.path.join(tempfile.mkdtemp(), "c.npz")
        >>> r.save(path)
        >>> segrocket.MonteCarloResult.load(path).outcomes()
        {'ok': 1}
        """
        meta, arrays = read_archive(path)
        result = cls(
            parameters={name: arrays[f"p:{name}"] for name, _ in meta["parameters"]},
            metrics={name: arrays[f"m:{name}"] for name, _ in meta["metrics"]},
            status=arrays["status"], messages=arrays["message"], done=arrays["done"],
            seed=int(meta["seed"]), input=meta["input"], output=meta["output"],
            dispersions=meta["dispersion_text"],
            nominal={k: np.asarray(v, dtype=float) for k, v in meta["nominal"].items()})
        object.__setattr__(result, "_meta_fingerprint", meta["fingerprint"])
        return result

    _meta_fingerprint = ""

    def _meta(self, fingerprint: str) -> dict[str, Any]:
        c = self._campaign
        return {"format": FORMAT, "fingerprint": fingerprint, "n": self.n, "seed": self.seed,
                "input": self.input, "output": self.output,
                "parameters": [[k, int(np.prod(v.shape[1:]))]
                               for k, v in self.parameters.items()],
                "metrics": [[k, int(np.prod(v.shape[1:]))] for k, v in self.metrics.items()],
                "dispersion_text": dict(self.dispersions),
                "dispersions": ({name: d.to_dict() for name, d, _ in c.draws}
                                if c is not None else {}),
                "nominal": {k: _json_numbers(v) for k, v in self.nominal.items()}}

    def _arrays(self) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {"done": self.done, "status": self.status,
                                      "message": self.messages}
        out |= {f"p:{k}": v for k, v in self.parameters.items()}
        out |= {f"m:{k}": v for k, v in self.metrics.items()}
        return out

    # -- display ----------------------------------------------------------------------------
    def _summary_rows(self) -> list[list[str]]:
        rows = [["metric", "finite", "min", "5 %", "median", "95 %", "max", "nominal"]]
        for name, values in self.metrics.items():
            if values.ndim != 1:
                rows.append([f"{name} ({values.shape[1]} per sample)", "", "", "", "", "",
                             "", ""])
                continue
            v = values[self.done]
            finite = v[np.isfinite(v)]
            cells = (["-"] * 5 if not finite.size else
                     [f"{x:.4g}" for x in (finite.min(), *np.quantile(finite, [0.05, 0.5, 0.95]),
                                           finite.max())])
            nominal = self.nominal.get(name)
            rows.append([name, f"{finite.size}/{v.size}", *cells,
                         f"{float(nominal[0]):.4g}" if nominal is not None and nominal.size
                         else "-"])
        return rows

    def summary(self) -> str:
        """Aligned text table of the scalar metrics (range, 5 %/50 %/95 % quantiles, the
        nominal vehicle), then the outcomes.

        Returns
        -------
        str

        Examples
        --------
        >>> import segrocket
        >>> r = segrocket.monte_carlo(segrocket.rocket_matrices(3), {}, 2,
        ...                           metrics=["feasible_pairs"])
        >>> print(r.summary().splitlines()[-1])
        outcomes: ok 2
        """
        outcomes = ", ".join(f"{k} {v}" for k, v in self.outcomes().items()) or "none yet"
        return (text_table(self._summary_rows(), "lrrrrrrr")
                + f"\noutcomes: {outcomes}")

    def _head(self) -> str:
        run = int(self.done.sum())
        done = f"{self.n} samples" if run == self.n else f"{run} of {self.n} samples run"
        spread = ", ".join(f"{k}: {v}" for k, v in self.dispersions.items()) or "no dispersion"
        if len(spread) > 300:
            spread = spread[:297] + "..."
        return (f"MonteCarloResult({done}, seed {self.seed}, pair ({self.input}, "
                f"{self.output}); {spread})")

    def __repr__(self) -> str:
        return f"{self._head()}\n{self.summary()}"

    def _repr_html_(self) -> str:
        outcomes = ", ".join(f"{k} {v}" for k, v in self.outcomes().items()) or "none yet"
        return html_table(self._summary_rows(), f"{self._head()}; outcomes: {outcomes} "
                                                f"(times in s, margins as defined by "
                                                f"ClosedLoop.margins)")


def _json_numbers(a: np.ndarray) -> Any:
    return [None if not np.isfinite(x) else float(x) for x in np.ravel(a)]


def _split_columns(flat: FloatArray, widths: Sequence[tuple[str, int]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    start = 0
    for name, width in widths:
        piece = flat[start:start + width]
        out[name] = float(piece[0]) if width == 1 else piece.copy()
        start += width
    return out


# -- building the campaign -----------------------------------------------------------------------
def _rocket_base(model: NumericRocket) -> tuple[int, dict[str, Any]]:
    """N and the rocket parameters expanded per segment, of a model of the paper's rocket."""
    n = model.n_segments
    params = dict(model.params)
    if model.coordinates != rocket_names(n)[0] or not {"m", "I", "h", "k", "T"} <= set(params):
        raise ArgumentTypeError(
            f"model must be a model of the segmented rocket (segrocket.rocket_matrices, "
            f"derive(N).numeric(), segmented_rocket(N).numeric()) whose parameters m, I, h, k, T "
            f"are known, got one with parameters {sorted(params)}; for another model pass a "
            f"callable building it from a parameter mapping")
    base: dict[str, Any] = {}
    for name, count in (("m", n), ("I", n), ("h", n), ("k", n - 1), ("s", n)):
        if name in params:
            base[name] = np.broadcast_to(np.asarray(params[name], dtype=float), (count,)).copy()
    base["T"] = np.asarray(float(params["T"]))
    return n, base


def _check_metrics(metrics: object) -> tuple[tuple[str, str | Callable[..., Any]], ...]:
    if isinstance(metrics, str):
        metrics = [metrics]
    if isinstance(metrics, Mapping):
        items = list(metrics.items())
    elif isinstance(metrics, Iterable):
        items = [(m, m) for m in metrics]
    else:
        raise ArgumentTypeError(f"metrics must be a sequence of metric names or a mapping of "
                                f"names to metric names or callables, got "
                                f"{type(metrics).__name__}")
    out: list[tuple[str, str | Callable[..., Any]]] = []
    for name, metric in items:
        if not isinstance(name, str) or not name:
            raise ArgumentTypeError(f"metric names must be non-empty strings, got {name!r}")
        if isinstance(metric, str):
            check_choice(f"metric {name!r}", metric, METRICS)
        elif not callable(metric):
            raise ArgumentTypeError(f"metric {name!r} must be one of {', '.join(METRICS)} or "
                                    f"a callable (rocket, params) -> float, got "
                                    f"{type(metric).__name__}")
        out.append((name, metric))
    if not out:
        raise OptionError("metrics must name at least one metric")
    if len({n for n, _ in out}) != len(out):
        raise OptionError(f"metrics has repeated names: {[n for n, _ in out]}")
    return tuple(out)


def _build(model: Any, dispersions: object, metrics: object, seed: object, input: Any,
           output: Any, design: str) -> tuple[_Campaign, dict[str, FloatArray]]:
    """The campaign, checked; and the nominal vehicle's metrics (which fix the widths)."""
    seed = integer("seed", seed, low=0)
    design = check_choice("design", design, ("nominal", "sample"))
    if not isinstance(dispersions, Mapping):
        raise ArgumentTypeError(f"dispersions must be a mapping of parameter names to "
                                f"distributions (segrocket.Normal, Uniform, LogNormal, Fixed), "
                                f"got {type(dispersions).__name__}")
    n_segments: int | None
    if isinstance(model, NumericRocket):
        n_segments, base = _rocket_base(model)
        allowed: tuple[str, ...] = (*_ROCKET_PARAMETERS, *LOOP_PARAMETERS)
    elif callable(model):
        n_segments, base, allowed = None, {}, ()
    else:
        raise ArgumentTypeError(f"model must be a NumericRocket or a callable building one "
                                f"from a parameter mapping, got {type(model).__name__}")
    checked = _check_metrics(metrics)
    nominal: dict[str, FloatArray | None] = {}
    for name, dist in dispersions.items():
        if not isinstance(name, str):
            raise ParameterError(f"dispersion names must be strings, got {name!r}")
        if not isinstance(dist, Distribution):
            raise ArgumentTypeError(f"dispersions[{name!r}] must be a distribution "
                                    f"(segrocket.Normal, Uniform, LogNormal or Fixed), got "
                                    f"{type(dist).__name__}")
        if allowed and name not in allowed:
            raise ParameterError(f"unknown parameter {name!r}: the dispersible parameters of "
                                 f"this model are {', '.join(allowed)}")
        if name in base:
            nominal[name] = base[name]
        elif name in ("sensor_delay", "actuator_lag"):
            nominal[name] = np.asarray(0.0)
        elif name == "s" and n_segments is not None:
            nominal[name] = np.ones(n_segments)
        else:
            nominal[name] = None  # a callable model's parameter, or the tuning (below)
    frozen_base = FrozenDict({k: (tuple(float(x) for x in v) if v.ndim else float(v))
                              for k, v in base.items()})

    def campaign(draws: Any = (), widths: Any = (), chain: Any = None) -> _Campaign:
        return _Campaign(model, n_segments, frozen_base, FrozenDict(nominal), tuple(draws),
                         checked, tuple(widths), input, output, design, chain, seed)

    # The nominal vehicle: every model parameter at its distribution's centre.
    def centre(name: str) -> FloatArray:
        value = np.asarray(dispersions[name].center(nominal[name]), dtype=float)
        known = nominal[name]
        if known is not None and value.shape != known.shape:
            try:
                value = np.array(np.broadcast_to(value, known.shape))
            except ValueError:
                raise ShapeError(f"dispersions[{name!r}] has numbers of shape {value.shape}; "
                                 f"the parameter has shape {known.shape}") from None
        return value

    centres = {name: centre(name) for name in nominal if name not in LOOP_PARAMETERS}
    nominal_rocket = _Sample(campaign(), centres).rocket
    nominal_chain = rocket_chain(nominal_rocket, input, output)
    tuning = wbc(nominal_chain)
    for name in ("omega", "k0"):
        if name in nominal:
            nominal[name] = np.asarray(float(getattr(tuning, name)))
    for name in nominal:
        if name in LOOP_PARAMETERS:
            centres[name] = centre(name)
    draws = [(name, dispersions[name], centres[name].shape) for name in nominal]
    probe = campaign(draws, chain=nominal_chain if design == "nominal" else None)
    vehicle = _Sample(probe, {name: centres[name] for name in nominal})
    n_out = nominal_rocket.n_segments
    widths = []
    nominal_metrics: dict[str, FloatArray] = {}
    for name, metric in checked:
        if isinstance(metric, str):
            width = _width(metric, n_out)
            try:
                value = np.asarray(_BUILTIN[metric](vehicle), dtype=float).ravel()
            except (_UnstableError, SegrocketError, np.linalg.LinAlgError):
                value = np.full(width, np.nan)
        else:
            value = np.asarray(metric(nominal_rocket, FrozenDict(vehicle.values)),
                               dtype=float).ravel()
            width = value.size
        widths.append(width)
        nominal_metrics[name] = value
    return _replace(probe, widths=tuple(widths)), nominal_metrics


def _replace(campaign: _Campaign, **changes: Any) -> _Campaign:
    from dataclasses import replace
    return replace(campaign, **changes)


def _fingerprint(campaign: _Campaign, n: int) -> str:
    """A hash of what determines the samples: model, dispersions, metrics, pair, seed, n."""
    def describe(obj: Any) -> str:
        return f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', repr(obj))}"
    model = campaign.model
    if isinstance(model, NumericRocket):
        digest = hashlib.sha256()
        for arr in (model.M, model.K, model.B, model.C):
            digest.update(np.ascontiguousarray(arr).tobytes())
        model_text = digest.hexdigest()
    else:
        model_text = describe(model)
    spec = {"model": model_text, "n": n, "seed": campaign.seed, "design": campaign.design,
            "input": str(campaign.input), "output": str(campaign.output),
            "dispersions": [[name, d.to_dict()] for name, d, _ in campaign.draws],
            "metrics": [[name, m if isinstance(m, str) else describe(m)]
                        for name, m in campaign.metrics]}
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


# -- running ---------------------------------------------------------------------------------------
def _chunks(todo: np.ndarray, size: int) -> Iterator[list[int]]:
    for start in range(0, todo.size, size):
        yield [int(i) for i in todo[start:start + size]]


def _is_dask_client(backend: object) -> bool:
    return type(backend).__module__.split(".")[0] == "distributed" and \
        hasattr(backend, "submit")


def _workers(backend: object) -> int:
    if backend is None:
        return 1
    if backend == "processes":
        return os.cpu_count() or 1
    return max(sum(backend.nthreads().values()), 1)  # type: ignore[attr-defined]


def _run_in_process(campaign: _Campaign, chunks: Iterator[list[int]],
                    accept: Callable[[Any], None]) -> None:
    for chunk in chunks:
        accept(_run_chunk(campaign, chunk))


def _run_processes(campaign: _Campaign, chunks: Iterator[list[int]],
                   accept: Callable[[Any], None], workers: int) -> None:
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                   initializer=_worker_setup)
    pending: set[Any] = set()
    try:
        for chunk in chunks:
            pending.add(executor.submit(_run_chunk, campaign, chunk))
            if len(pending) >= 2 * workers:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                accept(future.result())
                chunk = next(chunks, [])
                if chunk:
                    pending.add(executor.submit(_run_chunk, campaign, chunk))
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def _run_dask(campaign: _Campaign, chunks: Iterator[list[int]],
              accept: Callable[[Any], None], client: Any) -> None:
    from distributed import as_completed
    limit = 2 * _workers(client)
    futures = []
    for chunk in chunks:
        futures.append(client.submit(_run_chunk, campaign, chunk, pure=False))
        if len(futures) >= limit:
            break
    queue = as_completed(futures)  # type: ignore[no-untyped-call,unused-ignore]
    try:
        for future in queue:
            accept(future.result())
            future.release()
            chunk = next(chunks, [])
            if chunk:
                queue.add(  # type: ignore[no-untyped-call,unused-ignore]
                    client.submit(_run_chunk, campaign, chunk, pure=False))
    finally:
        for future in futures:
            future.cancel()


def monte_carlo(model: NumericRocket | Callable[[Mapping[str, Any]], NumericRocket],
                dispersions: Mapping[str, Distribution], n: int, *,
                metrics: Sequence[str] | Mapping[str, str | Callable[..., Any]] = (
                    "feasible_pairs", "settling_time", "delay_margin"),
                seed: int = 0, backend: Any = None, chunk: int | None = None,
                path: str | os.PathLike[str] | None = None, input: str = "delta",
                output: str = "alpha1", design: str = "nominal",
                progress: ProgressArg = None) -> MonteCarloResult:
    """Fly the nominal design over ``n`` dispersed vehicles: a Monte-Carlo campaign.

    Each sample draws the dispersed parameters from its own generator (the ``i``-th child
    of ``numpy.random.SeedSequence(seed)``), builds the vehicle, closes the loop of the
    pair ``(input, output)`` and evaluates the metrics. A sample whose vehicle or loop
    fails (no chain for the pair, an unstable loop, any :class:`SegrocketError`) is
    recorded with the error's class in :attr:`MonteCarloResult.status`; the campaign goes
    on. The results do not depend on the backend, the chunk size or the order of
    completion: the arrays are identical bit for bit.

    Parameters
    ----------
    model : NumericRocket or callable
        The nominal vehicle: a model of the segmented rocket
        (:func:`segrocket.rocket_matrices`, ``derive(N).numeric()``), whose parameters
        ``m, I, h, k, T`` (and ``s``) may be dispersed, per segment, through
        :func:`segrocket.rocket_matrices`; or a callable ``model(params) ->
        NumericRocket`` building a vehicle from a mapping of the dispersed values (floats,
        tuples for arrays), for models whose structure depends on the sample (it must be
        picklable for the parallel backends: a module-level function).
    dispersions : mapping of str to Distribution
        Parameter name -> :class:`segrocket.Normal`, :class:`segrocket.Uniform`,
        :class:`segrocket.LogNormal` or :class:`segrocket.Fixed`. Besides the model's
        parameters: the loop's ``sensor_delay`` [s] and ``actuator_lag`` [s] (nominal 0)
        and the tuning ``omega`` [rad/s], ``k0`` (nominal: the design's). A per-segment
        parameter gets independent draws per segment. The draws follow the mapping's order.
    n : int
        Number of samples, >= 1.
    metrics : sequence of str or mapping, default feasible pairs, settling time, delay margin
        Built-in names (:data:`METRICS`): ``"feasible_pairs"`` (how many single pairs of
        the sample pass Eq. 30/31), ``"masses"``, ``"springs"`` (the sample's own chain of
        the pair, Table 2), ``"settling_time"`` (2 % settling of the slowest attitude [s]),
        ``"overshoot"`` (the largest of the attitudes [%]), ``"gain_margin"``,
        ``"phase_margin"`` [deg] (:meth:`ClosedLoop.margins`), ``"delay_margin"`` (the
        added sensor delay that destabilises the flown loop [s]: the
        :meth:`ClosedLoop.delay_margin` of the loop without its sensor delay, less that
        delay; delays add, and this needs no Padé states),
        ``"critical_thrust"`` [N] (:func:`segrocket.critical_thrust`), ``"peak_actuator"``
        (the peak of the applied input over the unit step's samples, in its unit per rad),
        ``"stable"`` (1 or 0). A mapping names the columns: ``{"ts": "settling_time",
        "mine": f}`` with ``f(rocket, params) -> float or 1-D array`` (picklable for the
        parallel backends).
    seed : int, default 0
        Seed (>= 0) of the campaign's ``SeedSequence``.
    backend : None, "processes" or dask.distributed.Client, default None
        Where the samples run: in this process; a local process pool on every core
        (``os.cpu_count()``); or a Dask cluster (``pip install 'segrocket[dask]'``; a
        worker lost mid-campaign only delays its chunks, which the scheduler runs again).
        Chunks are submitted lazily, at most two per worker in flight.
    chunk : int, optional
        Samples per task (default: about 8 tasks per worker, at most 500 samples).
    path : str or path-like, optional
        A campaign file (``.npz``, see :meth:`MonteCarloResult.save`), written as the
        chunks complete (at most every 2 s, and when the run ends or is interrupted). If
        it exists, the campaign resumes: the samples it holds are kept, only the others
        run, and the finished file is the same, byte for byte, as an uninterrupted run's.
    input, output : str, default "delta", "alpha1"
        The pair of the loop metrics (a leading ``-`` negates the input), as for
        :func:`segrocket.simulate`.
    design : {"nominal", "sample"}, default "nominal"
        ``"nominal"``: the controller is designed once, on the nominal vehicle's chain,
        and flown on every sample (as :func:`segrocket.robustness_study`); ``"sample"``:
        each sample's own chain designs its controller.
    progress : bool or callable, optional
        ``True``: a progress bar (needs tqdm); a callable gets a message per chunk.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ArgumentTypeError
        A model, distribution or metric of the wrong kind.
    ParameterError
        An unknown parameter name, distribution numbers that do not fit the parameter.
    OptionError
        ``n``, ``chunk``, ``seed`` or ``backend`` invalid, an unknown metric, a file at
        ``path`` of another campaign, or a campaign too large for memory.
    SignConditionError, NameLookupError
        The nominal vehicle has no chain for the pair (``design="nominal"``).
    DataError
        The file at ``path`` is not a campaign file.

    See Also
    --------
    MonteCarloResult, segrocket.robustness_study, segrocket.simulate

    References
    ----------
    J. M. Hanson and B. B. Beard, "Applying Monte Carlo simulation to launch vehicle design
    and requirements analysis", NASA/TP-2010-216447 (2010): campaign sizing by order
    statistics and binomial confidence bounds.

    Examples
    --------
    >>> import segrocket
    >>> from segrocket import Uniform
    >>> result = segrocket.monte_carlo(
    ...     segrocket.rocket_matrices(3),
    ...     {"k": Uniform(rel=0.1), "T": Uniform(rel=0.05), "sensor_delay": Uniform(0, 0.005)},
    ...     4, metrics=["feasible_pairs", "stable"], seed=1)
    >>> result.outcomes(), result.parameters["k"].shape
    ({'ok': 4}, (4, 2))
    """
    count = integer("n", n, low=1)
    check_progress(progress)
    if backend is not None and backend != "processes" and not _is_dask_client(backend):
        raise OptionError(f"backend must be None, 'processes' or a dask.distributed.Client, "
                          f"got {backend!r}")
    workers = _workers(backend)
    size = (max(1, min(500, math.ceil(count / (8 * workers)))) if chunk is None
            else integer("chunk", chunk, low=1))
    campaign, nominal_metrics = _build(model, dispersions, metrics, seed, input, output, design)
    width_p = sum(int(np.prod(shape)) for _, _, shape in campaign.draws)
    check_work(f"monte_carlo(n = {count})",
               count * (8.0 * (width_p + sum(campaign.widths)) + 8 * _MESSAGE_LENGTH + 16),
               hint="split the campaign over several paths and seeds")

    params = np.full((count, width_p), np.nan)
    values = np.full((count, sum(campaign.widths)), np.nan)
    status = np.full(count, "", dtype=object)
    messages = np.full(count, "", dtype=object)
    done = np.zeros(count, dtype=bool)
    fingerprint = _fingerprint(campaign, count)
    if path is not None and Path(path).exists():
        meta, arrays = read_archive(path)
        if meta.get("fingerprint") != fingerprint:
            raise OptionError(f"path {os.fspath(path)!r} holds another campaign (different "
                              f"model, dispersions, metrics, pair, seed or n): remove it or "
                              f"choose another path")
        done[:] = arrays["done"]
        status[:] = arrays["status"]
        messages[:] = arrays["message"]
        params[:] = _columns([arrays[f"p:{k}"] for k, _, _ in campaign.draws], count)
        values[:] = _columns([arrays[f"m:{k}"] for k, _ in campaign.metrics], count)

    def result() -> MonteCarloResult:
        text = np.array(list(status), dtype=str) if count else np.array([], dtype=str)
        return MonteCarloResult(
            parameters=_split_matrix(params, [(k, shape) for k, _, shape in campaign.draws]),
            metrics=_split_matrix(values, [(k, () if w == 1 else (w,)) for (k, _), w in
                                           zip(campaign.metrics, campaign.widths,
                                               strict=True)]),
            status=text, messages=np.array(list(messages), dtype=str), done=done.copy(),
            seed=campaign.seed, input=str(campaign.input), output=str(campaign.output),
            dispersions={k: repr(d) for k, d, _ in campaign.draws}, nominal=nominal_metrics,
            _campaign=campaign)

    def save() -> None:
        if path is not None:
            current = result()
            write_archive(path, current._meta(fingerprint), current._arrays())

    todo = np.flatnonzero(~done)
    chunks = _chunks(todo, size)
    n_chunks = math.ceil(todo.size / size)
    last_save = time.perf_counter()
    with track(progress, "monte_carlo", n_chunks, unit="chunk") as bar:
        def accept(part: Any) -> None:
            nonlocal last_save
            idx, st, msg, p, m = part
            params[idx], values[idx] = p, m
            status[idx], messages[idx] = st, msg
            done[idx] = True
            bar.step(f"{int(done.sum())}/{count} samples")
            if path is not None and time.perf_counter() - last_save > _SAVE_EVERY:
                save()
                last_save = time.perf_counter()

        try:
            if backend is None:
                _run_in_process(campaign, chunks, accept)
            elif backend == "processes":
                _run_processes(campaign, chunks, accept, workers)
            else:
                _run_dask(campaign, chunks, accept, backend)
        finally:
            save()
    return result()


def _columns(blocks: Sequence[np.ndarray], count: int) -> FloatArray:
    if not blocks:
        return np.empty((count, 0))
    return np.column_stack([b.reshape(count, -1) for b in blocks])


def _split_matrix(matrix: FloatArray, shapes: Sequence[tuple[str, tuple[int, ...]]]
                  ) -> dict[str, FloatArray]:
    out: dict[str, FloatArray] = {}
    start = 0
    for name, shape in shapes:
        width = int(np.prod(shape))
        block = matrix[:, start:start + width]
        out[name] = block[:, 0].copy() if shape == () else block.copy()
        start += width
    return out
