"""Gain, phase and delay margins of a SISO loop: one structured frequency sweep.

For the loop gain ``L(s)`` (negative unity feedback) the margins follow from
its crossovers on the imaginary axis: the gain crossovers ``|L(j w)| = 1``
(phase and delay margins) and the phase crossovers ``Im L(j w) = 0, Re L < 0``
(gain margins). They are found in four steps:

1. **Frequency response.** ``L(j w)`` is evaluated in a form whose accuracy
   does not depend on the spread of the poles. A loop of
   :func:`segrocket.close_loop` is the connection of its plant (the complex
   Schur form of its first-order matrix, ``O(n^2)`` per frequency), its
   4-state controller, the lag ``1 / (1 + tau s)`` and the Padé sections
   ``(1 - s h/2 + (s h)^2/12) / (1 + s h/2 + (s h)^2/12)`` in closed form:
   a lag of 1e-15 s or the sections of a 1e-15 s delay enter by their value,
   never through an eigenproblem that mixes their ``1e15`` scale with the
   plant's. A general realisation ``(A, B, C, D)`` is evaluated on the
   complex Schur form of its balanced ``A``.
2. **Sweep.** A logarithmic grid (24 points a decade) from ``floor`` to ten
   times the largest pole, plus points at ``Im p + k |Re p|`` around every pole
   ``p`` (resonances as narrow as their damping, at least ``1e-6 |p|``),
   refined wherever ``L`` changes by more than 10 % (50 % away from ``|L| =
   1`` and the negative real axis) between neighbours, except between
   neighbours both beyond ``|L| = 1e4`` or both below ``1e-4`` (the approach
   to a pole or a zero on the axis): an interval whose change is ``r`` times
   the allowed one is split into ``ceil(r)`` (2 to 8) geometrically equal
   pieces, one next to a pole on the axis (``L`` not finite at an end) gets
   at once the points that repeated bisection towards the pole would place.
   The sweep evaluates the plant and the controller by their partial
   fractions where their eigenvectors are well conditioned (``O(n)`` a
   frequency), the refinement always on the Schur form.
3. **Bracketing and refinement.** Every sign change of ``log |L|`` and of
   ``Im L`` (with ``Re L < 0``) between neighbours is refined, all brackets
   together, by the Illinois variant of regula falsi with a bisection whenever
   three steps fail to halve the bracket (Dowell and Jarratt 1971; the
   bracket at least halves every four evaluations), to 4 ulp, and
   kept only if the crossing holds on ``L``
   itself to 1e-8 (phase crossovers also only where ``|L| < 1e8``: closer to
   an undamped pole the crossing is set by rounding, and a lower gain margin
   below 1e-8 is reported as 0).
4. **Cross-check.** The crossovers of a well-conditioned realisation of the
   loop (the loop itself, or its ideal-actuator-and-sensor loop when the lag
   and delay poles lie more than ``1e4`` times above every crossover found)
   are the imaginary eigenvalues of the Hamiltonian matrix ``[[A - B D C / R,
   -B B^T / R], [C^T C / R, -(A - B D C / R)^T]]``, ``R = D^2 - 1`` (Boyd,
   Balakrishnan and Kabamba 1989) and the imaginary finite generalised
   eigenvalues of the Rosenbrock pencil of ``L(s) - L(-s)``. Each one the
   sweep did not find is searched for again by a dense local sweep, so a
   crossover is missed only if both methods miss it. A margin is ``inf``
   only when neither finds a crossover.

For a loop stable at unit gain, the smallest gain above 1 (below 1) with
``k L(j w) = -1`` is the upper (lower) gain margin, and the smallest delay
``tau`` with ``exp(-j w tau) L(j w) = -1`` at a gain crossover ``w`` is the
delay margin (the closed-loop poles can reach the imaginary axis only there).
Frequencies below ``floor`` are not crossings: there the rigid-body double
integrator of the plant puts ``L`` on the negative real axis at infinite gain.

References
----------
S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for computing the
H-infinity norm of a transfer matrix and related problems", Math. Control
Signals Systems 2 (1989) 207-219. M. Dowell and P. Jarratt, "A modified regula
falsi method for computing the root of an equation", BIT 11 (1971) 168-174.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import scipy.linalg

from .._errors import IllConditionedError, TuningError
from .._threads import blas_threads
from .._validation import FloatArray
from ._closed_loop import ClosedLoop
from ._propagate import balance

__all__ = ["loop_margins", "loop_margins_batch", "margins_of", "StateSpaceResponse"]

#: A refined crossing must satisfy ``|L| = 1`` or ``Im L = 0`` to this relative accuracy.
VERIFY = 1e-8
#: Grid points per decade of the base sweep.
PER_DECADE = 24
#: Offsets ``k`` of the points ``Im p + k |Re p|`` placed around every pole ``p``.
AROUND = np.array([-16.0, -8.0, -4.0, -2.0, -1.0, -0.5, -0.25, 0.0,
                   0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0])
#: Largest relative change of ``L`` between neighbours near a crossing / elsewhere.
NEAR, FAR = 0.1, 0.5
#: Most pieces an interval of the sweep is split into in one round.
SPLIT = 8
#: Bound on the number of frequencies of one sweep.
MAX_POINTS = 200_000
#: Frequencies evaluated together.
CHUNK = 4096
#: Between neighbours both above ``BIG`` or both below ``1 / BIG`` in magnitude ``L`` is not
#: resolved further (a crossing there would need ``L`` to change by that factor).
BIG = 1e4
#: Lag and delay poles this many times above every crossover are "fast".
FAST = 1e4
#: Regula falsi steps allowed to shrink a bracket by less than half before a bisection.
_PATIENCE = 3
#: Largest plant order (states) searched in a batch (:func:`loop_margins_batch`): its
#: evaluation costs ``O(n^2)`` a frequency in the sweep too, where a single loop's partial
#: fractions cost ``O(n)``.
BATCH_STATES = 40


class _Response(Protocol):
    poles: np.ndarray
    at_infinity: float

    def __call__(self, w: FloatArray) -> np.ndarray: ...

    def sweep(self, w: FloatArray) -> np.ndarray: ...


_trsv = scipy.linalg.blas.get_blas_funcs("trsv", dtype=complex)


class _StateSpace:
    """``L(j w) = c (j w - T)^-1 b + d`` on the complex Schur form ``T`` of the balanced ``A``.

    Calling it solves the triangular systems (backward stable, ``O(n^2)`` a
    frequency). :meth:`sweep` uses the partial fractions ``sum r_i / (j w - p_i)``
    (``O(n)``) of the poles above ``1e-6`` times the largest, decoupled from the
    cluster at 0 by a Sylvester equation, when their eigenvectors are well
    conditioned (condition number at most ``1e8``), for the sweep's brackets; every
    crossing is refined and verified on the triangular solves.
    """

    def __init__(self, A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, *,
                 modal: bool = True) -> None:
        Ab, t = balance(A)
        n = Ab.shape[0]
        T, Z = scipy.linalg.schur(Ab, output="complex")
        select = np.abs(np.diag(T)) > 1e-6 * float(np.abs(np.diag(T)).max(initial=0.0))
        k = int(select.sum()) if modal else 0  # (no partial fractions: no reordering)
        if 0 < k < n:  # the poles at 0 last
            T, Z, *_ = scipy.linalg.lapack.ztrsen(select.astype(np.int32), T, Z, job="N")
        self._T = T
        self.norm = float(np.abs(T).max(initial=0.0))   # max |T|, for pole tolerances
        self._b = Z.conj().T @ (B[:, 0] / t)
        self._C = (C * t[None, :]) @ Z          # every output row (``responses``)
        self._D = np.asarray(D[:, 0], dtype=float)
        self._c = self._C[0]
        self.at_infinity = float(D[0, 0])
        self.poles = np.diag(T).copy()
        self._M: np.ndarray | None = None  # -T with the diagonal of the last frequency
        self._modal: tuple[np.ndarray, np.ndarray, _StateSpace | None] | None = None
        if n == 0 or k == 0:
            return
        T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
        with np.errstate(all="ignore"):
            X = scipy.linalg.solve_sylvester(T11, -T22, -T12) if k < n else np.zeros((k, 0))
            values, V = np.linalg.eig(T11)
            if not np.isfinite(V).all() or np.linalg.cond(V) > 1e8:
                return
            residues = (self._c[:k] @ V) * np.linalg.solve(V, self._b[:k] - X @ self._b[k:])
        rest = None
        if k < n:
            rest = _StateSpace.__new__(_StateSpace)
            rest._T, rest._b = T22, self._b[k:]
            rest._c = self._c[:k] @ X + self._c[k:]
            rest.at_infinity, rest.poles, rest._modal = 0.0, np.diag(T22).copy(), None
            rest._M = None
        self._modal = (values, residues, rest)

    def __call__(self, w: FloatArray) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        n = self._T.shape[0]
        out = np.full(w.shape, complex(self.at_infinity))
        if n == 0:
            return out
        T, diag = self._T, self.poles
        with np.errstate(all="ignore"):
            if len(w) <= max(4, n // 8):  # one triangular solve a frequency
                if self._M is None:
                    self._M = np.asfortranarray(-T)
                M, index = self._M, np.arange(n)
                for k, wk in enumerate(w):
                    M[index, index] = 1j * wk - diag
                    out[k] = self._c @ _trsv(M, self._b) + self.at_infinity
                w = w[:0]
            for start in range(0, len(w), CHUNK):
                out[start:start + CHUNK] = self._c @ self._states(w[start:start + CHUNK]) \
                    + self.at_infinity
        out[~np.isfinite(out)] = complex(np.inf)  # at a pole
        return out

    def _states(self, w: FloatArray) -> np.ndarray:
        """``(j w - T)^-1 b`` for every frequency of ``w`` at once (back substitution),
        shape ``(n, len(w))``."""
        T, diag, n = self._T, self.poles, self._T.shape[0]
        s = 1j * w
        x = np.empty((n, len(s)), dtype=complex)
        for k in range(n - 1, -1, -1):
            x[k] = (self._b[k] + T[k, k + 1:] @ x[k + 1:]) / (s - diag[k])
        return x

    def responses(self, w: FloatArray) -> np.ndarray:
        """``C (j w - A)^-1 b + D`` of every output row, shape ``(n_outputs, len(w))``
        (inf at a pole)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        out = np.empty((self._C.shape[0], len(w)), dtype=complex)
        with np.errstate(all="ignore"):
            for start in range(0, len(w), CHUNK):
                part = w[start:start + CHUNK]
                out[:, start:start + CHUNK] = (self._C @ self._states(part) if self._T.size
                                               else 0.0) + self._D[:, None]
        out[~np.isfinite(out)] = complex(np.inf)
        return out

    def sweep(self, w: FloatArray) -> np.ndarray:
        """``L(j w)`` for bracketing: the partial fractions where they are well conditioned."""
        if self._modal is None:
            return self(w)
        values, residues, rest = self._modal
        w = np.atleast_1d(np.asarray(w, dtype=float))
        out = np.full(w.shape, complex(self.at_infinity))
        with np.errstate(all="ignore"):
            for start in range(0, len(w), CHUNK):
                s = 1j * w[start:start + CHUNK]
                out[start:start + CHUNK] += (residues[None, :] / (s[:, None] - values[None, :])
                                             ).sum(axis=1)
            if rest is not None:
                out += rest(w)
        out[~np.isfinite(out)] = complex(np.inf)
        return out


