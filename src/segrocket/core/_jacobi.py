"""Jacobi matrices from spectral data: the inverse eigenvalue problem of Section 2.2.

A Jacobi matrix here is ``J = diag(d) - diag(e, 1) - diag(e, -1)`` with
``e > 0`` (negative co-diagonal, as in the paper's Eq. 13). Given its
eigenvalues ``lambda_1 < ... < lambda_n`` and the squared first components
``w_i = u_{1i}^2`` of its unit eigenvectors, J is unique.

Whatever the method, the data are sorted (the result does not depend on the
order they are given in) and scaled by powers of two (eigenvalues into
[-1, 1], weights to a largest weight in [0.5, 1)), so that ``lambda -> s
lambda`` gives ``J -> s J`` exactly for a power of two ``s`` and nothing
overflows or underflows anywhere in the double range. The result is then
checked a posteriori, by default or fully (``certify=True``; the levels and
what each guarantees: :mod:`segrocket.core._certify`): its eigenvalues and
its weights at the given eigenvalues must reproduce the data within the
stated bounds, else :class:`~segrocket.IllConditionedError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._errors import DataError, IllConditionedError, OptionError, ShapeError, SpectrumError
from .._validation import (
    FloatArray,
    as_finite_vector,
    check_bool,
    check_choice,
    describe_entries,
)
from ._certify import jacobi_check

__all__ = ["jacobi_from_spectrum", "JACOBI_METHODS", "reconstruct", "solve_scaled", "Scaled",
           "certify_jacobi", "power_of_two"]

#: ``"rkpw"`` stable O(n^2) (default), ``"lanczos"`` the paper's recursion,
#: ``"dense"`` an O(n^3) Householder oracle.
JACOBI_METHODS = ("rkpw", "lanczos", "dense")

_TINY = 10 * np.finfo(float).eps * np.finfo(float).tiny

_HINTS = {"lanczos": "; the paper's Lanczos recursion loses orthogonality on such data, "
                     "method='rkpw' is the stable one",
          "dense": "; the Householder oracle is only normwise accurate and loses tiny "
                   "weights, method='rkpw' keeps them",
          "rkpw": ""}


def jacobi_from_spectrum(eigenvalues: npt.ArrayLike, weights: npt.ArrayLike, *,
                         method: str = "rkpw", check: bool = True, certify: bool = False
                         ) -> tuple[FloatArray, FloatArray]:
    """Reconstruct the Jacobi matrix with given eigenvalues and first eigenvector components.

    Parameters
    ----------
    eigenvalues : array_like, shape (n,)
        Distinct eigenvalues, in any order (they are sorted; the result does
        not depend on the order).
    weights : array_like, shape (n,)
        Positive weights; normalised internally to sum to 1. ``weights[i]``
        becomes the squared first component of the unit eigenvector of
        ``eigenvalues[i]``. Weights down to the smallest normal double (relative
        to the largest) are handled without underflow.
    method : {"rkpw", "lanczos", "dense"}, default "rkpw"
        ``"rkpw"``: the rational Kahan-Pal-Walker algorithm of Gragg &
        Harrod (1984), numerically stable, O(n^2) operations, evaluated as a
        wavefront (all independent updates of one anti-diagonal at once) so
        numpy does the inner loop. ``"lanczos"``: the paper's recursion
        (Eqs. 14-18), without re-orthogonalisation; it loses orthogonality
        on larger problems and is kept to reproduce the paper.
        ``"dense"``: Householder tridiagonalisation of ``Q diag(lambda) Q^T``
        with ``Q e_1 = sqrt(w)``, O(n^3), an independent oracle (normwise
        accurate only: tiny weights are lost, and the check then refuses).
    check : bool, default True
        Check the result a posteriori (the default check of
        :mod:`segrocket.core._certify`): every eigenvalue of J within ``8 n
        eps ||J||`` of the data (``eps = 2**-53``, ``||J|| = max |d| + 2 max
        e``), and the weights of J at a sample of at most 32 eigenvalues
        within their bound. ``False``: no check at all (the raw method).
    certify : bool, default False
        The full certificate instead: the weights at every eigenvalue too
        (10-60x the cost of the solve at n = 1000-5000). Needs ``check=True``.

    Returns
    -------
    d : ndarray, shape (n,)
        Diagonal of J.
    e : ndarray, shape (n - 1,)
        Positive co-diagonal magnitudes (J has ``-e`` off the diagonal).

    Raises
    ------
    ShapeError
        If the arrays are not 1-D of equal length.
    SpectrumError
        If two eigenvalues are equal.
    DataError
        If a value is not finite or a weight is not positive.
    IllConditionedError
        If the result fails its check (the message gives the measured
        residual, the bound and the eigenvalue concerned).
    OptionError, ArgumentTypeError
        If ``method`` is unknown, ``check`` or ``certify`` not a bool, or
        ``certify=True`` with ``check=False``.

    See Also
    --------
    equivalent_chain : the chain built on this reconstruction.

    References
    ----------
    W. B. Gragg and W. J. Harrod, "The numerically stable reconstruction of
    Jacobi matrices from spectral data", Numer. Math. 44 (1984) 317-335.
    G. M. L. Gladwell, *Inverse Problems in Vibration*, Nijhoff, 1986.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.linalg import eigh_tridiagonal
    >>> from segrocket import jacobi_from_spectrum
    >>> lam, w = np.array([0.0, 1.0, 3.0]), np.array([0.2, 0.5, 0.3])
    >>> d, e = jacobi_from_spectrum(lam, w)
    >>> vals, vecs = eigh_tridiagonal(d, -e)
    >>> bool(np.allclose(vals, lam) and np.allclose(vecs[0] ** 2, w))
    True
    """
    method = check_choice("method", method, JACOBI_METHODS)
    check = check_bool("check", check)
    certify = check_bool("certify", certify)
    if certify and not check:
        raise OptionError("certify=True asks for the full check, check=False for none: "
                          "pass one of them")
    lam = as_finite_vector("eigenvalues", eigenvalues)
    w = as_finite_vector("weights", weights)
    if w.shape != lam.shape:
        raise ShapeError(f"eigenvalues and weights must have the same length, "
                         f"got {lam.shape[0]} and {w.shape[0]}")
    bad = np.flatnonzero(w <= 0)
    if bad.size:
        raise DataError(f"weights must be positive; {describe_entries(bad, w)}")
    order = np.argsort(lam, kind="stable")
    lam, w = lam[order], w[order]
    same = np.flatnonzero(np.diff(lam) == 0)
    if same.size:
        i, j = order[same[0]], order[same[0] + 1]
        raise SpectrumError(f"eigenvalues must be distinct; eigenvalues[{min(i, j)}] = "
                            f"eigenvalues[{max(i, j)}] = {float(lam[same[0]])!r}")
    d, e = reconstruct(lam, w, method, check=check, certify=certify,
                       caller="jacobi_from_spectrum")
    return d, e


def power_of_two(value: float) -> float:
    """The power of two ``2**k`` with ``value / 2**k`` in [0.5, 1) (1.0 for 0); at most
    ``2**1023``, the largest double power of two (``value / 2**1023`` in [1, 2) above it)."""
    return 1.0 if value == 0 else math.ldexp(1.0, min(math.frexp(value)[1], 1023))


class Scaled(NamedTuple):
    """A reconstruction on power-of-two scaled data: J = (d, e) for nodes x, weights p.

    The caller's J is ``(d * scale, e * scale)`` for eigenvalues ``x * scale``.
    """

    x: FloatArray
    p: FloatArray
    scale: float
    d: FloatArray
    e: FloatArray


def reconstruct(lam: FloatArray, w: FloatArray, method: str = "rkpw", *, check: bool = True,
                certify: bool = False, caller: str = "jacobi_from_spectrum"
                ) -> tuple[FloatArray, FloatArray]:
    """``(d, e)`` for checked data: ascending distinct ``lam``, positive ``w`` (any sum).

    Scales by powers of two, solves, checks (unless ``check`` is False; the
    full certificate with ``certify``) and scales back: exact equivariance
    under ``lambda -> 2**k lambda``.
    """
    result = solve_scaled(lam, w, method)
    if check:
        certify_jacobi(result.x, result.p, result.d, result.e, method, caller, result.scale,
                       certify=certify)
    return result.d * result.scale, result.e * result.scale


def solve_scaled(lam: FloatArray, w: FloatArray, method: str) -> Scaled:
    """The unchecked reconstruction of ``(lam, w)`` on scaled data (see :func:`reconstruct`).

    ``lam`` is divided by the power of two above ``max |lam|``, ``w``
    normalised to sum 1 after a power-of-two scaling (no underflow).
    """
    scale = power_of_two(float(np.abs(lam).max()))
    p = w / power_of_two(float(w.max()))
    x, p = lam / scale, p / p.sum()
    if method == "rkpw":
        alpha, beta = _rkpw(x, p)
        d, e = alpha, np.sqrt(beta[1:])
    elif method == "lanczos":
        d, e = paper_lanczos(x, p)[:2]
    else:
        d, e = _dense(x, p)
    return Scaled(x, p, scale, d, e)


def certify_jacobi(x: FloatArray, p: FloatArray, d: FloatArray, e: FloatArray, method: str,
                   caller: str, scale: float = 1.0, entry_error: float = 0.0,
                   checks: Mapping[str, tuple[float, float, int]] | None = None, *,
                   certify: bool = False) -> None:
    """Raise :class:`IllConditionedError` unless J = (d, e) reproduces (x, p) (scaled data).

    ``entry_error``: the relative error J's entries are known to carry (widens
    the bounds, see :func:`~segrocket.core._certify.jacobi_check`). ``checks``:
    that check's result when already computed (with the same arguments);
    ``certify``: the full certificate, else the default check.
    """
    if checks is None:
        checks = jacobi_check(x, p, d, e, entry_error, certify=certify)
    known = (f"; J's entries carry an estimated relative error {entry_error:.2g}"
             if entry_error else "")
    res, bound, i = checks["eigenvalues"]
    if not res <= bound:
        raise IllConditionedError(
            f"{caller}(method={method!r}): the reconstructed J does not reproduce the "
            f"eigenvalues: |eig(J) - lambda| = {res * scale:.3g} at eigenvalue "
            f"{x[i] * scale:.6g} (number {i + 1} ascending), above the bound 8 n eps ||J|| = "
            f"{bound * scale:.3g}{known}{_HINTS[method]}")
    res, bound, i = checks["weights"]
    if not res <= bound:
        raise IllConditionedError(
            f"{caller}(method={method!r}): the reconstructed J does not reproduce the "
            f"weights: |log w_J - log w| = {res:.3g} for weight {p[i]:.3g} of eigenvalue "
            f"{x[i] * scale:.6g} (number {i + 1} ascending), above its bound {bound:.3g} "
            f"(8 n eps + n^2 eps + the change of the weight within the eigenvalue bound)"
            f"{known}{_HINTS[method]}")


def _rkpw(x: FloatArray, w: FloatArray) -> tuple[FloatArray, FloatArray]:
    """RKPW on nodes x and normalised weights w: (alpha, beta), beta[0] = sum(w).

    Adding node k + 1 sweeps positions l = 0..k+1 of the recurrence
    coefficients; the update at (k, l) needs (k, l - 1) and (k - 1, l), so
    all (k, l) with k + l = tau are independent and are done together
    (position l is kept at row n - l, so that they are one slice in the order
    of k).
    """
    n = x.shape[0]
    if n == 1:
        return x[:1].copy(), w[:1].copy()
    alpha = np.zeros(n + 1)  # row n - l: position l
    beta = np.zeros(n + 1)
    alpha[n], beta[n] = x[0], w[0]
    m = n - 1  # nodes still to add: k = 0..m-1 adds node k + 1
    pk = w[1:].copy()
    gam = np.ones(m)
    sig = np.zeros(m)
    t = np.zeros(m)
    xlam = x[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        for tau in range(2 * m):
            klo, khi = tau // 2, min(tau, m - 1)
            ks = slice(klo, khi + 1)
            a = alpha[n - tau + klo:n - tau + khi + 1]  # positions l = tau - k
            b = beta[n - tau + klo:n - tau + khi + 1]
            g, s, tt, p = gam[ks], sig[ks], t[ks], pk[ks]
            rho = b + p
            ok = rho > _TINY
            sb = s * b
            g_new = np.where(ok, b / rho, 1.0)
            np.multiply(g, rho, out=b)
            s.fill(0.0)
            np.divide(p, rho, out=s, where=ok)  # sigma_new
            tk = s * (a - xlam[ks]) - g_new * tt
            a -= tk - tt
            # t^2 / sigma as t (t / sigma): t ~ sigma ~ a weight can be 1e-300, t^2 not
            np.multiply(tk, tk / s, out=p)
            np.copyto(p, sb, where=s <= _TINY)
            g[...] = g_new
            tt[...] = tk
    return alpha[n:0:-1], beta[n:0:-1]


def paper_lanczos(eigenvalues: npt.ArrayLike, weights: npt.ArrayLike
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The paper's Lanczos recursion, Eqs. 14-18 (no re-orthogonalisation).

    Returns ``(d, e, X)`` with ``X`` the n x n matrix of Lanczos vectors
    (``X = U^T``, Eq. 12). Inputs are assumed checked.
    """
    lam = np.asarray(eigenvalues, dtype=float)
    n = lam.shape[0]
    X = np.zeros((n, n))
    d = np.zeros(n)
    e = np.zeros(max(n - 1, 0))
    X[:, 0] = np.sqrt(np.asarray(weights, dtype=float) / np.sum(weights))
    for j in range(n):
        x = X[:, j]
        lx = lam * x  # Eq. 16: "lambda_1 x_1" is the matrix product Lambda x_1
        d[j] = x @ lx  # Eq. 15
        if j == n - 1:
            break
        xhat = d[j] * x - lx  # Eq. 16
        if j > 0:
            xhat -= e[j - 1] * X[:, j - 1]
        e[j] = np.linalg.norm(xhat)  # Eq. 17
        if e[j] == 0.0:
            raise IllConditionedError(f"the Lanczos recursion broke down at step {j + 1}: "
                                      f"e_{j + 1} = 0 (use method='rkpw')")
        X[:, j + 1] = xhat / e[j]  # Eq. 18
    return d, e, X


def _dense(lam: FloatArray, w: FloatArray) -> tuple[FloatArray, FloatArray]:
    """O(n^3) oracle: Householder tridiagonalisation with e_1 kept fixed."""
    n = lam.shape[0]
    v = np.sqrt(w)
    u = v.copy()
    u[0] -= 1.0
    norm = np.linalg.norm(u)
    H = np.eye(n)
    if norm > 0:
        u /= norm
        H -= 2.0 * np.outer(u, u)  # H e_1 = v, H symmetric orthogonal
    A = (H * lam) @ H
    T = scipy.linalg.hessenberg(A)  # Householder from column 0: Q e_1 = e_1
    return np.diag(T).copy(), np.abs(np.diag(T, 1))
