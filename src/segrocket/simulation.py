"""One-call closed-loop simulation of a rocket pair, and the robustness study."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain import rocket_chain
from .closed_loop import close_loop, rocket_plant
from .numeric_rocket import NumericRocket
from .step import StepResponse, step_response
from .controller import wbc

__all__ = ["simulate", "RobustnessStudy", "robustness_study"]


def simulate(rocket: NumericRocket, input: str, output: str, *, omega=None, k0=None,
             actuator_lag=0.0, sensor_delay=0.0, r=1.0, t_end=None) -> StepResponse:
    """WBC step response of the full rocket for one actuator/sensor pair (Fig. 4).

    The chain of ``(input, output)`` (:func:`rocket_chain`) tunes the
    controller (:func:`wbc`, ``omega = sqrt(k1/m1)``, ``k0 = k1`` unless
    given); the loop is closed around the rocket in physical coordinates with
    the input sign of Eq. 31. Reported: every segment attitude and the chain
    positions ``x = P q``.

    Raises
    ------
    SignConditionError
        If the pair has no equivalent chain (names the modes).
    NameLookupError, TuningError
        Unknown names; bad tuning, lag or delay.

    Examples
    --------
    >>> from segrocket import derive, simulate
    >>> resp = simulate(derive(3).numeric(), "delta", "alpha1")
    >>> resp.stable, resp.at_rest, round(resp.final["alpha3"], 9)
    (True, True, 1.0)
    """
    chain = rocket_chain(rocket, input, output)
    controller = wbc(chain, omega=omega, k0=k0)
    loop = close_loop(rocket_plant(rocket, chain), controller, actuator_lag=actuator_lag,
                      sensor_delay=sensor_delay)
    return step_response(loop, r, t_end=t_end)


@dataclass(frozen=True)
class RobustnessStudy:
    """Settling times of the sensor output and of the far segment.

    ``delays`` [s] with ``delay_sensor``/``delay_far`` [s]; ``stiffness_errors``
    (relative, e.g. -0.3..0.3) with ``stiffness_sensor``/``stiffness_far`` [s];
    ``inf`` marks a response that does not settle (or an unstable loop).
    """

    input: str
    output: str
    far: str
    delays: np.ndarray
    delay_sensor: np.ndarray
    delay_far: np.ndarray
    stiffness_errors: np.ndarray
    stiffness_sensor: np.ndarray
    stiffness_far: np.ndarray

    def to_dict(self):
        clean = lambda a: [None if not np.isfinite(v) else float(v) for v in a]  # noqa: E731
        return {"input": self.input, "output": self.output, "far": self.far,
                "delays": clean(self.delays), "delay_sensor": clean(self.delay_sensor),
                "delay_far": clean(self.delay_far), "stiffness_errors": clean(self.stiffness_errors),
                "stiffness_sensor": clean(self.stiffness_sensor),
                "stiffness_far": clean(self.stiffness_far)}


def _far_output(outputs, sensor):
    i = outputs.index(sensor)
    distance = [abs(j - i) for j in range(len(outputs))]
    best = max(distance)
    return outputs[max(j for j, d in enumerate(distance) if d == best)]


def robustness_study(model, input, output, *, params=None, delays=None, stiffness_errors=None,
                     progress=None) -> RobustnessStudy:
    """Settling time vs sensor delay and vs joint-stiffness error (controller tuned nominally).

    Parameters
    ----------
    model : SymbolicRocket
        Anything with ``numeric(params)`` returning a :class:`NumericRocket`.
    input, output : str
        A feasible pair, e.g. ``"delta"``, ``"alpha1"``.
    params : mapping, optional
        Nominal parameters (default Vega).
    delays : array_like, optional
        Sensor delays [s], default ``0 .. 0.2`` in 11 steps.
    stiffness_errors : array_like, optional
        Relative errors of every spring of the *plant*, default ``-0.3 .. 0.3``
        in 13 steps; the controller keeps the nominal tuning.
    progress : callable, optional
        Called with a message per simulation.
    """
    params = dict(params or {})
    nominal = model.numeric(params)
    chain = rocket_chain(nominal, input, output)
    controller = wbc(chain)
    far = _far_output(nominal.outputs, chain.output)
    delays = np.linspace(0.0, 0.2, 11) if delays is None else np.asarray(delays, dtype=float)
    errors = (np.linspace(-0.3, 0.3, 13) if stiffness_errors is None
              else np.asarray(stiffness_errors, dtype=float))
    ds, df, ss, sf = [], [], [], []
    for d in delays:
        if progress:
            progress(f"sensor delay {d:.3g} s")
        resp = step_response(close_loop(rocket_plant(nominal, chain), controller, sensor_delay=d))
        ds.append(resp.settling_time[chain.output])
        df.append(resp.settling_time[far])
    k_nominal = nominal.params["k"]
    for eps in errors:
        if progress:
            progress(f"stiffness error {eps:+.0%}")
        k = (tuple(v * (1 + eps) for v in k_nominal) if isinstance(k_nominal, tuple)
             else k_nominal * (1 + eps))
        plant_rocket = model.numeric({**nominal.params, "k": k})
        try:
            resp = step_response(close_loop(rocket_plant(plant_rocket, chain), controller))
            ss.append(resp.settling_time[chain.output])
            sf.append(resp.settling_time[far])
        except np.linalg.LinAlgError:  # pragma: no cover - defensive
            ss.append(np.inf)
            sf.append(np.inf)
    signed = f"-{chain.input}" if chain.sign < 0 else chain.input
    return RobustnessStudy(signed, chain.output, far, delays, np.array(ds), np.array(df), errors,
                           np.array(ss), np.array(sf))