#: The frequency response of ``(A, B, C, D)`` on its Schur form (one input; also used by
#: :meth:`ClosedLoop.frequency_response`).
StateSpaceResponse = _StateSpace


class _LoopResponse:
    """``L(j w)`` of a :class:`ClosedLoop` broken at the actuator or the sensor, from its parts.

    ``G`` (plant, ``x1 / f0``), the controller's ``K_x`` (from the delayed reading) and
    ``K_f`` (from the applied force), the lag ``1 / (1 + tau s)`` and the Padé cascade
    ``P``: at the actuator ``L = -(K_x P G + K_f) lag``; at the sensor ``L = -G lag K_x P /
    (1 - lag K_f)`` (the controller's own feedback of ``f0`` closed through the lag).
    """

    def __init__(self, loop: ClosedLoop, at: str) -> None:
        self._plant = _plant_response(loop)
        self._kx, self._kf, controller_poles = _controller_parts(loop.controller)
        self._blocks = _Blocks(loop, at)
        self.poles = np.concatenate([self._plant.poles, controller_poles, self._blocks.poles])
        self.at_infinity = self._blocks.at_infinity

    def __call__(self, w: FloatArray) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        return self._blocks.combine(w, self._plant(w), self._kx(w), self._kf(w))

    def sweep(self, w: FloatArray) -> np.ndarray:
        """``L(j w)`` for bracketing (the plant and the controller by their partial
        fractions)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        return self._blocks.combine(w, self._plant.sweep(w), self._kx.sweep(w),
                                    self._kf.sweep(w))


def _plant_response(loop: ClosedLoop, *, modal: bool = True) -> _StateSpace:
    """The plant's ``x1 / f0`` on the Schur form of its first-order matrix."""
    plant = loop.plant
    n = plant.n
    MK = np.linalg.solve(plant.M, np.column_stack([plant.K, plant.damping, plant.b]))
    Ap = np.block([[np.zeros((n, n)), np.eye(n)], [-MK[:, :n], -MK[:, n:2 * n]]])
    Bp = np.asarray(np.concatenate([np.zeros(n), MK[:, 2 * n]])[:, None], dtype=float)
    Cp = np.concatenate([plant.c, np.zeros(n)])[None, :]
    return _StateSpace(Ap, Bp, Cp, np.zeros((1, 1)), modal=modal)


