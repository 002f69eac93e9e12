"""One-call closed-loop simulation of a rocket pair, and the robustness study."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, Protocol, overload

import numpy as np
import numpy.typing as npt

from .._errors import ArgumentTypeError, TuningError
from .._io import Tables
from .._progress import ProgressArg, track
from .._validation import (
    FloatArray,
    as_finite_vector,
    check_type,
    freeze,
    positive_number,
    real_number,
)
from ..core._rocket_chain import rocket_chain
from ..core._weights import BlendSpec
from ..model._engine import NonlinearMultibody
from ..model._numeric import NumericRocket
from ._closed_loop import ClosedLoop, check_sensor_delay, close_loop
from ._controller import wbc
from ._forced import ForcedResponse
from ._nonlinear_loop import (
    NonlinearPlant,
    _histories,
    nonlinear_forced_response,
    nonlinear_step_response,
)
from ._plant import chain_vectors, rocket_plant
from ._servo import Servo
from ._shaping import SmoothStep, check_shaping
from ._step import StepResponse, analyse, default_duration, step_response

__all__ = ["simulate", "RobustnessStudy", "robustness_study"]


def _servo_limits(rocket: NumericRocket, chain: Any, servo: Servo | None,
                  saturation: Mapping[str, float] | None,
                  rate_limit: Mapping[str, float] | None
                  ) -> tuple[Mapping[str, float] | None, Mapping[str, float] | None]:
    """``saturation`` and ``rate_limit`` with the servo's limits on every physical input of
    the loop's actuator (a TuningError where both give one for the same input)."""
    if servo is None:
        return saturation, rate_limit
    w, _, _ = chain_vectors(rocket, chain)
    used = [name for k, name in enumerate(rocket.inputs) if w[k]]
    merged = []
    for label, given, value in (("saturation", saturation, servo.position_limit),
                                ("rate_limit", rate_limit, servo.rate_limit)):
        if value is None:
            merged.append(given)
            continue
        both = sorted(set(given or {}) & set(used))
        if both:
            raise TuningError(f"{label} gives a limit for {', '.join(map(repr, both))}, and "
                              f"so does the actuator {servo!r}: give it once")
        merged.append({**(given or {}), **dict.fromkeys(used, value)})
    return merged[0], merged[1]


def _with_inputs(resp: StepResponse, rocket: NumericRocket, chain: Any) -> StepResponse:
    """The exact response with the physical input histories ``sign w_k f0`` too, named as
    those of the simulated loop (the signed input, or each driven input of ``rocket``, the
    model the loop drives)."""
    w, _, own = chain_vectors(rocket, chain)
    applied = float(chain.sign) * resp.actuators["f0"]
    return replace(resp, actuators={**_histories(rocket, chain, w, applied, own),
                                    **resp.actuators})


@overload
def simulate(rocket: NumericRocket, input: BlendSpec, output: BlendSpec, *,
             omega: float | None = ..., k0: float | None = ..., actuator_lag: float = ...,
             sensor_delay: float = ..., r: float = ..., t_end: float | None = ...,
             plant: NumericRocket | NonlinearPlant | None = ...,
             saturation: Mapping[str, float] | None = ...,
             rate_limit: Mapping[str, float] | None = ..., modes: int | None = ...,
             max_frequency: float | None = ..., actuator: Servo | None = ...,
             shaping: SmoothStep | None = ..., sample_rate: float | None = ...,
             reference: None = None, disturbances: None = None) -> StepResponse: ...
@overload
def simulate(rocket: NumericRocket, input: BlendSpec, output: BlendSpec, *,
             omega: float | None = ..., k0: float | None = ..., actuator_lag: float = ...,
             sensor_delay: float = ..., r: float = ..., t_end: float | None = ...,
             plant: NumericRocket | NonlinearPlant | None = ...,
             saturation: Mapping[str, float] | None = ...,
             rate_limit: Mapping[str, float] | None = ..., modes: int | None = ...,
             max_frequency: float | None = ..., actuator: Servo | None = ...,
             shaping: SmoothStep | None = ..., sample_rate: float | None = ...,
             reference: Any = ...,
             disturbances: Mapping[str, Any] | None = ...) -> StepResponse | ForcedResponse: ...
