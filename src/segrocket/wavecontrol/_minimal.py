"""Minimal exports of the closed and open WBC loops: the structural zero modes removed.

The WBC loop has modes at an eigenvalue exactly 0 by construction: the rigid
drift of the plant against the controller's integrating wave filters (a
common shift of the plant and of the wave state ``b0``), which the reference
never excites, and, in the loop broken at the actuator, the plant's rigid
modes and the filters' integrators. A zero mode that the inputs cannot reach
or the outputs cannot see is no part of the input-output map, but an
eigenvalue of ~1e-14 left in an export makes python-control's ``dcgain``,
``step_info`` and ``nyquist_plot`` fail or warn.

The exact null spaces of ``A`` give these modes without any decision about
small eigenvalues:

* a left null vector ``w`` (``w^T A = 0``) with ``w^T B = 0`` is an
  uncontrollable zero mode: ``w^T z`` is conserved and 0 from rest, so the
  state ``z_J`` with the largest ``|w_J|`` is ``-(w_rest . z_rest) / w_J``
  and is eliminated; the other states keep their meaning and names;
* a right null vector ``v`` (``A v = 0``) with ``C v = 0`` is an unobservable
  zero mode: the states are taken modulo ``v``, ``xi = z_rest - (v_rest / v_J)
  z_J`` (the state ``z_J`` with the largest ``|v_J|`` removed), which the
  outputs and the dynamics see only through ``xi``.

Both are exact similarity reductions (no approximation: the transfer function
is unchanged, to rounding). They repeat until no such vector is left (a
Jordan chain at 0 surfaces one vector at a time). The vectors are sought
among the plant and controller states only (``support``), where the rigid
modes and the integrators live: the rows of the lag and Padé states, with
entries ~1/tau and ~1/h^2, then never enter the null space, so the removal
stays exact to rounding for the stiff loops (balancing the whole matrix
would spread the null vector's entries over ~1e10 and lose digits in its
small ones). Null spaces come from a column-pivoted QR whose diagonal
entries below ``1e3 n eps |R_11|`` count as zero; a unit null vector is
uncontrollable when the smallest singular value of its couplings is below
``1e3 n eps |B|`` (``|.|`` the largest absolute entry), unobservable when it
is below ``1e3 n eps |C|``. The structural zeros of the WBC loop sit at
~1e-16 of these scales, every genuine coupling at ~1e-1 or more.

References
----------
C.-T. Chen, *Linear System Theory and Design*, 3rd ed., Oxford University
Press 1999, Sec. 6.4 (Kalman decomposition) and Thm. 6.01/6.O1 (PBH tests:
a mode at ``lambda`` is uncontrollable iff a left eigenvector ``w`` has
``w^T B = 0``, unobservable iff a right eigenvector ``v`` has ``C v = 0``);
P. Van Dooren, IEEE Trans. Autom. Control 26 (1981) 111-129 (orthogonal
reductions for these tests).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from .._validation import FloatArray

if TYPE_CHECKING:
    from ._closed_loop import ClosedLoop

__all__ = ["Reduction", "remove_structural_zeros", "loop_realisation", "ZERO_TOLERANCE"]

#: Relative tolerance, in units of ``n eps``, of the rank and coupling decisions.
ZERO_TOLERANCE = 1e3


@dataclass(frozen=True)
class Reduction:
    """A realisation with its uncontrollable and unobservable zero modes removed.

    ``A, B, C, D`` in the original units; ``kept`` the indices of the original
    states that remain (in order); ``uncontrollable`` and ``unobservable``
    the original states eliminated for each kind of mode; ``coupling`` the
    largest ``|w^T B| / (|w| |B|)`` or ``|C v| / (|C| |v|)`` of the removed
    modes (0 when none was removed), ``|w^T A| / (|w| |A|)`` and ``|A v| /
    (|A| |v|)`` included.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    kept: tuple[int, ...]
    uncontrollable: tuple[int, ...]
    unobservable: tuple[int, ...]
    coupling: float


def _null(M: FloatArray) -> FloatArray:
    """Orthonormal basis of the left null space of ``M`` (n, k), by a pivoted QR."""
    n = M.shape[0]
    if n == 0:
        return np.zeros((0, 0))
    Q, R, _p = scipy.linalg.qr(M, pivoting=True)
    diag = np.abs(np.diag(R))
    scale = diag[0] if diag.size and diag[0] > 0 else 1.0
    k = int(np.sum(diag <= ZERO_TOLERANCE * n * float(np.finfo(float).eps) * scale))
    k += n - diag.size
    return np.asarray(Q[:, n - k:])


def _padded(basis: FloatArray, n: int) -> FloatArray:
    """``basis`` (m, k) with zero rows appended to n rows."""
    return np.vstack([basis, np.zeros((n - basis.shape[0], basis.shape[1]))])