class _Blocks:
    """The lag (or servo), the Padé cascade and the break point of a loop: how ``G``,
    ``K_x`` and ``K_f`` combine to ``L`` (:class:`_LoopResponse`), and the poles of the
    controller's ``f0`` feedback through the lag."""

    def __init__(self, loop: ClosedLoop, at: str) -> None:
        ctrl = loop.controller
        Ac, Bc, Cc = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C))
        Dc = np.asarray(ctrl.D, dtype=float)
        self.tau = loop.actuator_lag
        self.servo = loop.servo if loop.servo is not None and loop.servo.order == 2 else None
        n_delay = loop.n_states - 2 * loop.plant.n - ctrl.order - loop.n_actuator_states
        self.sections = n_delay // 2
        self.h = loop.sensor_delay / self.sections if self.sections else 0.0
        self.at = at
        d01 = float(Dc[0, 1])
        if self.servo is not None:  # the controller's f0 feedback through the servo
            As, bs, cs = self.servo.matrices()
            inner = np.block([[Ac, np.outer(Bc[:, 1], cs)],
                              [np.outer(bs, Cc[0]), As + d01 * np.outer(bs, cs)]])
        elif self.tau > 0:  # the controller's f0 feedback through the lag
            inner = np.block([[Ac, Bc[:, 1:2]], [Cc / self.tau,
                                                 np.array([[(d01 - 1.0) / self.tau]])]])
        else:
            inner = Ac + np.outer(Bc[:, 1], Cc[0]) / (1.0 - d01)
        self.poles = np.concatenate([np.linalg.eigvals(inner), np.array(loop.block_poles)])
        lag_inf = 0.0 if self.tau > 0 or self.servo is not None else 1.0
        self.at_infinity = -d01 * lag_inf if at == "actuator" else 0.0

    def combine(self, w: FloatArray, G: np.ndarray, Kx: np.ndarray, Kf: np.ndarray, *,
                tau: Any = None, h: Any = None, sections: Any = None) -> np.ndarray:
        """``L`` from the parts at ``w``; ``tau``, ``h``, ``sections`` (per frequency)
        replace the loop's own (:class:`_BatchLoopResponse`)."""
        tau = self.tau if tau is None else tau
        h = self.h if h is None else h
        sections = self.sections if sections is None else sections
        s = 1j * w
        with np.errstate(all="ignore"):
            lag = (self.servo.response(s) if self.servo is not None
                   else 1.0 / (1.0 + s * tau))
            sh = s * h
            pade = ((1.0 - sh / 2 + sh * sh / 12) / (1.0 + sh / 2 + sh * sh / 12)) ** sections
            if self.at == "actuator":
                return np.asarray(-(Kx * pade * G + Kf) * lag)
            return np.asarray(-G * lag * Kx * pade / (1.0 - lag * Kf))


#: The controllers' frequency responses, by controller and thread: the responses keep
#: scratch space, and a campaign flies one controller on many plants.
_CONTROLLERS: dict[tuple[int, int], tuple[Any, tuple[_StateSpace, _StateSpace, np.ndarray]]] = {}


def _controller_parts(ctrl: Any) -> tuple[_StateSpace, _StateSpace, np.ndarray]:
    """``(K_x, K_f, poles)`` of a WBC controller: the responses from the reading and from
    the applied force, and the eigenvalues of its ``A`` (built once per controller and
    thread)."""
    key = (id(ctrl), threading.get_ident())
    hit = _CONTROLLERS.get(key)
    if hit is not None and hit[0]() is ctrl:
        return hit[1]
    Ac, Bc, Cc = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C))
    Dc = np.asarray(ctrl.D, dtype=float)
    parts = (_StateSpace(Ac, Bc[:, 0:1], Cc, Dc[:, 0:1]),
             _StateSpace(Ac, Bc[:, 1:2], Cc, Dc[:, 1:2]), np.linalg.eigvals(Ac))
    if len(_CONTROLLERS) >= 16:
        _CONTROLLERS.clear()
    _CONTROLLERS[key] = (weakref.ref(ctrl), parts)
    return parts


def _grid(poles: np.ndarray, floor: float) -> FloatArray:
    """Base grid from ``floor`` to ten times the largest pole, and points around every pole."""
    p = poles[np.isfinite(poles) & (np.abs(poles) > floor)]
    top = 10.0 * max(float(np.abs(p).max(initial=0.0)), 10.0 * floor)
    decades = math.log10(top / floor)
    base = np.geomspace(floor, top, max(math.ceil(decades * PER_DECADE), 2) + 1)
    width = np.maximum(np.abs(p.real), 1e-6 * np.abs(p))
    local = (np.abs(p.imag)[:, None] + width[:, None] * AROUND[None, :]).ravel()
    w = np.concatenate([base, local, np.abs(p)])
    w = w[(w >= floor) & (w <= top)]
    return np.unique(w)