def simulate(rocket: NumericRocket, input: BlendSpec, output: BlendSpec, *,
             omega: float | None = None, k0: float | None = None, actuator_lag: float = 0.0,
             sensor_delay: float = 0.0, r: float = 1.0, t_end: float | None = None,
             plant: NumericRocket | NonlinearPlant | None = None,
             saturation: Mapping[str, float] | None = None,
             rate_limit: Mapping[str, float] | None = None, modes: int | None = None,
             max_frequency: float | None = None, actuator: Servo | None = None,
             shaping: SmoothStep | None = None, sample_rate: float | None = None,
             reference: Any = None,
             disturbances: Mapping[str, Any] | None = None) -> StepResponse | ForcedResponse:
    """WBC step response of the full rocket for one actuator/sensor pair (Fig. 4).

    The chain of ``(input, output)`` (:func:`rocket_chain`, on every mode of
    ``rocket`` or a reduced model of it) tunes the controller (:func:`wbc`,
    ``omega = sqrt(k1/m1)``, ``k0 = k1`` unless given); the loop is closed
    around the rocket, or the truth model ``plant``, in physical coordinates
    with the input sign of Eq. 31. Reported: every segment attitude and, on the
    design model, the chain positions ``x = P q``.

    With a nonlinear ``plant`` or actuator limits the same controller (designed on the
    linear ``rocket``) drives the plant in a numerical integration (DOP853, rtol 1e-9;
    :mod:`segrocket.wavecontrol._nonlinear_loop`): ``y`` is in the outputs' units (rad),
    ``final`` is the simulated end value and the settling times and overshoot are relative
    to ``r``; ``actuators`` holds the input histories.

    With a ``reference`` signal or ``disturbances`` the result is the
    :class:`ForcedResponse` to them on ``linspace(0, t_end, 2001)``, from rest: exact
    (:meth:`ClosedLoop.forced_response`, the signals linear between the samples) for the
    linear plant without limits, integrated as above (the functions evaluated at every
    step of the integrator) otherwise.

    Parameters
    ----------
    rocket : NumericRocket
        The linear model the controller is designed on (and the plant when ``plant`` is
        not given).
    input : str or mapping of str to float
        Actuator name; a leading ``-`` negates it (``"-f2"``). Or a blended
        actuator ``{"delta": 1.0, "f3": -0.2}`` (text ``"delta=1,f3=-0.2"``),
        see :func:`rocket_chain`.
    output : str or mapping of str to float
        Sensor name (``"alpha1"``, ...), or a blended sensor ``{"alpha1": 0.5,
        "alpha3": 0.5}`` (weights normalised to sum 1); the response then
        names the sensor ``"x1"``.
    omega, k0 : float, optional
        WBC tuning (default ``sqrt(k1/m1)`` and ``k1`` of the chain).
    actuator_lag : float, default 0
        First-order actuator time constant [s] (0: ideal).
    sensor_delay : float, default 0
        Pure sensor delay [s] (Padé cascade; 0: none, else at least
        1e-300 s). Linear plant without limits only.
    r : float, default 1
        Step of the reference [rad].
    t_end : float, optional
        Simulated time [s] (default: from the slowest closed-loop mode of the linear loop).
        A simulated loop is integrated over at most 20 000 periods
        of its fastest closed-loop mode.
    plant : NumericRocket, NonlinearNumericRocket or NonlinearMultibody, optional
        The truth model to close the loop around, default the linear ``rocket``. A linear
        model of the same vehicle with any number of segments (or damping, or other
        numbers): the design's actuator and sensor move to it by station (see
        :func:`rocket_plant`), and the response is exact as for the design model (with
        limits it is integrated as the design model is: a fine model's fast modes make
        that slow, see the work bound under ``t_end``). Or a
        nonlinear plant: the
        Kane rocket (:func:`derive_nonlinear`, ``.numeric(params)``) or any description's
        :meth:`Multibody.nonlinear` (slosh masses, trees of bodies, torques). Its
        coordinates and inputs are the design model's, by name and in order (e.g.
        ``rocket = description.numeric()``, ``plant = description.nonlinear()``; the
        plant may differ in its numbers, to test robustness), or it is the
        :meth:`Multibody.nonlinear` of another segmented model of the vehicle, which
        the design drives and reads by station as a linear truth model. The outputs
        reported are the plant's sensors ``C q`` at its state (the design model's
        when they share coordinates); ``saturation`` and ``rate_limit`` name the plant's
        inputs.
    saturation : mapping of str to float, optional
        Magnitude limits of the physical inputs, e.g. ``{"delta": 0.1}`` (rad) or
        ``{"f3": 2e5}`` (N). For a blend, each input's limit bounds the command by
        ``limit / |weight|``.
    rate_limit : mapping of str to float, optional
        Rate limits of the inputs [units/s]; needs an actuator with dynamics
        (``actuator_lag > 0`` or ``actuator``).
    modes, max_frequency : optional
        Design on a reduced model: the rigid mode and the first ``modes`` elastic modes,
        or those up to ``max_frequency`` [rad/s] (see :func:`rocket_chain`).
    actuator : Servo, optional
        The actuator model instead of ``actuator_lag`` (see :func:`close_loop`):
        a second-order gimbal servo, or a first-order lag. Its
        ``position_limit`` and ``rate_limit`` bound every physical input of the
        loop's actuator (as ``saturation`` and ``rate_limit`` would; not both
        for the same input) in the time-stepped loop.
    shaping : SmoothStep, optional
        A smooth step of the reference instead of the paper's step (exact linear
        response only; see :func:`step_response`). For a nonlinear or limited loop give
        the shaped step as a signal, ``reference=lambda t: r * shape.value(t)``.
    sample_rate : float, optional
        [Hz] A digital controller (:func:`close_loop`): discretised exactly at this
        rate, its command held (zero-order hold) from one sample after it is
        computed; the exact linear step response is then that of the sampled loop
        (:func:`step_response`). With limits or a nonlinear plant the plant and
        actuator are integrated one sample interval at a time under the held
        command, the controller updated at the samples. Not with reference or
        disturbance signals (a TuningError).
    reference : float or callable, optional
        A reference signal instead of the step ``r`` (then leave ``r`` at 1): a
        number (a step) or a function of t [s] returning a number.
    disturbances : mapping of str to float or callable, optional
        Disturbance signals (numbers or functions of t) by the names of
        :attr:`ClosedLoop.disturbance_names` of the loop around the plant: ``"u"`` at
        the actuator command (limited with it), a rocket input (``"f2"``; the loop's
        own actuator at its command) or a torque ``"torque_alpha3"`` [N m] on that
        body (in the nonlinear plant the generalised force ``C_j^T tau``, exact since
        its attitudes are ``C q``).

    Returns
    -------
    StepResponse or ForcedResponse
        A :class:`ForcedResponse` when ``reference`` or ``disturbances`` is given.

    Raises
    ------
    SignConditionError
        If the pair has no equivalent chain (names the modes).
    NameLookupError, TuningError
        Unknown names; bad tuning, lag, delay, limits or duration (a simulated loop longer
        than its work bound is refused before it starts); a step ``r`` whose responses
        overflow; a failed integration.
    ArgumentTypeError, ShapeError
        ``rocket`` or ``plant`` of the wrong kind, or a plant whose coordinates or inputs
        are not the design model's (the message names both).

    See Also
    --------
    rocket_chain, wbc, close_loop, step_response, derive_nonlinear, Multibody.nonlinear

    References
    ----------
    Fig. 4 and Section 5 of the paper; O'Connor and Fumagalli (2009) for WBC on
    nonlinear plants.

    Examples
    --------
    >>> from segrocket import derive, derive_nonlinear, simulate
    >>> vega = derive(3).numeric()
    >>> resp = simulate(vega, "delta", "alpha1")
    >>> resp.stable, resp.at_rest, round(resp.final["alpha3"], 9)
    (True, True, 1.0)
    >>> big = simulate(vega, "delta", "alpha1", r=0.5, plant=derive_nonlinear(3).numeric(),
    ...                saturation={"delta": 0.1}, t_end=30.0)
    >>> bool(abs(big.actuators["delta"]).max() <= 0.1)
    True

    A design on the rigid mode and two elastic modes of a 10-segment model, flown on
    a damped 40-segment model of the same 30 m vehicle:

    >>> from segrocket import beam_parameters, rocket_matrices
    >>> beam = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}
    >>> design = rocket_matrices(10, beam_parameters(10, **beam))
    >>> truth = rocket_matrices(40, {**beam_parameters(40, **beam), "zeta": 0.005})
    >>> resp = simulate(design, "delta", "alpha1", modes=2, plant=truth)
    >>> resp.stable, len(resp.y), round(resp.final["alpha40"], 9)
    (True, 40, 1.0)

    A description flown nonlinearly (here with a slosh pendulum), designed on its own
    linear model:

    >>> from segrocket import rocket_with_slosh
    >>> wet = rocket_with_slosh(3, tanks=[{"segment": 1, "mass": 5e3, "at": 2.0,
    ...                                    "length": 1.2}])
    >>> resp = simulate(wet.numeric(), "delta", "alpha1", r=1e-3, plant=wet.nonlinear(),
    ...                 t_end=5.0)
    >>> resp.plant, resp.y["alpha1"].shape
    ('nonlinear', (2001,))

    A torque pulse [N m] on the top segment of the nonlinear rocket, whose rotation the
    loop stops at an offset [mrad]:

    >>> import numpy as np
    >>> pulse = lambda t: np.interp(t, [0.0, 0.5, 1.0], [1e4, 1e4, 0.0])
    >>> gust = simulate(vega, "delta", "alpha1", plant=derive_nonlinear(3).numeric(),
    ...                 disturbances={"torque_alpha3": pulse}, t_end=5.0)
    >>> gust.plant, list(gust.inputs), round(gust.final["alpha3"] * 1e3, 3)
    ('nonlinear', ['torque_alpha3'], 0.404)
    """
    check_type("rocket", rocket, NumericRocket, " (see SymbolicRocket.numeric)")
    check_sensor_delay(sensor_delay)
    limited = (saturation is not None or rate_limit is not None
               or getattr(actuator, "position_limit", None) is not None
               or getattr(actuator, "rate_limit", None) is not None)
    if check_shaping(shaping) is not None and (
            reference is not None or disturbances is not None or limited
            or not (plant is None or isinstance(plant, NumericRocket))):
        raise TuningError("shaping shapes the step of the exact linear response; for signals, "
                          "limits or a nonlinear plant give the shaped step as a signal, "
                          "reference=lambda t: r * shaping.value(t)")
    chain = rocket_chain(rocket, input, output, modes=modes, max_frequency=max_frequency)
    controller = wbc(chain, omega=omega, k0=k0)
    linear_truth = isinstance(plant, NumericRocket)
    loop = close_loop(rocket_plant(plant if isinstance(plant, NumericRocket) else rocket,
                                   chain), controller, actuator_lag=actuator_lag,
                      sensor_delay=sensor_delay, actuator=actuator, sample_rate=sample_rate)
    if loop.sample_rate is not None and (reference is not None or disturbances is not None):
        raise TuningError("sample_rate: the sampled loop is simulated for a step of r (its "
                          "exact linear response, or integrated with limits or a nonlinear "
                          "plant); reference and disturbance signals take the continuous "
                          "controller: leave sample_rate at None for them")
    saturation, rate_limit = _servo_limits(rocket, chain, loop.servo, saturation,
                                           rate_limit)
    if reference is not None or disturbances is not None:
        return _forced(loop, rocket, chain, controller, plant, r, t_end, saturation,
                       rate_limit, reference, disturbances)
    if (plant is None or linear_truth) and saturation is None and rate_limit is None:
        return _with_inputs(step_response(loop, r, t_end=t_end, shaping=shaping),
                            plant if isinstance(plant, NumericRocket) else rocket, chain)
    r = real_number("r", r, error=TuningError)
    if r == 0:
        raise TuningError("r must be a non-zero step, got 0.0")
    if loop.sensor_delay:
        raise TuningError("sensor_delay is supported for the exact linear response only; "
                          "simulate the nonlinear or saturated loop without it")
    duration = default_duration(loop) if t_end is None else positive_number(
        "t_end", t_end, error=TuningError, unit="s")
    _check_work(loop, duration)
    if isinstance(plant, NumericRocket):
        # a linear truth model with limits: integrated as the linear plant it is, read and
        # driven by station (the loop above was closed around it)
        rocket, plant = plant, None
    if isinstance(plant, NonlinearMultibody) and plant.coordinates != rocket.coordinates:
        # another model of the vehicle: the loop reads and drives it by station, through
        # the names and rows of its own linear model
        rocket = plant.model.numeric()
        _check_work(close_loop(rocket_plant(rocket, chain), controller,
                               actuator_lag=actuator_lag, actuator=actuator,
                               sample_rate=sample_rate), duration)
    return nonlinear_step_response(rocket, chain, controller, plant, r=r, saturation=saturation,
                                   rate_limit=rate_limit, actuator_lag=loop.actuator_lag,
                                   t_end=duration, servo=loop._second_order,
                                   sample_rate=loop.sample_rate)


