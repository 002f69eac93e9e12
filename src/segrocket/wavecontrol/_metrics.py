"""Settling times and overshoots of sampled step responses, located between the samples.

The samples come blocked, ``y3[o, i, j] = y_o(t_(i m + j))`` (a
:class:`~segrocket.wavecontrol._propagate.Propagation`). Every search screens
blocks first (their maxima and minima), then the samples of the few blocks that
can matter, then refines on the analytic response inside the sample intervals
found: all outputs at once, no loop over outputs or blocks.

Settling time
    The last sample outside the band ``|y - final| > 0.02 |final|`` (last block
    outside, last sample in it); then the local maxima of ``|y - final|`` after it
    that come within 0.8 of the band are refined (an excursion between two samples
    inside the band), and the last crossing of either edge of the band is located on
    the interpolant of its interval (Newton's method safeguarded by bisection).
Overshoot
    The largest ``sign(final) y`` between samples. The interpolant can rise above
    the larger sample of its interval by at most ``dt^2 / 8 max |y''|`` on the
    interval; with at least 3 samples per fastest period this is bounded by ``0.25
    max |second difference|`` over the interval and 4 samples on either side (a
    factor 2 of margin, and at least a period of the fastest mode on each side).
    Only a peak above ``|final|`` counts. Blocks that cannot reach the largest sample
    (or ``|final|``, if higher) even with the coarser bound ``0.5 (max - min)`` over
    every block that window touches (``|second difference| <= 2 (max - min)``) are
    skipped; in the others every interval whose samples plus its bound reach it is
    refined on the interpolant.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .._validation import FloatArray
from ._propagate import Propagation, batch_last_crossing, batch_maximum

__all__ = ["SETTLING_BAND", "settling_times", "overshoots"]

#: Settling band: |y - y_final| <= 2 % of the step.
SETTLING_BAND = 0.02
#: Samples on each side of an interval over which its bound on the rise is taken.
_REACH = 4


def _last_true(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(any, index of the last True)`` along the last axis (index meaningless if none)."""
    has = np.asarray(mask.any(axis=-1))
    return has, np.asarray(mask.shape[-1] - 1 - np.argmax(mask[..., ::-1], axis=-1))


def _windows(prop: Propagation, rows: np.ndarray, blocks: np.ndarray,
             pad: int = 1) -> np.ndarray:
    """Samples ``i m - pad .. i m + m - 1 + pad`` (clipped to the response) of output
    ``rows[p]`` in block ``i = blocks[p]``: shape (P, m + 2 pad)."""
    m = prop.block
    k = blocks[:, None] * m + np.arange(-pad, m + pad)[None, :]
    return np.asarray(prop.y[rows[:, None], np.clip(k, 0, prop.n - 1)])


def settling_times(prop: Propagation, rows: np.ndarray, finals: FloatArray,
                   hi: FloatArray, lo: FloatArray) -> FloatArray:
    """Last time with ``|y - final| = band |final|`` for outputs ``rows`` (0 if always
    inside, inf if outside at the end). ``hi``, ``lo``: block maxima and minima (R, M)."""
    n, m = prop.n, prop.block
    band = SETTLING_BAND * np.abs(finals)
    outside = (hi > (finals + band)[:, None]) | (lo < (finals - band)[:, None])
    has, blk = _last_true(outside)
    seg = prop.y3[rows, blk]  # (R, m): the last block outside the band
    k = blk[:, None] * m + np.arange(m)[None, :]
    inside_out = (np.abs(seg - finals[:, None]) > band[:, None]) & (k < n)
    _has, j = _last_true(inside_out)
    last = np.where(has, blk * m + j, -1)
    out = np.where(last < 0, 0.0, np.where(last == n - 1, np.inf, np.nan))
    active = np.flatnonzero(np.isnan(out))
    if active.size == 0:
        return out
    # a hidden excursion between two samples inside the band: the local maxima of
    # |y - final| after the last sample outside that come close to the band, refined
    dev_blk = np.maximum(hi[active] - finals[active, None], finals[active, None] - lo[active])
    la = last[active]
    near = (dev_blk > 0.8 * band[active, None]) & (
        (np.arange(prop.n_blocks)[None, :] + 1) * m > la[:, None] + 1)
    pa, pb = np.nonzero(near)
    if pa.size:
        win = np.abs(_windows(prop, rows[active[pa]], pb) - finals[active[pa], None])
        mid = win[:, 1:-1]
        k = pb[:, None] * m + np.arange(m)[None, :]
        peak = ((mid >= win[:, :-2]) & (mid >= win[:, 2:])
                & (mid > 0.8 * band[active[pa], None]) & (k > la[pa, None]) & (k < n))
        pp, pj = np.nonzero(peak)
        kk = np.concatenate([k[pp, pj] - 1, k[pp, pj]])
        owner = np.concatenate([pa[pp], pa[pp]])
        keep = (kk > la[owner]) & (kk < n - 1)
        kk, owner = _unique_pairs(owner[keep], kk[keep], n)
        if kk.size:
            j_all = active[owner]
            coef = prop.intervals(kk, rows[j_all])
            ones = np.ones(kk.size)
            excess = np.maximum(batch_maximum(coef, ones) - finals[j_all],
                                batch_maximum(coef, -ones) + finals[j_all])
            hit = excess > band[j_all]
            np.maximum.at(last, j_all[hit], kk[hit])
    # the last crossing of either edge of the band in that interval (the interpolant can
    # leave on one side and come back from the other)
    ks = last[active]
    coef = np.vstack([prop.intervals(ks, rows[active])] * 2)
    f_a, b_a = finals[active], band[active]
    both = batch_last_crossing(coef, np.concatenate([f_a + b_a, f_a - b_a]))
    x = np.fmax(both[:ks.size], both[ks.size:])
    t = prop.t[ks] + 0.5 * prop.dt * (x + 1.0)
    out[active] = np.where(np.isnan(x), prop.t[np.minimum(ks + 1, n - 1)], t)
    return out


