"""A-posteriori checks of reconstructed Jacobi matrices and chains (the tolerance design).

Every inverse-problem result is checked against the data it was computed
from, with a bound derived from the conditioning of the check itself; a
result that fails raises :class:`~segrocket.IllConditionedError` naming the
measured residual and the bound. Quantities:

``eps``
    The unit roundoff of doubles, 2**-53 (``np.finfo(float).eps / 2``).
eigenvalues of J
    ``eig(J)`` by the symmetric tridiagonal eigensolver (LAPACK ``stebz``
    bisection), backward stable: each computed eigenvalue is within
    ``c n eps ||J||`` of an exact one. The bound is ``tol_lambda = 8 n eps
    ||J||`` with ``||J|| = max |d| + 2 max e``.
weights of J
    The squared first component of the eigenvector for the *given*
    eigenvalue, computed from a twisted factorisation of ``J - lambda I``
    (the top-down and bottom-up pivot recurrences meet where the eigenvector
    is largest, so both run in their stable direction and every component is
    a product of ratios, kept in logarithms: no underflow down to 1e-308 and
    far below). Compared in ``log``: ``|log w_J - log w| <= tol_w,i`` with
    ``tol_w,i = 8 n eps + n^2 eps + s_i`` (the weights of a reconstructed J
    carry the rounding of its n node insertions, each a sweep of up to n
    rotations; measured up to 0.15 n^2 eps on Gauss-Legendre data), where
    ``s_i`` is how much ``log w_J`` changes when the eigenvalue moves by
    ``tol_lambda`` either way, or when every entry of J moves by its backward
    error (``tol_lambda`` on d, ``8 n eps`` relative on e; two probes with
    random signs), measured with the same factorisation: a weight that is
    sensitive to its eigenvalue or to J is only checked to the accuracy that
    a backward-stable J allows.

:func:`jacobi_checks` checks several matrices at once (the weights of all of
them, at all their points, in one pass of the factorisation); every number is
the one :func:`jacobi_check` of that matrix alone gives, to the bit.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .._validation import FloatArray

__all__ = ["EPS", "jacobi_norm", "twisted_log_weights", "jacobi_check", "jacobi_checks",
           "CheckItem"]

#: Unit roundoff of IEEE doubles.
EPS = float(np.finfo(float).eps) / 2.0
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
    """:func:`twisted_log_weights` of several matrices at once.

    Matrix j is ``(d[:, j], e[:, j])`` with its pivot floor ``pivmin[j]``;
    point i is ``lam[i]`` of matrix ``owner[i]``. Every point goes through the
    same operations as alone (the results are the same to the bit). A matrix
    of m >= 2 rows may be padded to n by rows ``d = inf``, ``e = 0``: its
    pivots are unchanged (the padded ones are inf, ``e^2 / inf = 0``), its
    ``gamma`` there NaN (never the twist), its bottom-up log sum stays ``-inf``
    down to row m - 1 (where it starts), so the results are those of the m
    rows alone, to the bit.

    The two pivot recurrences run side by side (top-down at row s, bottom-up
    at row n - 1 - s); the twist index r is then chosen over all rows at once
    (the first smallest ``|gamma|``), and the log-sum recurrences are run
    only as far as r needs (top-down above r, bottom-up below), on the points
    sorted by r so that those still running are one slice.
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


def jacobi_check(lam: FloatArray, w: FloatArray, d: FloatArray, e: FloatArray,
                 entry_error: float = 0.0) -> dict[str, tuple[float, float, int]]:
    """Measured residuals and bounds of J against its data (ascending ``lam``, ``sum w = 1``).

    Returns ``{"eigenvalues": (residual, bound, index), "weights": (residual, bound,
    index)}`` for the worst entry (largest residual / bound): eigenvalues as
    ``|eig(J)_i - lambda_i|`` against ``tol_lambda``, weights as
    ``|log w_J,i - log w_i|`` against ``tol_w,i``. A J with a zero or negative
    co-diagonal entry is not a Jacobi matrix and fails the weight check (residual inf).
    ``entry_error``: a relative error the entries of J are known to carry (an
    equivalent chain's estimated error): it widens the bounds by ``2 entry_error
    ||J||`` (eigenvalues) and ``2 n entry_error`` (log weights).
    """
    return jacobi_checks([(lam, w, d, e, entry_error)])[0]


#: ``(lam, w, d, e, entry_error)``: one matrix to check against its data.
CheckItem = tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]


