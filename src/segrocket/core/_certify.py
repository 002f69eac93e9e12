"""The tolerance design: what the a-posteriori checks of the inverse problems guarantee.

Every reconstruction (:func:`~segrocket.jacobi_from_spectrum`,
:func:`~segrocket.equivalent_chain`, :func:`~segrocket.rocket_chain`) is
checked against the data it was computed from, at one of two levels; a
result that fails raises :class:`~segrocket.IllConditionedError` naming the
measured residual, the bound and the eigenvalue concerned. All arithmetic is
IEEE double on every platform. Quantities (J of order n, data
``lambda_i, w_i`` ascending, ``sum w = 1``):

``eps``
    The unit roundoff of doubles, 2**-53.
``tol_lambda = 8 n eps ||J||``, ``||J|| = max |d| + 2 max e``
    The i-th eigenvalue of J must be within ``tol_lambda`` of ``lambda_i``
    (the backward error of a stable solver). Measured by LAPACK's symmetric
    tridiagonal eigensolver (``scipy.linalg.eigvalsh_tridiagonal``, each
    computed eigenvalue within ``c n eps ||J||`` of an exact one), or decided
    by Sturm counts: ``#{eig(J) < lambda_i - tol_lambda} <= i - 1`` and
    ``#{eig(J) < lambda_i + tol_lambda} >= i`` is exactly ``lambda_i -
    tol_lambda <= eig(J)_i < lambda_i + tol_lambda`` (the count of the pivots of
    ``J - sigma I`` is exact for a J with co-diagonals changed by a few ulps,
    which moves no eigenvalue by more than ``3 eps ||J||``).
``tol_w,i = 8 n eps + n^2 eps + s_i``
    The weight of J at ``lambda_i`` (the squared first component of the
    eigenvector, from a twisted factorisation of ``J - lambda_i I``, in
    logarithms: no underflow down to 1e-308) must be within ``tol_w,i`` of
    ``log w_i``. ``n^2 eps`` covers the rounding of the n node insertions
    of RKPW (measured up to 0.15 n^2 eps on Gauss-Legendre data); ``s_i``
    is how much ``log w_J,i`` changes when the eigenvalue moves by
    ``tol_lambda`` either way, or when every entry of J moves by its
    backward error (two probes with seeded random signs): a weight that is
    sensitive to its eigenvalue or to J is only checked to the accuracy a
    backward-stable J allows.

The levels:

default check (``certify=False``)
    Every eigenvalue against ``tol_lambda`` by Sturm counts at the ``2 n``
    points ``lambda_i -+ tol_lambda`` (one pivot recurrence, vectorised over
    the points; LAPACK measures the residual only when it fails, for the
    message), and the weights at a sample of
    at most :data:`SAMPLE` indices (all of them when ``n <= SAMPLE``; else
    the four lowest and highest eigenvalues, the eight smallest and four
    largest weights and equispaced indices) against ``tol_w,i``.
    Guarantee: J is a Jacobi matrix whose spectrum is that of the data to
    the backward error of a stable solver, and whose weights agree with the
    data at the sampled indices. Cost: O(n^2) for the counts, O(n) per
    sampled point for the weights: with the RKPW solve 1.3-1.7x the solve
    alone at n = 1000-5000 (``bench/core.py``).
    For a chain, the default checks the Jacobi matrix of the data and the
    chain's own Jacobi matrix this way, and measures the condition of the
    masses and springs (two perturbed solves, see
    :func:`~segrocket.core._qd.certified_chain`).
full certificate (``certify=True``)
    Every eigenvalue measured by LAPACK and every weight, and for a chain
    also the Jacobi
    matrix of the dual data ``G G^T``. Guarantee: J reproduces all of its
    data (spectrum and weights determine a Jacobi matrix uniquely) to the
    bounds above. Cost: the twisted factorisation at 5 n points, O(n^2) in
    a Python loop over the rows: 10-60x the solve at n = 1000-5000.
no check (``check=False``, :func:`~segrocket.jacobi_from_spectrum` only)
    The raw solver; nothing is checked.

Accuracy of a chain at both levels: ``error_bound = 8 n eps condition``
(``condition`` the measured relative change of the masses and springs per
relative perturbation of the data), the contract the round trips are tested
against (mpmath references, :mod:`segrocket.core._highprec`); a chain whose
``error_bound`` exceeds ``max_error`` is refused.
"""