def _forced(loop: ClosedLoop, rocket: NumericRocket, chain: Any, controller: Any,
            plant: NumericRocket | NonlinearPlant | None, r: object, t_end: float | None,
            saturation: Mapping[str, float] | None, rate_limit: Mapping[str, float] | None,
            reference: object, disturbances: object) -> ForcedResponse:
    """:func:`simulate` with signals: the exact linear response, or the integrated loop."""
    from ._forced import simulated_signals
    if real_number("r", r, error=TuningError) != 1.0:
        raise TuningError(f"give either the step r (here {r!r}) or a reference signal or "
                          f"disturbances, not both: leave r at 1 and give "
                          f"reference={r!r} for the step")
    duration = default_duration(loop) if t_end is None else positive_number(
        "t_end", t_end, error=TuningError, unit="s")
    grid = np.linspace(0.0, duration, 2001)
    if isinstance(plant, NumericRocket) or (plant is None and saturation is None
                                            and rate_limit is None):
        signals = simulated_signals(loop, reference, disturbances, len(rocket.inputs), grid)
        on_grid = signals.on_grid(grid)
        return loop.forced_response(
            grid, reference=on_grid.get("r"),
            disturbances={k: v for k, v in on_grid.items() if k != "r"} or None)
    if loop.sensor_delay:
        raise TuningError("sensor_delay is supported for the exact linear response only; "
                          "simulate the nonlinear or saturated loop without it")
    _check_work(loop, duration)
    if isinstance(plant, NonlinearMultibody) and plant.coordinates != rocket.coordinates:
        # another model of the vehicle (as for the step): its own linear model names the
        # inputs and attitudes the signals act on
        rocket = plant.model.numeric()
        loop = close_loop(rocket_plant(rocket, chain), controller,
                          actuator_lag=loop.actuator_lag, actuator=loop.servo)
        _check_work(loop, duration)
    signals = simulated_signals(loop, reference, disturbances, len(rocket.inputs), grid)
    return nonlinear_forced_response(rocket, chain, controller, plant, signals=signals,
                                     saturation=saturation, rate_limit=rate_limit,
                                     actuator_lag=loop.actuator_lag, t_end=duration,
                                     servo=loop._second_order)


