"""Reference shaping: a smooth step of chosen duration in place of the paper's step.

WBC requests ``f_r = k0 (r/2 + b0 - x1)``: a step of the reference makes the command jump by
``k0 r / 2`` at ``t = 0``, whatever the actuator can do (on the 30 m vehicle at N = 10 with
the paper's tuning, hundreds of radians of gimbal per radian of step). A :class:`SmoothStep`
passes the reference through ``order`` first-order lags of one time constant ``tau``
(the binomial filter ``1 / (tau s + 1)^order``): the shaped reference starts with zero
value and zero derivatives up to ``order - 1``, has unit DC gain, and enters the 2 % band of
its final value at ``duration``, which fixes ``tau = duration / x`` with ``x`` the 2 %
point of the unit-rate filter (the upper 2 % point of a gamma distribution of shape
``order``: ``P(order, x) = 0.98``).

The filter is linear, so the shaped response is still the exact step response of a linear
system (the loop with the filter's states in front of its reference), propagated and located
like any other (:func:`step_response`); the loop, its margins and its final values are
unchanged (the filter is outside the loop, and its gain at rest is 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.special

from .._display import html_table
from .._errors import ArgumentTypeError, TuningError
from .._validation import FloatArray, integer, positive_number

__all__ = ["SmoothStep", "shaped"]


@dataclass(frozen=True)
class SmoothStep:
    """A smooth step of the reference: ``order`` equal first-order lags, in the 2 % band of
    the step at ``duration``.

    Parameters
    ----------
    duration : float
        Time [s] at which the shaped reference enters the 2 % band of the step (> 0).
    order : int, default 3
        Number of lags, 1 to 8; the shaped reference is ``order - 1`` times continuously
        differentiable at ``t = 0``, so the command starts without a jump (order >= 1)
        and without a jump of its rate (order >= 2).

    Attributes
    ----------
    duration : float
        The 2 % time [s].
    order : int
        The number of lags.
    tau : float
        Time constant of each lag [s].

    Raises
    ------
    TuningError
        A duration that is not a positive finite number, or an order out of range.

    See Also
    --------
    step_response, simulate

    References
    ----------
    M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions*, Dover (1965),
    6.5.1 (the regularised incomplete gamma function: the step response of the binomial
    filter is ``P(order, t / tau)``).

    Examples
    --------
    >>> from segrocket import SmoothStep
    >>> shape = SmoothStep(1.0)
    >>> round(shape.tau, 6), round(float(shape.value(1.0)), 6)
    (0.133039, 0.98)
    """

    duration: float
    order: int = 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", positive_number(
            "SmoothStep duration", self.duration, error=TuningError, unit="s"))
        object.__setattr__(self, "order", integer("SmoothStep order", self.order, low=1,
                                                  high=8, error=TuningError))

    @property
    def tau(self) -> float:
        """Time constant of each lag [s]."""
        return float(self.duration / scipy.special.gammaincinv(self.order, 0.98))

    def value(self, t: FloatArray | float) -> FloatArray:
        """The shaped unit step at times ``t`` [s] (``P(order, t / tau)``, 0 before 0)."""
        x = np.maximum(np.asarray(t, dtype=float), 0.0) / self.tau
        return np.asarray(scipy.special.gammainc(self.order, x))

    def matrices(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(A_f, b_f, c_f)`` of ``x_f' = A_f x_f + b_f r``, shaped reference ``c_f x_f``."""
        n, rate = self.order, 1.0 / self.tau
        A = rate * (np.eye(n, k=-1) - np.eye(n))
        b = np.zeros(n)
        b[0] = rate
        c = np.zeros(n)
        c[-1] = 1.0
        return A, b, c

    def __repr__(self) -> str:
        return f"SmoothStep(duration={self.duration:g} s, order={self.order})"

    def _repr_html_(self) -> str:
        return html_table([["duration [s]", "order", "tau [s]"],
                           [f"{self.duration:g}", str(self.order), f"{self.tau:.6g}"]],
                          "Smooth step of the reference: equal first-order lags, in the 2 % "
                          "band at the duration")


def check_shaping(shaping: object) -> SmoothStep | None:
    """``shaping`` as a :class:`SmoothStep` (or None); an ArgumentTypeError otherwise."""
    if shaping is None or isinstance(shaping, SmoothStep):
        return shaping
    raise ArgumentTypeError(f"shaping must be a SmoothStep or None, got "
                            f"{type(shaping).__name__}")


def shaped(A: FloatArray, B: FloatArray, rows: FloatArray, feedthrough: FloatArray | None,
           shape: SmoothStep) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The loop ``z' = A z + B r`` with the filter in front of ``r``: ``(A', B', rows')``.

    ``rows`` are output rows over ``z``; ``feedthrough`` (one entry per row, or None)
    their direct term in ``r``, which becomes a row on the filter's output.
    """
    Af, bf, cf = shape.matrices()
    n, m = A.shape[0], Af.shape[0]
    A2 = np.zeros((n + m, n + m))
    A2[:n, :n], A2[:n, n:], A2[n:, n:] = A, np.outer(B, cf), Af
    B2 = np.concatenate([np.zeros(n), bf])
    R2 = np.zeros((rows.shape[0], n + m))
    R2[:, :n] = rows
    if feedthrough is not None:
        R2[:, n:] = np.outer(feedthrough, cf)
    return A2, B2, R2