from __future__ import annotations

import functools

import numpy as np
import numpy.typing as npt

from .._validation import FloatArray

__all__ = ["EPS", "SAMPLE", "jacobi_norm", "twisted_log_weights", "sturm_counts",
           "sample_indices", "jacobi_check"]

#: Unit roundoff of IEEE doubles.
EPS = float(np.finfo(float).eps) / 2.0
#: Most weights the default check compares (all of them for matrices up to this order).
SAMPLE = 32
_BLOCK = 1 << 23  # entries of one (n, points) work array at most
_POINTS = 1024  # points of one pass at most (more only cost memory traffic)
_CHUNK = 1 << 15  # entries of one pass over rows of the work arrays (in cache)


def jacobi_norm(d: FloatArray, e: FloatArray) -> float:
    """``max |d| + 2 max e``: an upper bound of the 2-norm of J (never below tiny)."""
    value = float(np.abs(d).max()) + (2.0 * float(np.abs(e).max()) if e.size else 0.0)
    return max(value, float(np.finfo(float).tiny))


def twisted_log_weights(d: FloatArray, e: FloatArray, lam: FloatArray
                        ) -> tuple[FloatArray, FloatArray]:
    """``(log w, residual)`` of J at each point of ``lam``.

    ``log w``: log of the squared first component of the twisted-factorisation
    vector z of ``J - lam I`` (the eigenvector when ``lam`` is an eigenvalue);
    ``residual``: ``||(J - lam) z|| / ||z||`` (the eigen-residual, >= the
    distance from ``lam`` to the spectrum of J). The twist index r minimises
    ``|gamma_r|``; with ``z_r = 1`` the components above are products of the
    top-down ratios ``e_j / D+_j``, those below of the bottom-up ratios
    ``e_(j-1) / D-_j``, accumulated in logarithms (no underflow or overflow).
    Pivots smaller than ``eps^2 ||J||`` are replaced by ``-eps^2 ||J||`` (a
    perturbation of J far below its rounding).
    """
    pivmin = np.array([EPS * EPS * jacobi_norm(d, e)])
    return _twisted(d[:, None], e[:, None], pivmin, lam, np.zeros(lam.shape[0], dtype=np.intp))


