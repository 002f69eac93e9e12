"""The open-loop export with its imaginary-axis poles exactly on the axis.

The loop broken at the actuator has poles on the imaginary axis by
construction: the plant's rigid modes (a double pole at 0) and, for an
undamped plant, its flexible modes ``+-i sqrt(lambda_k)``, ``lambda_k`` the
eigenvalues of ``M^-1 K``. In the physical coordinates LAPACK returns them
with real parts of ~1e-15 of either sign, and the defective double pole at 0
as a pair ``~+-1e-8``; python-control's ``nyquist_response`` counts a pole
with a positive real part as unstable and indents around it the other way,
so its encirclement count then disagrees with the Nyquist criterion and it
warns. This module gives the same transfer function in coordinates in which
these poles are exact:

* The open loop is block triangular: the plant (with the actuator lag) is
  driven by the input only, the sensor delay and the controller read the
  plant. The minimal realisation (:mod:`segrocket.wavecontrol._minimal`)
  removes a controller state, so the plant rows keep this structure; it is
  checked entry by entry (exact zeros), and the export falls back to the
  physical coordinates when it does not hold (the reduction eliminates a
  controller state whenever its entry in the null vector is at least a tenth
  of the largest).
* The plant block ``P`` (``2 n`` states, entries ~``|M^-1 K|``, none of the
  lag's or Padé's stiffness) is brought to an ordered real Schur form ``T =
  Z^T P Z`` (an orthogonal change of the plant coordinates only): the
  ``n_0`` poles of the rigid modes first, made exactly nilpotent (an
  orthogonal deflation of the leading block, its first columns set to 0),
  then every 2x2 block of a certified undamped pair with its (equal,
  standardised) diagonal entries set to 0, so that its eigenvalues are
  ``+-i sqrt(-b c)`` exactly.
* The states are ordered controller and delay states, then the plant's Schur
  coordinates, then the lag: the matrix is block upper triangular and the
  plant block is quasi-triangular, which LAPACK's balancing, Hessenberg
  reduction and QR iteration leave untouched (zero columns give identity
  reflectors; a 2x2 block with equal diagonal entries and off-diagonal
  entries of opposite signs is already in standard form, LAPACK's
  ``dlanv2``), so ``numpy.linalg.eigvals`` returns real parts exactly 0.

The changes are backward errors: each entry set is at most
``1e3 n eps |P|`` (checked; a block that would need more is left as it is),
and the transfer function is unchanged to rounding (tested against the
physical realisation).

Certificates (from the plant alone): ``lambda_k`` of ``W = M^-1 K`` with
left and right eigenvectors ``y, x`` has the first-order error bound
``r_k = n eps |W| |y| |x| / |y^H x|`` (Wilkinson's condition number). A
computed real ``lambda_k`` whose disc of radius ``2 r_k`` holds no other
eigenvalue is exactly real (a simple eigenvalue of a real matrix; complex
ones come in conjugate pairs). ``|lambda_k| <= r_k`` is a rigid mode
(eigenvalue 0); ``lambda_k > r_k`` an undamped pair when the plant has no
damping. With damping only the rigid modes are made exact: a rigid mode
``K v = 0`` gives a double pole at 0 when ``D v = 0``, a single one
otherwise.

References
----------
G. H. Golub and C. F. Van Loan, *Matrix Computations*, 4th ed. (2013),
Sec. 7.4-7.6 (real Schur form, standardised 2x2 blocks, ordering) and
Sec. 7.2.2 (the condition of a simple eigenvalue); E. Anderson et al.,
*LAPACK Users' Guide*, 3rd ed., SIAM 1999, Sec. 2.4.8 (``xGEBAL``,
``xGEHRD``, ``xHSEQR``, ``xLANV2``); H. Nyquist, Bell Syst. Tech. J. 11
(1932) 126-147 (the criterion whose count needs the poles on the axis).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from .._validation import FloatArray

if TYPE_CHECKING:
    from ._closed_loop import ClosedLoop
    from ._plant import MechanicalPlant

__all__ = ["axis_modes", "open_loop_realisation", "exact_axis_schur"]

_EPS = float(np.finfo(float).eps)

#: Largest entry change, in units of ``n eps |P|``, accepted to put a pole on the axis.
AXIS_TOLERANCE = 1e3


def axis_modes(plant: MechanicalPlant) -> tuple[int, FloatArray]:
    """``(n_zero, lambdas)``: the number of plant poles at 0 (rigid modes) and the
    certified eigenvalues ``lambda_k > 0`` of ``M^-1 K`` whose poles ``+-i sqrt(lambda_k)``
    are on the imaginary axis (none when the plant is damped); see the module notes."""
    W = np.linalg.solve(plant.M, plant.K)
    n = W.shape[0]
    lam, y, x = scipy.linalg.eig(W, left=True, right=True)
    scale = float(np.abs(W).max()) or 1.0
    kappa = (np.linalg.norm(y, axis=0) * np.linalg.norm(x, axis=0)
             / np.maximum(np.abs(np.sum(y.conj() * x, axis=0)), np.finfo(float).tiny))
    radius = n * _EPS * scale * kappa
    damping = np.asarray(plant.damping)
    damped = bool(np.any(damping))
    n_zero, pairs = 0, []
    for k in range(n):
        others = np.delete(lam, k)
        isolated = not others.size or bool(np.min(np.abs(others - lam[k])) > 2 * radius[k])
        if lam[k].imag != 0 or not isolated:
            continue
        value = float(lam[k].real)
        if abs(value) <= radius[k]:
            v = np.real(x[:, k])
            still = float(np.abs(damping @ v).max()) <= radius[k] * (
                float(np.abs(damping).max()) or 1.0)
            n_zero += 2 if still else 1
        elif value > 0 and not damped:
            pairs.append(value)
    return n_zero, np.asarray(sorted(pairs))


def _nilpotent_lead(T: FloatArray, Z: FloatArray, k: int, limit: float) -> bool:
    """Make the leading k x k block of the quasi-triangular ``T`` exactly strictly upper
    triangular by orthogonal deflations (``T``, ``Z`` updated in place); False, and
    nothing changed, if an entry would change by more than ``limit``."""
    Tn, Zn = T.copy(), Z.copy()
    for j in range(k):
        if j < k - 1:
            _u, _s, vt = np.linalg.svd(Tn[j:k, j:k])
            G = np.eye(T.shape[0])
            G[j:k, j:k] = scipy.linalg.qr(vt[-1][:, None])[0]
            Tn, Zn = G.T @ Tn @ G, Zn @ G
        if np.abs(Tn[j:, j]).max() > limit:
            return False
        Tn[j:, j] = 0.0
    T[...], Z[...] = Tn, Zn
    return True


def exact_axis_schur(P: FloatArray, n_zero: int, lambdas: FloatArray
                     ) -> tuple[FloatArray, FloatArray]:
    """``(T, Z)``: ``T = Z^T P Z`` in real Schur form with ``n_zero`` exact zero poles first
    and the 2x2 blocks of the pairs ``+-i sqrt(lambdas)`` with exact zero real parts."""
    n = P.shape[0]
    limit = AXIS_TOLERANCE * n * _EPS * (float(np.abs(P).max()) or 1.0)
    size = np.sort(np.abs(np.linalg.eigvals(P)))
    if 0 < n_zero < n and size[n_zero] > 1e3 * max(size[n_zero - 1], limit):
        cut = float(np.sqrt(max(size[n_zero - 1], limit) * size[n_zero]))
        T, Z, sdim = scipy.linalg.schur(P, output="real",
                                        sort=lambda re, im: bool(np.hypot(re, im) < cut))
        if sdim == n_zero:
            _nilpotent_lead(T, Z, n_zero, limit)
    else:
        T, Z = scipy.linalg.schur(P, output="real")
    omega = np.sqrt(lambdas)
    i = 0
    while i < n:
        if i + 1 < n and T[i + 1, i] != 0.0:
            a, d = T[i, i], T[i + 1, i + 1]
            imag = float(np.sqrt(abs(T[i, i + 1] * T[i + 1, i])))
            if (omega.size and a == d and T[i, i + 1] * T[i + 1, i] < 0 and abs(a) <= limit
                    and np.min(np.abs(omega - imag)) <= 1e-8 * imag):
                T[i, i] = T[i + 1, i + 1] = 0.0
            i += 2
        else:
            i += 1
    return T, Z


def open_loop_realisation(loop: ClosedLoop
                          ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                     tuple[str, ...]]:
    """``(A, B, C, D, state names)`` of the minimal open loop with its axis poles exact:
    controller and delay states, the plant's Schur coordinates ``plant1..plant{2n}``, the
    lag state ``f0`` (see the module notes). The physical minimal realisation when the
    plant rows are not decoupled."""
    from .._control import velocity_names
    from ._minimal import remove_structural_zeros
    n2, nc = 2 * loop.plant.n, loop.controller.order
    red = remove_structural_zeros(*loop._open_matrices("actuator"), support=n2 + nc,
                                  prefer=tuple(range(n2, n2 + nc)))
    A, B, C, D = red.A, red.B, red.C, red.D
    names = tuple(loop.state_names[i] for i in red.kept)
    physical = set(velocity_names(loop.plant.coordinates))
    plant = [i for i, s in enumerate(names) if s in physical]
    lag = [i for i, s in enumerate(names) if s == "f0" and loop.actuator_lag > 0]
    rest = [i for i in range(len(names)) if i not in plant and i not in lag]
    if len(plant) != n2 or np.any(A[np.ix_(plant, rest)]):
        return A, B, C, D, names
    n_zero, lambdas = axis_modes(loop.plant)
    T, Z = exact_axis_schur(A[np.ix_(plant, plant)], n_zero, lambdas)
    order = rest + plant + lag
    Q = np.eye(len(names))[:, order]
    Q[np.ix_(plant, range(len(rest), len(rest) + n2))] = Z
    An = Q.T @ A @ Q
    k = len(rest)
    An[k:k + n2, :k] = 0.0  # exact: the plant rows do not read the controller and delay
    An[k:k + n2, k:k + n2] = T
    if lag:
        An[-1, :-1] = 0.0  # the lag reads the input only
    states = (*(names[i] for i in rest), *(f"plant{j + 1}" for j in range(n2)),
              *(names[i] for i in lag))
    return An, Q.T @ B, C @ Q, D, states