#: The simulated (integrated) loop runs for at most this many periods of its fastest
#: closed-loop mode (an explicit integrator takes at least one step per ~1/|lambda|).
_MAX_SIMULATED_PERIODS = 20_000
def _check_work(loop: Any, t_end: float) -> None:
    """Refuse an integration longer than ``_MAX_SIMULATED_PERIODS`` periods of the
    fastest closed-loop mode of the linear loop (actuator lag included), before it starts."""
    # (a sampled loop's continuous counterpart: the plant's modes set the integrator's steps)
    lam = (np.linalg.eigvals(loop.A) if loop.sample_rate is not None
           else analyse(loop, 1.0).eigenvalues)
    fastest = float(np.abs(lam).max()) if lam.size else 0.0
    periods = t_end * fastest / (2 * np.pi)
    if periods > _MAX_SIMULATED_PERIODS:
        raise TuningError(
            f"t_end = {t_end:g} s spans {periods:.3g} periods of the fastest closed-loop mode "
            f"({2 * np.pi / fastest:.3g} s); a simulated (nonlinear or saturated) loop is "
            f"integrated over at most {_MAX_SIMULATED_PERIODS} of them: give t_end <= "
            f"{_MAX_SIMULATED_PERIODS * 2 * np.pi / fastest:.4g} s")