def _twisted(d: FloatArray, e: FloatArray, pivmin: FloatArray, lam: FloatArray,
             owner: npt.NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
    """:func:`twisted_log_weights` of several matrices of one order at once.

    Matrix j is ``(d[:, j], e[:, j])`` with its pivot floor ``pivmin[j]``;
    point i is ``lam[i]`` of matrix ``owner[i]`` (the probes of one check:
    every point goes through the operations it would alone).

    The two pivot recurrences run side by side (top-down at row s, bottom-up
    at row n - 1 - s); the twist index r is then chosen over all rows at once
    (the first smallest ``|gamma|``; a NaN ``gamma`` is never chosen), and the
    log-sum recurrences are run only as far as r needs (top-down above r,
    bottom-up below), on the points sorted by r so that those still running
    are one slice.
    """
    n = d.shape[0]
    m = lam.shape[0]
    if n == 1:
        return np.zeros(m), np.abs(d[0, owner] - lam)
    logw = np.zeros(m)
    res = np.zeros(m)
    e2 = e * e
    with np.errstate(divide="ignore"):
        loge = np.log(e)
    block = max(1, min(m, _POINTS, _BLOCK // n))
    chunk = max(1, _CHUNK // (2 * block))  # rows of one pass over the work arrays
    steps = np.arange(n - 1)
    for start in range(0, m, block):
        x = lam[start:start + block]
        own = owner[start:start + block]
        B = x.shape[0]
        piv_min = pivmin[own]
        floor = -piv_min
        # the matrix of each point; of all of them alike: broadcast, not gathered
        single = bool(np.all(own == own[0]))
        cols_of = slice(own[0], own[0] + 1) if single else own
        d_cols, e2_cols = d[:, cols_of], e2[:, cols_of]
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            # row s: top-down (D+ at j = s) and bottom-up (D- at j = n - 1 - s) side by side
            pivots = np.empty((n, 2, B))
            shift = np.empty((min(chunk, n), 2, B))  # d_j - lambda, the rows of one pass
            coupling = np.empty((min(chunk, n), 2, B))  # e_j^2 (top-down e_(s-1))
            for top in range(0, n, chunk):
                rows = slice(top, min(top + chunk, n))
                size = rows.stop - top
                np.subtract(d_cols[rows], x, out=shift[:size, 0])
                np.subtract(d_cols[n - rows.stop:n - top][::-1], x, out=shift[:size, 1])
                low = max(top, 1)  # e_(s-1) and e_(n-1-s) for rows s >= 1
                coupling[low - top:size, 0] = e2_cols[low - 1:rows.stop - 1]
                coupling[low - top:size, 1] = e2_cols[n - rows.stop:n - low][::-1]
                for row in range(top, rows.stop):
                    piv = shift[row - top]
                    if row:
                        piv = piv - coupling[row - top] / pivots[row - 1]
                    pivots[row] = np.where(np.abs(piv) < piv_min, floor, piv)
            # the twist: the first smallest |gamma_j| = |D+_j + D-_j - (d_j - lambda)|
            r = np.zeros(B, dtype=np.intp)
            best = np.full(B, np.inf)
            cols = np.arange(B)
            for top in range(0, n, chunk):
                rows = slice(top, min(top + chunk, n))
                gamma = np.abs(pivots[rows, 0] + pivots[n - rows.stop:n - top, 1][::-1]
                               - (d_cols[rows] - x))
                gamma[np.isnan(gamma)] = np.inf
                at = np.argmin(gamma, axis=0)
                value = gamma[at, cols]
                take = value < best
                r = np.where(take, at + top, r)
                best = np.where(take, value, best)
            # the points in the order of r; doubled log ratios (in place of the pivots):
            # top-down e_j / D+_j at row j, bottom-up e_(j-1) / D-_j at row n - 1 - j
            order = np.argsort(r)
            r = r[order]
            loge_cols = loge[:, cols_of] if single else loge[:, own[order]]
            ratio = pivots[:-1]
            for top in range(0, n - 1, chunk):
                rows = slice(top, min(top + chunk, n - 1))
                part = np.take(ratio[rows], order, axis=2)
                np.abs(part, out=part)
                np.log(part, out=part)
                np.subtract(loge_cols[rows], part[:, 0], out=ratio[rows, 0])
                np.subtract(loge_cols[n - 1 - rows.stop:n - 1 - top][::-1], part[:, 1],
                            out=ratio[rows, 1])
                ratio[rows] *= 2.0
            # log sum_k prod (ratio)^2: top-down for rows j < r gives lX_r, bottom-up for
            # rows j > r gives lY_(r+1); the points still running: r > s, r < n - 1 - s.
            # L_r = sum_(i<r) top-down log ratio (the log of z_r / z_0 up to sign)
            L = np.zeros(B)
            bX = np.full(B, -np.inf)
            bY = np.full(B, -np.inf)
            first = np.searchsorted(r, steps, side="right")
            stop = np.searchsorted(r, n - 1 - steps, side="left")
            for step in range(n - 1):
                down = ratio[step, 0, first[step]:]
                part = L[first[step]:]
                np.add(part, 0.5 * down, out=part)  # 2 x then / 2: exact
                part = bX[first[step]:]
                np.add(down, np.logaddexp(0.0, part), out=part)
                part = bY[:stop[step]]
                np.add(ratio[step, 1, :stop[step]], np.logaddexp(0.0, part), out=part)
            best = best[order]
            found = best < np.inf
            bL = np.where(found, L, 0.0)
            bX = np.where(found, bX, -np.inf)
            bY = np.where(found, bY, -np.inf)
            lognorm2 = np.logaddexp(0.0, np.logaddexp(bX, bY))
            logw[start + order] = 2.0 * bL - lognorm2
            res[start + order] = best * np.exp(-0.5 * lognorm2)
    return logw, res


def sample_indices(w: FloatArray) -> npt.NDArray[np.intp]:
    """The indices of the weights the default check compares (ascending, at most SAMPLE).

    All of them for ``n <= SAMPLE``; else the four first and last, the eight
    smallest and four largest weights, and equispaced indices.
    """
    n = w.shape[0]
    if n <= SAMPLE:
        return np.arange(n)
    order = np.argsort(w, kind="stable")
    picks = np.concatenate([np.arange(4), np.arange(n - 4, n), order[:8], order[-4:]])
    spread = np.linspace(0, n - 1, SAMPLE - picks.size).round().astype(np.intp)
    return np.unique(np.concatenate([picks, spread]))


def jacobi_check(lam: FloatArray, w: FloatArray, d: FloatArray, e: FloatArray,
                 entry_error: float = 0.0, *, certify: bool = False
                 ) -> dict[str, tuple[float, float, int]]:
    """Measured residuals and bounds of J against its data (ascending ``lam``, ``sum w = 1``).

    Returns ``{"eigenvalues": (residual, bound, index), "weights": (residual, bound,
    index)}`` for the worst entry (largest residual / bound): eigenvalues as
    ``|eig(J)_i - lambda_i|`` against ``tol_lambda``, weights as
    ``|log w_J,i - log w_i|`` against ``tol_w,i`` (see the module docstring).
    With ``certify`` every eigenvalue residual is measured (LAPACK) and every
    weight compared; else the eigenvalues are decided by Sturm counts (the
    residual is then reported as the bound itself when they pass: it is at
    most that; when they fail, the LAPACK residual at the first failing index,
    or inf if LAPACK puts that eigenvalue within the bound) and the weights
    compared at :func:`sample_indices`. A J with a zero
    or negative co-diagonal entry is not a Jacobi matrix and fails (residual inf).
    ``entry_error``: a relative error the entries of J are known to carry (an
    equivalent chain's estimated error): it widens the bounds by ``2 entry_error
    ||J||`` (eigenvalues) and ``2 n entry_error`` (log weights).
    """
    n = lam.shape[0]
    tol_lam = (8.0 * n * EPS + 2.0 * entry_error) * jacobi_norm(d, e)
    if n > 1 and not (np.all(np.isfinite(d)) and np.all(np.isfinite(e)) and np.all(e > 0)):
        return {"eigenvalues": (np.inf, tol_lam, 0), "weights": (np.inf, 8.0 * n * EPS, 0)}
    eigenvalues = _eigenvalue_check(lam, d, e, tol_lam, certify)
    at = np.arange(n) if certify else sample_indices(w)
    x = lam[at]
    m = x.shape[0]
    # the weights at lambda and at lambda -+ tol_lambda (how much they can change within
    # the eigenvalue bound), and within a backward error of J itself: two probes with
    # every entry moved by 8 n eps (||J|| for d, relative for e) with random signs (seeded)
    sd1, se1, sd2, se2 = _probe_signs(n)
    mats = [(d, e), (d + tol_lam * sd1, e * (1.0 + 8.0 * n * EPS * se1)),
            (d + tol_lam * sd2, e * (1.0 + 8.0 * n * EPS * se2))]
    d_all = np.stack([mat[0] for mat in mats], axis=1)
    e_all = np.stack([mat[1] for mat in mats], axis=1)
    pivmin = EPS * EPS * np.array([jacobi_norm(*mat) for mat in mats])
    owner = np.repeat(np.array([0, 1, 2]), [3 * m, m, m])
    logw = _twisted(d_all, e_all, pivmin, np.concatenate([x, x + tol_lam, x - tol_lam, x, x]),
                    owner)[0]
    own, up, down, probe1, probe2 = (logw[i * m:(i + 1) * m] for i in range(5))
    spread = np.maximum(np.abs(up - own), np.abs(down - own))
    for probe in (probe1, probe2):
        spread = np.maximum(spread, np.abs(probe - own))
    tol_w = 8.0 * n * EPS + n * n * EPS + 2.0 * n * entry_error + spread
    with np.errstate(divide="ignore"):  # a weight that underflowed to 0: an infinite error
        w_err = np.abs(own - np.log(w[at]))
    w_err[~np.isfinite(w_err)] = np.inf
    i_w = int(np.argmax(w_err / tol_w))
    return {"eigenvalues": eigenvalues,
            "weights": (float(w_err[i_w]), float(tol_w[i_w]), int(at[i_w]))}


def _eigenvalue_check(lam: FloatArray, d: FloatArray, e: FloatArray, tol: float,
                      certify: bool) -> tuple[float, float, int]:
    """``(residual, tol, index)`` of the eigenvalues (see :func:`jacobi_check`)."""
    import scipy.linalg

    n = lam.shape[0]
    if n == 1:
        return float(abs(d[0] - lam[0])), tol, 0
    if not certify:
        # eig(J)_i >= lambda_i - tol: at most i - 1 below; eig(J)_i < lambda_i + tol: i below
        below = sturm_counts(d, e, np.concatenate([lam - tol, lam + tol]))
        index = np.arange(n)
        wrong = np.flatnonzero(np.concatenate([below[:n] > index, below[n:] < index + 1]))
        if not wrong.size:
            return tol, tol, 0
        i = int(wrong[0] % n)
        lapack = scipy.linalg.eigvalsh_tridiagonal(d, -e)
        res = float(abs(lapack[i] - lam[i]))
        return (res if res > tol else float("inf")), tol, i
    err = np.abs(scipy.linalg.eigvalsh_tridiagonal(d, -e) - lam)
    i = int(np.argmax(err))
    return float(err[i]), tol, i


def sturm_counts(d: FloatArray, e: FloatArray, sigma: FloatArray) -> npt.NDArray[np.intp]:
    """The number of eigenvalues of J below each point of ``sigma`` (Sturm counts).

    The negative pivots of ``J - sigma I = L D L^T``, one recurrence
    ``q_j = d_j - sigma - e_(j-1)^2 / q_(j-1)`` vectorised over the points; a
    pivot 0 gives ``-inf`` next and then ``d_j - sigma`` (the limit of a tiny
    positive pivot, IEEE arithmetic as in LAPACK's ``dlaneg``).
    """
    e2 = e * e
    q = d[0] - sigma
    below: npt.NDArray[np.intp] = (q < 0).astype(np.intp)
    ratio = np.empty_like(q)
    negative = np.empty(q.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(1, d.shape[0]):
            np.divide(e2[j - 1], q, out=ratio)
            np.subtract(d[j], sigma, out=q)
            q -= ratio
            np.less(q, 0.0, out=negative)
            below += negative
    return below


@functools.lru_cache(maxsize=64)
def _probe_signs(n: int) -> tuple[FloatArray, ...]:
    """The random signs of the two probes of J of size n (seeded: the same every time)."""
    rng = np.random.default_rng(8)
    signs = [rng.choice([-1.0, 1.0], size) for _ in range(2) for size in (n, n - 1)]
    for arr in signs:
        arr.flags.writeable = False
    return tuple(signs)