def overshoots(prop: Propagation, rows: np.ndarray, finals: FloatArray, hi: FloatArray,
               lo: FloatArray) -> FloatArray:
    """Percent beyond ``final`` in the direction of the step for outputs ``rows``, the peak
    located between samples. ``hi``, ``lo``: block maxima and minima (R, M)."""
    n, m = prop.n, prop.block
    sign = np.sign(finals)
    tops = np.where(sign[:, None] > 0, hi, -lo)  # block maxima of sign * y
    best = tops.max(axis=1)
    # only a peak above the final value counts (the overshoot is 0 otherwise)
    need = np.maximum(best, np.abs(finals))
    pad = _REACH + 2
    # blocks: skip those whose samples cannot reach the best one even with the coarse bound
    # 0.5 (max - min) over every block the fine bound below looks into
    r = -(-pad // m)
    wide = _spread(hi, r, np.maximum) - _spread(lo, r, np.minimum)
    maybe = _spread(tops, r, np.maximum) + 0.5 * wide >= need[:, None]
    pa, pb = np.nonzero(maybe)
    # samples -pad .. m - 1 + pad of each such block, their second differences (zero at
    # and beyond the ends of the response), and for each interval [s, s + 1] (s = -1 ..
    # m - 1) a quarter of the largest one over s - REACH .. s + 1 + REACH
    win = sign[pa, None] * _windows(prop, rows[pa], pb, pad)
    k = pb[:, None] * m + np.arange(-pad, m + pad)[None, :]
    second = np.abs(win[:, 2:] - 2.0 * win[:, 1:-1] + win[:, :-2])
    second[(k[:, 1:-1] <= 0) | (k[:, 1:-1] >= n - 1)] = 0.0
    gain = 0.25 * sliding_window_view(second, 2 * _REACH + 2, axis=1).max(axis=2)
    top = np.maximum(win[:, pad - 1:pad + m], win[:, pad:pad + m + 1])
    kint = k[:, pad - 1:pad + m]
    reach = (top + gain >= need[pa, None]) & (kint >= 0) & (kint < n - 1)
    pp, pj = np.nonzero(reach)
    kk, owner = _unique_pairs(pa[pp], kint[pp, pj], n)
    if kk.size:
        peaks = batch_maximum(prop.intervals(kk, rows[owner]), sign[owner])
        np.maximum.at(best, owner, peaks)
    return np.asarray(np.maximum(0.0, best - np.abs(finals)) / np.abs(finals) * 100.0)


def _spread(a: FloatArray, r: int, fn: np.ufunc) -> FloatArray:
    """``fn`` (maximum or minimum) of ``a`` over the blocks within ``r`` along axis 1."""
    out = a.copy()
    for s in range(1, r + 1):
        fn(out[:, s:], a[:, :-s], out=out[:, s:])
        fn(out[:, :-s], a[:, s:], out=out[:, :-s])
    return out


def _unique_pairs(owner: np.ndarray, k: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(k, owner)`` without repeated pairs, sorted by owner then k."""
    key = np.unique(owner.astype(np.int64) * n + k)
    return key % n, key // n