def _near(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where ``L`` is near ``|L| = 1`` and near the negative real axis."""
    with np.errstate(all="ignore"):
        m = np.abs(L)
        return (m < 2.0) & (m > 0.5), (L.real < 0) & (np.abs(L.imag) < 0.5 * m)


def _needs_points(w: FloatArray, L: np.ndarray) -> np.ndarray:
    """Neighbours between which ``L`` may hide a crossing (``True``: refine)."""
    return np.asarray(_excess(w, L) > 1)


def _excess(w: FloatArray, L: np.ndarray, owner: np.ndarray | None = None) -> FloatArray:
    """The change of ``L`` between neighbours over what they may differ by (> 1: refine;
    ``inf`` where ``L`` is not finite at an end, 0 where the interval is resolved or, with
    ``owner``, its ends belong to different loops)."""
    a, b = L[:-1], L[1:]
    wide = w[1:] > w[:-1] * (1 + 1e-12)
    if owner is not None:
        wide &= owner[1:] == owner[:-1]
    finite = np.isfinite(a) & np.isfinite(b)
    with np.errstate(all="ignore"):
        ma, mb = np.abs(a), np.abs(b)
        small = np.minimum(ma, mb)
        near_one = (small < 3.0) & (np.maximum(ma, mb) > 1.0 / 3.0)
        negative = ((a.real < 0) & (np.abs(a.imag) < 0.5 * ma)) | \
            ((b.real < 0) & (np.abs(b.imag) < 0.5 * mb))
        tol = np.where(near_one | negative, NEAR, FAR)
        ratio = np.abs(b - a) / (tol * small)
        extreme = (small >= BIG) | (np.maximum(ma, mb) <= 1.0 / BIG)
        ratio = np.where(extreme | ~(ratio > 1), 0.0, ratio)  # (NaN ratio: 0 / 0)
    return np.where(wide, np.where(finite, ratio, np.inf), 0.0)


def _new_points(w: FloatArray, L: np.ndarray, excess: FloatArray, bad: np.ndarray
                ) -> tuple[np.ndarray, FloatArray]:
    """The points refining the intervals ``bad``: ``(interval, w)``, in order.

    An interval whose ends differ by ``excess`` times what they may is split into
    ``ceil(excess)`` (2 to :data:`SPLIT`) geometrically equal pieces, so that the
    approach to a zero takes few rounds. One with ``L`` finite at one end only (a pole on
    the axis at the other) gets at once every point that repeated bisection towards that
    end would place until the interval is below ``1e-12`` relative."""
    lo, hi = w[bad], w[bad + 1]
    fa, fb = np.isfinite(L[bad]), np.isfinite(L[bad + 1])
    one_sided = fa != fb
    with np.errstate(all="ignore"):
        depth = np.ceil(np.log2(np.log(hi / lo) / 1e-12))
        pieces = np.clip(np.ceil(np.nan_to_num(excess[bad], posinf=2.0)), 2, SPLIT)
    count = np.where(one_sided, np.clip(depth, 1, 60), pieces - 1).astype(int)
    owner = np.repeat(np.arange(bad.size), count)
    k = np.arange(owner.size) - np.repeat(np.cumsum(count) - count, count) + 1
    half = 0.5 ** k
    frac = np.where(one_sided[owner], np.where(fb[owner], half, 1.0 - half),
                    k / np.repeat(pieces, count))
    order = np.lexsort((frac, owner))
    owner, frac = owner[order], frac[order]
    return bad[owner], lo[owner] * (hi[owner] / lo[owner]) ** frac


def _sweep(response: _Response, w: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """``L`` on ``w`` refined (:func:`_new_points`) until :func:`_needs_points` holds
    nowhere."""
    L = response.sweep(w)
    while True:
        excess = _excess(w, L)
        bad = np.flatnonzero(excess > 1)
        if not len(bad):
            return w, L
        owner, mid = _new_points(w, L, excess, bad)
        if len(w) + len(mid) > MAX_POINTS:
            raise _unresolved(w)
        Lm = response.sweep(mid)
        w = np.insert(w, owner + 1, mid)
        L = np.insert(L, owner + 1, Lm)


def _unresolved(w: FloatArray) -> IllConditionedError:
    return IllConditionedError(
        f"margins: the frequency response does not resolve on {MAX_POINTS} "
        f"frequencies between {w[0]:.3g} and {w[-1]:.3g} rad/s")


def _sweep_batch(response: _BatchLoopResponse, w: FloatArray, owner: np.ndarray
                 ) -> tuple[FloatArray, np.ndarray, np.ndarray, dict[int, Exception]]:
    """:func:`_sweep` of several loops at once: ``w`` holds each loop's grid in turn
    (``owner`` its loop), refined the same way within each; a loop whose sweep exceeds
    :data:`MAX_POINTS` is dropped with its error. Returns ``w``, ``L``, ``owner`` and the
    errors by loop."""
    L = response(w, owner)
    failed: dict[int, Exception] = {}
    while True:
        excess = _excess(w, L, owner)
        bad = np.flatnonzero(excess > 1)
        if not len(bad):
            return w, L, owner, failed
        at, mid = _new_points(w, L, excess, bad)
        grown = np.bincount(owner, minlength=response.count) + \
            np.bincount(owner[at], minlength=response.count)
        over = np.flatnonzero(grown > MAX_POINTS)
        if len(over):
            for k in over:
                failed[int(k)] = _unresolved(w[owner == k])
            keep = ~np.isin(owner, over)
            w, L, owner = w[keep], L[keep], owner[keep]
            continue
        Lm = response(mid, owner[at])
        w = np.insert(w, at + 1, mid)
        L = np.insert(L, at + 1, Lm)
        owner = np.insert(owner, at + 1, owner[at])


def _log_gain(L: np.ndarray) -> np.ndarray:
    """``log |L|`` (``+-1e300`` at a pole or a zero)."""
    m = np.abs(L)
    good = (m > 0) & np.isfinite(m)
    return np.where(good, np.log(np.where(good, m, 1.0)), np.where(m > 1, 1e300, -1e300))


def _imag(L: np.ndarray) -> np.ndarray:
    """``Im L / |L|`` (0 at a pole or a zero)."""
    m = np.abs(L)
    good = (m > 0) & np.isfinite(m)
    return np.where(good, L.imag / np.where(good, m, 1.0), 0.0)


def _crossings(response: _Response, w: FloatArray, L: np.ndarray, *, phases: bool = True,
               known: tuple[list[float], list[float]] = ([], [])
               ) -> tuple[list[float], list[float]]:
    """Gain and (with ``phases``) phase crossovers bracketed on the sampled ``L`` and refined
    on ``response``; brackets holding a ``known`` crossover are skipped."""
    found = _crossing_roots(response, w, L, phases, known, None)
    return [float(r) for r in found[0][0]], [float(r) for r in found[1][0]]


def _crossing_roots(response: Any, w: FloatArray, L: np.ndarray, phases: bool,
                    known: tuple[list[float], list[float]], owner: np.ndarray | None
                    ) -> tuple[tuple[FloatArray, np.ndarray], tuple[FloatArray, np.ndarray]]:
    """:func:`_crossings` as arrays ``(roots, their owners)``; with ``owner`` (the loop of
    each frequency of a batched sweep) only brackets within one loop count."""
    out: list[tuple[FloatArray, np.ndarray]] = [(np.empty(0), np.empty(0, dtype=int))] * 2
    with np.errstate(all="ignore"):
        ok = np.isfinite(L[:-1]) & np.isfinite(L[1:])
        if owner is not None:
            ok &= owner[1:] == owner[:-1]
        g = np.log(np.abs(L))
        brackets = [ok & (np.sign(g[:-1]) * np.sign(g[1:]) < 0)]
        if phases:
            neg = (L[:-1].real < 0) | (L[1:].real < 0)
            brackets.append(ok & neg & (np.sign(L[:-1].imag) * np.sign(L[1:].imag) < 0))
    for index, (where, f) in enumerate(zip(brackets, (_log_gain, _imag), strict=False)):
        seen = np.sort(np.asarray(known[index], dtype=float))
        k = np.flatnonzero(where)
        if len(seen):
            hit = np.searchsorted(seen, w[k], side="left")
            k = k[(hit >= len(seen)) | (seen[np.minimum(hit, len(seen) - 1)] > w[k + 1])]
        if not len(k):
            continue
        own = None if owner is None else owner[k]
        roots = _roots(response, f, w[k], w[k + 1], own)
        finite = np.isfinite(roots)
        roots = roots[finite]
        own = None if own is None else own[finite]
        values = response(roots) if own is None else response(roots, own)
        with np.errstate(all="ignore"):
            fine = np.isfinite(values)
            if index == 0:
                fine &= np.abs(np.abs(values) - 1.0) <= VERIFY
            else:
                fine &= (np.abs(values.imag) <= VERIFY * np.abs(values)) \
                    & (values.real < 0) & (values.real > -BIG * BIG)
        out[index] = (roots[fine], np.zeros(int(fine.sum()), dtype=int) if own is None
                      else own[fine])
    return out[0], out[1]


def _roots(response: Any, f: Callable[[np.ndarray], np.ndarray], a: FloatArray,
           b: FloatArray, owner: np.ndarray | None = None) -> FloatArray:
    """Roots of ``f(L(j w))`` in the brackets ``[a_i, b_i]``, all refined together by the
    Illinois method to 4 ulp (``nan`` where ``f`` has no sign change on ``response``;
    with ``owner``, bracket ``i`` is on the loop ``owner[i]`` of a batched response)."""
    a, b = a.astype(float), b.astype(float)

    def value(x: FloatArray, rows: Any) -> np.ndarray:
        return np.asarray(f(response(x) if owner is None else response(x, owner[rows])))

    everything = slice(None)
    with np.errstate(all="ignore"):
        fa, fb = value(a, everything), value(b, everything)
        root = np.where(fa == 0, a, np.where(fb == 0, b, np.nan))
        active = (fa != 0) & (fb != 0) & ((fa > 0) != (fb > 0))
        side = np.zeros(len(a), dtype=int)  # which end stayed last time (Illinois halving)
        slow = np.zeros(len(a), dtype=bool)  # the last _PATIENCE steps did not halve it
        ref = np.abs(b - a)  # the bracket's width when it last halved (or at the start)
        steps = np.zeros(len(a), dtype=int)  # steps since then
        for _ in range(400):
            if not active.any():
                break
            i = np.flatnonzero(active)
            ai, bi, fai, fbi = a[i], b[i], fa[i], fb[i]
            c = bi - fbi * (bi - ai) / (fbi - fai)
            lo, hi = np.minimum(ai, bi), np.maximum(ai, bi)
            # a step to within 2 ulp of an end is taken as 2 ulp into the bracket: a root
            # found at one end then closes the bracket from the other at once
            tol = 2 * np.finfo(float).eps * np.maximum(np.abs(lo), np.abs(hi))
            c = np.where((c <= lo + tol) & (c >= lo), lo + tol, c)
            c = np.where((c >= hi - tol) & (c <= hi), hi - tol, c)
            bad = ~((c > lo) & (c < hi)) | slow[i]
            c = np.where(bad, 0.5 * (ai + bi), c)
            fc = value(c, i)
            zero = fc == 0
            same = (fc > 0) == (fbi > 0)
            # [a, b] -> [b, c] when f(c) has the sign of f(a); else [a, c], halving f(a)
            new_a = np.where(same, ai, bi)
            new_fa = np.where(same, np.where(side[i] == 1, fai / 2, fai), fbi)
            side[i] = np.where(same, 1, 0)
            width = np.abs(c - new_a)
            halved = width <= 0.5 * ref[i]
            steps[i] += 1
            slow[i] = ~halved & (steps[i] >= _PATIENCE)
            restart = halved | slow[i]
            ref[i] = np.where(restart, width, ref[i])
            steps[i] = np.where(restart, 0, steps[i])
            a[i], fa[i], b[i], fb[i] = new_a, new_fa, c, fc
            done = zero | (np.abs(c - new_a) <= 4 * np.finfo(float).eps * np.abs(c))
            root[i[done]] = c[done]
            active[i[done]] = False
    return root


def _imaginary(values: np.ndarray, floor: float) -> list[float]:
    """Positive frequencies ``w > floor`` of eigenvalues near the imaginary axis."""
    values = values[np.isfinite(values)]
    near = np.abs(values.real) <= 1e-3 * np.abs(values)  # candidates: each is searched
    return sorted({float(w) for w in np.abs(values[near].imag) if w > floor})


def _hamiltonian(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                 floor: float, phases: bool) -> tuple[list[float], list[float]]:
    """Candidate gain and (with ``phases``) phase crossovers of ``(A, B, C, D)`` from
    eigenvalue problems."""
    Ab, t = balance(A)
    B, C = B / t[:, None], C * t[None, :]
    d = float(D[0, 0])
    R = d * d - 1.0
    gains: list[float] = []
    if R != 0:
        Ah = Ab - B @ C * (d / R)
        H = np.block([[Ah, -B @ B.T / R], [C.T @ C / R, -Ah.T]])
        gains = _imaginary(scipy.linalg.eigvals(H), floor)
    if not phases:
        return gains, []
    n = Ab.shape[0]
    AF = np.block([[Ab, np.zeros((n, n))], [np.zeros((n, n)), -Ab]])
    P = np.block([[AF, np.vstack([B, B])], [np.hstack([C, C]), np.zeros((1, 1))]])
    Q = np.zeros_like(P)
    Q[:2 * n, :2 * n] = np.eye(2 * n)
    with np.errstate(all="ignore"):
        values = scipy.linalg.eigvals(P, Q)
    scale = max(1.0, float(np.abs(Ab).sum(axis=1).max(initial=0.0)))  # >= every |pole|
    return gains, _imaginary(values[np.abs(values) < 1e6 * scale], floor)


def _search(response: _Response, floor: float,
            model: Callable[[list[float]], tuple[FloatArray, ...]] | None, *,
            with_phases: bool = True) -> tuple[list[float], list[float]]:
    """Every gain and (``with_phases``) phase crossover above ``floor``: the sweep,
    cross-checked on ``model`` (a function of the crossovers found that returns a
    realisation for the eigenvalue test)."""
    w, L = _sweep(response, _grid(response.poles, floor))
    gains, phases = _crossings(response, w, L, phases=with_phases)
    return _cross_check(response, floor, model, gains, phases, with_phases)


def _cross_check(response: _Response, floor: float,
                 model: Callable[[list[float]], tuple[FloatArray, ...]] | None,
                 gains: list[float], phases: list[float], with_phases: bool
                 ) -> tuple[list[float], list[float]]:
    """Step 4 of the search: the crossovers of ``model``'s eigenvalue tests the sweep did
    not find, searched for again by a dense local sweep; the distinct crossovers."""
    if model is not None:
        A, B, C, D = model(gains + phases)
        cand_g, cand_p = _hamiltonian(A, B, C, D, floor, with_phases)
        p = response.poles
        axis = np.abs(p.imag[np.abs(p.real) <= 1e-6 * np.abs(p)])
        for cand, found, index in ((cand_g, gains, 0), (cand_p, phases, 1)):
            for wc in cand:
                if any(abs(wc - v) <= 1e-3 * v for v in found) \
                        or np.any(np.abs(axis - wc) <= 1e-7 * wc):
                    continue  # found, or a pole on the axis (of both L(s) and L(-s))
                value = complex(response(np.array([wc]))[0])
                if index and value.real > 0 and abs(value.imag) <= 1e-3 * abs(value):
                    continue  # L(j w) real and positive: not a phase crossover
                local = np.geomspace(wc / 1.05, wc * 1.05, 201)
                values = response.sweep(local)
                if not np.any(_near(values)[index]):
                    continue  # L stays away from the crossing this candidate stands for
                lw, lL = _sweep(response, local)
                found.extend(_crossings(response, lw, lL, phases=bool(index),
                                        known=(gains, phases))[index])
    return _distinct(gains), _distinct(phases)


def _distinct(values: list[float]) -> list[float]:
    out: list[float] = []
    for v in sorted(values):
        if not out or v > out[-1] * (1 + 1e-9):
            out.append(v)
    return out


def loop_margins(loop: ClosedLoop, at: str = "actuator", *, gains: bool = True
                 ) -> dict[str, float]:
    """Margins of ``loop`` broken at its actuator or sensor (see :meth:`ClosedLoop.margins`);
    without ``gains`` only the phase and delay margins."""
    with blas_threads(loop.n_states):
        return _loop_margins(loop, at, gains)


def _loop_margins(loop: ClosedLoop, at: str, gains: bool) -> dict[str, float]:
    from ._step import analyse
    if not analyse(loop, 1.0).stable:
        raise TuningError("margins: the closed loop is unstable, so it has no stability margins")
    if loop.sample_rate is not None:
        return _sampled_margins(loop, at, gains)
    floor = _floor(loop)
    return _margins(_LoopResponse(loop, at), floor, _model(loop, at, floor), gains=gains)


def _floor(loop: ClosedLoop) -> float:
    """The frequency below which no crossing counts: 1e-6 of the ideal loop's norm."""
    ideal = loop.dc_loop if loop.dc_loop is not None else loop
    return 1e-6 * float(np.linalg.norm(balance(ideal.A)[0], 2))


def _model(loop: ClosedLoop, at: str, floor: float
           ) -> Callable[[list[float]], tuple[FloatArray, ...]]:
    """The realisation of the cross-check for the crossovers found: the ideal loop when
    the lag and delay poles are fast above them all, else the loop."""
    def model(found: list[float]) -> tuple[FloatArray, ...]:
        fast = loop.fast_pole >= FAST * max(found, default=floor)
        return (loop.dc_loop if fast and loop.dc_loop is not None
                else loop)._open_matrices(at)
    return model


def _sampled_margins(loop: ClosedLoop, at: str, gains: bool) -> dict[str, float]:
    """Margins of a sampled loop: the discrete open loop on the unit circle, through its
    bilinear transform (:mod:`segrocket.wavecontrol._sampled`), the frequencies mapped back
    by ``w = (2 / T) atan(nu T / 2)``."""
    from ._sampled import tustin
    T = 1.0 / float(loop.sample_rate)  # type: ignore[arg-type]
    A, B, C, D = tustin(*loop._open_matrices(at), T)
    floor = 1e-6 * float(np.linalg.norm(balance(A)[0], 2))
    return _margins(_StateSpace(A, B, C, D), floor, lambda _found: (A, B, C, D), gains=gains,
                    warp=0.5 * T)


def margins_of(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, floor: float, *,
               gains: bool = True) -> dict[str, float]:
    """Margins of the stable loop ``L = (A, B, C, D)`` closed by negative unity feedback;
    crossings at frequencies below ``floor`` are ignored. Without ``gains`` the gain
    margins are not computed (``nan``)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (A, B, C, D))
    with blas_threads(A.shape[0]):
        return _margins(_StateSpace(A, B, C, D), floor, lambda _found: (A, B, C, D), gains=gains)


def _margins(response: _Response, floor: float,
             model: Callable[[list[float]], tuple[FloatArray, ...]] | None, *,
             gains: bool, warp: float | None = None) -> dict[str, float]:
    """The margins from the crossovers of ``response``; with ``warp`` (``T / 2``) the
    response is a discrete loop's bilinear transform, whose frequency ``nu`` is ``w =
    atan(nu warp) / warp`` (``pi / T`` at ``nu = inf``): the reported frequencies and the
    delay margin are in ``w``."""
    gain_w, phase_w = _search(response, floor, model, with_phases=gains)
    return _from_crossovers(response, gain_w, phase_w, gains, warp=warp)


def _from_crossovers(response: _Response, gain_w: list[float], phase_w: list[float],
                     gains: bool, values: tuple[np.ndarray, np.ndarray] | None = None, *,
                     warp: float | None = None) -> dict[str, float]:
    """The margins from the crossovers (``L`` evaluated there on ``response``, or given:
    ``values``, ``L`` at the gain and at the phase crossovers; ``warp`` as for
    :func:`_margins`)."""
    def frequency(nu: float) -> float:
        return nu if warp is None or math.isnan(nu) else math.atan(nu * warp) / warp

    upper, lower, w_upper, w_lower = math.inf, 0.0, math.nan, math.nan
    if not gains:
        upper, lower = math.nan, math.nan
    else:
        at_phase = (np.concatenate([response(np.array([w])) for w in phase_w])
                    if values is None and phase_w else
                    np.empty(0, dtype=complex) if values is None else values[1])
        candidates = [(w, complex(v).real) for w, v in zip(phase_w, at_phase, strict=True)]
        if response.at_infinity < 0:
            candidates.append((math.inf, response.at_infinity))
        for w, real in candidates:
            gain = -1.0 / real
            if 1.0 < gain < upper:
                upper, w_upper = gain, w
            elif lower < gain < 1.0:
                lower, w_lower = gain, w
    pm, w_pm, delay, w_delay = math.inf, math.nan, math.inf, math.nan
    at_gain = response(np.array(gain_w, dtype=float)) if values is None else values[0]
    for w, value in zip(gain_w, at_gain, strict=True):
        phase = math.degrees(np.angle(complex(value)))
        margin = (phase + 360.0) % 360.0 - 180.0  # 180 + phase, in [-180, 180)
        if abs(margin) < abs(pm):
            pm, w_pm = margin, frequency(w)
        lag = math.radians(margin % 360.0) / frequency(w)  # the added phase lag that reaches -180
        if 0 < lag < delay:
            delay, w_delay = lag, frequency(w)
    return {"gain_margin": upper, "gain_margin_db": 20.0 * math.log10(upper),
            "lower_gain_margin": lower, "phase_crossover": frequency(w_upper),
            "lower_phase_crossover": frequency(w_lower), "phase_margin": pm, "gain_crossover": w_pm,
            "delay_margin": delay, "delay_crossover": w_delay}


# -- several loops at once ---------------------------------------------------------------------
def loop_margins_batch(loops: list[ClosedLoop], at: str = "actuator", *, gains: bool = True
                       ) -> list[dict[str, float] | Exception]:
    """:func:`loop_margins` of many loops, their sweeps and root refinements done together.

    The search is that of :func:`loop_margins`, step for step, on every loop at once: the
    loops' grids side by side, refined within each loop by the same rule, the brackets of
    all loops refined together, then each loop's cross-check. The frequency response of
    each loop is evaluated on its plant's Schur form (sweep and refinement alike), one
    elementwise operation at a time, so a loop's margins do not depend on the other loops
    of the batch, bit for bit; they agree with :func:`loop_margins` to the refinement's
    accuracy (the crossovers to a few ulp of the responses' rounding). Loops sharing a
    controller (the same object) and their plant's size are batched together; a sampled
    loop, a loop with a second-order servo or a plant of more than :data:`BATCH_STATES`
    states takes :func:`loop_margins`.

    Parameters
    ----------
    loops : list of ClosedLoop
    at : {"actuator", "sensor"}, default "actuator"
        Where the loops are broken (as :func:`loop_margins`).
    gains : bool, default True
        Without gains only the phase and delay margins (gain margins ``nan``).

    Returns
    -------
    list
        Per loop, its margins (the keys of :meth:`ClosedLoop.margins`), or the
        :class:`IllConditionedError` / :class:`TuningError` / ``LinAlgError`` that
        :func:`loop_margins` would raise on it.

    See Also
    --------
    loop_margins, segrocket.monte_carlo

    References
    ----------
    The search of the module notes: Boyd, Balakrishnan and Kabamba (1989) for the
    cross-check, Dowell and Jarratt (1971) for the refinement.

    Examples
    --------
    >>> from segrocket import close_loop, derive, rocket_chain, rocket_plant, wbc
    >>> from segrocket.wavecontrol._margins import loop_margins, loop_margins_batch
    >>> vega = derive(3).numeric()
    >>> chain = rocket_chain(vega, "delta", "alpha1")
    >>> loops = [close_loop(rocket_plant(vega, chain), wbc(chain), sensor_delay=d)
    ...          for d in (0.0, 0.002)]
    >>> batch = loop_margins_batch(loops, "sensor", gains=False)
    >>> [round(m["delay_margin"] * 1e3, 2) for m in batch]
    [9.9, 7.9]
    >>> alone = loop_margins(loops[1], "sensor", gains=False)["delay_margin"]
    >>> abs(batch[1]["delay_margin"] / alone - 1) < 1e-10
    True
    """
    from .._errors import SegrocketError
    from ._step import analyse
    out: list[dict[str, float] | Exception | None] = [None] * len(loops)
    groups: dict[tuple[int, int], list[int]] = {}
    parts: dict[int, tuple[_StateSpace, _Blocks, float]] = {}
    size = max((loop.n_states for loop in loops), default=1)
    with blas_threads(size):
        for i, loop in enumerate(loops):
            try:
                if (loop.servo is not None and loop.servo.order == 2) \
                        or loop.sample_rate is not None or 2 * loop.plant.n > BATCH_STATES:
                    out[i] = _loop_margins(loop, at, gains)
                    continue
                if not analyse(loop, 1.0).stable:
                    raise TuningError("margins: the closed loop is unstable, so it has no "
                                      "stability margins")
                # each loop's own parts (what fails, fails for that loop alone)
                parts[i] = (_plant_response(loop, modal=False), _Blocks(loop, at),
                            _floor(loop))
            except (SegrocketError, np.linalg.LinAlgError) as exc:
                out[i] = exc
                continue
            groups.setdefault((id(loop.controller), loop.plant.n), []).append(i)
        for members in groups.values():
            batch = [loops[i] for i in members]
            found = _margins_batch(batch, [parts[i] for i in members], at, gains)
            for i, value in zip(members, found, strict=True):
                out[i] = value
    return [value for value in out if value is not None]


def _margins_batch(loops: list[ClosedLoop], parts: list[tuple[_StateSpace, _Blocks, float]],
                   at: str, gains: bool) -> list[dict[str, float] | Exception]:
    """The search of :func:`_margins` on loops sharing a controller, with their plants'
    responses, blocks and floors ``parts``."""
    from .._errors import SegrocketError
    floors = [floor for *_, floor in parts]
    out: list[dict[str, float] | Exception] = []
    try:  # (the controller's parts: a failure is every loop's that flies it)
        response = _BatchLoopResponse(loops[0].controller, [p for p, _, _ in parts],
                                      [b for _, b, _ in parts])
    except np.linalg.LinAlgError as exc:
        return [exc] * len(loops)
    grids = [_grid(response.poles[k], floor) for k, floor in enumerate(floors)]
    w = np.concatenate(grids)
    owner = np.repeat(np.arange(len(loops)), [len(g) for g in grids])
    w, L, owner, failed = _sweep_batch(response, w, owner)
    (g_roots, g_owner), (p_roots, p_owner) = _crossing_roots(response, w, L, gains,
                                                             ([], []), owner)
    found: dict[int, tuple[list[float], list[float]]] = {}
    for k, (loop, floor) in enumerate(zip(loops, floors, strict=True)):
        if k in failed:
            continue
        try:
            found[k] = _cross_check(
                _OneLoop(response, k), floor, _model(loop, at, floor),
                [float(r) for r in g_roots[g_owner == k]],
                [float(r) for r in p_roots[p_owner == k]], gains)
        except (SegrocketError, np.linalg.LinAlgError) as exc:
            failed[k] = exc
    # L at every loop's crossovers, in one evaluation (each point its own arithmetic)
    keys = list(found)
    points = [np.array(found[k][side], dtype=float) for k in keys for side in (0, 1)]
    where = np.repeat(np.repeat(keys, 2), [len(p) for p in points]) if keys else \
        np.empty(0, dtype=int)
    values = response(np.concatenate(points) if points else np.empty(0), where.astype(int))
    ends = np.cumsum([0] + [len(p) for p in points])
    for k in range(len(loops)):
        if k in failed:
            out.append(failed[k])
            continue
        j = 2 * keys.index(k)
        gain_w, phase_w = found[k]
        out.append(_from_crossovers(_OneLoop(response, k), gain_w, phase_w, gains,
                                    (values[ends[j]:ends[j + 1]],
                                     values[ends[j + 1]:ends[j + 2]])))
    return out


def _triangular(T: np.ndarray, b: np.ndarray, c: np.ndarray, d: Any, s: np.ndarray,
                owner: np.ndarray | None) -> np.ndarray:
    """``c (s - T)^-1 b + d`` at every point of ``s`` by back substitution, one
    elementwise operation at a time (a point's arithmetic is its own, whatever the other
    points): ``T`` upper triangular ``(n, n)``, or ``(loops, n, n)`` with ``b``, ``c``,
    ``d`` per loop and ``owner`` the loop of each point; ``inf`` at a pole."""
    n = T.shape[-1]

    def at(arr: np.ndarray, *index: int) -> Any:
        return arr[index] if owner is None else arr[(owner, *index)]

    x: list[Any] = [None] * n
    with np.errstate(all="ignore"):
        out = np.zeros(s.shape, dtype=complex) + (d if owner is None else d[owner])
        for k in range(n - 1, -1, -1):
            acc = np.zeros(s.shape, dtype=complex) + at(b, k)
            for j in range(k + 1, n):
                acc = acc + at(T, k, j) * x[j]
            x[k] = acc / (s - at(T, k, k))
        for k in range(n):
            out = out + at(c, k) * x[k]
    out[~np.isfinite(out)] = complex(np.inf)
    return np.asarray(out)


class _BatchLoopResponse:
    """``L(j w)`` of several loops sharing one controller, at points ``(w, owner)``: each
    plant and the controller on their Schur forms by :func:`_triangular`, combined as
    :class:`_LoopResponse` does."""

    def __init__(self, controller: Any, plants: list[_StateSpace], blocks: list[_Blocks]
                 ) -> None:
        self._T = np.stack([p._T for p in plants])
        self._b = np.stack([p._b for p in plants])
        self._c = np.stack([p._c for p in plants])
        self._zero = np.zeros(len(plants))
        self._kx, self._kf, controller_poles = _controller_parts(controller)
        self._blocks = blocks[0]
        self._tau = np.array([b.tau for b in blocks], dtype=float)
        self._h = np.array([b.h for b in blocks], dtype=float)
        self._sections = np.array([b.sections for b in blocks], dtype=int)
        self.poles = [np.concatenate([p.poles, controller_poles, b.poles])
                      for p, b in zip(plants, blocks, strict=True)]
        self.at_infinity = np.array([b.at_infinity for b in blocks], dtype=float)
        self.count = len(plants)

    def __call__(self, w: FloatArray, owner: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=float)
        s = 1j * w
        G = _triangular(self._T, self._b, self._c, self._zero, s, owner)
        Kx, Kf = (_triangular(k._T, k._b, k._c, k.at_infinity, s, None)
                  for k in (self._kx, self._kf))
        L = self._blocks.combine(w, G, Kx, Kf, tau=self._tau[owner], h=self._h[owner],
                                 sections=self._sections[owner])
        return L


class _OneLoop:
    """Loop ``k`` of a :class:`_BatchLoopResponse`, as a single response (its cross-check
    and margins evaluate on the batch's arithmetic)."""

    def __init__(self, batch: _BatchLoopResponse, k: int) -> None:
        self._batch, self._k = batch, k
        self.poles = batch.poles[k]
        self.at_infinity = float(batch.at_infinity[k])

    def __call__(self, w: FloatArray) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        return self._batch(w, np.full(w.shape, self._k))

    sweep = __call__