def _direction(basis: FloatArray, coupling: FloatArray, scale: float
               ) -> tuple[FloatArray, float] | None:
    """The unit combination ``w = basis @ c`` whose coupling ``c @ coupling`` is smallest,
    if it is zero to the tolerance; ``coupling`` has shape (k, m), ``basis`` (n, k)."""
    n, k = basis.shape
    if k == 0:
        return None
    if coupling.shape[1] == 0:
        return basis[:, 0], 0.0
    U, s, _Vt = scipy.linalg.svd(coupling, full_matrices=True)
    smallest = float(s[-1]) if s.size == k else 0.0
    if smallest > ZERO_TOLERANCE * n * float(np.finfo(float).eps) * scale:
        return None
    return basis @ U[:, -1], smallest / scale if scale > 0 else 0.0


def _pivot(vector: FloatArray, kept: list[int], prefer: frozenset[int]) -> int:
    """The state eliminated along ``vector``: its largest entry, or the largest among the
    ``prefer``-red original states when that is at least a tenth of it."""
    size = np.abs(vector)
    j = int(np.argmax(size))
    among = [i for i in range(size.size) if kept[i] in prefer]
    if among:
        best = among[int(np.argmax(size[among]))]
        if size[best] >= 0.1 * size[j]:
            return best
    return j


def remove_structural_zeros(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                            support: int | None = None, prefer: tuple[int, ...] = ()
                            ) -> Reduction:
    """The realisation ``(A, B, C, D)`` without its uncontrollable and unobservable zero modes.

    ``support``: the modes are sought among the first ``support`` states only
    (null vectors ``w``, ``v`` with no component on the others; all states by
    default). ``prefer``: states to eliminate when the null vector's entry
    there is at least a tenth of its largest (else the largest). See the
    module notes for the method and the tolerances. The transfer function
    ``C (sI - A)^-1 B + D`` is unchanged.
    """
    preferred = frozenset(prefer)
    Ab = np.asarray(A, dtype=float)
    Bb = np.asarray(B, dtype=float)
    Cb = np.asarray(C, dtype=float)
    kept = list(range(A.shape[0]))
    unctrb: list[int] = []
    unobsv: list[int] = []
    worst = 0.0
    while Ab.shape[0]:
        n = Ab.shape[0]
        a_scale = float(np.abs(Ab).max()) or 1.0
        m = n if support is None else support - (A.shape[0] - n)
        W = _padded(_null(Ab[:m]), n)
        found = _direction(W, W.T @ Bb, float(np.abs(Bb).max()))
        if found is not None:
            w, coupling = found
            j = _pivot(w, kept, preferred)
            rest = [i for i in range(n) if i != j]
            S = np.eye(n)[:, rest]
            S[j, :] = -w[rest] / w[j]
            worst = max(worst, coupling, float(np.abs(w @ Ab).max()) / a_scale)
            Ab, Bb, Cb = Ab[rest] @ S, Bb[rest], Cb @ S
            unctrb.append(kept.pop(j))
            continue
        V = _padded(_null(Ab[:, :m].T), n)
        found = _direction(V, (Cb @ V).T, float(np.abs(Cb).max()) if Cb.size else 0.0)
        if found is not None:
            v, coupling = found
            j = _pivot(v, kept, preferred)
            rest = [i for i in range(n) if i != j]
            T = np.eye(n)[rest]
            T[:, j] = -v[rest] / v[j]
            worst = max(worst, coupling, float(np.abs(Ab @ v).max()) / a_scale)
            Ab, Bb, Cb = T @ Ab[:, rest], T @ Bb, Cb[:, rest]
            unobsv.append(kept.pop(j))
            continue
        break
    return Reduction(Ab, Bb, Cb, np.asarray(D, dtype=float), tuple(kept), tuple(unctrb),
                     tuple(unobsv), worst)


def loop_realisation(loop: ClosedLoop, at: str, minimal: bool
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, tuple[str, ...]]:
    """``(A, B, C, D, state names)`` of the closed loop (``at="closed"``: ``r`` to the
    reported positions) or of the loop broken at the actuator (``at="actuator"``), with
    the structural zero modes removed when ``minimal``."""
    if at == "closed":
        A, B, C = loop.A, loop.B[:, None], loop.Yz
        D = np.zeros((C.shape[0], 1))
    else:
        A, B, C, D = loop._open_matrices(at)
    names = loop.state_names
    if not minimal:
        return A, B, C, D, names
    red = remove_structural_zeros(A, B, C, D, support=2 * loop.plant.n + loop.controller.order)
    return red.A, red.B, red.C, red.D, tuple(names[i] for i in red.kept)
