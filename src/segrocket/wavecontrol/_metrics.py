"""Settling times and overshoots of a response known at knots and between them.

One locator for every response: the exact linear one (:mod:`._propagate`,
knots the output samples) and the simulated one (:mod:`._nonlinear_loop`,
knots the integrator's steps). It is given the values at the knots and a way
to evaluate the response at :data:`NODES` equispaced points of any knot
interval (from which the interval's polynomial is fitted). A sampled
response also gets a bound on how far it can leave the range of two
neighbouring samples (below); only the intervals where that bound lets a
crossing or a peak be are evaluated. The knots of an integrator have no such
bound: every interval that can matter is evaluated. All outputs at once, no
loop over outputs or intervals.

Settling time
    The last time ``|y - final| = band |final|`` (``band`` =
    :data:`SETTLING_BAND`): after the last knot outside the band, every
    interval whose knots plus its bound can leave the band is evaluated; the
    last one whose polynomial leaves it (or, if none, the interval that starts
    at the last knot outside) holds the last crossing of either edge, located
    on the polynomial (the last sign change on a 48-point grid, then Newton's
    method safeguarded by bisection; the top of an excursion narrower than the
    grid's cells). 0 if the response never leaves the band, ``inf`` if it is
    outside at the last knot.
Overshoot
    The largest ``sign(final) y`` beyond ``|final|``, in percent of
    ``|final|``: every interval whose larger knot value plus its bound reaches
    the largest knot value (and ``|final|``) is evaluated and its polynomial's
    maximum located (the best of a 48-point grid refined by Newton's method).

The bound of a sampled response: the response rises above the larger end
value of a sample interval by at most ``dt^2 / 8 max |y''|`` on it. For a mode
of frequency ``w`` sampled at least 3 times per period (``w dt <= 2 pi / 3``)
the second differences over the interval and :data:`_REACH` samples on either
side (more than a period) reach at least ``4 sin^2(w dt / 2) / (w dt)^2
cos(pi / 6) >= 0.59`` of ``dt^2 max |y''|``, so ``dt^2 / 8 max |y''| <= 0.21
max |second difference|``; the bound used is half of it (a margin of 2.4).
With modes the samples do not resolve (faster than ``2 pi / (3 dt)``), the
response is ``s + c + g``: ``s`` the resolved modes, ``c`` a constant, ``g``
the oscillating part of the others, ``|g| <= G(t)`` (a bound the caller gives,
non-increasing in t). Then ``s`` rises above its end values by at most ``0.21
max |second difference of s|``, those differ from the samples' by at most ``4
G``, and ``|g| <= G`` at the ends and between them: the rise of the response is
at most ``0.5 max |second difference| + 4 G`` (G at the window's first knot), and
the evaluated intervals are cut into pieces whose nodes resolve every mode.
The screening is by blocks of :data:`_BLOCK` samples: a block's
maximum and minimum decide first, with the coarser bound ``|second
difference| <= 2 (max - min)`` over the blocks the intervals' windows reach;
the fine bound is computed only for the samples of the blocks that remain.

References
----------
The error of linear interpolation, ``|f - p_1| <= h^2 / 8 max |f''|``: e.g. Atkinson,
*An Introduction to Numerical Analysis*, 2nd ed., Wiley 1989, Eq. (3.2.12).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .._validation import FloatArray

__all__ = ["SETTLING_BAND", "NODES", "FIT", "NodeValues", "FastBound", "locate",
           "batch_maximum", "batch_last_crossing"]

#: Settling band: |y - y_final| <= 2 % of the step.
SETTLING_BAND = 0.02
#: Equispaced evaluation points per knot interval (a polynomial of degree NODES - 1).
NODES = 12
#: Node values -> monomial coefficients (highest first) in x = 2 (t - t_k) / h_k - 1.
FIT = np.linalg.inv(np.vander(np.linspace(-1.0, 1.0, NODES), NODES))
#: Knots per block of the screening of a sampled response.
_BLOCK = 64
#: Samples on each side of an interval over which its curvature bound is taken.
_REACH = 4
#: Half the largest second difference bounds the rise between samples (module notes).
_CURVATURE = 0.5
#: A peak counts as an overshoot only beyond this relative margin over |final| (below it
#: the largest sample is reported: rounding of a flat tail is not searched).
_PEAK_FLOOR = 1e-12
#: Intervals evaluated at once (their states: ``_CHUNK`` times the loop's order doubles).
_CHUNK = 8192
#: The unresolved modes' bound ``G`` enters the rise bound of an interval as ``_FAST G``
#: (module notes).
_FAST = 4.0

#: ``nodes(ks, rows)``: the response of row ``rows[p]`` at the NODES equispaced points of
#: knot interval ``ks[p]`` (ends included), shape (P, NODES).
NodeValues = Callable[[np.ndarray, np.ndarray], FloatArray]
#: ``fast(times)``: a bound on the oscillating part of the unresolved modes of every row at
#: ``times``, shape (R, len(times)), non-increasing in time.
FastBound = Callable[[FloatArray], FloatArray]


def locate(t: FloatArray, y: FloatArray, finals: FloatArray, nodes: NodeValues,
           sampled: bool = False, *, pieces: int = 1, fast: FastBound | None = None,
           peak_tol: float = 0.0, overshoot: bool = True) -> tuple[FloatArray, FloatArray]:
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
        ``nodes(ks, rows)`` -> (P, (NODES - 1) pieces + 1) values at the equispaced
        points of the intervals ``[t[ks], t[ks + 1]]`` of the rows ``rows`` (indices into
        ``y``): NODES nodes on each of ``pieces`` equal pieces of an interval.
    sampled : bool, default False
        Whether the knots sample the response at least 3 times per period of every mode
        but those ``fast`` bounds: it is then screened by blocks of :data:`_BLOCK` knots
        with the curvature bound of the module notes. Otherwise (the knots of an
        integrator: no bound) every interval that can matter is evaluated.
    pieces : int, default 1
        Pieces per interval on which the response is fitted (each piece's nodes resolve
        every mode of the response).
    fast : callable, optional
        ``fast(times)`` -> (R, len(times)): a bound on the oscillating part of the modes
        the knots do not resolve, non-increasing in time (module notes); with it
        ``sampled`` knots are screened with that part as a bounded perturbation.
    peak_tol : float, default 0
        How far below the peak an overshoot may be reported, relative to ``|final|``.
    overshoot : bool, default True
        Whether to locate the overshoots (NaN otherwise).

    Returns
    -------
    settling : ndarray, shape (R,)
    overshoot : ndarray, shape (R,)
    """
    screen = _Screen(y, _BLOCK if sampled else None, t, fast)
    return (_settling(t, y, finals, nodes, screen, pieces),
            _overshoot(y, finals, nodes, screen, pieces, peak_tol) if overshoot
            else np.full(len(finals), np.nan))