def jacobi_checks(items: Sequence[CheckItem]) -> list[dict[str, tuple[float, float, int]]]:
    """:func:`jacobi_check` of several matrices (any sizes), the weights all in one pass.

    Each result is that of :func:`jacobi_check` alone, to the bit: matrices
    of fewer rows than the largest are padded by rows ``d = inf``, ``e = 0``
    (see :func:`_twisted`), and the eigenvalues of a matrix given twice (the
    same arrays) are computed once.
    """
    import scipy.linalg

    results: list[dict[str, tuple[float, float, int]]] = [{} for _ in items]
    eigenvalues: dict[tuple[int, int], FloatArray] = {}
    todo = []
    for k, (lam, _w, d, e, entry_error) in enumerate(items):
        n = lam.shape[0]
        tol_lam = (8.0 * n * EPS + 2.0 * entry_error) * jacobi_norm(d, e)
        if n > 1 and not (np.all(np.isfinite(d)) and np.all(np.isfinite(e)) and np.all(e > 0)):
            results[k] = {"eigenvalues": (np.inf, tol_lam, 0),
                          "weights": (np.inf, 8.0 * n * EPS, 0)}
            continue
        key = (id(d), id(e))
        if key not in eigenvalues:
            eigenvalues[key] = (scipy.linalg.eigvalsh_tridiagonal(d, -e) if n > 1
                                else d.copy())
        lam_err = np.abs(eigenvalues[key] - lam)
        # the weights at lambda and at lambda -+ tol_lambda (how much they can change within
        # the eigenvalue bound), and within a backward error of J itself: two probes with
        # every entry moved by 8 n eps (||J|| for d, relative for e) with random signs (seeded)
        sd1, se1, sd2, se2 = _probe_signs(n)
        matrices = [(d, e), (d + tol_lam * sd1, e * (1.0 + 8.0 * n * EPS * se1)),
                    (d + tol_lam * sd2, e * (1.0 + 8.0 * n * EPS * se2))]
        todo.append((k, tol_lam, lam_err, matrices))
    logw = _weights_of(items, todo)
    for (k, tol_lam, lam_err, _matrices), (at, up, down, probe1, probe2) in zip(todo, logw,
                                                                               strict=True):
        lam, w, _d, _e, entry_error = items[k]
        n = lam.shape[0]
        spread = np.maximum(np.abs(up - at), np.abs(down - at))
        for probe in (probe1, probe2):
            spread = np.maximum(spread, np.abs(probe - at))
        tol_w = 8.0 * n * EPS + n * n * EPS + 2.0 * n * entry_error + spread
        with np.errstate(divide="ignore"):  # a weight that underflowed to 0: an infinite error
            w_err = np.abs(at - np.log(w))
        w_err[~np.isfinite(w_err)] = np.inf
        i_lam = int(np.argmax(lam_err))
        i_w = int(np.argmax(w_err / tol_w))
        results[k] = {"eigenvalues": (float(lam_err[i_lam]), tol_lam, i_lam),
                      "weights": (float(w_err[i_w]), float(tol_w[i_w]), i_w)}
    return results


@functools.lru_cache(maxsize=64)
def _probe_signs(n: int) -> tuple[FloatArray, ...]:
    """The random signs of the two probes of J of size n (seeded: the same every time)."""
    rng = np.random.default_rng(8)
    signs = [rng.choice([-1.0, 1.0], size) for _ in range(2) for size in (n, n - 1)]
    for arr in signs:
        arr.flags.writeable = False
    return tuple(signs)


def _weights_of(items: Sequence[CheckItem],
                todo: list[tuple[int, float, FloatArray, list[tuple[FloatArray, FloatArray]]]]
                ) -> list[tuple[FloatArray, ...]]:
    """Log weights of every matrix of ``todo``: J at lambda, lambda + tol, lambda - tol,
    the two probes at lambda; those of 1 x 1 matrices and of the others in one pass each."""
    out: list[tuple[FloatArray, ...]] = [() for _ in todo]
    for single in (True, False):
        group = [g for g, (k, *_rest) in enumerate(todo) if (items[k][0].shape[0] == 1) == single]
        if not group:
            continue
        mats = [mat for g in group for mat in todo[g][3]]
        size = max(mat[0].shape[0] for mat in mats)
        d_all = np.full((size, len(mats)), np.inf)
        e_all = np.zeros((size - 1, len(mats)))
        for j, (d, e) in enumerate(mats):
            d_all[:d.shape[0], j], e_all[:e.shape[0], j] = d, e
        real = np.arange(size)[:, None] < np.array([mat[0].shape[0] for mat in mats])
        norm = np.abs(d_all).max(axis=0, initial=0.0, where=real)  # = jacobi_norm of each
        if size > 1:
            norm = norm + 2.0 * np.abs(e_all).max(axis=0)
        pivmin = EPS * EPS * np.maximum(norm, float(np.finfo(float).tiny))
        points, owner = [], []
        for j, g in enumerate(group):
            k, tol_lam, _lam_err, _matrices = todo[g]
            lam = items[k][0]
            points += [lam, lam + tol_lam, lam - tol_lam, lam, lam]
            n = lam.shape[0]
            owner.append(3 * j + np.repeat(np.array([0, 1, 2]), [3 * n, n, n]))
        logw = _twisted(d_all, e_all, pivmin, np.concatenate(points), np.concatenate(owner))[0]
        start = 0
        for g in group:
            n = items[todo[g][0]][0].shape[0]
            out[g] = tuple(logw[start + i * n:start + (i + 1) * n] for i in range(5))
            start += 5 * n
    return out
