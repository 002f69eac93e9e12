"""The actuator model of a loop: a gimbal servo (second order) or a thruster lag (first order).

A :class:`Servo` turns the commanded chain force ``f_r`` into the applied ``f0``:

* second order (``damping`` given): ``f0'' + 2 zeta w f0' + w^2 f0 = w^2 f_r``, the usual
  model of a position-controlled gimbal actuator of bandwidth ``w`` and damping ratio
  ``zeta``;
* first order (``damping=None``): ``f0' = w (f_r - f0)``, a lag of time constant ``1 / w``
  (the ``actuator_lag`` of :func:`segrocket.close_loop`).

Both have unit DC gain. The linear loop uses the model as it is; the limits
(``position_limit`` on the physical input, ``rate_limit`` on its rate) act only in the
time-stepped loop of :func:`segrocket.simulate`, where the command is clipped at the position
limit and the servo's velocity at the rate limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import TuningError
from .._validation import FloatArray, positive_number

__all__ = ["Servo"]


@dataclass(frozen=True)
class Servo:
    """A gimbal servo (second order) or thruster lag (first order) as a loop's actuator.

    Parameters
    ----------
    bandwidth : float
        Natural frequency ``w`` [rad/s] (second order) or the inverse time
        constant ``1 / tau`` [rad/s] (first order); > 0.
    damping : float or None
        Damping ratio ``zeta`` > 0 of the second-order servo; ``None`` for the
        first-order lag.
    position_limit : float, optional
        Largest ``|u|`` of the physical input (its units, e.g. rad for the
        gimbal ``delta``), applied to every input of the loop's actuator (each
        blended input); only in the time-stepped loop of :func:`segrocket.simulate`.
    rate_limit : float, optional
        Largest ``|du/dt|`` [units/s], likewise.

    Attributes
    ----------
    bandwidth, damping, position_limit, rate_limit
        The parameters, validated.
    order : int
        2 for the servo, 1 for the lag.
    lag : float
        ``1 / bandwidth`` [s] for the lag, 0 for the servo.
    poles : tuple of complex
        The poles of ``f0 / f_r`` [rad/s].

    Raises
    ------
    TuningError
        A bandwidth, damping or limit that is not a positive finite number.

    See Also
    --------
    segrocket.close_loop, segrocket.simulate

    References
    ----------
    G. F. Franklin, J. D. Powell and A. Emami-Naeini, *Feedback Control of Dynamic
    Systems*, Pearson, ch. 3 (the second-order system ``w^2 / (s^2 + 2 zeta w s + w^2)``);
    the thrust vector control actuator as such a model: B. Wie, *Space Vehicle Dynamics
    and Control*, 2nd ed., AIAA (2008), the launch-vehicle TVC chapter.

    Examples
    --------
    >>> from segrocket import Servo
    >>> servo = Servo(50.0, 0.7, position_limit=0.1, rate_limit=0.5)
    >>> servo.order, [round(complex(p).real, 6) for p in servo.poles]
    (2, [-35.0, -35.0])
    >>> abs(servo.response(0.0)), Servo(20.0, None).order   # unit DC gain; a lag
    (1.0, 1)
    """

    bandwidth: float
    damping: float | None
    position_limit: float | None = None
    rate_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "bandwidth", positive_number(
            "Servo bandwidth", self.bandwidth, error=TuningError, unit="rad/s"))
        if self.damping is not None:
            object.__setattr__(self, "damping", positive_number(
                "Servo damping", self.damping, error=TuningError, unit="damping ratio"))
        for name in ("position_limit", "rate_limit"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, positive_number(
                    f"Servo {name}", value, error=TuningError, unit="input units"
                    + ("/s" if name == "rate_limit" else "")))

    @property
    def order(self) -> int:
        """2 for the servo, 1 for the lag."""
        return 1 if self.damping is None else 2

    @property
    def lag(self) -> float:
        """The first-order time constant ``1 / bandwidth`` [s] (0 for a second-order servo)."""
        return 1.0 / self.bandwidth if self.damping is None else 0.0

    @property
    def poles(self) -> tuple[complex, ...]:
        """``-w`` (lag) or ``w (-zeta +- sqrt(zeta^2 - 1))`` (servo)."""
        w = self.bandwidth
        if self.damping is None:
            return (complex(-w),)
        root = np.sqrt(complex(self.damping ** 2 - 1.0))
        return (complex(w * (-self.damping + root)), complex(w * (-self.damping - root)))

    def matrices(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(A, b, c)`` of ``x' = A x + b f_r``, ``f0 = c x`` (states ``f0`` and, for the
        servo, ``f0'``)."""
        w = self.bandwidth
        if self.damping is None:
            return np.array([[-w]]), np.array([w]), np.array([1.0])
        return (np.array([[0.0, 1.0], [-w * w, -2.0 * self.damping * w]]),
                np.array([0.0, w * w]), np.array([1.0, 0.0]))

    def response(self, s: Any) -> Any:
        """The transfer function ``f0 / f_r`` at the complex frequency ``s``."""
        w = self.bandwidth
        if self.damping is None:
            return w / (s + w)
        return w * w / (s * s + 2.0 * self.damping * w * s + w * w)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the four parameters."""
        return {"bandwidth": self.bandwidth, "damping": self.damping,
                "position_limit": self.position_limit, "rate_limit": self.rate_limit}

    def describe(self) -> str:
        """One line: ``second-order servo 50 rad/s, damping 0.7`` or ``first-order lag 0.05 s``."""
        if self.damping is None:
            return f"first-order lag {self.lag:.4g} s"
        return f"second-order servo {self.bandwidth:.4g} rad/s, damping {self.damping:.3g}"

    def __repr__(self) -> str:
        limits = [f"{k} = {v:.4g}" for k, v in (("position_limit", self.position_limit),
                                               ("rate_limit", self.rate_limit)) if v]
        return f"Servo({self.describe()}{''.join(', ' + x for x in limits)})"

    def _repr_html_(self) -> str:
        from .._display import html_table
        rows: list[list[object]] = [
            ["quantity", "value"], ["order", self.order],
            ["bandwidth [rad/s]", f"{self.bandwidth:.6g}"],
            ["damping ratio", "—" if self.damping is None else f"{self.damping:.4g}"],
            ["position limit", "none" if self.position_limit is None
             else f"{self.position_limit:.6g}"],
            ["rate limit [1/s]", "none" if self.rate_limit is None
             else f"{self.rate_limit:.6g}"]]
        return html_table(rows, f"Servo: {self.describe()}")


def check_servo(actuator: object, actuator_lag: float) -> Servo | None:
    """``actuator`` as a :class:`Servo` (or None), not given together with ``actuator_lag``."""
    if actuator is None:
        return None
    if not isinstance(actuator, Servo):
        from .._errors import ArgumentTypeError
        raise ArgumentTypeError(f"actuator must be a segrocket.Servo, got "
                                f"{type(actuator).__name__}")
    if actuator_lag > 0:
        raise TuningError(f"give the actuator model once: actuator = {actuator!r} and "
                          f"actuator_lag = {actuator_lag:g} s (a first-order lag is "
                          f"Servo(1 / actuator_lag, None))")
    return actuator
