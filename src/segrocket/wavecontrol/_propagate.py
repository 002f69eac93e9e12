"""Exact sampled step responses without a time loop, and metrics located between samples.

For ``z' = A z + B r`` from ``z(0) = 0`` the zero-order-hold step
``z_(k+1) = Phi z_k + Gamma`` (``[Phi Gamma] = expm([[A, B r], [0, 0]] dt)``) is
exact for a step. In augmented coordinates ``u = (z, 1)`` it is linear, ``u_(k+1) =
E u_k`` with ``E = [[Phi, Gamma], [0, 1]]``, and ``u_0 = (0, 1)``. Instead of n_t
sequential matrix-vector products the samples are computed in blocks of ``m`` (at most
64): the powers ``E^j`` (``j < m``) and the block starts ``u_(im)`` are built by
doubling (a few large matrix products: ``E^(j + h) = E^j E^h`` for a whole stack of
``j`` at once, ``u_((i + h) m) = E^(hm) u_(im)`` for a whole stack of ``i``), and the
outputs of every block at once as ``y_(im + j) = (Y E^j) u_(im)``, one matrix product
per output.

Between samples the response is analytic: ``z(t_k + s) = E(s) z_k + g(s)``.
:meth:`Propagation.intervals` evaluates it exactly at 12 equispaced points of
``[t_k, t_k + dt]`` (the powers of one ``expm`` over ``dt / 11``, shared by
every interval and output) and interpolates by a degree-11 polynomial; with
at least 3 samples per period of the fastest resolved mode (``w dt <= 2.1``)
the interpolation error is below ~1e-10 of that mode's amplitude (``(w
dt)^12 / 12!`` times the node polynomial, ``<= 2e-5``), so crossings and
extrema found as roots of the interpolant are accurate to far better than
1e-6 s.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .._validation import FloatArray

__all__ = ["Propagation", "propagate", "balance", "batch_maximum", "batch_last_crossing"]

_NODES = 12
#: Longest block of samples; the stack of powers E^j holds at most _STACK numbers.
_MAX_BLOCK = 64
_STACK = 1 << 21


def balance(A: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(T^-1 A T, diag(T))``: LAPACK's diagonal balancing by powers of two (no permutation).

    (SciPy casts the scaling factors to int on the way, which warns for factors
    beyond 2**63 as the lag and delay states of a 1e-12 s loop have; the
    factors themselves are exact.)
    """
    with np.errstate(invalid="ignore"):
        Ab, T = scipy.linalg.matrix_balance(A, permute=False)
    return Ab, np.diag(T).copy()


