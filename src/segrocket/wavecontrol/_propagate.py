"""Exact sampled step responses without a time loop, and their values between samples.

For ``z' = A z + B r`` from ``z(0) = 0`` the zero-order-hold step
``z_(k+1) = Phi z_k + Gamma`` (``[Phi Gamma] = expm([[A, B r], [0, 0]] dt)``) is
exact for a step. In augmented coordinates ``u = (z, 1)`` it is linear, ``u_(k+1) =
E u_k`` with ``E = [[Phi, Gamma], [0, 1]]``, and ``u_0 = (0, 1)``. Instead of n_t
sequential matrix-vector products the samples are split into ``m`` (at most 64) runs
of ``M`` consecutive samples: the states ``u_i`` of the first run (``i < M``) are built
by doubling (``u_(i + h) = E^h u_i`` for a whole stack of ``i`` at once, a few large
matrix products), the propagators ``E^(jM)`` (``j < m``) likewise, and every output
sample of every run at once as ``y_(jM + i) = (Y E^(jM)) u_i``: one matrix product of
the ``(n_out m) x (N + 1)`` rows ``Y E^(jM)`` by the ``(N + 1) x M`` states, whose
result is already the outputs in time order. Its cost, ``n_t n_out (N + 1)``
multiply-adds, is that of producing every output sample once.

Between samples the response is analytic: ``z(t_k + s) = E(s) z_k + g(s)``.
:meth:`Propagation.node_values` evaluates it exactly at 12 equispaced points of
``[t_k, t_k + dt]`` (the powers of one ``expm`` over ``dt / 11``, shared by
every interval and output), which the metric locator (:mod:`._metrics`)
interpolates by a degree-11 polynomial; with
at least 3 samples per period of the fastest resolved mode (``w dt <= 2.1``)
the interpolation error is below ~1e-10 of that mode's amplitude (``(w
dt)^12 / 12!`` times the node polynomial, ``<= 2e-5``), so crossings and
extrema found as roots of the interpolant are accurate to far better than
1e-6 s. A grid that resolves only the slower modes is evaluated on ``pieces``
equal pieces of each interval instead (12 nodes per piece, the powers of one
``expm`` over ``dt / (11 pieces)`` times the output rows); :func:`fast_modes`
bounds the modes it does not resolve.

Any input signal (:func:`forced_outputs`): with the input linear between two
consecutive samples (first-order hold), ``z' = A z + B u`` over a step ``h`` is
exact as ``z_(k+1) = Phi z_k + Gamma_0 u_k + Gamma_1 u_(k+1)`` from one ``expm``
of the augmented matrix ``[[A h, B h, 0], [0, 0, I], [0, 0, 0]]``, shared by every
step of the same length (one ``expm`` for a uniform grid; a non-uniform grid's
steps are grouped by length, equal to the rounding of the time values). The
recursion runs over ``m`` (at most 64) runs of ``M`` consecutive samples, all runs
at once: one pass gives each run's forced state from rest, the run starts follow by
``Phi^M`` (``m`` products), and a second pass from the true starts gives every
sample: ``2 M`` products of ``(N x N)`` by ``(N x m)``, the cost of the plain
recursion without its ``n_t`` Python steps.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg

from .._errors import IllConditionedError
from .._validation import FloatArray
from ._metrics import NODES

__all__ = ["Propagation", "propagate", "balance", "FastModes", "fast_modes",
           "forced_outputs", "step_groups"]

#: Most runs of samples; the stack of their propagators holds at most _STACK numbers.
_MAX_RUNS = 64
_STACK = 1 << 21


def balance(A: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(T^-1 A T, diag(T))``: LAPACK's diagonal balancing by powers of two (no permutation).

    (SciPy casts the scaling factors to int on the way, which warns for factors
    beyond 2**63 as the lag and delay states of a 1e-12 s loop have; the
    factors themselves are exact.)
    """
    A = np.asarray(A)
    if A.ndim == 2 and A.shape[0] == A.shape[1] and A.size and A.dtype.char in "fdFD" \
            and np.isfinite(A).all():  # LAPACK's gebal itself, as matrix_balance calls it
        gebal = scipy.linalg.get_lapack_funcs("gebal", (A,))
        Ab, _lo, _hi, scale, info = gebal(A, scale=1, permute=0)
        if info == 0:
            return Ab, scale
    with np.errstate(invalid="ignore"):  # (its refusals and its empty matrices)
        Ab, T = scipy.linalg.matrix_balance(A, permute=False)
    return Ab, np.diag(T).copy()