def _fits(values: FloatArray, pieces: int) -> FloatArray:
    """Monomial coefficients of every piece of ``values`` (P, (NODES - 1) pieces + 1),
    piece by piece: shape (P pieces, NODES)."""
    idx = (NODES - 1) * np.arange(pieces)[:, None] + np.arange(NODES)[None, :]
    return np.asarray(values[:, idx].reshape(-1, NODES) @ FIT.T)


class _Screen:
    """Blocks of ``m`` knots of every row: their maxima and minima (R, M), coarse bounds
    on the rise over each block, and the fine bounds of the intervals of some blocks."""

    def __init__(self, y: FloatArray, block: int | None, t: FloatArray,
                 fast: FastBound | None = None) -> None:
        R, n = y.shape
        self.y, self.n = y, n
        self.bounded = block is not None
        m = max(1, min(int(block), n)) if block is not None else n
        self.m, self.M = m, -(-n // m)
        full = (self.M - 1) * m
        head = y[:, :full].reshape(R, self.M - 1, m)
        self.hi = np.concatenate([head.max(axis=2), y[:, full:].max(axis=1)[:, None]], axis=1)
        self.lo = np.concatenate([head.min(axis=2), y[:, full:].min(axis=1)[:, None]], axis=1)
        # knots on either side of a block that its fine bounds look at, and the blocks
        # those reach
        self.pad = _REACH + 2
        self.r = -(-self.pad // m)
        # the unresolved modes' share of the rise bound of the intervals whose windows
        # start in each block, (R, M): _FAST times their bound at the window's first knot
        self.fast = np.zeros((R, self.M))
        if fast is not None and self.bounded:
            first = np.maximum(np.arange(self.M) * m - self.pad, 0)
            self.fast = _FAST * np.asarray(fast(t[first]))

    def spread(self, a: FloatArray, fn: np.ufunc) -> FloatArray:
        """``fn`` (maximum or minimum) of ``a`` (R, M) over the blocks within ``r``."""
        out = a.copy()
        for s in range(1, min(self.r, self.M - 1) + 1):
            fn(out[:, s:], a[:, :-s], out=out[:, s:])
            fn(out[:, :-s], a[:, s:], out=out[:, :-s])
        return out

    def coarse(self) -> FloatArray:
        """Bound on the rise in any interval whose window touches each block, (R, M):
        ``|second difference| <= 2 (max - min)`` over the blocks the window reaches."""
        if not self.bounded:
            return np.full(self.hi.shape, np.inf)
        wide = self.spread(self.hi, np.maximum) - self.spread(self.lo, np.minimum)
        return np.asarray(2.0 * _CURVATURE * wide + self.spread(self.fast, np.maximum))

    def intervals(self, rows: np.ndarray, blocks: np.ndarray
                  ) -> tuple[FloatArray, FloatArray, np.ndarray]:
        """For the intervals ``[k, k + 1]``, ``k = b m - 1 .. b m + m - 1``, of block ``b =
        blocks[p]`` of row ``rows[p]``: their end values (P, m + 2), their fine bounds
        (P, m + 1) and ``k`` (P, m + 1) (``k < 0`` or ``k >= n - 1``: outside the
        response)."""
        m, n, pad = self.m, self.n, self.pad
        k = blocks[:, None] * m + np.arange(-pad, m + pad)[None, :]
        win = np.asarray(self.y[rows[:, None], np.clip(k, 0, n - 1)])
        kint = k[:, pad - 1:pad + m]
        ends = win[:, pad - 1:pad + m + 1]
        if not self.bounded:
            return ends, np.full(kint.shape, np.inf), kint
        second = np.abs(win[:, 2:] - 2.0 * win[:, 1:-1] + win[:, :-2])
        second[(k[:, 1:-1] <= 0) | (k[:, 1:-1] >= n - 1)] = 0.0
        gain = _CURVATURE * sliding_window_view(second, 2 * _REACH + 2, axis=1).max(axis=2)
        return ends, np.asarray(gain + self.fast[rows, blocks][:, None]), kint


def _settling(t: FloatArray, y: FloatArray, finals: FloatArray, nodes: NodeValues,
              screen: _Screen, pieces: int) -> FloatArray:
    n, m = screen.n, screen.m
    band = SETTLING_BAND * np.abs(finals)
    # the last knot outside the band: the last block outside, the last knot in it
    outside = (screen.hi > (finals + band)[:, None]) | (screen.lo < (finals - band)[:, None])
    has, blk = _last_true(outside)
    k = blk[:, None] * m + np.arange(m)[None, :]
    seg = y[np.arange(y.shape[0])[:, None], np.minimum(k, n - 1)]
    _has, j = _last_true((np.abs(seg - finals[:, None]) > band[:, None]) & (k < n))
    last = np.where(has, blk * m + j, -1)
    out = np.where(last == n - 1, np.inf, np.nan)
    # intervals after the last knot outside that may leave the band: blocks first (their
    # deviation and coarse bound), then their intervals (end values and fine bound)
    dev = np.maximum(screen.hi - finals[:, None], finals[:, None] - screen.lo)
    may = screen.spread(dev, np.maximum) + screen.coarse() > band[:, None]
    may &= (((np.arange(screen.M)[None, :] + 1) * m > last[:, None] + 1)
            & (last < n - 1)[:, None])
    pa, pb = np.nonzero(may)
    if pa.size:
        ends, gain, kint = screen.intervals(pa, pb)
        off = np.abs(ends - finals[pa, None])
        reach = np.maximum(off[:, :-1], off[:, 1:]) + gain > band[pa, None]
        reach &= (kint > last[pa, None]) & (kint >= 0) & (kint < n - 1)
        pp, pj = np.nonzero(reach)
        keys, _ = _unique_keys(pa[pp], kint[pp, pj], n, np.zeros(pp.size))
        # the latest intervals first, in chunks; one before the latest that leaves the
        # band for its output cannot hold the last crossing (bounded memory, same result)
        order = np.argsort(-(keys % n), kind="stable")
        for start in range(0, order.size, _CHUNK):
            part = order[start:start + _CHUNK]
            live = part[keys[part] % n > last[keys[part] // n]]
            if live.size == 0:
                continue
            chosen = np.sort(keys[live])
            ks, rows = chosen % n, chosen // n
            hit = (_excess(_fits(nodes(ks, rows), pieces), np.repeat(finals[rows], pieces))
                   .reshape(-1, pieces) > band[rows, None]).any(axis=1)
            np.maximum.at(last, rows[hit], ks[hit])
    out[(last < 0) & np.isnan(out)] = 0.0
    active = np.flatnonzero(np.isnan(out))
    if active.size == 0:
        return out
    # the last crossing of either edge of the band in that interval (the polynomial can
    # leave on one side and come back from the other)
    ks = last[active]
    f_a, b_a = finals[active], band[active]
    # the last piece of the interval whose polynomial leaves the band (the first if none:
    # its first node, the last knot outside, is outside; the only one of a whole interval)
    coef = _fits(nodes(ks, active), pieces).reshape(ks.size, pieces, NODES)
    piece = np.zeros(ks.size, dtype=int)
    if pieces > 1:
        leaves = _excess(coef.reshape(-1, NODES), np.repeat(f_a, pieces)).reshape(
            ks.size, pieces) > b_a[:, None]
        _any, last_piece = _last_true(leaves)
        piece = np.where(_any, last_piece, 0)
    coef = coef[np.arange(ks.size), piece]
    both = batch_last_crossing(np.vstack([coef, coef]), np.concatenate([f_a + b_a, f_a - b_a]))
    x = np.fmax(both[:ks.size], both[ks.size:])
    grazing = np.flatnonzero(np.isnan(x))
    if grazing.size:
        # an excursion narrower than the grid's cells: its crossings are next to its top
        ones = np.ones(grazing.size)
        up, x_up = _maximum(coef[grazing], ones)
        down, x_down = _maximum(coef[grazing], -ones)
        x[grazing] = np.where(up - f_a[grazing] >= down + f_a[grazing], x_up, x_down)
    h = (t[ks + 1] - t[ks]) / pieces
    out[active] = t[ks] + h * piece + 0.5 * h * (x + 1.0)
    return out


def _excess(coef: FloatArray, finals: FloatArray) -> FloatArray:
    """The largest ``|p(x) - final|`` of every row's polynomial on [-1, 1]."""
    ones = np.ones(coef.shape[0])
    return np.maximum(batch_maximum(coef, ones) - finals, batch_maximum(coef, -ones) + finals)


def _overshoot(y: FloatArray, finals: FloatArray, nodes: NodeValues,
               screen: _Screen, pieces: int, peak_tol: float) -> FloatArray:
    n = screen.n
    sign = np.sign(finals)
    tops = np.where(sign[:, None] > 0, screen.hi, -screen.lo)  # block maxima of sign * y
    best = tops.max(axis=1)
    # only a peak above the final value counts (the overshoot is 0 otherwise)
    need = np.maximum(best, np.abs(finals) * (1.0 + _PEAK_FLOOR))
    # an interval is evaluated only if it can beat the best peak by more than the tolerance
    slack = peak_tol * np.abs(finals)
    need = need + slack
    maybe = screen.spread(tops, np.maximum) + screen.coarse() >= need[:, None]
    pa, pb = np.nonzero(maybe)
    if pa.size:
        ends, gain, kint = screen.intervals(pa, pb)
        s = sign[pa, None] * ends
        reach = np.maximum(s[:, :-1], s[:, 1:]) + gain >= need[pa, None]
        reach &= (kint >= 0) & (kint < n - 1)
        pp, pj = np.nonzero(reach)
        upper = (np.maximum(s[:, :-1], s[:, 1:]) + gain)[pp, pj]
        keys, upper = _unique_keys(pa[pp], kint[pp, pj], n, upper)
        # largest bound first, in chunks; an interval whose bound is below the best peak
        # found so far for its output cannot hold the peak (the same result as evaluating
        # them all, in bounded memory)
        order = np.argsort(-upper, kind="stable")
        for start in range(0, order.size, _CHUNK):
            part = order[start:start + _CHUNK]
            rows = keys[part] // n
            live = part[upper[part] >= np.maximum(best + slack, need)[rows]]
            if live.size:
                chosen = np.sort(keys[live])
                ks, rows = chosen % n, chosen // n
                peaks = batch_maximum(_fits(nodes(ks, rows), pieces),
                                      np.repeat(sign[rows], pieces)).reshape(-1, pieces)
                peaks = peaks.max(axis=1)
                np.maximum.at(best, rows, peaks)
            if upper[part[-1]] < np.maximum(best + slack, need).min():
                break
    return np.asarray(np.maximum(0.0, best - np.abs(finals)) / np.abs(finals) * 100.0)


def _last_true(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(any, index of the last True)`` along the last axis (index meaningless if none)."""
    has = np.asarray(mask.any(axis=-1))
    return has, np.asarray(mask.shape[-1] - 1 - np.argmax(mask[..., ::-1], axis=-1))


def _unique_keys(owner: np.ndarray, k: np.ndarray, n: int, value: FloatArray
                 ) -> tuple[np.ndarray, FloatArray]:
    """The distinct intervals ``owner * n + k`` (sorted) and the largest ``value`` of
    each."""
    keys, inverse = np.unique(owner.astype(np.int64) * n + k, return_inverse=True)
    best = np.full(keys.size, -np.inf)
    np.maximum.at(best, inverse, value)
    return keys, best


def batch_maximum(coef: FloatArray, sign: FloatArray) -> FloatArray:
    """``max`` of ``sign[p] * p_p(x)`` on [-1, 1] for every row p of ``coef`` (P, NODES):
    the best of the 48-point grid, refined by Newton's method on the derivative (8 steps,
    vectorised) kept within the grid cells on either side of the best point (so a peak
    in the first or last cell, next to a knot, is refined too)."""
    return _maximum(coef, sign)[0]


def _maximum(coef: FloatArray, sign: FloatArray) -> tuple[FloatArray, FloatArray]:
    """:func:`batch_maximum` and where it is (x in [-1, 1])."""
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
        moved = np.clip(x - step, lo, hi)
        if (moved == x).all():  # a fixed point: the remaining steps stay on it
            break
        x = moved
    refined = _horner_rows(c, x)
    better = refined > best
    return np.where(better, refined, best), np.where(better, x, _GRID[i])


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
    done = ~has  # rows without a crossing, and converged ones, stay where they are
    for _ in range(64):
        f = _horner_rows(coef, x) - level
        if not f.any():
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
        converged = (np.abs(x_new - x) <= 1e-15) | (hi - lo <= 1e-15) | (f == 0)
        x = np.where((f == 0) | done, x, x_new)
        done |= converged
        if done.all():
            break
    out = x
    out[~has] = np.nan
    return np.asarray(out)


def _horner_rows(coef: FloatArray, x: FloatArray) -> FloatArray:
    """Row p's polynomial at ``x[p]`` for every row (Horner, vectorised over rows, in
    place: each step rounds ``acc x`` and then its sum with the coefficient)."""
    cols = coef.T
    acc = cols[0].copy()
    for k in range(1, cols.shape[0]):
        acc *= x
        acc += cols[k]
    return np.asarray(acc)


_GRID = np.linspace(-1.0, 1.0, 4 * NODES)
_GRID_POWERS = np.vander(_GRID, NODES).T  # (NODES, 48): coef @ this = values on the grid
_DERIV1 = np.arange(NODES - 1, 0, -1, dtype=float)  # d/dx of x^(NODES-1-k), k < NODES - 1
_DERIV2 = _DERIV1[:-1] * (_DERIV1[:-1] - 1.0)
