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
on the sorted data: the data and the two perturbed probes of the condition
number give six Jacobi reconstructions (primal and dual of each, the dual data
do not depend on the primal result), solved in one RKPW wavefront; the weights
of the three certified matrices (the two reconstructions of the data and the
chain's own J) are then checked in one pass of
:func:`~segrocket.core._certify.jacobi_checks`. Every number is the one a
solve one problem at a time (in the same floating type) gives, to the bit, and
the checks are judged, a failure raised, in that order: the data's J, the dual
J, representability of the chain, the condition, the chain's own J.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from .._errors import IllConditionedError
from .._validation import FloatArray
from ._certify import EPS, CheckItem, jacobi_checks
from ._jacobi import WIDE, Scaled, certify_jacobi, power_of_two, reconstruct_many

__all__ = ["Spectra", "reconstruct_spectra", "chain_masses", "CertifiedChain",
           "certified_chain"]


class Spectra(NamedTuple):
    """The two Jacobi reconstructions behind one chain (unchecked).

    ``lam``: the ascending eigenvalues divided by ``scale`` (a power of two
    that brings them into [0, 1]; ``lambda -> s lambda`` leaves the masses
    and scales the springs); ``w``: the weights (sum 1). ``primal``: J of
    ``(lam, w)``; ``dual``: that of ``G G^T`` (nodes ``lam[1:]``, weights
    ``lam w`` free-free; nodes ``lam``, weights ``w / lam`` grounded), ``None``
    when there is none (n = 1, or free-free with n = 2); ``dual_weights``: those
    weights (empty for n = 1). A solver's failure stands in place of its result.
    """

    lam: FloatArray
    w: FloatArray
    scale: float
    primal: Scaled | Exception
    dual: Scaled | Exception | None
    dual_weights: FloatArray


def reconstruct_spectra(lams: Sequence[FloatArray], ws: Sequence[FloatArray], method: str
                        ) -> list[Spectra]:
    """Both reconstructions of each data set (ascending distinct ``lam >= 0``, ``sum w = 1``).

    The dual data do not depend on the primal J, so every primal and dual
    problem of every data set is one :func:`~segrocket.core._jacobi.reconstruct_many`.
    With ``"rkpw"`` the dual weights and both solves are carried in
    :data:`~segrocket.core._jacobi.WIDE` (``w`` may be given in it), for
    :func:`chain_masses`.
    """
    wide = method == "rkpw"
    kind = WIDE if wide else np.float64
    scaled = []
    problems: list[tuple[FloatArray, FloatArray]] = []
    for lam, w in zip(lams, ws, strict=True):
        scale = power_of_two(float(lam[-1]))
        lam = np.asarray(lam, dtype=kind) / scale
        w = np.asarray(w, dtype=kind)
        problems.append((lam, w))
        nodes = lam[1:] if lam[0] == 0.0 else lam
        with np.errstate(over="ignore", under="ignore"):
            if lam.shape[0] == 1:
                dual_w = np.zeros(0, dtype=kind)
            elif lam[0] == 0.0:
                dual_w = lam[1:] * w[1:]
            else:
                dual_w = w / lam
        if nodes.shape[0] > 1:
            problems.append((nodes, dual_w))
        scaled.append((lam, w, scale, dual_w, nodes.shape[0] > 1))
    solved = iter(reconstruct_many([p[0] for p in problems], [p[1] for p in problems], method,
                                   wide=wide))
    return [Spectra(lam, w, scale, next(solved), next(solved) if has_dual else None, dual_w)
            for lam, w, scale, dual_w, has_dual in scaled]


def chain_masses(spectra: Spectra, m1: float
                 ) -> tuple[FloatArray, FloatArray, float, FloatArray, FloatArray]:
    """``(masses, springs, ground, d, e)`` from solved :class:`Spectra` (``d, e``: J of the data).

    No floating-point warnings (these are computed before the reconstructions
    are judged): a mass or spring that over- or underflows, or comes out NaN or
    0, is for the caller's representability check to refuse.
    """
    lam, _w, scale, primal, dual, dual_w = spectra
    if isinstance(primal, Exception) or isinstance(dual, Exception):
        raise ValueError("chain_masses needs solved reconstructions")
    n = lam.shape[0]
    d_out = primal.d * primal.scale * scale
    e_out = primal.e * primal.scale * scale
    if n == 1:
        ground = float(lam[0] * m1)
        return np.array([float(m1)]), np.zeros(0), ground * scale, d_out, e_out
    # the products and ratios below in the type the reconstructions were solved in (their
    # unrounded co-diagonals), rounded to doubles once at the end
    e = _solved_codiagonal(primal)
    with np.errstate(all="ignore"):
        et = np.zeros(0) if dual is None else _solved_codiagonal(dual)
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
        return (np.asarray(masses, dtype=float), np.asarray(springs, dtype=float) * scale,
                float(ground) * scale, d_out, e_out)


def _solved_codiagonal(part: Scaled) -> FloatArray:
    """The co-diagonal of a reconstruction as solved (in WIDE for a wide solve), unscaled."""
    return (part.e if part.e_wide is None else part.e_wide) * part.scale


class CertifiedChain(NamedTuple):
    """A chain that passed every check of :func:`certified_chain`.

    ``masses, springs, ground``: the chain; ``d, e``: the Jacobi matrix of the
    data; ``d2, e2``: the chain's own Jacobi matrix divided by ``scale`` (a
    power of two); ``condition, error_bound``: as in
    :class:`~segrocket.EquivalentChain`; ``check``:
    :func:`~segrocket.core._certify.jacobi_check` of ``(d2, e2)`` against the
    scaled data without entry error (the chain's residuals).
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
                    max_error: float) -> CertifiedChain:
    """The chain of ascending distinct ``lam >= 0`` and ``sum w = 1``, checked (see _chain).

    ``w`` and ``m1`` may be given in :data:`~segrocket.core._jacobi.WIDE` (the
    chain is then assembled from their unrounded values; the checks use doubles).
    The data and the two probes of the condition (:func:`_probe_data`) are
    solved in one pass (:func:`reconstruct_spectra`), the weights of the three
    matrices checked (both reconstructions, then the chain's own J) in one
    more (:func:`~segrocket.core._certify.jacobi_checks`); the checks are then
    judged, and a failure raised, in the order of a one-by-one solve (see the
    module docstring).

    Raises
    ------
    IllConditionedError
        The first check that fails (the messages of the one-by-one solve).
    """
    probes, distinct = _probe_data(lam, np.asarray(w, dtype=float))
    main, *probed = reconstruct_spectra([lam, *(p[0] for p in probes)],
                                        [w, *(p[1] for p in probes)], method)
    w = np.asarray(w, dtype=float)
    if isinstance(main.primal, Exception):
        raise main.primal
    solved = [part for part in (main.primal, main.dual) if isinstance(part, Scaled)]
    items: list[CheckItem] = [(part.x, part.p, part.d, part.e, 0.0) for part in solved]
    scale = power_of_two(float(lam[-1]))
    chain = (main.dual if isinstance(main.dual, Exception)
             else _unchecked_chain(main, probed, distinct, m1, scale, max_error))
    if isinstance(chain, CertifiedChain):
        # the chain's own J: with its estimated error (the check) and without (the
        # residuals: which weight is the worst depends on the bounds)
        own = (lam / scale, w, chain.d2, chain.e2)
        items += [(*own, chain.error_bound), (*own, 0.0)]
    checks = jacobi_checks(items)
    for part, check in zip(solved, checks, strict=False):
        certify_jacobi(part.x, part.p, part.d, part.e, method, "equivalent_chain", part.scale,
                       checks=check)
    if isinstance(chain, Exception):
        raise chain
    certify_jacobi(lam / scale, w, chain.d2, chain.e2, method,
                   "equivalent_chain (the chain's own J)", scale, entry_error=chain.error_bound,
                   checks=checks[-2])
    return chain._replace(check=checks[-1])


def _unchecked_chain(main: Spectra, probed: list[Spectra], distinct: bool, m1: float,
                     scale: float, max_error: float) -> CertifiedChain | Exception:
    """The chain of solved data, or the failure of representability or condition."""
    masses, springs, ground, d, e = chain_masses(main, m1)
    d2, e2 = _chain_jacobi(masses, springs, ground, scale)
    if not (np.all(np.isfinite(d2)) and np.all(np.isfinite(e2)) and np.all(masses > 0)
            and np.all(springs > 0)):
        return IllConditionedError(
            f"equivalent_chain: the masses or springs over- or underflow (masses "
            f"{masses.min():.3g} .. {masses.max():.3g}): the chain is not representable in "
            f"double precision")
    condition = _condition(probed, distinct, m1, masses, springs)
    if isinstance(condition, Exception):
        return condition  # pragma: no cover
    n = masses.shape[0]
    error_bound = 8.0 * n * EPS * condition
    if not error_bound <= max_error:
        return IllConditionedError(
            f"equivalent_chain: the chain is ill-conditioned: its masses and springs change "
            f"by {condition:.3g} times a relative perturbation of the data, so their "
            f"estimated relative error 8 n eps condition = {error_bound:.3g} is above "
            f"max_error = {max_error:g}")
    return CertifiedChain(masses, springs, ground, d, e, d2, e2, scale, condition, error_bound,
                          {})


def _chain_jacobi(masses: FloatArray, springs: FloatArray, ground: float,
                  scale: float) -> tuple[FloatArray, FloatArray]:
    """The chain's Jacobi matrix ``M^-1/2 K M^-1/2`` divided by ``scale``."""
    k_all = np.concatenate([[ground], springs, [0.0]]) / scale
    root = np.sqrt(masses)
    with np.errstate(all="ignore"):  # refused by the caller when not finite
        d2 = (k_all[:-1] + k_all[1:]) / masses
        e2 = (k_all[1:-1] / root[:-1]) / root[1:]
    return d2, e2


def _probe_data(lam: FloatArray, w: FloatArray
                ) -> tuple[list[tuple[FloatArray, FloatArray]], bool]:
    """The data of :func:`_condition`'s probes, and whether all of them are distinct.

    Two probes with the eigenvalues and weights perturbed by ``2**-30`` times
    standard normal numbers (rigid mode kept at 0), seeded for reproducibility,
    each sorted (weights normalised): those before the first with repeated
    eigenvalues (which make the condition infinite).
    """
    rng = np.random.default_rng(20240611)
    probes: list[tuple[FloatArray, FloatArray]] = []
    for _ in range(2):
        lp = lam * (1.0 + _DELTA * rng.standard_normal(lam.shape))
        wp = w * (1.0 + _DELTA * rng.standard_normal(w.shape))
        srt = np.argsort(lp)
        if np.any(np.diff(lp[srt]) <= 0):
            return probes, False
        probes.append((lp[srt], wp[srt] / wp.sum()))
    return probes, True


#: Relative size of the perturbations of :func:`_probe_data`.
_DELTA = 2.0**-30


def _condition(probed: list[Spectra], distinct: bool, m1: float, masses: FloatArray,
               springs: FloatArray) -> float | Exception:
    """Relative change of masses and springs per relative perturbation of the data.

    From the probes of :func:`_probe_data` (solved, unchecked): infinite if a
    probe has repeated eigenvalues or its solver failed with a floating-point,
    value or zero-division error; another failure of the solver is returned, to
    be raised.
    """
    ref = np.concatenate([masses, springs])
    worst = 0.0
    for spectra in probed:
        for part in (spectra.primal, spectra.dual):
            if isinstance(part, (FloatingPointError, ValueError, ZeroDivisionError)):
                return float("inf")  # pragma: no cover
            if isinstance(part, Exception):
                return part  # pragma: no cover
        try:
            mp, kp, _g, _d, _e = chain_masses(spectra, m1)
        except (FloatingPointError, ValueError, ZeroDivisionError):  # pragma: no cover
            return float("inf")
        with np.errstate(invalid="ignore", over="ignore"):
            change = np.abs(np.concatenate([mp, kp]) - ref) / ref
        worst = max(worst, float(np.max(change)) if change.size else 0.0)
    if not distinct:
        return float("inf")
    return worst / _DELTA if np.isfinite(worst) else float("inf")