class Propagation:
    """Sampled outputs of a step response, and exact evaluation between the samples.

    ``y``: the outputs at every sample, shape (n_out, n); ``y3``: the same laid
    out by blocks, shape (n_out, M, m) (padded past the last sample with its
    value), for block-wise screening.
    """

    def __init__(self, A: FloatArray, B: FloatArray, Y: FloatArray, t_end: float,
                 n_samples: int) -> None:
        N = A.shape[0]
        N1 = N + 1
        # work in balanced coordinates z = T z_b: expm of a balanced matrix is accurate even
        # when the lag and delay states of a 1e-12 s loop put entries ~1e24 into A
        A, t = balance(A)
        B, Y = B / t, Y * t[None, :]
        self.scaling = t
        self.n = n_samples
        self.dt = t_end / (n_samples - 1)
        self.t = np.linspace(0.0, t_end, n_samples)
        aug = np.zeros((N1, N1))
        aug[:N, :N], aug[:N, N] = A, B
        # propagator over dt / (NODES - 1): its powers give the states at equispaced points
        # of every sample interval (interpolation nodes) and, NODES - 1 of them, one sample
        sub = _augmented(scipy.linalg.expm(aug * (self.dt / (_NODES - 1))))
        nodes = _powers(sub, _NODES)
        E = _augmented(nodes[-1])  # [[Phi, Gamma], [0, 1]]
        m = max(1, min(_MAX_BLOCK, n_samples, _STACK // (N1 * N1)))
        M = -(-n_samples // m)
        self.block, self.n_blocks = m, M
        self._pw = _powers(E, m)  # E^j, j < m
        # block starts u_(im) = E^(im) u_0 for i < M, by doubling
        U = np.zeros((N1, M))
        U[N, 0] = 1.0
        step = _augmented(self._pw[-1] @ E)  # E^m
        have = 1
        while have < M:
            take = min(have, M - have)
            U[:, have:have + take] = step @ U[:, :take]
            have += take
            if have < M:
                step = _augmented(step @ step)
        self._U = U
        Ya = np.hstack([Y, np.zeros((Y.shape[0], 1))])
        R = np.matmul(Ya, self._pw)  # (m, n_out, N1): Y E^j
        # y[o, i m + j] = R[j, o] . U[:, i], for every output o as one product
        self.y3 = np.matmul(U.T, R.transpose(1, 2, 0))  # (n_out, M, m)
        flat = self.y3.reshape(Y.shape[0], M * m)
        flat[:, n_samples:] = flat[:, n_samples - 1:n_samples]  # padding: the last sample
        self.y = flat[:, :n_samples]
        # monomial coefficients (highest first) in x = 2 (t - t_k) / dt - 1 from node values
        self._fit = np.linalg.inv(np.vander(np.linspace(-1.0, 1.0, _NODES), _NODES))
        # every output row times the node propagators: the values at the nodes of interval k
        # are RE[row] @ u_k (for the batched interpolants of :meth:`intervals`)
        self._RE = np.matmul(Ya, nodes).transpose(1, 0, 2)  # (n_out, NODES, N1)

    def state(self, k: int) -> FloatArray:
        """The exact (balanced) state at sample k."""
        i, j = divmod(k, self.block)
        return np.asarray(self._pw[j, :-1] @ self._U[:, i])

    def velocities(self, Vz: FloatArray) -> FloatArray:
        """Rows ``Vz`` (unbalanced) at every block start and at the last sample, (n_v, M + 1)."""
        Vb = Vz * self.scaling[None, :]
        tops = Vb @ self._U[:-1]
        return np.asarray(np.hstack([tops, (Vb @ self.state(self.n - 1))[:, None]]))

    def intervals(self, ks: np.ndarray, rows: np.ndarray) -> FloatArray:
        """Interpolant coefficients (highest first, in ``x``) of output ``rows[p]`` on
        ``[t_ks[p], t_ks[p] + dt]`` for every p at once: shape ``(P, NODES)``."""
        ks = np.asarray(ks, dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        i, j = np.divmod(ks, self.block)
        N1 = self._U.shape[0]
        values = np.empty((ks.size, _NODES))
        chunk = max(1, _STACK // (N1 * N1))  # intervals per gathered stack of E^j
        for lo in range(0, ks.size, chunk):
            sl = slice(lo, lo + chunk)
            states = np.einsum("pab,bp->pa", self._pw[j[sl]], self._U[:, i[sl]])
            values[sl] = np.einsum("pmb,pb->pm", self._RE[rows[sl]], states)
        return np.asarray(values @ self._fit.T)


def _augmented(E: FloatArray) -> FloatArray:
    """``E`` with its last row set to exactly (0, ..., 0, 1) (the constant input state)."""
    E[-1, :-1] = 0.0
    E[-1, -1] = 1.0
    return E


def _powers(E: FloatArray, count: int) -> FloatArray:
    """``E^0 .. E^(count - 1)`` as a (count, n, n) stack, by doubling (one product of the
    whole stack with ``E^h`` per doubling)."""
    n = E.shape[0]
    out = np.empty((count, n, n))
    out[0] = np.eye(n)
    have = 1
    step = E  # E^have
    while have < count:
        take = min(have, count - have)
        out[have:have + take] = (out[:take].reshape(take * n, n) @ step).reshape(take, n, n)
        have += take
        if have < count:
            step = out[have - 1] @ E
    return out


def batch_maximum(coef: FloatArray, sign: FloatArray) -> FloatArray:
    """``max`` of ``sign[p] * p_p(x)`` on [-1, 1] for every row p of ``coef`` (P, NODES):
    the best of the 48-point grid, refined by Newton's method on the derivative (8 steps,
    vectorised) where the grid's best is interior."""
    c = coef * np.asarray(sign, dtype=float)[:, None]
    v = c @ _GRID_POWERS
    i = np.argmax(v, axis=1)
    best = v[np.arange(v.shape[0]), i]
    interior = (i > 0) & (i < _GRID.size - 1)
    if np.any(interior):
        ci = c[interior]
        d1 = ci[:, :-1] * _DERIV1
        d2 = ci[:, :-2] * _DERIV2
        x = _GRID[i[interior]]
        for _ in range(8):
            den = _horner_rows(d2, x)
            step = _horner_rows(d1, x) / np.where(den == 0, -1.0, den)
            x = np.clip(x - step, -1.0, 1.0)
        best[interior] = np.maximum(best[interior], _horner_rows(ci, x))
    return np.asarray(best)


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


_GRID = np.linspace(-1.0, 1.0, 4 * _NODES)
_GRID_POWERS = np.vander(_GRID, _NODES).T  # (NODES, 48): coef @ this = values on the grid
_DERIV1 = np.arange(_NODES - 1, 0, -1, dtype=float)  # d/dx of x^(NODES-1-k), k < NODES - 1
_DERIV2 = _DERIV1[:-1] * (_DERIV1[:-1] - 1.0)


def propagate(A: FloatArray, B: FloatArray, Y: FloatArray, t_end: float,
              n_samples: int) -> Propagation:
    """The step response ``Y z(t)`` of ``z' = A z + B`` on ``linspace(0, t_end, n_samples)``."""
    return Propagation(A, B, Y, t_end, n_samples)
