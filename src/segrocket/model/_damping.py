"""The damping matrix of the rocket: modal damping ratios and joint dashpots (no SymPy).

``D = D_modal + D_joints`` in ``M q'' + D q' + K q = B u``. The joint dashpots ``c_j``
act on the joint angles ``phi_j`` (``D_joints = diag(0, c_1, ..., c_{N-1})``, assembled by
the multibody engine from the joints' ``damping``). The modal part gives every elastic mode
of the *structure*, the rocket at zero thrust, its ratio ``zeta_i``:

    D_modal = M Phi diag(2 zeta_i omega_i) Phi^T M,

with ``Phi`` the mass-normalised elastic modes of ``(M, K_0)``, ``K_0 = K(T = 0)`` the
(symmetric) spring stiffness. The follower thrust is a load, not a property of the
structure: it makes ``K(T)`` nonsymmetric, and its modes are not orthogonal; built on the
structure's modes, ``D`` is symmetric positive semidefinite at every thrust (the damping
dissipates energy, never feeds it), does not depend on the thrust, and leaves the rigid
mode undamped (``D`` times the rigid mode is zero, by the mass orthogonality of the modes).
At ``T = 0`` each elastic mode has exactly the ratio ``zeta_i``; under thrust the damped
modes of ``M q'' + D q' + K(T) q = 0`` have ratios near, not equal to, ``zeta_i``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._validation import FloatArray
from ._parameters import DAMPING_RATIO, DASHPOT

__all__ = ["modal_damping", "dashpot_damping", "damping_matrix"]


def dashpot_damping(n_segments: int, c: float | tuple[float, ...]) -> FloatArray:
    """``diag(0, c_1, ..., c_{N-1})``: the joint dashpots on the joint angles ``phi_j``.

    Parameters
    ----------
    n_segments : int
        N (the coordinates are ``theta, phi1, ..., phi_{N-1}``).
    c : float or tuple of float
        One dashpot [N m s/rad] for every joint, or one per joint (bottom first).

    Returns
    -------
    ndarray, shape (N, N)

    Examples
    --------
    >>> from segrocket.model._damping import dashpot_damping
    >>> dashpot_damping(3, (1.0, 2.0)).tolist()
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]
    """
    n = n_segments
    values = np.broadcast_to(np.asarray(c, dtype=float), (n - 1,))
    return np.diag(np.concatenate([[0.0], values]))


def modal_damping(M: Any, K0: Any, zeta: float | tuple[float, ...] | Any, *,
                  rigid: int = 1) -> FloatArray:
    """The damping matrix that gives each elastic mode of ``(M, K0)`` the ratio ``zeta_i``.

    ``D = M Phi diag(2 zeta_i omega_i) Phi^T M`` over the elastic modes ``phi_i``
    (mass-normalised, ``Phi^T M Phi = I``, ``Phi^T K0 Phi = diag(omega_i^2)``) of
    the symmetric pencil ``K0 phi = omega^2 M phi``, ascending in frequency; the
    ``rigid`` lowest modes (frequency 0) get no damping. Then ``Phi^T D Phi =
    diag(2 zeta_i omega_i)``: each mode of ``M q'' + D q' + K0 q = 0`` decouples
    as ``eta'' + 2 zeta_i omega_i eta' + omega_i^2 eta = 0``.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Mass matrix, symmetric positive definite.
    K0 : array_like, shape (n, n)
        Stiffness of the structure, symmetric positive semidefinite (for the
        rocket, ``K`` at zero thrust: its springs).
    zeta : float or sequence of float
        One ratio >= 0 for every elastic mode, or one per elastic mode
        (length ``n - rigid``, the lowest frequency first).
    rigid : int, default 1
        Number of rigid modes (the rocket's free attitude).

    Returns
    -------
    ndarray, shape (n, n)
        Symmetric positive semidefinite.

    Raises
    ------
    ParameterError
        ``zeta`` of the wrong length, or elastic modes whose ``omega^2`` is not
        positive (``K0`` with more rigid modes than ``rigid``, or indefinite).

    See Also
    --------
    segrocket.rocket_matrices : takes ``zeta`` among its parameters.

    References
    ----------
    A. K. Chopra, *Dynamics of Structures*, Prentice Hall, ch. 11 (classical damping
    matrices, "superposition of modal damping matrices"); R. R. Craig and A. J. Kurdila,
    *Fundamentals of Structural Dynamics*, 2nd ed., Wiley (2006), the mode-superposition
    chapter (modal damping).

    Examples
    --------
    Two masses on a spring (free-free: one rigid mode, one elastic mode of
    ``omega = 2``), damped at 10 %:

    >>> import numpy as np
    >>> from segrocket.model._damping import modal_damping
    >>> M, K0 = np.eye(2), np.array([[2.0, -2.0], [-2.0, 2.0]])
    >>> modal_damping(M, K0, 0.1).round(12).tolist()  # 2 zeta omega phi phi^T, phi = [1, -1]/sqrt 2
    [[0.2, -0.2], [-0.2, 0.2]]
    """
    from scipy.linalg import eigh  # (loaded only here: scipy.linalg is slow to import)

    M = np.asarray(M, dtype=float)
    K0 = np.asarray(K0, dtype=float)
    n = M.shape[0]
    count = n - rigid
    ratios = np.asarray(zeta, dtype=float)
    if ratios.ndim == 0:
        ratios = np.full(count, float(ratios))
    if ratios.shape != (count,):
        raise ParameterError(f"parameter {DAMPING_RATIO!r} must be a scalar or have length "
                             f"{count} (the elastic modes), got shape {ratios.shape}")
    if count == 0 or not ratios.any():
        return np.zeros((n, n))
    w2, Phi = eigh(0.5 * (K0 + K0.T), 0.5 * (M + M.T))
    R, w2, Phi = Phi[:, :rigid], w2[rigid:], Phi[:, rigid:]
    scale = float(np.max(np.abs(w2)))
    if not w2[0] > 1e3 * np.finfo(float).eps * scale:
        raise ParameterError(f"modal damping needs {count} elastic modes of positive "
                             f"frequency, but the structure's lowest elastic omega^2 is "
                             f"{w2[0]!r} (of at most {scale:.6g})")
    MPhi = M @ Phi
    if rigid:  # R^T M Phi = 0 exactly: no rounding couples the rigid modes to the damping
        MPhi -= R @ np.linalg.lstsq(R, MPhi, rcond=None)[0]
    D = (MPhi * (2.0 * ratios * np.sqrt(w2))) @ MPhi.T
    return np.asarray(0.5 * (D + D.T))


def damping_matrix(M: FloatArray, K0: FloatArray, resolved: Mapping[str, Any]) -> FloatArray:
    """``D`` of resolved rocket parameters: modal (``zeta``) plus joint dashpots (``c``)."""
    n = M.shape[0]
    D = np.zeros((n, n))
    if DAMPING_RATIO in resolved:
        D += modal_damping(M, K0, resolved[DAMPING_RATIO])
    if DASHPOT in resolved and n > 1:
        D += dashpot_damping(n, resolved[DASHPOT])
    return D