@dataclass(frozen=True, eq=False)
class RobustnessStudy(Tables):
    """Settling times of the sensor output and of the far segment.

    Made by :func:`robustness_study`.

    Attributes
    ----------
    input, output : str
        The pair (input with its sign).
    far : str
        The output farthest from the sensor.
    delays : ndarray, shape (n_d,)
        Sensor delays [s].
    delay_sensor, delay_far : ndarray, shape (n_d,)
        2 % settling times [s] of the sensor output and the far output.
    stiffness_errors : ndarray, shape (n_k,)
        Relative errors of every plant spring (e.g. -0.3..0.3).
    stiffness_sensor, stiffness_far : ndarray, shape (n_k,)
        Settling times [s]; ``inf`` marks a response that does not settle
        (or an unstable loop).

    Examples
    --------
    >>> from segrocket import derive, robustness_study
    >>> study = robustness_study(derive(3), "-f3", "alpha3", delays=[0.0],
    ...                          stiffness_errors=[-0.2, 0.2])
    >>> study.to_dict()["far"], len(study.stiffness_far)
    ('alpha1', 2)
    """

    input: str
    output: str
    far: str
    delays: FloatArray
    delay_sensor: FloatArray
    delay_far: FloatArray
    stiffness_errors: FloatArray
    stiffness_sensor: FloatArray
    stiffness_far: FloatArray

    def __post_init__(self) -> None:
        freeze(self, arrays=("delays", "delay_sensor", "delay_far", "stiffness_errors",
                             "stiffness_sensor", "stiffness_far"))

    def __repr__(self) -> str:
        def span(a: FloatArray) -> str:
            finite = a[np.isfinite(a)]
            return (f"{finite.min():.3g} .. {finite.max():.3g} s" if finite.size else "-") + (
                f", {int(np.sum(~np.isfinite(a)))} not settling" if finite.size < a.size else "")
        return (f"RobustnessStudy(({self.input}, {self.output}), far output {self.far})\n"
                f"  {self.delays.size} sensor delays {_range(self.delays * 1e3, 'ms')}: "
                f"settling {span(self.delay_sensor)} ({self.output}), "
                f"{span(self.delay_far)} ({self.far})\n"
                f"  {self.stiffness_errors.size} stiffness errors "
                f"{_range(self.stiffness_errors * 100, '%')}: settling "
                f"{span(self.stiffness_sensor)} ({self.output}), {span(self.stiffness_far)} "
                f"({self.far})")

    def _repr_html_(self) -> str:
        from .._display import html_table

        def cell(v: float) -> str:
            return f"{v:.4g}" if np.isfinite(v) else "does not settle"
        rows: list[list[object]] = [["perturbation", f"settling of {self.output} [s]",
                                     f"settling of {self.far} [s]"]]
        rows += [[f"sensor delay {d * 1e3:.3g} ms", cell(a), cell(b)]
                 for d, a, b in zip(self.delays, self.delay_sensor, self.delay_far, strict=True)]
        rows += [[f"plant stiffness {e:+.0%}", cell(a), cell(b)] for e, a, b in
                 zip(self.stiffness_errors, self.stiffness_sensor, self.stiffness_far,
                     strict=True)]
        return html_table(rows, f"RobustnessStudy of WBC for ({self.input}, {self.output}): "
                                f"2 % settling times, controller tuned nominally")

    def to_pandas(self) -> Any:
        """One row per perturbation: ``perturbation`` (``"delay"`` [s] or
        ``"stiffness_error"`` [relative]), ``value`` and the settling times [s] of the
        sensor and of the far output.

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
        >>> study = segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1",
        ...                                    delays=[0.0], stiffness_errors=[0.1])
        >>> study.to_pandas()["perturbation"].tolist()
        ['delay', 'stiffness_error']
        """
        from .._io import robustness_frame
        return robustness_frame(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``None`` for ``inf``)."""
        def clean(a: FloatArray) -> list[float | None]:
            return [None if not np.isfinite(v) else float(v) for v in a]
        return {"input": self.input, "output": self.output, "far": self.far,
                "delays": clean(self.delays), "delay_sensor": clean(self.delay_sensor),
                "delay_far": clean(self.delay_far),
                "stiffness_errors": clean(self.stiffness_errors),
                "stiffness_sensor": clean(self.stiffness_sensor),
                "stiffness_far": clean(self.stiffness_far)}


def _range(values: FloatArray, unit: str) -> str:
    return f"{values.min():.3g} .. {values.max():.3g} {unit}" if values.size else "(none)"


def _far_output(outputs: tuple[str, ...], sensor: str) -> str:
    i = outputs.index(sensor)
    distance = [abs(j - i) for j in range(len(outputs))]
    best = max(distance)
    return outputs[max(j for j, d in enumerate(distance) if d == best)]


class _Model(Protocol):
    def numeric(self, params: Any = None) -> NumericRocket: ...


def robustness_study(model: _Model, input: BlendSpec, output: BlendSpec, *,
                     params: Mapping[str, Any] | None = None,
                     delays: npt.ArrayLike | None = None,
                     stiffness_errors: npt.ArrayLike | None = None,
                     progress: ProgressArg = None) -> RobustnessStudy:
    """Settling time vs sensor delay and vs joint-stiffness error (controller tuned nominally).

    Parameters
    ----------
    model : SymbolicRocket
        Anything with ``numeric(params)`` returning a :class:`NumericRocket`.
    input, output : str or mapping of str to float
        A feasible pair, e.g. ``"delta"``, ``"alpha1"``, or a blend (see
        :func:`rocket_chain`; a blended sensor is reported as ``"x1"``).
    params : mapping, optional
        Nominal parameters (default Vega).
    delays : array_like, optional
        Sensor delays [s], default ``0 .. 0.2`` in 11 steps.
    stiffness_errors : array_like, optional
        Relative errors of every spring of the *plant*, default ``-0.3 .. 0.3``
        in 13 steps; the controller keeps the nominal tuning.
    progress : bool or callable, optional
        ``True``: a progress bar on a terminal (needs tqdm). A callable is
        called with a message per simulation. The messages are also logged
        (logger ``"segrocket"``, level INFO).

    Returns
    -------
    RobustnessStudy

    Raises
    ------
    ArgumentTypeError
        If ``model`` has no ``numeric`` method (pass the SymbolicRocket,
        not a NumericRocket), or ``progress`` is neither a bool nor a callable.
    TuningError
        Negative or non-finite delays.
    SignConditionError, NameLookupError
        As for :func:`rocket_chain`.

    See Also
    --------
    simulate, segrocket.plotting.plot_robustness

    Examples
    --------
    >>> from segrocket import derive, robustness_study
    >>> study = robustness_study(derive(3), "delta", "alpha1", delays=[0.0, 0.004],
    ...                          stiffness_errors=[0.0])
    >>> study.far, bool(study.delay_sensor[1] > study.delay_sensor[0])
    ('alpha3', True)
    """
    if not callable(getattr(model, "numeric", None)) or isinstance(model, NumericRocket):
        raise ArgumentTypeError(
            f"model must be a SymbolicRocket (anything with numeric(params)), got "
            f"{type(model).__name__}; pass derive(N), not derive(N).numeric()")
    params = dict(params or {})
    nominal = model.numeric(params)
    chain = rocket_chain(nominal, input, output)
    controller = wbc(chain)
    sensor = chain.output if len(chain.output_weights) == 1 else "x1"
    heaviest = max(chain.output_weights, key=lambda y: abs(chain.output_weights[y]))
    far = _far_output(nominal.outputs, heaviest)
    delay_grid = (np.linspace(0.0, 0.2, 11) if delays is None
                  else as_finite_vector("delays", delays))
    if np.any(delay_grid < 0):
        raise TuningError(f"delays must be >= 0 [s], got {delay_grid.tolist()}")
    errors = (np.linspace(-0.3, 0.3, 13) if stiffness_errors is None
              else as_finite_vector("stiffness_errors", stiffness_errors))
    if np.any(errors <= -1):
        raise TuningError(f"stiffness_errors must be > -1 (a positive plant stiffness), got "
                          f"{errors.tolist()}")
    ds: list[float] = []
    df: list[float] = []
    ss: list[float] = []
    sf: list[float] = []
    with track(progress, "robustness study", len(delay_grid) + len(errors),
               unit="run") as bar:
        for d in delay_grid:
            bar.step(f"sensor delay {d:.3g} s")
            resp = step_response(close_loop(rocket_plant(nominal, chain), controller,
                                            sensor_delay=d))
            ds.append(resp.settling_time[sensor])
            df.append(resp.settling_time[far])
        k_nominal = nominal.params["k"]
        for eps in errors:
            bar.step(f"stiffness error {eps:+.0%}")
            k = (tuple(v * (1 + eps) for v in k_nominal) if isinstance(k_nominal, tuple)
                 else k_nominal * (1 + eps))
            plant_rocket = model.numeric({**nominal.params, "k": k})
            try:
                resp = step_response(close_loop(rocket_plant(plant_rocket, chain), controller))
                ss.append(resp.settling_time[sensor])
                sf.append(resp.settling_time[far])
            except np.linalg.LinAlgError:  # pragma: no cover - defensive
                ss.append(np.inf)
                sf.append(np.inf)
    return RobustnessStudy(chain.signed_input, sensor, far, delay_grid, np.array(ds), np.array(df),
                           errors, np.array(ss), np.array(sf))