class Propagation:
    """Sampled outputs of a step response, and exact evaluation between the samples.

    ``y``: the outputs at every sample, shape (n_out, n) (a view of the product that
    computes them); ``stride``: the number of consecutive samples ``M`` whose states
    are kept (``y`` is made of ``m`` runs of ``M`` samples, see the module notes).
    """

    def __init__(self, A: FloatArray, B: FloatArray, Y: FloatArray, t_end: float,
                 n_samples: int, pieces: int = 1) -> None:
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
        self.pieces = pieces
        aug = np.zeros((N1, N1))
        aug[:N, :N], aug[:N, N] = A, B
        # propagator over dt / ((NODES - 1) pieces): its powers give the states at the
        # equispaced nodes of every piece of a sample interval and, NODES - 1 of them, one
        # piece; ``pieces`` pieces make a sample
        sub = _augmented(scipy.linalg.expm(aug * (self.dt / ((NODES - 1) * pieces))))
        Ya = np.hstack([Y, np.zeros((Y.shape[0], 1))])
        if pieces == 1:
            nodes = _powers(sub, NODES)
            E = _augmented(nodes[-1])  # [[Phi, Gamma], [0, 1]]
            # every output row times the node propagators: the values at the nodes of
            # interval k are RE[row] @ u_k (:meth:`node_values`)
            self._RE = np.matmul(Ya, nodes).transpose(1, 0, 2)  # (n_out, NODES, N1)
        else:
            # the sample propagator by its own expm (not as a power of the node propagator:
            # the samples' rounding grows with the powers taken); the rows times the node
            # propagators directly (not the stack of the propagators: n_out <~ N1)
            E = _augmented(scipy.linalg.expm(aug * self.dt))
            self._RE = _row_powers(Ya, sub, (NODES - 1) * pieces + 1)
        m = max(1, min(_MAX_RUNS, n_samples, _STACK // (N1 * N1)))
        M = -(-n_samples // m)
        self.stride = M
        # the states u_i = E^i u_0 of the first M samples, by doubling
        U = np.zeros((N1, M))
        U[N, 0] = 1.0
        step = E  # E^have
        have = 1
        while have < M:
            take = min(have, M - have)
            U[:, have:have + take] = step @ U[:, :take]
            have += take
            if have < M:
                step = _augmented(step @ step)
        self._U = U
        # E^(jM), j < m: the propagators from the first run of samples to the others
        self._pw = _powers(_augmented(np.linalg.matrix_power(E, M)), m)
        R = np.matmul(Ya, self._pw).transpose(1, 0, 2)  # (n_out, m, N1): Y E^(jM)
        # y[o, jM + i] = R[o, j] . u_i: every output sample as one matrix product, laid out
        # in time order
        flat = (R.reshape(Y.shape[0] * m, N1) @ U).reshape(Y.shape[0], m * M)
        self.y = flat[:, :n_samples]

    def _states(self, ks: np.ndarray) -> FloatArray:
        """The (balanced, augmented) states at samples ``ks``, shape (N1, P): one product
        per run ``j = k // M`` (``E^(jM)`` times the kept states of every k in it)."""
        j, i = np.divmod(ks, self.stride)
        states = np.empty((self._U.shape[0], ks.size))
        for jj, sel in _groups(j):
            # (the first run's states are kept as they are: E^0 = I)
            states[:, sel] = self._pw[jj] @ self._U[:, i[sel]] if jj else self._U[:, i[sel]]
        return states

    def state(self, k: int) -> FloatArray:
        """The exact (balanced) state at sample k."""
        return np.asarray(self._states(np.array([k]))[:-1, 0])

    def velocities(self, Vz: FloatArray) -> FloatArray:
        """Rows ``Vz`` (unbalanced) at up to 1024 equispaced samples of the first run (the
        first ``1/m`` of the response, where its transient is), at the start of every
        run and at the last sample: shape (n_v, P)."""
        Vb = np.hstack([Vz * self.scaling[None, :], np.zeros((Vz.shape[0], 1))])
        M, m = self.stride, self._pw.shape[0]
        first = np.arange(0, M, max(1, M // 1024))
        starts = np.arange(1, m) * M
        starts = starts[starts < self.n - 1]
        # the first run's states are kept; a run's start is E^(jM) times the first state
        states = np.hstack([self._U[:, first], (self._pw[1:1 + starts.size] @ self._U[:, 0]).T,
                            self._states(np.array([self.n - 1]))])
        return np.asarray(Vb @ states)

    def node_values(self, ks: np.ndarray, rows: np.ndarray) -> FloatArray:
        """Output ``rows[p]`` at the ``(NODES - 1) pieces + 1`` equispaced points of
        ``[t_ks[p], t_ks[p] + dt]`` (ends included) for every p at once: shape ``(P,
        (NODES - 1) pieces + 1)``, the NODES nodes of piece ``j`` in columns ``(NODES - 1) j
        ..  (NODES - 1) (j + 1)``.

        The states at the interval starts take one matrix product per run of samples
        (:meth:`_states`), the node values one product per output row (its node
        propagators times those states)."""
        ks = np.asarray(ks, dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        states = self._states(ks)
        values = np.empty((ks.size, self._RE.shape[1]))
        for row, sel in _groups(rows):
            values[sel] = (self._RE[row] @ states[:, sel]).T
        return values


def _groups(keys: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """``(key, positions)`` for every distinct key of ``keys``."""
    if keys.size == 0:
        return []
    order = np.argsort(keys, kind="stable")
    cuts = np.flatnonzero(np.diff(keys[order])) + 1
    return [(int(keys[part[0]]), part) for part in np.split(order, cuts)]


def _augmented(E: FloatArray) -> FloatArray:
    """``E`` with its last row set to exactly (0, ..., 0, 1) (the constant input state)."""
    E[-1, :-1] = 0.0
    E[-1, -1] = 1.0
    return E


def _row_powers(Y: FloatArray, E: FloatArray, count: int) -> FloatArray:
    """``Y E^0 .. Y E^(count - 1)`` as an (n_rows, count, n) array, by doubling (one product
    of the rows found so far with ``E^h`` per doubling)."""
    rows, n = Y.shape
    out = np.empty((count, rows, n))
    out[0] = Y
    have = 1
    step = E  # E^have
    while have < count:
        take = min(have, count - have)
        out[have:have + take] = (out[:take].reshape(take * rows, n) @ step).reshape(
            take, rows, n)
        have += take
        if have < count:
            step = step @ step
    return out.transpose(1, 0, 2)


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


class FastModes:
    """A bound on the oscillating part of the step response's modes faster than a cutoff.

    For ``z' = A z + B`` from 0 with distinct eigenvalues ``lambda_i`` (eigenvectors ``V``
    of the balanced matrix), output ``o`` is ``sum_i c_oi beta_i / lambda_i (exp(lambda_i
    t) - 1)`` (``c = Y V``, ``beta = V^-1 B``). The modes above the cutoff add a constant
    (exact for any interpolating polynomial) and ``g_o(t) = sum_i c_oi beta_i / lambda_i
    exp(lambda_i t)``, ``|g_o(t)| <= sum_i |c_oi beta_i / lambda_i| exp(Re lambda_i t)``.
    The computed decomposition is accurate to about ``n eps kappa(V)`` of the modal sums
    (first-order eigenvector perturbation, Golub and Van Loan, *Matrix Computations*, 4th
    ed., 2013, Sec. 7.2): the amplitudes are enlarged by that factor and a floor of it
    times every mode's ``|c_oi beta_i / lambda_i|`` is added.

    Attributes: ``rates`` (n_f,) the ``Re lambda_i`` of the fast modes, ``amps`` (n_out,
    n_f), ``floor`` (n_out,), ``count`` (distinct fast modes, conjugate pairs once).
    """

    def __init__(self, rates: FloatArray, amps: FloatArray, floor: FloatArray,
                 count: int) -> None:
        self.rates, self.amps, self.floor, self.count = rates, amps, floor, count

    def bound(self, times: FloatArray, rows: np.ndarray | None = None) -> FloatArray:
        """The bound at ``times`` for output ``rows`` (default all), shape (R, len(times))."""
        amps = self.amps if rows is None else self.amps[rows]
        floor = self.floor if rows is None else self.floor[rows]
        with np.errstate(over="ignore"):  # (a growing mode's bound: inf)
            grow = np.exp(np.multiply.outer(self.rates, np.asarray(times, dtype=float)))
        return np.asarray(amps @ grow + floor[:, None])


def fast_modes(A: FloatArray, B: FloatArray, Y: FloatArray, cutoff: float) -> FastModes:
    """:class:`FastModes` of ``z' = A z + B``, outputs ``Y z``, above ``cutoff`` [rad/s].

    Raises
    ------
    IllConditionedError
        If the eigenvectors are too ill-conditioned (``n eps kappa(V) > 1e-3``) to bound
        the fast modes.
    """
    Ab, t = balance(A)
    Bb, Yb = B / t, Y * t[None, :]
    lam, V = scipy.linalg.eig(Ab)
    n = lam.size
    kappa = float(np.linalg.cond(V))
    rel = n * float(np.finfo(float).eps) * kappa
    if not np.isfinite(rel) or rel > 1e-3:
        raise IllConditionedError(
            f"the closed-loop eigenvectors (condition number {kappa:.3g}) cannot bound the "
            f"modes faster than {cutoff:.4g} rad/s (n eps kappa = {rel:.3g} > 1e-3): sample "
            f"every mode (raise n_samples or lower t_end)")
    beta = np.linalg.solve(V, Bb)
    big = float(np.abs(lam).max()) if n else 0.0
    live = np.abs(lam) > 1e3 * n * float(np.finfo(float).eps) * big  # (not the rigid zeros)
    amp = np.zeros((Yb.shape[0], n))
    amp[:, live] = np.abs((Yb @ V[:, live]) * (beta[live] / lam[live])[None, :])
    fast = np.abs(lam) > cutoff
    count = int(np.sum(fast & (lam.imag >= 0)))
    return FastModes(lam.real[fast].copy(), amp[:, fast] * (1.0 + rel), rel * amp.sum(axis=1),
                     count)


def propagate(A: FloatArray, B: FloatArray, Y: FloatArray, t_end: float,
              n_samples: int, pieces: int = 1) -> Propagation:
    """The step response ``Y z(t)`` of ``z' = A z + B`` on ``linspace(0, t_end, n_samples)``,
    evaluated between samples on ``pieces`` pieces of every sample interval."""
    return Propagation(A, B, Y, t_end, n_samples, pieces)


#: Runs of fewer steps than this are propagated one step at a time.
_SHORT_RUN = 4 * _MAX_RUNS


def step_groups(t: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """``(lengths, label)``: the distinct step lengths of the grid ``t`` and the group
    of every step (``lengths[label[k]]`` is ``t[k + 1] - t[k]``).

    Steps that differ by less than the rounding of the time values (``8 eps
    max|t|``) are one length (their mean); a uniform grid has one."""
    h = np.diff(t)
    tol = 8.0 * float(np.finfo(float).eps) * float(np.abs(t).max())
    order = np.argsort(h, kind="stable")
    hs = h[order]
    first = np.r_[False, np.diff(hs) > tol]  # a new group at every gap above tol
    label_sorted = np.cumsum(first)
    span = np.maximum.reduceat(hs, np.r_[0, np.flatnonzero(first)]) - hs[np.r_[
        0, np.flatnonzero(first)]]
    if np.any(span > tol):  # steps creeping up by less than tol: cut by each group's first
        first[:] = False
        start = 0
        for i in range(1, hs.size):
            if hs[i] - hs[start] > tol:
                first[i] = True
                start = i
        label_sorted = np.cumsum(first)
    label = np.empty_like(label_sorted)
    label[order] = label_sorted
    lengths = np.bincount(label_sorted, weights=hs) / np.bincount(label_sorted)
    return lengths, label


def _hold(Ab: FloatArray, Bb: FloatArray, h: float
          ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Phi, Gamma_0, Gamma_1)`` of the first-order hold over a step ``h``."""
    N, p = Bb.shape
    aug = np.zeros((N + 2 * p, N + 2 * p))
    aug[:N, :N] = Ab * h
    aug[:N, N:N + p] = Bb * h
    aug[N:N + p, N + p:] = np.eye(p)
    E = scipy.linalg.expm(aug)
    G1 = E[:N, N + p:]
    return E[:N, :N], E[:N, N:N + p] - G1, G1


def _recur(Phi: FloatArray, W: FloatArray, z: FloatArray, Y: FloatArray,
           out: FloatArray) -> FloatArray:
    """``z_(i+1) = Phi z_i + W[:, i]`` from ``z``: ``out[:, i] = Y z_(i+1)`` for every
    column of ``W``; returns the last state. Blockwise over runs (module notes)."""
    L = W.shape[1]
    if L < _SHORT_RUN:
        for i in range(L):
            z = Phi @ z + W[:, i]
            out[:, i] = Y @ z
        return z
    N = Phi.shape[0]
    m = _MAX_RUNS
    M = -(-L // m)
    Wr = np.zeros((N, m * M))
    Wr[:, :L] = W
    Wr = Wr.reshape(N, m, M)  # run j holds the steps jM .. jM + M - 1
    F = np.zeros((N, m))
    for i in range(M):  # every run's state from rest
        F = Phi @ F + Wr[:, :, i]
    PhiM = np.linalg.matrix_power(Phi, M)
    S = np.empty((N, m))
    S[:, 0] = z
    for j in range(m - 1):  # the true run starts
        S[:, j + 1] = PhiM @ S[:, j] + F[:, j]
    outs = np.empty((Y.shape[0], m, M))
    last_run, last_i = divmod(L - 1, M)
    for i in range(M):  # every sample, from the true starts
        S = Phi @ S + Wr[:, :, i]
        outs[:, :, i] = Y @ S
        if i == last_i:
            z = S[:, last_run].copy()
    out[:, :] = outs.reshape(Y.shape[0], m * M)[:, :L]
    return z


def forced_outputs(A: FloatArray, Bu: FloatArray, Y: FloatArray, t: FloatArray,
                   U: FloatArray, z0: FloatArray) -> FloatArray:
    """``Y z(t_k)`` of ``z' = A z + Bu u``, ``z(t_0) = z0``, ``u`` linear between the samples
    ``U[:, k]`` at ``t[k]`` (exact first-order hold, module notes): shape (n_out, n_t).

    ``Bu``: shape (N, p) (p may be 0); ``t`` strictly increasing; ``U``: shape (p, n_t).
    Computed in balanced coordinates (:func:`balance`)."""
    Ab, s = balance(A)
    Bb, Yb, zb = Bu / s[:, None], Y * s[None, :], z0 / s
    N, p = Bb.shape
    n_t = t.size
    out = np.empty((Y.shape[0], n_t))
    out[:, 0] = Yb @ zb
    if n_t == 1:
        return out
    lengths, label = step_groups(t)
    holds = [_hold(Ab, Bb, float(h)) for h in lengths]
    W = np.zeros((N, n_t - 1))
    if p:
        for g, sel in _groups(label):
            _Phi, G0, G1 = holds[g]
            W[:, sel] = G0 @ U[:, sel] + G1 @ U[:, sel + 1]
    # runs of consecutive steps of one length share their propagator
    cuts = np.r_[0, np.flatnonzero(np.diff(label)) + 1, n_t - 1]
    z = zb
    for a, b in itertools.pairwise(cuts):
        z = _recur(holds[int(label[a])][0], W[:, a:b], z, Yb, out[:, a + 1:b + 1])
    return out
