"""Masses and springs from spectral data by products only (no cancellation).

The chain's Jacobi matrix factors as ``J = M^-1/2 K M^-1/2 = G^T G`` with a
bidiagonal G built from ``sqrt(k / m)``:

* free-free (``lambda_1 = 0``): G is (n-1) x n upper bidiagonal, ``G_ii =
  -sqrt(q_i)``, ``G_i,i+1 = sqrt(h_i)`` with ``q_i = k_i / m_i`` and ``h_i =
  k_i / m_(i+1)``. Then ``e_i^2 = q_i h_i`` (from ``J = G^T G``) and, for the
  *dual* matrix ``G G^T`` -- the Jacobi matrix of the nodes ``lambda_2..n``
  with weights ``lambda_i w_i`` -- ``e~_i^2 = h_i q_(i+1)``. With ``q_1 =
  sum lambda_i w_i``: ``q_(i+1) = q_i e~_i^2 / e_i^2``, ``h_i = e_i^2 / q_i``,
  ``m_(i+1) = m_i q_i / h_i``, ``k_i = q_i m_i``.
* grounded (``lambda_1 > 0``): G is n x n lower bidiagonal, ``G_jj =
  sqrt(k_(j-1) / m_j)`` (``k_0`` the ground spring), ``G_(j+1),j =
  -sqrt(k_j / m_j)``; ``G G^T`` has the nodes ``lambda`` with weights
  ``w_i / lambda_i`` and ``G_11^2 = 1 / sum w_i / lambda_i``.

Each mass and spring is a product of ratios of co-diagonal entries, so its
relative accuracy is that of the co-diagonals (RKPW computes them to high
relative accuracy on well-conditioned data), not the absolute accuracy of
the diagonal, which the classical null-vector / row-by-row formulas need
(they subtract ``k_(i-1) / m_i`` from ``(k_(i-1) + k_i) / m_i`` and lose every
digit of a weak spring ``k_i``).

:func:`certified_chain` does all the work of :func:`~segrocket.equivalent_chain`
on the sorted data, in doubles, one problem at a time, and judges the checks
in this order: the Jacobi matrix of the data, that of the dual data (with
``certify=True``), representability of the chain, its condition (two
solves of perturbed data), the chain's own Jacobi matrix (the levels: see
:mod:`segrocket.core._certify`). One problem at a time: solving the six
problems of a chain (data, dual, two perturbed probes of each) in one padded
RKPW wavefront is 1.1-2.0x faster per ``rocket_chain`` call (N = 3, 24, 40;
``bench/chain_speed.py --baseline`` a revision with it), below the 2x that
would pay for its machinery.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from .._errors import IllConditionedError
from .._validation import FloatArray
from ._certify import EPS, jacobi_check
from ._jacobi import Scaled, certify_jacobi, power_of_two, solve_scaled

__all__ = ["Spectra", "solve_spectra", "chain_masses", "CertifiedChain", "certified_chain"]


class Spectra(NamedTuple):
    """The two Jacobi reconstructions behind one chain (unchecked).

    ``lam``: the ascending eigenvalues divided by ``scale`` (a power of two
    that brings them into [0, 1]; ``lambda -> s lambda`` leaves the masses
    and scales the springs); ``w``: the weights (sum 1). ``primal``: J of
    ``(lam, w)``; ``dual``: that of ``G G^T`` (nodes ``lam[1:]``, weights
    ``lam w`` free-free; nodes ``lam``, weights ``w / lam`` grounded), ``None``
    when there is none (n = 1, or free-free with n = 2); ``dual_weights``: those
    weights (empty for n = 1).
    """

    lam: FloatArray
    w: FloatArray
    scale: float
    primal: Scaled
    dual: Scaled | None
    dual_weights: FloatArray


def solve_spectra(lam: FloatArray, w: FloatArray, method: str,
                  primal: Scaled | None = None) -> Spectra:
    """Both reconstructions of one data set (ascending distinct ``lam >= 0``, ``sum w = 1``).

    ``primal``: the reconstruction of ``(lam, w)`` when already solved. Solver
    failures (a Lanczos breakdown, floating-point errors) propagate.
    """
    scale = power_of_two(float(lam[-1]))
    lam = lam / scale
    if primal is None:
        primal = solve_scaled(lam, w, method)
    nodes = lam[1:] if lam[0] == 0.0 else lam
    with np.errstate(over="ignore", under="ignore"):
        if lam.shape[0] == 1:
            dual_w = np.zeros(0)
        elif lam[0] == 0.0:
            dual_w = lam[1:] * w[1:]
        else:
            dual_w = w / lam
    if not np.all(np.isfinite(dual_w)):
        raise IllConditionedError(
            f"equivalent_chain: the springs' data w_i / lambda_i overflow (smallest "
            f"eigenvalue {nodes[0] * scale:.3g}, largest "
            f"{lam[-1] * scale:.3g}): the chain is not representable in double precision")
    dual = solve_scaled(nodes, dual_w, method) if nodes.shape[0] > 1 else None
    return Spectra(lam, w, scale, primal, dual, dual_w)


def chain_masses(spectra: Spectra, m1: float
                 ) -> tuple[FloatArray, FloatArray, float, FloatArray, FloatArray]:
    """``(masses, springs, ground, d, e)`` from solved :class:`Spectra` (``d, e``: J of the data).

    No floating-point warnings (these are computed before the reconstructions
    are judged): a mass or spring that over- or underflows, or comes out NaN or
    0, is for the caller's representability check to refuse.
    """
    lam, _w, scale, primal, dual, dual_w = spectra
    n = lam.shape[0]
    d_out = primal.d * primal.scale * scale
    e_out = primal.e * primal.scale * scale
    if n == 1:
        ground = float(lam[0] * m1)
        return np.array([float(m1)]), np.zeros(0), ground * scale, d_out, e_out
    e = primal.e * primal.scale
    with np.errstate(all="ignore"):
        et = np.zeros(0) if dual is None else dual.e * dual.scale
        if lam[0] == 0.0:
            first = np.sum(dual_w)  # q_1 = sum lambda_i w_i
            ratio = (et / e[:-1]) ** 2  # q_(i+1) / q_i
            q = first * np.concatenate([[1.0], np.cumprod(ratio)])
            h = e * e / q
            masses = m1 * np.concatenate([[1.0], np.cumprod(q / h)])
            springs = q * masses[:-1]
            ground = 0.0
        else:
            alpha0 = 1.0 / np.sum(dual_w)  # G_11^2 = k_0 / m_1
            # alpha_j = G_jj^2 = k_(j-1) / m_j, beta_j = G_(j+1),j^2 = k_j / m_j:
            # e~_j^2 = alpha_j beta_j, e_j^2 = beta_j alpha_(j+1)
            ratio = (e / et) ** 2  # alpha_(j+1) / alpha_j
            alpha = alpha0 * np.concatenate([[1.0], np.cumprod(ratio)])
            beta = et * et / alpha[:-1]
            masses = m1 * np.concatenate([[1.0], np.cumprod(beta / alpha[1:])])
            springs = beta * masses[:-1]
            ground = alpha0 * m1
        return masses, springs * scale, float(ground) * scale, d_out, e_out


class CertifiedChain(NamedTuple):
    """A chain that passed every check of :func:`certified_chain`.

    ``masses, springs, ground``: the chain; ``d, e``: the Jacobi matrix of the
    data; ``d2, e2``: the chain's own Jacobi matrix divided by ``scale`` (a
    power of two); ``condition, error_bound``: as in
    :class:`~segrocket.EquivalentChain`; ``check``:
    :func:`~segrocket.core._certify.jacobi_check` of ``(d2, e2)`` against the
    scaled data without entry error, at the level asked for (the chain's
    residuals).
    """

    masses: FloatArray
    springs: FloatArray
    ground: float
    d: FloatArray
    e: FloatArray
    d2: FloatArray
    e2: FloatArray
    scale: float
    condition: float
    error_bound: float
    check: Mapping[str, tuple[float, float, int]]


def certified_chain(lam: FloatArray, w: FloatArray, m1: float, method: str,
                    max_error: float, *, certify: bool = False) -> CertifiedChain:
    """The chain of ascending distinct ``lam >= 0`` and ``sum w = 1``, checked (see _qd).

    ``certify``: the full certificate (every weight of the data's, the dual
    and the chain's own Jacobi matrix), else the default check.

    Raises
    ------
    IllConditionedError
        The first check that fails, in the order of the module docstring.
    """
    name = "equivalent_chain"
    scale = power_of_two(float(lam[-1]))
    primal = solve_scaled(lam / scale, w, method)
    certify_jacobi(primal.x, primal.p, primal.d, primal.e, method, name, primal.scale,
                   certify=certify)
    main = solve_spectra(lam, w, method, primal)
    if certify and main.dual is not None:
        dual = main.dual
        certify_jacobi(dual.x, dual.p, dual.d, dual.e, method, name, dual.scale, certify=True)
    masses, springs, ground, d, e = chain_masses(main, m1)
    d2, e2 = _chain_jacobi(masses, springs, ground, scale)
    if not (np.all(np.isfinite(d2)) and np.all(np.isfinite(e2)) and np.all(masses > 0)
            and np.all(springs > 0)):
        raise IllConditionedError(
            f"equivalent_chain: the masses or springs over- or underflow (masses "
            f"{masses.min():.3g} .. {masses.max():.3g}): the chain is not representable in "
            f"double precision")
    condition = _condition(lam, w, m1, method, masses, springs)
    n = masses.shape[0]
    error_bound = 8.0 * n * EPS * condition
    if not error_bound <= max_error:
        raise IllConditionedError(
            f"equivalent_chain: the chain is ill-conditioned: its masses and springs change "
            f"by {condition:.3g} times a relative perturbation of the data, so their "
            f"estimated relative error 8 n eps condition = {error_bound:.3g} is above "
            f"max_error = {max_error:g}")
    # the chain's own J: with its estimated error (the check) and without (the residuals)
    x = lam / scale
    certify_jacobi(x, w, d2, e2, method, "equivalent_chain (the chain's own J)", scale,
                   entry_error=error_bound, certify=certify)
    check = jacobi_check(x, w, d2, e2, certify=certify)
    return CertifiedChain(masses, springs, ground, d, e, d2, e2, scale, condition, error_bound,
                          check)


def _chain_jacobi(masses: FloatArray, springs: FloatArray, ground: float,
                  scale: float) -> tuple[FloatArray, FloatArray]:
    """The chain's Jacobi matrix ``M^-1/2 K M^-1/2`` divided by ``scale``."""
    k_all = np.concatenate([[ground], springs, [0.0]]) / scale
    root = np.sqrt(masses)
    with np.errstate(all="ignore"):  # refused by the caller when not finite
        d2 = (k_all[:-1] + k_all[1:]) / masses
        e2 = (k_all[1:-1] / root[:-1]) / root[1:]
    return d2, e2


#: Relative size of the perturbations of :func:`_condition`.
_DELTA = 2.0**-30


def _condition(lam: FloatArray, w: FloatArray, m1: float, method: str, masses: FloatArray,
               springs: FloatArray) -> float:
    """Relative change of masses and springs per relative perturbation of the data.

    Two probes with the eigenvalues and weights perturbed by ``2**-30`` times
    standard normal numbers (rigid mode kept at 0), seeded for reproducibility,
    each sorted (weights normalised) and solved unchecked. Infinite if a probe
    has repeated eigenvalues or its solver fails with a floating-point, value or
    zero-division error; another failure of the solver propagates.
    """
    rng = np.random.default_rng(20240611)
    ref = np.concatenate([masses, springs])
    worst = 0.0
    for _ in range(2):
        lp = lam * (1.0 + _DELTA * rng.standard_normal(lam.shape))
        wp = w * (1.0 + _DELTA * rng.standard_normal(w.shape))
        srt = np.argsort(lp)
        if np.any(np.diff(lp[srt]) <= 0):
            return float("inf")
        try:
            with np.errstate(all="ignore"):
                spectra = solve_spectra(lp[srt], wp[srt] / wp.sum(), method)
            mp, kp, _g, _d, _e = chain_masses(spectra, m1)
        except (FloatingPointError, ValueError, ZeroDivisionError):  # pragma: no cover
            return float("inf")
        with np.errstate(invalid="ignore", over="ignore"):
            change = np.abs(np.concatenate([mp, kp]) - ref) / ref
        worst = max(worst, float(np.max(change)) if change.size else 0.0)
    return worst / _DELTA if np.isfinite(worst) else float("inf")
