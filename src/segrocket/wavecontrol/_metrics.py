"""Settling times and overshoots of a response known at knots and between them.

One locator for every response: the exact linear one (:mod:`._propagate`,
knots the output samples) and the simulated one (:mod:`._nonlinear_loop`,
knots the integrator's steps). It is given the values at the knots, a way to
evaluate the response at :data:`NODES` equispaced points of any knot interval
(from which the interval's polynomial is fitted), and optionally a bound on
how far the response can leave the range of its two knot values inside each
interval. Only the intervals where that bound lets a crossing or a peak be are
evaluated (all of them without a bound); all outputs at once, no loop over
outputs or intervals.

Settling time
    The last time ``|y - final| = band |final|`` (``band`` =
    :data:`SETTLING_BAND`): after the last knot outside the band, every
    interval whose knots plus its bound can leave the band is evaluated; the
    last one whose polynomial leaves it (or, if none, the interval after the
    last knot outside) holds the last crossing of either edge, located on the
    polynomial (Newton's method safeguarded by bisection). 0 if the response
    never leaves the band, ``inf`` if it is outside at the last knot.
Overshoot
    The largest ``sign(final) y`` beyond ``|final|``, in percent of
    ``|final|``: every interval whose larger knot value plus its bound reaches
    the largest knot value (and ``|final|``) is evaluated and its polynomial's
    maximum located (the best of a 48-point grid refined by Newton's method).

The bound for sampled responses (:func:`curvature_bound`): a polynomial
through the samples rises above its larger end value by at most ``dt^2 / 8
max |y''|`` on the interval; with at least 3 samples per period of the
fastest mode the second differences of the samples over the interval and
:data:`_REACH` samples on either side bound ``dt^2 max |y''|`` within a factor
``1 / (4 sin^2(w dt / 2) / (w dt)^2 cos(pi / 6)) <= 1.7``; the bound is half
the largest second difference (a margin of 2.3 over ``1 / 8``).

References
----------
The error of linear interpolation, ``|f - p_1| <= h^2 / 8 max |f''|``: e.g. Atkinson,
*An Introduction to Numerical Analysis*, 2nd ed., Wiley 1989, Eq. (3.2.12).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.ndimage import maximum_filter1d

from .._validation import FloatArray

__all__ = ["SETTLING_BAND", "NODES", "FIT", "NodeValues", "locate", "curvature_bound",
           "batch_maximum", "batch_last_crossing"]

#: Settling band: |y - y_final| <= 2 % of the step.
SETTLING_BAND = 0.02
#: Equispaced evaluation points per knot interval (a polynomial of degree NODES - 1).
NODES = 12
#: Node values -> monomial coefficients (highest first) in x = 2 (t - t_k) / h_k - 1.
FIT = np.linalg.inv(np.vander(np.linspace(-1.0, 1.0, NODES), NODES))
#: Samples on each side of an interval over which its curvature bound is taken.
_REACH = 4
#: Half the largest second difference bounds the rise between samples (module notes).
_CURVATURE = 0.5
#: A peak counts as an overshoot only beyond this relative margin over |final| (below it
#: the largest sample is reported: rounding of a flat tail is not searched).
_PEAK_FLOOR = 1e-12

#: ``nodes(ks, rows)``: the response of row ``rows[p]`` at the NODES equispaced points of
#: knot interval ``ks[p]`` (ends included), shape (P, NODES).
NodeValues = Callable[[np.ndarray, np.ndarray], FloatArray]


def locate(t: FloatArray, y: FloatArray, finals: FloatArray, nodes: NodeValues,
           bound: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """Settling times and overshoots [%] of the rows of ``y``, located between the knots.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Increasing knots [s].
    y : ndarray, shape (R, n)
        The responses at the knots.
    finals : ndarray, shape (R,)
        Final values (non-zero): the band is ``SETTLING_BAND |final|``, the overshoot is
        in the direction of ``sign(final)``.
    nodes : callable
        ``nodes(ks, rows)`` -> (P, NODES) values at the equispaced points of the
        intervals ``[t[ks], t[ks + 1]]`` of the rows ``rows`` (indices into ``y``).
    bound : ndarray, shape (R, n - 1), optional
        How far each row can leave the range of its two knot values inside each
        interval; without it every interval that can matter is evaluated.

    Returns
    -------
    settling : ndarray, shape (R,)
    overshoot : ndarray, shape (R,)
    """
    return _settling(t, y, finals, nodes, bound), _overshoot(y, finals, nodes, bound)


def _settling(t: FloatArray, y: FloatArray, finals: FloatArray, nodes: NodeValues,
              bound: FloatArray | None) -> FloatArray:
    R, n = y.shape
    band = SETTLING_BAND * np.abs(finals)
    dev = np.abs(y - finals[:, None])
    outside = dev > band[:, None]
    any_out = outside.any(axis=1)
    last = np.where(any_out, n - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    out = np.where(last == n - 1, np.inf, np.nan)
    # intervals after the last knot outside whose polynomial may leave the band
    reach = np.maximum(dev[:, :-1], dev[:, 1:])
    may = (reach + bound > band[:, None]) if bound is not None else np.ones((R, n - 1), bool)
    may &= np.arange(n - 1)[None, :] > last[:, None]
    may[last == n - 1] = False
    rows, ks = np.nonzero(may)
    if rows.size:
        coef = nodes(ks, rows) @ FIT.T
        ones = np.ones(rows.size)
        excess = np.maximum(batch_maximum(coef, ones) - finals[rows],
                            batch_maximum(coef, -ones) + finals[rows])
        hit = excess > band[rows]
        np.maximum.at(last, rows[hit], ks[hit])
    out[(last < 0) & np.isnan(out)] = 0.0
    active = np.flatnonzero(np.isnan(out))
    if active.size == 0:
        return out
    # the last crossing of either edge of the band in that interval (the polynomial can
    # leave on one side and come back from the other)
    ks = last[active]
    coef = nodes(ks, active) @ FIT.T
    f_a, b_a = finals[active], band[active]
    both = batch_last_crossing(np.vstack([coef, coef]), np.concatenate([f_a + b_a, f_a - b_a]))
    x = np.fmax(both[:ks.size], both[ks.size:])
    h = t[ks + 1] - t[ks]
    out[active] = np.where(np.isnan(x), t[ks + 1], t[ks] + 0.5 * h * (x + 1.0))
    return out


def _overshoot(y: FloatArray, finals: FloatArray, nodes: NodeValues,
               bound: FloatArray | None) -> FloatArray:
    sign = np.sign(finals)
    s = sign[:, None] * y
    best = s.max(axis=1)
    # only a peak above the final value counts (the overshoot is 0 otherwise)
    need = np.maximum(best, np.abs(finals) * (1.0 + _PEAK_FLOOR))
    top = np.maximum(s[:, :-1], s[:, 1:])
    rows, ks = np.nonzero(top + (bound if bound is not None else np.inf) >= need[:, None])
    if rows.size:
        peaks = batch_maximum(nodes(ks, rows) @ FIT.T, sign[rows])
        np.maximum.at(best, rows, peaks)
    return np.asarray(np.maximum(0.0, best - np.abs(finals)) / np.abs(finals) * 100.0)


def curvature_bound(y: FloatArray) -> FloatArray:
    """Bound on the rise of a well-sampled response between its samples, shape (R, n - 1).

    Half the largest ``|y_(j+1) - 2 y_j + y_(j-1)|`` over the interval and
    :data:`_REACH` samples on either side (module notes); ``y`` of shape (R, n).
    """
    R, n = y.shape
    second = np.zeros((R, n))
    second[:, 1:-1] = np.abs(y[:, 2:] - 2.0 * y[:, 1:-1] + y[:, :-2])
    wide = maximum_filter1d(second, size=2 * _REACH + 3, axis=1, mode="constant", cval=0.0)
    return np.asarray(_CURVATURE * np.maximum(wide[:, :-1], wide[:, 1:]))


def batch_maximum(coef: FloatArray, sign: FloatArray) -> FloatArray:
    """``max`` of ``sign[p] * p_p(x)`` on [-1, 1] for every row p of ``coef`` (P, NODES):
    the best of the 48-point grid, refined by Newton's method on the derivative (8 steps,
    vectorised) kept within the grid cells on either side of the best point (so a peak
    in the first or last cell, next to a knot, is refined too)."""
    c = coef * np.asarray(sign, dtype=float)[:, None]
    v = c @ _GRID_POWERS
    i = np.argmax(v, axis=1)
    best = v[np.arange(v.shape[0]), i]
    lo = _GRID[np.maximum(i - 1, 0)]
    hi = _GRID[np.minimum(i + 1, _GRID.size - 1)]
    d1 = c[:, :-1] * _DERIV1
    d2 = c[:, :-2] * _DERIV2
    x = _GRID[i]
    for _ in range(8):
        den = _horner_rows(d2, x)
        step = _horner_rows(d1, x) / np.where(den == 0, -1.0, den)
        x = np.clip(x - step, lo, hi)
    return np.asarray(np.maximum(best, _horner_rows(c, x)))


def batch_last_crossing(coef: FloatArray, level: FloatArray) -> FloatArray:
    """Largest ``x`` in [-1, 1] with ``p_p(x) = level[p]`` for every row (NaN where none):
    the last sign change on the 48-point grid, then Newton's method safeguarded by
    bisection of that bracket (vectorised; until every bracket or step is below 1e-15)."""
    level = np.asarray(level, dtype=float)
    v = coef @ _GRID_POWERS - level[:, None]
    change = np.sign(v[:, :-1]) * np.sign(v[:, 1:]) <= 0
    has = change.any(axis=1)
    last = change.shape[1] - 1 - np.argmax(change[:, ::-1], axis=1)
    lo, hi = _GRID[last].copy(), _GRID[last + 1].copy()
    f_lo = v[np.arange(v.shape[0]), last]
    deriv = coef[:, :-1] * _DERIV1
    x = 0.5 * (lo + hi)
    for _ in range(64):
        f = _horner_rows(coef, x) - level
        if not np.any(f):
            break
        keep = ((f > 0) == (f_lo > 0)) & (f != 0)  # the root lies in [x, hi]
        lo = np.where(keep, x, lo)
        f_lo = np.where(keep, f, f_lo)
        hi = np.where(keep, hi, x)
        d = _horner_rows(deriv, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = x - f / d
        inside = (newton > lo) & (newton < hi)
        x_new = np.where(inside, newton, 0.5 * (lo + hi))
        done = (np.abs(x_new - x) <= 1e-15) | (hi - lo <= 1e-15) | (f == 0)
        x = np.where(f == 0, x, x_new)
        if done.all():
            break
    out = x
    out[~has] = np.nan
    return np.asarray(out)


def _horner_rows(coef: FloatArray, x: FloatArray) -> FloatArray:
    """Row p's polynomial at ``x[p]`` for every row (Horner, vectorised over rows)."""
    acc = np.zeros(coef.shape[0])
    for k in range(coef.shape[1]):
        acc = acc * x + coef[:, k]
    return acc


_GRID = np.linspace(-1.0, 1.0, 4 * NODES)
_GRID_POWERS = np.vander(_GRID, NODES).T  # (NODES, 48): coef @ this = values on the grid
_DERIV1 = np.arange(NODES - 1, 0, -1, dtype=float)  # d/dx of x^(NODES-1-k), k < NODES - 1
_DERIV2 = _DERIV1[:-1] * (_DERIV1[:-1] - 1.0)
