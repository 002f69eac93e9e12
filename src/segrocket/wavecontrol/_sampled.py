"""Sampled-data WBC loops: the controller discretised at a sample rate, zero-order hold, one
sample of computation delay.

The plant, the actuator model and the sensor delay stay continuous, ``z_c' = A_c z_c + b_h
h`` (``z_c``: plant positions and velocities, actuator and Padé states), driven by the held
command ``h``. At every sample instant ``t_k = k T`` (``T = 1 / sample_rate``) the
controller reads ``u_k = [x1(t_k), f0(t_k), r(t_k)]`` (the reading of the sensor through its
delay, the actuator's output (for the ideal actuator the held command in effect from
``t_k``), the reference) and updates its state by the zero-order-hold equivalent of its
continuous equations, ``x_w[k + 1] = A_d x_w[k] + B_d u_k`` with ``[A_d, B_d] =
expm([[A_w, B_w], [0, 0]] T)`` (one augmented exponential, Van Loan 1978): exact for the
readings held over the period. The command ``f_r[k] = C_w x_w[k] + D_w u_k`` it computes is
applied from ``t_(k + 1)`` and held to ``t_(k + 2)`` (one sample of computation delay).

In the state ``d_k = [z_c(t_k), x_w[k], h_k]`` (``h_k`` the command held over ``[t_k,
t_(k + 1))``, computed at ``t_(k - 1)``) one period is the linear map ``d_(k + 1) = Phi d_k
+ Gamma r``: the flow ``[Phi_c, Gamma_c] = expm([[A_c, b_h], [0, 0]] T)`` of the continuous
part with ``h_k`` held, and the controller's update from the readings at ``t_k``. ``Phi`` is
the monodromy matrix of the hybrid loop (flow, then the jump of the controller's state and
of the held command): the loop is stable iff its spectral radius is below 1, apart from the
structural multipliers at 1 (the drift mode of the continuous loop, which the zero-order-hold
equivalent keeps: a constant input holds the continuous equilibria, Franklin, Powell and
Workman, Sec. 6.3). Between the samples the response is the flow ``expm([[A_c, b_h], [0, 0]]
tau)`` from ``[z_c(t_k), h_k]``, exact at any ``tau`` (:class:`SampledPropagation`).

The open loop broken at the actuator input is ``d_(k + 1) = Phi_o d_k + b_o u_k``, ``y_k =
-h_k`` (``Phi`` with the held command's column moved to the input ``u``: the plant's
zero-order-hold equivalent times the controller times ``z^-1``); its frequency response on
the unit circle, ``L(e^(j w T))`` for ``0 < w <= pi / T``, is the continuous frequency response
of its bilinear (Tustin) transform at ``nu = (2 / T) tan(w T / 2)``, an exact change of
variable of the unit circle onto the imaginary axis, so that the one margin search of
:mod:`segrocket.wavecontrol._margins` (sweep and Hamiltonian cross-check) finds its
crossovers; the frequencies are mapped back.

References
----------
G. F. Franklin, J. D. Powell and M. L. Workman, *Digital Control of Dynamic Systems*, 3rd
ed., Addison-Wesley 1998, Sec. 4.3 and 6.3 (zero-order-hold equivalents, computation
delay), Sec. 6.1 (the bilinear transform). C. F. Van Loan, "Computing integrals involving
the matrix exponential", IEEE Trans. Automat. Control 23 (1978) 395-404 (the augmented
exponential of ``B_d``).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from .._errors import TuningError
from .._validation import FloatArray, freeze, positive_number
from ._loop_matrices import _assemble, _pade_delay
from ._metrics import NODES
from ._propagate import _augmented, _groups, _powers, _recur, balance

if TYPE_CHECKING:
    from ._closed_loop import ClosedLoop
    from ._shaping import SmoothStep

__all__ = ["Hybrid", "hybrid", "check_sample_rate", "zoh", "SampledPropagation",
           "open_matrices", "tustin"]


def check_sample_rate(sample_rate: object, controller: Any) -> float | None:
    """``sample_rate`` [Hz]: None (continuous), or a positive finite number whose Nyquist
    frequency ``pi sample_rate`` is above every pole of the controller; otherwise a
    :class:`TuningError`."""
    if sample_rate is None:
        return None
    rate = positive_number("sample_rate", sample_rate, error=TuningError, unit="Hz")
    fastest = float(np.abs(np.linalg.eigvals(np.asarray(controller.A, dtype=float))).max(
        initial=0.0))
    if fastest >= math.pi * rate:
        raise TuningError(
            f"sample_rate = {rate:g} Hz: its Nyquist frequency pi * sample_rate = "
            f"{math.pi * rate:.4g} rad/s is not above the controller's fastest pole "
            f"{fastest:.4g} rad/s (WBC: the wave filter's bandwidth): its discrete equivalent "
            f"aliases it; sample at least {fastest / math.pi:.4g} Hz or lower omega")
    return rate


def zoh(A: FloatArray, B: FloatArray, T: float) -> tuple[FloatArray, FloatArray]:
    """``(A_d, B_d)``: the zero-order-hold equivalent of ``x' = A x + B u`` over ``T``, from
    one exponential of ``[[A, B], [0, 0]] T`` (balanced; Van Loan 1978)."""
    n, p = B.shape
    aug = np.zeros((n + p, n + p))
    aug[:n, :n], aug[:n, n:] = A, B
    Ab, s = balance(aug)
    E = scipy.linalg.expm(Ab * T) * (s[:, None] / s[None, :])
    return E[:n, :n], E[:n, n:]


@dataclass(frozen=True, eq=False)
class Hybrid:
    """The sampled loop's matrices (module notes), per unit of the reference.

    ``Phi`` (N_d, N_d), ``Gamma`` (N_d,): one period over ``d = [z_c, x_w, h]``.
    ``Af`` (N_w, N_w), ``Bf`` (N_w,): the flow of ``w = [z_c, h]`` between samples (``Bf``
    the reference's constant input: non-zero only for the states of a shaping filter).
    ``flow``: the indices of ``w`` in ``d``. ``Yw``, ``Vw``, ``Uw``: positions, velocities
    and ``[commanded, applied]`` rows over ``w``. ``reading``: the sensor row over ``d``
    (what the controller reads as ``x1``). ``n_c``: states of the continuous part.
    """

    T: float
    Phi: FloatArray
    Gamma: FloatArray
    Af: FloatArray
    Bf: FloatArray
    flow: np.ndarray
    Yw: FloatArray
    Vw: FloatArray
    Uw: FloatArray
    reading: FloatArray
    n_c: int

    def __post_init__(self) -> None:
        freeze(self, arrays=("Phi", "Gamma", "Af", "Bf", "Yw", "Vw", "Uw", "reading"))

    @property
    def hold(self) -> int:
        """Index of the held command in ``d`` (the last)."""
        return int(self.Phi.shape[0]) - 1


#: The unshaped :class:`Hybrid` of every live sampled loop (a loop is immutable).
_HYBRIDS: weakref.WeakKeyDictionary[ClosedLoop, Hybrid] = weakref.WeakKeyDictionary()


def hybrid(loop: ClosedLoop, shape: SmoothStep | None = None) -> Hybrid:
    """:class:`Hybrid` of a sampled loop, with the filter of ``shape`` in front of the
    reference (its states continuous, read at the samples) if given."""
    if shape is None:
        found = _HYBRIDS.get(loop)
        if found is None:
            found = _HYBRIDS[loop] = _hybrid(loop, None)
        return found
    return _hybrid(loop, shape)


def _hybrid(loop: ClosedLoop, shape: SmoothStep | None) -> Hybrid:
    assert loop.sample_rate is not None
    T = 1.0 / loop.sample_rate
    plant, ctrl = loop.plant, loop.controller
    n = plant.n
    act = loop.n_actuator_states
    k = ctrl.order
    n_delay = loop.n_states - 2 * n - k - act
    sections = max(n_delay // 2, 1)
    F, _fr, Yz, Vz, _s = _assemble(plant, ctrl, loop.actuator_lag, loop.sensor_delay,
                                   sections, open_at_actuator=True, servo=loop._second_order)
    N = F.shape[0]
    keep = np.r_[0:2 * n, 2 * n + k:N]
    Acc = F[np.ix_(keep, keep)]
    bh = F[keep, N + 1]
    # the readings over z_c: x1 through the sensor delay, the applied force
    x1 = np.zeros(N)
    x1[:n] = plant.c
    if loop.sensor_delay > 0:
        _Ad, _Bd, Cd, Dd = _pade_delay(loop.sensor_delay, sections)
        x1 = Dd[0, 0] * x1
        x1[2 * n + k + act:] += Cd[0]
    rx = x1[keep]
    m = 0 if shape is None else shape.order
    nc = keep.size + m
    Nw = nc + 1
    Af = np.zeros((Nw, Nw))
    Af[:keep.size, :keep.size] = Acc
    Af[:keep.size, nc] = bh
    Bf = np.zeros(Nw)
    read_r = np.zeros(Nw)         # the reference as read, over w (shaped) ...
    direct_r = 1.0                # ... or directly
    if shape is not None:
        Asf, bsf, csf = shape.matrices()
        Af[keep.size:nc, keep.size:nc] = Asf
        Bf[keep.size:nc] = bsf
        read_r[keep.size:nc] = csf
        direct_r = 0.0
    f0 = np.zeros(Nw)
    if act:
        f0[2 * n] = 1.0            # the actuator's output state (first after the plant)
    else:
        f0[nc] = 1.0               # the ideal actuator applies the held command
    # one period of the flow, with the reference's constant input
    aug = np.zeros((Nw + 1, Nw + 1))
    aug[:Nw, :Nw], aug[:Nw, Nw] = Af, Bf
    Ab, s = balance(aug)
    E = scipy.linalg.expm(Ab * T) * (s[:, None] / s[None, :])
    Ad, Bd = zoh(np.asarray(ctrl.A, dtype=float), np.asarray(ctrl.B, dtype=float), T)
    Cw, Dw = np.asarray(ctrl.C, dtype=float)[0], np.asarray(ctrl.D, dtype=float)[0]
    Nd = nc + k + 1
    flow = np.r_[0:nc, nc + k]
    iw = slice(nc, nc + k)
    R = np.zeros((3, Nd))          # u_k = R d_k + e_r r
    R[0, flow] = np.concatenate([rx, np.zeros(m + 1)])
    R[1, flow] = f0
    R[2, flow] = read_r
    er = np.array([0.0, 0.0, direct_r])
    Phi = np.zeros((Nd, Nd))
    Phi[np.ix_(np.arange(nc), flow)] = E[:nc, :Nw]
    Phi[iw, iw] = Ad
    Phi[iw, :] += Bd @ R
    Phi[nc + k, iw] = Cw
    Phi[nc + k, :] += Dw @ R
    Gamma = np.zeros(Nd)
    Gamma[:nc] = E[:nc, Nw]
    Gamma[iw] = Bd @ er
    Gamma[nc + k] = Dw @ er
    Yw = np.zeros((Yz.shape[0], Nw))
    Yw[:, :keep.size] = Yz[:, keep]
    Vw = np.zeros((Vz.shape[0], Nw))
    Vw[:, :keep.size] = Vz[:, keep]
    held = np.zeros(Nw)
    held[nc] = 1.0
    return Hybrid(T, Phi, Gamma, Af, Bf, flow, Yw, Vw, np.vstack([held, f0]), R[0], nc)


def open_matrices(loop: ClosedLoop, at: str = "actuator"
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(A, B, C, D)`` of the discrete open loop of a sampled loop (step ``T``), broken at
    the actuator input (input the held command ``u``, output ``-f_r`` one sample later) or
    at the sensor (input the reading ``x1`` fed to the controller, output minus the
    plant's reading): ``A + B (-C)`` closes it back to ``Phi`` (module notes)."""
    h = hybrid(loop)
    Phi = h.Phi.copy()
    Nd = Phi.shape[0]
    C = np.zeros((1, Nd))
    if at == "actuator":
        B = Phi[:, h.hold].copy()
        Phi[:, h.hold] = 0.0
        C[0, h.hold] = -1.0
    else:
        ctrl = loop.controller
        _Ad, Bd = zoh(np.asarray(ctrl.A, dtype=float), np.asarray(ctrl.B, dtype=float), h.T)
        B = np.zeros(Nd)
        B[h.n_c:h.hold] = Bd[:, 0]
        B[h.hold] = float(np.asarray(ctrl.D, dtype=float)[0, 0])
        Phi -= np.outer(B, h.reading)
        C[0] = -h.reading
    return Phi, B[:, None], C, np.zeros((1, 1))


def tustin(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, T: float
           ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The continuous system whose response at ``j nu`` is the discrete one's at ``z =
    e^(j w T)``, ``nu = (2 / T) tan(w T / 2)`` (the bilinear transform ``z = (1 + s T / 2)
    / (1 - s T / 2)``): ``A_c = (2 / T) (A - I) (I + A)^-1``, ``B_c = (2 / sqrt(T)) (I +
    A)^-1 B``, ``C_c = (2 / sqrt(T)) C (I + A)^-1``, ``D_c = D - C (I + A)^-1 B``
    (Franklin, Powell and Workman, Sec. 6.1)."""
    n = A.shape[0]
    P = np.eye(n) + A
    PB = np.linalg.solve(P, B)
    CP = np.linalg.solve(P.T, C.T).T
    Ac = (2.0 / T) * np.linalg.solve(P.T, (A - np.eye(n)).T).T
    return Ac, (2.0 / math.sqrt(T)) * PB, (2.0 / math.sqrt(T)) * CP, D - C @ PB


class SampledPropagation:
    """Exact step response of a sampled loop on a grid of ``p`` steps per sample period.

    The states ``d_k`` at the ``K + 1`` sample instants by the recursion ``d_(k + 1) = Phi
    d_k + Gamma``; the grid point ``t_k + j dt`` (``dt = T / p``, ``j < p``) from the flow
    state ``w_k`` of ``d_k`` by ``E^j w_k`` (``E = expm([[Af, Bf], [0, 0]] dt)``); between
    grid points the flow over ``dt / (NODES - 1)`` gives :data:`NODES` equispaced values
    (the interface of :class:`segrocket.wavecontrol._propagate.Propagation` with one
    piece per interval). Rows ``Y`` over ``w``; the held command's value at a sample
    instant is the one held from it (right-continuous).
    """

    def __init__(self, h: Hybrid, Y: FloatArray, periods: int, p: int) -> None:
        Nw = h.Af.shape[0]
        N1 = Nw + 1
        self.n = periods * p + 1
        self.dt = h.T / p
        self.t: FloatArray = np.arange(self.n, dtype=float) * self.dt
        self.t[-1] = periods * h.T
        # the flow states of d_1 .. d_K (d_0 = 0), blockwise over runs of samples
        Nd = h.Phi.shape[0]
        W = np.zeros((N1, periods + 1))
        W[-1] = 1.0
        select = np.zeros((Nw, Nd))
        select[np.arange(Nw), h.flow] = 1.0
        _recur(h.Phi, np.repeat(h.Gamma[:, None], periods, axis=1), np.zeros(Nd), select,
               W[:Nw, 1:])
        self._W = W
        aug = np.zeros((N1, N1))
        aug[:Nw, :Nw], aug[:Nw, Nw] = h.Af, h.Bf
        Ab, s = balance(aug)
        scale = s[:, None] / s[None, :]
        sub = _augmented(scipy.linalg.expm(Ab * (self.dt / (NODES - 1))) * scale)
        step = _augmented(scipy.linalg.expm(Ab * self.dt) * scale)
        self._P = _powers(step, p)                            # E^0 .. E^(p - 1)
        self.p = p
        Ya = np.hstack([Y, np.zeros((Y.shape[0], 1))])
        self._RE = np.matmul(Ya, _powers(sub, NODES)).transpose(1, 0, 2)
        rows = np.matmul(Ya, self._P)                          # (p, n_out, N1)
        y = np.empty((Y.shape[0], periods, p))
        for j in range(p):
            y[:, :, j] = rows[j] @ W[:, :periods]
        self.y = np.concatenate([y.reshape(Y.shape[0], periods * p), Ya @ W[:, -1:]], axis=1)

    def _states(self, ks: np.ndarray) -> FloatArray:
        k, j = np.divmod(ks, self.p)
        states = np.empty((self._W.shape[0], ks.size))
        for jj, sel in _groups(j):
            states[:, sel] = self._P[jj] @ self._W[:, k[sel]]
        return states

    def velocities(self, Vw: FloatArray) -> FloatArray:
        """Rows ``Vw`` at every sample instant, shape (n_v, K + 1)."""
        return np.asarray(np.hstack([Vw, np.zeros((Vw.shape[0], 1))]) @ self._W)

    def node_values(self, ks: np.ndarray, rows: np.ndarray) -> FloatArray:
        """Row ``rows[p]`` at the NODES equispaced points of grid interval ``ks[p]``."""
        ks = np.asarray(ks, dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        states = self._states(ks)
        values = np.empty((ks.size, NODES))
        for row, sel in _groups(rows):
            values[sel] = (self._RE[row] @ states[:, sel]).T
        return values
