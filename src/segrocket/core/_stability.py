"""Stability of the rocket under its follower thrust: the critical thrust and the stability map.

With ``K(T) = K_s + T K_1`` (springs plus the thrust's non-symmetric part) the
spectrum of ``M q'' + K(T) q = 0`` holds the rigid rotation (eigenvalue 0,
``K e_1 = 0`` for every T) and N - 1 elastic eigenvalues ``lambda = omega^2``.
They are those of the deflated pencil (the rigid coordinate eliminated)

    K~(T) phi = lambda S phi,   K~ = K_pp - M_p0 K_0p / M_00,   S = M_pp - M_p0 M_0p / M_00,

S symmetric positive definite (a Schur complement of M). At T = 0 they are
real and positive; the follower thrust makes the system lose stability
either by an eigenvalue through zero (divergence, ``det K~(T) = 0``) or by
two eigenvalues meeting and leaving the real axis as a complex pair
(flutter). The pencil is scaled by ``D = diag(k)^(-1/2)`` so that
``D K~ D = 1 + T G``.

Every spectrum is that of one standard matrix: with the Cholesky factor
``S = L L^T``, computed once, the reciprocals ``mu = 1 / lambda`` are the
eigenvalues of

    B(T) = L^T K~(T)^-1 L,

formed per thrust by an LU factorisation of ``K~(T)`` and solved by the
LAPACK Hessenberg-QR routines (``geev``, ``gees`` with reordering). The
reciprocal matters: the low modes, the ones that meet or cross zero, are the
largest eigenvalues of ``B``, resolved to the working precision of ``||B||``;
the direct form ``L^-1 K~ L^-T`` (like ``S^-1 K~``) has a norm about the
highest eigenvalue, which swamps the low modes for large N (at N = 500 the
ratio of the extreme eigenvalues is about 1e10).

The critical thrust (:func:`critical_thrust`) is found without reading a
grid: a march in T with steps predicted from the shrinking gaps between
neighbouring eigenvalues brackets the first loss of stability; then

* divergence: ``T = -1 / mu`` exactly, ``mu`` the eigenvalue of ``G``
  (``det(1 + T G) = prod (1 + T mu)``), with its condition number;
* flutter: the root of ``f(T) = (lambda_a - lambda_b)^2`` for the two
  eigenvalues that meet, computed from the 2 x 2 block of the reordered
  real Schur form of ``B(T)`` (an analytic function of T with a simple
  root, unlike the eigenvalues themselves, which have a square-root branch
  point there), by Brent's method;

and the result certifies itself: the spectrum is stable at ``T (1 - d)``
and unstable at ``T (1 + d)``, each decided with a margin above the
rounding-error bound, for the stated relative accuracy ``d``. The bound
(:meth:`DeflatedPencil.cluster`) is first order in the rounding errors of
the route, each componentwise: the Cholesky factorisation (``L L^T = S +
F``), the solve ``X = K~^-1 L`` (through its residual ``K~ X - L``, computed,
with the error of that computation), the product ``L^T X`` and, normwise, the
real Schur form of ``B``; they reach the decisive eigenvalues through the
left and right invariant subspaces of their block. It covers the formation
of the pencil from the model's matrices too: the Schur complements that
eliminate the rigid rotation (which cancel, for strongly graded masses, all
but a few digits), bounded componentwise from the magnitudes of their
operands, the scaling, and ``K0 + T K1`` at each thrust.

Where these bounds do not certify the requested accuracy in double
precision, the pencil is formed again from the model's matrices in 50-digit
arithmetic (up to 10 elastic modes) and the loss of stability located and
decided there; otherwise an :class:`~segrocket.IllConditionedError`. The
certificate holds for every model within :data:`DATA_ROUNDING` eps of each
entry of the model's matrices ``M``, ``K_thrust`` and the springs as
assembled (:func:`linear_parts`), so for the exact model too: that
perturbation enters the formation bounds of the double-precision route, and
the 50-digit route decides stability on first-order perturbation discs of
the critical eigenvalues. A critical thrust that the rounding of the model's
own data moves by more than the accuracy asked for (a near-double root of
the flutter function, say) is refused with an IllConditionedError naming
that cause.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._errors import (
    ArgumentTypeError,
    DataError,
    DescriptionError,
    IllConditionedError,
    ParameterError,
    SegmentCountError,
    SpectrumError,
)
from .._io import Tables
from .._threads import blas_threads
from .._validation import FloatArray, as_finite_vector, freeze, integer
from ..model._engine import linear_parts_of
from ..model._matrices import LinearParts, linear_parts
from ..model._multibody import Multibody
from ..model._numeric import NumericRocket
from ..model._parameters import check_segments

__all__ = ["CriticalThrust", "critical_thrust", "StabilityMap", "stability_map",
           "DeflatedPencil", "Cluster", "deflated_pencil", "elastic_pencil", "search_critical"]

#: The most thrusts a stability map takes (one eigenvalue problem each).
MAX_MAP_POINTS = 100_000

#: Relative accuracies tried, in order, when certifying a critical thrust.
_CERTIFY = (1e-10, 1e-9, 3e-9, 1e-8, 3e-8, 1e-7, 1e-6)
#: The accuracy :func:`critical_thrust` guarantees.
ACCURACY = 1e-8
_EPS = float(np.finfo(float).eps)
#: Componentwise relative rounding, in units of eps, of the rocket's matrices ``M`` and
#: ``K_thrust`` as assembled (:func:`segrocket.model._engine.linear_parts_of`), taken
#: for the springs too: the assembly rounds each entry within about 4 eps of the sum of
#: the magnitudes of its exact terms (the 50-digit oracle of ``tests/test_multibody.py``;
#: at most 3.2 eps of the entry itself on the 200 wide-range rockets of
#: ``tests/test_stability_sweep.py``). A critical thrust is certified for every model
#: within this perturbation of the assembled one, so for the exact model too.
DATA_ROUNDING = 4.0
#: Largest elastic pencil whose certificate is refined in :data:`_DPS`-digit arithmetic
#: when the double-precision one cannot be established.
_REFINE_SIZE = 10
#: Digits of that refinement.
_DPS = 50


def _norm2(A: FloatArray) -> float:
    """The spectral norm: the root of the largest eigenvalue of ``A^T A``."""
    n = A.shape[1]
    if n == 0:
        return 0.0
    top = scipy.linalg.eigh(A.T @ A, eigvals_only=True, subset_by_index=[n - 1, n - 1])
    return math.sqrt(max(float(top[0]), 0.0))


def _gamma(m: int) -> float:
    """Higham's ``gamma_m = m eps / (1 - m eps)``, the rounding factor of an m-term sum."""
    return m * _EPS / (1 - m * _EPS)


def _sorted(lam: npt.NDArray[np.complex128]) -> npt.NDArray[np.complex128]:
    return np.asarray(lam[np.lexsort((lam.imag, lam.real))])


@dataclass(frozen=True)
class _Reduced:
    """``B(T) = L^T K(T)^-1 L`` with the LU factors of ``K(T)`` and ``X = K(T)^-1 L``."""

    B: FloatArray
    lu: FloatArray
    piv: npt.NDArray[np.int32]
    X: FloatArray


@dataclass(frozen=True)
class Cluster:
    """The eigenvalues of a pencil in a window of real parts, as a block of ``B(T)``.

    Made by :meth:`DeflatedPencil.cluster`. ``block`` (k x k) is the leading
    block of the reordered real Schur form of ``B(T)``: its eigenvalues are
    the reciprocals ``mu = 1 / lambda`` of the k eigenvalues in the window.
    ``bound`` bounds (first order, a factor 2 for the neglected terms) the
    2-norm of the perturbation of that block caused by rounding, so that
    every similarity invariant of the exact block lies within it (``nan``
    when not asked for). ``eigenvalues`` are all the pencil's eigenvalues
    ``lambda`` at that thrust, sorted by real part (then imaginary).
    """

    block: FloatArray
    bound: float
    eigenvalues: npt.NDArray[np.complex128]

    def mean(self) -> float:
        """The mean real part of the block's eigenvalues ``lambda = 1 / mu``:
        ``trace / (k det)`` for k = 2, ``1 / mu`` for k = 1."""
        a = self.block
        if a.shape == (1, 1):
            return float(1.0 / a[0, 0])
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return float((a[0, 0] + a[1, 1]) / (2 * det))

    def gap2(self) -> tuple[float, float]:
        """``((lambda_a - lambda_b)^2, error bound)`` of a block of two eigenvalues.

        With ``t = mu_a + mu_b`` and ``p = mu_a mu_b`` the block's trace and
        determinant, ``(lambda_a - lambda_b)^2 = (t^2 - 4 p) / p^2``: analytic
        in T, with a simple root where the two eigenvalues meet.
        """
        a, e = self.block, self.bound
        t = float(a[0, 0] + a[1, 1])
        p = float(a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0])
        g_mu = t * t - 4.0 * p
        gap2 = g_mu / (p * p)
        if not math.isfinite(e):
            return gap2, e
        # |d t| <= 2 e, |d p| <= |adj(a)|_F |d a|_F + e^2 <= sqrt2 |a|_F e + 2 e^2
        dt = 2.0 * e
        dp = math.sqrt(2.0) * float(np.linalg.norm(a)) * e + 2.0 * e * e
        if dp >= abs(p):
            return gap2, math.inf
        dg_mu = 2.0 * abs(t) * dt + dt * dt + 4.0 * dp
        # (g + dg) / (p - dp)^2 - g / p^2, bounded for |dp| < |p|
        q = (abs(p) - dp) ** 2
        err = dg_mu / q + abs(g_mu) * (1.0 / q - 1.0 / (p * p))
        return gap2, err


@dataclass(frozen=True, eq=False)
class DeflatedPencil:
    """The elastic part of a structure, rigid modes eliminated: ``(K0 + T K1) x = lambda S x``.

    ``S`` is symmetric positive definite and ``K0`` (the thrust-free
    stiffness) has a unit diagonal (:func:`deflated_pencil` and
    :func:`elastic_pencil` make it the identity). ``rigid`` is the number of
    rigid modes that were eliminated (they come first in the mode numbering).

    The spectra are computed from ``B(T) = L^T (K0 + T K1)^-1 L``, ``S = L
    L^T`` (factorised once): its eigenvalues are ``1 / lambda`` (see the
    module notes for why the reciprocal).

    ``formation`` bounds, componentwise, the rounding of forming the pencil:
    ``(E0, E1, ES)`` with ``|K0 - K0_exact| <= E0`` and so on, where the exact
    pencil is that of the model's matrices as given, or within
    :data:`DATA_ROUNDING` eps of them entrywise for a rocket's pencil
    (``None``: formed exactly). ``source`` holds those matrices ``(M, K_thrust, springs)`` of a
    rocket whose rigid rotation is coordinate 0, from which the pencil is
    formed again in higher precision when a certificate needs it (``None``:
    not available).
    """

    K0: FloatArray
    K1: FloatArray
    S: FloatArray
    rigid: int
    formation: tuple[FloatArray, FloatArray, FloatArray] | None = None
    source: tuple[FloatArray, FloatArray, FloatArray] | None = None

    @property
    def size(self) -> int:
        return int(self.K0.shape[0])

    @cached_property
    def cholesky(self) -> FloatArray:
        """The lower Cholesky factor ``L`` of ``S``."""
        return np.asarray(scipy.linalg.cholesky(self.S, lower=True, check_finite=False))

    @cached_property
    def norms(self) -> tuple[float, float]:
        """``(||K0||_2, ||K1||_2)``."""
        return _norm2(self.K0), _norm2(self.K1)

    def _reduce(self, thrust: float) -> _Reduced | None:
        """``B(T)`` and its factors; None if ``K0 + T K1`` is exactly singular (an LU pivot 0)."""
        K = self.K0 + thrust * self.K1
        getrf, getrs = scipy.linalg.get_lapack_funcs(("getrf", "getrs"), (K,))
        lu, piv, info = getrf(K, overwrite_a=True)
        if info > 0:
            return None
        L = self.cholesky
        X, _ = getrs(lu, piv, L)
        return _Reduced(L.T @ X, lu, piv, X)

    def eigenvalues(self, thrust: float) -> npt.NDArray[np.complex128]:
        """The elastic eigenvalues at ``thrust``, sorted by real part (then imaginary).

        ``1 / eig(B(T))``; at a thrust where ``K0 + T K1`` is exactly singular
        in floating point (a divergence root to the last bit: B does not
        exist) by the QZ algorithm on the pencil.
        """
        reduced = self._reduce(thrust)
        if reduced is None:
            alpha, beta = scipy.linalg.eigvals(self.K0 + thrust * self.K1, self.S,
                                               homogeneous_eigvals=True)
            return _sorted(np.asarray(alpha / beta, dtype=complex))
        mu = scipy.linalg.eigvals(reduced.B, overwrite_a=True, check_finite=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            return _sorted(np.asarray(1.0 / mu, dtype=complex))

    def cluster(self, thrust: float, window: tuple[float, float], *,
                bound: bool = True) -> Cluster:
        """The eigenvalues whose real parts lie in ``window`` as a block of ``B(thrust)``.

        The real Schur form of ``B`` is reordered (LAPACK ``gees``) to bring
        them to the leading block. With ``bound``, the rounding-error bound of
        that block, first order in the componentwise errors (Higham, "Accuracy
        and Stability of Numerical Algorithms", 2nd ed., sections 3.5, 10.1) of
        the Cholesky factorisation (``|F| <= gamma_(n+1) |L| |L^T|``), the
        solve (``X = K^-1 (L - R)`` exactly, ``R`` the residual, computed to
        within ``gamma_(n+1) (|K| |X| + |L|)``), the product ``L^T X``
        (``gamma_n |L^T| |X|``) and, normwise, the real Schur form (``n eps
        ||B||_F``). They reach the block through the bases of its invariant
        subspaces: ``U, W`` (right, left) for ``B`` with ``W^T U = 1``, and
        ``X_p = L^-T U``, ``Y_p = K^-T L W`` for the pencil ``(S, K)``
        (``Y_p^T K X_p = 1``, ``Y_p^T S X_p = block``): ``|Y_p|^T |F| |X_p|``,
        ``|Y_p|^T |R| |U|``, ``|W|^T |L^T| |X| |U|`` and ``|W| ||E_B||``; the
        2-norms of these k x k terms are summed and doubled for the
        second-order terms.

        Raises
        ------
        SpectrumError
            If ``K0 + T K1`` is exactly singular, or the reordering fails.
        """
        lo, hi = window
        reduced = self._reduce(thrust)
        if reduced is None:
            raise SpectrumError(f"the stiffness K0 + T K1 is exactly singular at "
                                f"T = {thrust:.17g} N")
        n = self.size
        norm_B = float(np.linalg.norm(reduced.B))

        def inside(wr: float, wi: float) -> bool:
            size = wr * wr + wi * wi
            if not size > 0:                 # mu = 0 (or below the double range): lambda
                return hi == math.inf        # is infinite
            re = wr / size                   # real part of lambda = 1 / (wr + i wi)
            return bool(lo < re < hi)

        gees = scipy.linalg.get_lapack_funcs("gees", (reduced.B,))
        T, k, wr, wi, Q, _, info = gees(inside, reduced.B, compute_v=int(bound), sort_t=1,
                                        overwrite_a=True)
        if info != 0:
            raise SpectrumError(f"the real Schur form of B at T = {thrust:.10g} N could not "
                                f"be reordered (LAPACK gees info = {info})")
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = _sorted(np.asarray(1.0 / (wr + 1j * wi), dtype=complex))
        block = np.array(T[:k, :k])
        if not bound or k == 0:
            return Cluster(block, math.nan, lam)
        Z = np.zeros((k, n - k))
        if k < n:   # the left subspace [1, Z] Q^T: block Z - Z T_22 = T_12
            trsyl = scipy.linalg.get_lapack_funcs("trsyl", (T,))
            Z, scale, info = trsyl(T[:k, :k], T[k:, k:], T[:k, k:], isgn=-1)
            if info < 0 or scale == 0:
                raise SpectrumError(f"the invariant subspace at T = {thrust:.10g} N could "
                                    f"not be separated (LAPACK trsyl info = {info})")
            Z = Z / scale
        U = Q[:, :k]
        W = Q @ np.vstack([np.eye(k), Z.T])
        L = self.cholesky
        getrs = scipy.linalg.get_lapack_funcs("getrs", (reduced.lu,))
        right = scipy.linalg.solve_triangular(L, U, lower=True, trans="T", check_finite=False)
        left, _ = getrs(reduced.lu, reduced.piv, L @ W, trans=1)
        # componentwise first-order bounds, each a k x k matrix of absolute values
        aU, aX, aL = np.abs(U), np.abs(reduced.X), np.abs(L)
        XU = aX @ aU
        K = self.K0 + thrust * self.K1
        # X = K^-1 (L - R) exactly, R the residual: computed, it is within
        # gamma_(n+1) (|K| |X| + |L|) of the exact one
        residual = np.abs(L - K @ reduced.X) @ aU + _gamma(n + 1) * (np.abs(K) @ XU + aL @ aU)
        chol = np.abs(left).T @ (aL @ (aL.T @ np.abs(right)))
        solve = np.abs(left).T @ residual
        product = np.abs(W).T @ (aL.T @ XU)
        # the pencil as formed: K0 + T K1 within E_K of the model's, S within E_S; in
        # the basis (X_p, Y_p) the block moves by Y_p^T dS X_p - (Y_p^T dK X_p) block
        aR, aY = np.abs(right), np.abs(left)
        E_K = _gamma(2) * (np.abs(self.K0) + abs(thrust) * np.abs(self.K1))
        formation = 0.0
        if self.formation is not None:
            E0, E1, ES = self.formation
            E_K = E_K + E0 + abs(thrust) * E1
            formation = float(np.linalg.norm(aY.T @ (ES @ aR), 2))
        formation += float(np.linalg.norm(aY.T @ (E_K @ aR), 2) * np.linalg.norm(block, 2))
        first = (_gamma(n + 1) * np.linalg.norm(chol, 2) + np.linalg.norm(solve, 2)
                 + _gamma(n) * np.linalg.norm(product, 2)
                 + _gamma(n) * np.linalg.norm(W, 2) * norm_B + formation)
        return Cluster(block, 2.0 * float(first), lam)

    def pair_gap2(self, thrust: float, window: tuple[float, float], *,
                  bound: bool = True) -> tuple[float, float]:
        """``((lambda_a - lambda_b)^2, error bound)`` of the two eigenvalues whose real parts
        lie in ``window``, from the 2 x 2 leading block of the reordered Schur form of
        ``B(thrust)`` (the bound is ``nan`` without ``bound``)."""
        part = self.cluster(thrust, window, bound=bound)
        count = part.block.shape[0]
        if count != 2:
            lo, hi = window
            raise SpectrumError(f"{count} eigenvalues in the flutter window [{lo:.6g}, "
                                f"{hi:.6g}] at T = {thrust:.10g} N (a pair is expected)")
        return part.gap2()


def elastic_pencil(M: FloatArray, K0: FloatArray, K1: FloatArray,
                   rigid: FloatArray) -> DeflatedPencil:
    """Eliminate the rigid modes from ``(K0 + T K1) v = lambda M v``.

    ``rigid`` (n x r) spans an invariant subspace of ``M^-1 (K0 + T K1)`` for
    every T on which it is nilpotent (the rigid motions: ``K0 R = 0`` and
    ``K1 R`` in ``M R``). With W an M-orthogonal complement of R the other
    eigenvalues are those of ``(W^T K W, W^T M W)``: in the basis [R, W] the
    operator is block upper triangular. With the Cholesky factor ``W^T K0 W =
    C^T C`` (positive definite: K0 is, off its null space span R) the pencil is
    returned in the coordinates ``C W^T v``, where the thrust-free stiffness is
    the identity: the conditioning of the stiffness (about ``(L/h)^4`` for
    finite elements) stays in its formation rather than in every solve.
    """
    R = np.linalg.qr(rigid)[0]
    MR = M @ R
    # W: orthonormal basis of the complement of span(M R) (so R^T M W = 0)
    W = scipy.linalg.null_space(MR.T)
    S = W.T @ M @ W
    A0, A1 = W.T @ K0 @ W, W.T @ K1 @ W
    # A0 = C^T C (symmetric positive definite: K0 is, off its null space span R): in the
    # coordinates C v the thrust-free stiffness is the identity, as for the rocket
    C = scipy.linalg.cholesky((A0 + A0.T) / 2, lower=False)

    def congruence(A: FloatArray) -> FloatArray:
        half = scipy.linalg.solve_triangular(C, A.T, trans="T").T       # A C^-1
        return np.asarray(scipy.linalg.solve_triangular(C, half, trans="T"))  # C^-T A C^-1

    S1 = congruence(S)
    return DeflatedPencil(np.eye(A0.shape[0]), congruence(A1), (S1 + S1.T) / 2,
                          rigid.shape[1])


def deflated_pencil(parts: LinearParts) -> DeflatedPencil:
    """The scaled elastic pencil of a rocket split by :func:`linear_parts` (N >= 2): the
    rigid rotation ``e_1`` eliminated (a Schur complement of M)."""
    M, K1 = parts.M, parts.K_thrust
    m00, m0p = M[0, 0], M[0, 1:]
    S = M[1:, 1:] - np.outer(m0p, m0p) / m00
    G = K1[1:, 1:] - np.outer(m0p, K1[0, 1:]) / m00
    springs = np.diag(parts.springs)[1:]
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        d = 1.0 / np.sqrt(springs)
        scale = d[:, None] * d[None, :]
        S_scaled, G_scaled = (S + S.T) / 2 * scale, G * scale
        # componentwise rounding of the Schur complements (a product, a quotient, a
        # difference: gamma_3 of the operands' magnitudes, whatever the cancellation),
        # then of the scaling (a square root, a quotient, two products: gamma_5 relative)
        # and the data: M, K_thrust and the springs each within DATA_ROUNDING eps of
        # their exact entries, which moves a Schur complement a - b c / d by at most
        # that relative size times |a| + 3 |b c / d| (first order)
        mm, mk = np.abs(np.outer(m0p, m0p) / m00), np.abs(np.outer(m0p, K1[0, 1:]) / m00)
        data = DATA_ROUNDING * _EPS
        ES = ((_gamma(3) + data) * np.abs(M[1:, 1:]) + (_gamma(3) + 3 * data) * mm
              + _gamma(5) * np.abs(S)) * scale
        E1 = ((_gamma(3) + data) * np.abs(K1[1:, 1:]) + (_gamma(3) + 3 * data) * mk
              + _gamma(5) * np.abs(G)) * scale
    _check_scaled(springs, (S_scaled, G_scaled, ES, E1))
    return DeflatedPencil(np.eye(M.shape[0] - 1), G_scaled, S_scaled, 1,
                          formation=(data * np.eye(M.shape[0] - 1), E1, ES),
                          source=(M, K1, np.asarray(parts.springs)))


def _check_scaled(springs: FloatArray, arrays: tuple[FloatArray, ...]) -> None:
    """A :class:`ParameterError` if the pencil scaled by the springs left the double range
    (a spring so weak, or so stiff, that ``M / k`` or ``K_thrust / k`` overflows, or the
    thrust scale ``k / h`` is subnormal)."""
    tiny = float(np.finfo(float).tiny)
    weakest, stiffest = float(springs.min()), float(springs.max())
    if all(np.isfinite(a).all() for a in arrays) and weakest >= tiny / _EPS \
            and stiffest <= 1 / (tiny / _EPS):
        return
    which = weakest if weakest < tiny / _EPS or not stiffest <= 1 / (tiny / _EPS) \
        else stiffest
    raise ParameterError(
        f"parameter 'k' (spring stiffness) = {which!r} N m/rad puts the critical thrust's "
        f"scale outside the double range: the elastic pencil scaled by 1/k overflows or "
        f"its thrust scale k/h underflows (springs must be in [{tiny / _EPS:.3g}, "
        f"{_EPS / tiny:.3g}] N m/rad here); rescale the units (e.g. kN m/rad)")


@dataclass(frozen=True, eq=False)
class CriticalThrust:
    """The thrust at which the rocket first loses stability (divergence or flutter).

    Made by :func:`critical_thrust`. The arrays are read-only.

    Attributes
    ----------
    thrust : float
        The critical thrust [N].
    kind : str
        ``"divergence"`` (an elastic eigenvalue through zero: static
        buckling) or ``"flutter"`` (a growing oscillation: without damping
        two eigenvalues meet and become a complex pair; with damping a
        complex pair crosses the imaginary axis).
    modes : tuple of int
        The modes involved, numbered 1..N in ascending eigenvalue order below
        the critical thrust (mode 1 is the rigid rotation): one mode for
        divergence, the two that meet for flutter without damping, the one
        whose pair crosses for flutter with damping (numbered by frequency).
    eigenvalue : float
        The eigenvalue ``omega^2`` [1/s^2] at the critical thrust: 0 for
        divergence, the double eigenvalue for flutter (with damping: the
        square of the crossing frequency, ``lambda = +- i omega``).
    accuracy : float
        Certified relative accuracy: the spectrum is stable at ``thrust * (1
        - accuracy)`` and unstable at ``thrust * (1 + accuracy)``.
    path_thrusts : ndarray, shape (k,)
        The thrusts at which the search evaluated the spectrum, ascending.
    path_eigenvalues : ndarray, shape (k, N) or (k, 2 N), complex
        The eigenvalues there (the rigid 0 first, then sorted by real part):
        ``omega^2`` [1/s^2] without damping; with damping the 2 N eigenvalues
        ``lambda`` [1/s] of ``lambda^2 M + lambda D + K`` (the rigid double 0
        first).
    n_segments : int
    damped : bool
        Whether the model has damping (``D`` not zero): then the stability
        is that of ``M q'' + D q' + K q = 0``, all eigenvalues ``lambda`` in
        the open left half-plane below ``thrust``.

    See Also
    --------
    critical_thrust, stability_map

    Examples
    --------
    >>> from segrocket import critical_thrust
    >>> crit = critical_thrust(3)  # Table 1 values per segment
    >>> crit.kind, round(crit.thrust)  # divergence at 6 k / h
    ('divergence', 36000000)
    """

    thrust: float
    kind: str
    modes: tuple[int, ...]
    eigenvalue: float
    accuracy: float
    path_thrusts: FloatArray
    path_eigenvalues: npt.NDArray[np.complex128]
    n_segments: int
    damped: bool = False

    def __post_init__(self) -> None:
        freeze(self, arrays=("path_thrusts",), names=("modes",))
        values = np.array(self.path_eigenvalues, dtype=complex)
        values.flags.writeable = False
        object.__setattr__(self, "path_eigenvalues", values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no path)."""
        return {"thrust": self.thrust, "kind": self.kind, "modes": list(self.modes),
                "eigenvalue": self.eigenvalue, "accuracy": self.accuracy,
                "n_segments": self.n_segments, "damped": self.damped}

    def __repr__(self) -> str:
        if self.kind == "divergence":
            which = f"mode {self.modes[0]}"
        elif self.damped:
            which = (f"mode {self.modes[0]} crosses at omega = "
                     f"{math.sqrt(self.eigenvalue):.6g} rad/s")
        else:
            which = (f"modes {self.modes[0]} and {self.modes[1]} meet at "
                     f"lambda = {self.eigenvalue:.6g} 1/s^2")
        damped = ", damped" if self.damped else ""
        return (f"CriticalThrust(N={self.n_segments}{damped}: {self.kind} at T = "
                f"{self.thrust:.10g} N (relative accuracy {self.accuracy:.1g}), {which})")

    def _repr_html_(self) -> str:
        from .._display import html_table
        rows: list[list[object]] = [
            ["quantity", "value"], ["kind", self.kind],
            ["critical thrust T [N]", f"{self.thrust:.10g}"],
            ["certified relative accuracy", f"{self.accuracy:.1g}"],
            ["modes (1 = rigid rotation)", ", ".join(map(str, self.modes))],
            ["eigenvalue ω² at T [1/s²]", f"{self.eigenvalue:.6g}"],
            ["damped", "yes" if self.damped else "no"],
            ["thrusts evaluated by the search", self.path_thrusts.size]]
        return html_table(rows, f"CriticalThrust of the {self.n_segments}-segment rocket")


def _is_stable(lam: npt.NDArray[np.complex128]) -> bool:
    """All elastic eigenvalues real and positive (imaginary parts up to 1e-7 |lambda|: the
    rounding of two close eigenvalues near their meeting point)."""
    scale = np.abs(lam)
    return bool(np.all(np.abs(lam.imag) <= 1e-7 * scale) and np.all(lam.real > 0))


def _first_divergence(pencil: DeflatedPencil) -> tuple[float, float] | None:
    """The least positive thrust with ``det(K0 + T K1) = 0``: ``(T, relative error bound)``.

    ``1 / T`` is the largest real positive eigenvalue ``nu`` of ``C = -K0^-1 K1``;
    its right and left vectors (inverse iteration on ``C - nu``) give the
    first-order perturbation bound ``n eps (|K0| + T |K1|) |y| |x| / (T |y^T K1 x|)``
    of the pencil ``(K0, -K1)``.
    """
    K0, K1 = pencil.K0, pencil.K1
    n = pencil.size
    getrf, getrs = scipy.linalg.get_lapack_funcs(("getrf", "getrs"), (K0,))
    lu0, piv0, info = getrf(K0)
    if info > 0:
        raise SpectrumError("the thrust-free stiffness K0 of the elastic pencil is singular")
    C = -getrs(lu0, piv0, K1)[0]
    nu = scipy.linalg.eigvals(C, check_finite=False)
    real = nu[(nu.real > 0) & (np.abs(nu.imag) <= 1e-12 * np.abs(nu))].real
    if not real.size:
        return None
    top = float(real.max())
    shifted = C - top * np.eye(n)
    lu, piv, _ = getrf(shifted)
    pivots = np.abs(np.diag(lu))
    floor = _EPS * max(float(np.linalg.norm(C, 1)), top)    # a zero pivot made eps |C|
    np.fill_diagonal(lu, np.where(pivots < floor, floor, np.diag(lu)))
    x = np.ones(n)
    y = np.ones(n)
    for _ in range(3):  # one step is enough for a simple eigenvalue; two more polish
        x = getrs(lu, piv, x)[0]
        x /= np.linalg.norm(x)
        y = getrs(lu, piv, y, trans=1)[0]
        y /= np.linalg.norm(y)
    y = getrs(lu0, piv0, y, trans=1)[0]     # left vector of the pencil: y^T (K0 + T K1) = 0
    dot = abs(float(y @ (K1 @ x)))
    if dot == 0:
        return None
    t = 1.0 / top
    n0, n1 = pencil.norms
    kappa = float(np.linalg.norm(y)) * (n0 + t * n1) / (t * dot)
    return t, float(n * _EPS * kappa)


def critical_thrust(n_segments: int | NumericRocket | Multibody,
                    params: Mapping[str, Any] | None = None) -> CriticalThrust:
    """The thrust at which the rocket first diverges or flutters, to relative accuracy 1e-8.

    Parameters
    ----------
    n_segments : int, Multibody or NumericRocket
        Number of segments N >= 2 of the paper's rocket (a single rigid body
        has no elastic mode), or a :class:`segrocket.Multibody` with a thrust
        and a spring on every coordinate but the root's attitude, or a
        numeric model built from one (its ``.description``, as from
        :func:`segrocket.rocket_matrices` or :meth:`segrocket.Multibody.numeric`).
    params : mapping, optional
        Per-segment parameters as for :func:`segrocket.rocket_matrices` (for
        example from :func:`segrocket.beam_parameters`); default Table 1.
        For a description, values as for :meth:`segrocket.Multibody.with_values`.
        The thrust ``T`` in it is ignored: the thrust is what is searched.
        Damping (``zeta``, ``c`` here, the dashpots of a description, the
        ``D`` of a numeric model) routes to the damped search below.

    Returns
    -------
    CriticalThrust
        ``.thrust`` [N], ``.kind`` (``"divergence"`` or ``"flutter"``),
        ``.modes``, the certified ``.accuracy`` (at most 1e-8; with damping
        at most 1e-6) and the eigenvalue path of the search.

    Notes
    -----
    With damping ``D`` (``M q'' + D q' + K(T) q = 0``) the rocket loses
    stability where an eigenvalue of ``lambda^2 M + lambda D + K(T)``
    crosses the imaginary axis: through 0 at a root of ``det K(T)`` (the
    divergence, where it is without damping) or as a complex pair (flutter).
    The search (:mod:`segrocket.core._damped`) marches in T on the spectrum
    of a first-order linearisation, locates the root of the spectral
    abscissa ``max Re lambda(T)`` and certifies it: every eigenvalue's
    first-order error disc in the left half-plane at ``T (1 - d)``, one in
    the right half-plane at ``T (1 + d)``. Light damping makes the crossing
    slow (the real part moves with T at a rate about the damping), so the
    data's rounding limits the accuracy: 1e-8 where it allows, down to 1e-6,
    else an :class:`~segrocket.IllConditionedError`. Small damping can lower
    the flutter thrust well below the undamped one, by an amount that depends
    on how the damping is distributed, not on its size (the destabilisation
    paradox; see the stability guide).

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 2 (nor a description or model).
    ParameterError
        Bad parameters (as for :func:`segrocket.rocket_matrices`).
    DescriptionError
        A description without a thrust, without an elastic coordinate, or with a
        coordinate that has no spring (a free hinge, a pendulum slosh mass).
    ArgumentTypeError
        A numeric model without a description.
    SpectrumError
        If no instability is found up to 1e4 times the thrust scale of the
        model.
    ParameterError
        Damping that leaves an elastic mode without decay at zero thrust, or
        that damps the rigid rotation.
    IllConditionedError
        If the result cannot be certified to 1e-8, in double precision nor in
        the 50-digit refinement (pencils of up to 10 elastic modes), for
        every model within the rounding of the model's matrices
        (:data:`DATA_ROUNDING` eps per entry): the message says when that
        rounding alone is the cause.

    See Also
    --------
    stability_map, segrocket.rocket_matrices, segrocket.modal_form

    References
    ----------
    M. Beck, "Die Knicklast des einseitig eingespannten, tangential
    gedrückten Stabes", ZAMP 3 (1952) 225-228 (flutter under a follower
    force); T. R. Beal, "Dynamic stability of a flexible missile under
    constant and pulsating thrusts", AIAA J. 3 (1965) 486-494 (the free-free
    beam under an end follower thrust); R. P. Brent, "Algorithms for
    Minimization without Derivatives" (1973), ch. 4 (the root finder);
    J. H. Wilkinson, "The Algebraic Eigenvalue Problem" (1965), ch. 2, sections
    5-10 (first-order perturbation of a simple eigenvalue through its left and
    right vectors: the discs of the data's rounding). With damping:
    F. Tisseur and K. Meerbergen, "The quadratic eigenvalue problem", SIAM
    Rev. 43 (2001) 235-286 (linearisation); F. Tisseur, "Backward error and
    condition of polynomial eigenvalue problems", Linear Algebra Appl. 309
    (2000) 339-361 (the quadratic eigenvalue's condition); H. Ziegler, "Die
    Stabilitätskriterien der Elastomechanik", Ing.-Arch. 20 (1952) 49-56;
    O. N. Kirillov, "Nonconservative Stability Problems of Modern Physics",
    De Gruyter (2013) (the destabilisation paradox).

    Examples
    --------
    >>> from segrocket import critical_thrust
    >>> crit = critical_thrust(4)  # Table 1 values per segment: flutter near 2.45e7 N
    >>> crit.kind, crit.modes, f"{crit.thrust:.4e}"
    ('flutter', (2, 3), '2.4520e+07')

    One percent of modal damping lowers the flutter thrust:

    >>> damped = critical_thrust(4, {"zeta": 0.01})
    >>> damped.kind, damped.damped, damped.thrust < crit.thrust
    ('flutter', True, True)
    """
    pencil, n = _pencil(n_segments, params, "a critical thrust")
    return search_critical(pencil, n)


def _pencil(model: Any, params: Mapping[str, Any] | None, what: str
            ) -> tuple[Any, int]:
    """The elastic pencil of an N-segment rocket, a description or a numeric model built
    from one, and its number of coordinates: a :class:`DeflatedPencil`, or a
    :class:`~segrocket.core._damped.DampedPencil` where the model has damping."""
    pencil, n, M, D, springs = _elastic(model, params, what)
    if D is None or not D.any():
        return pencil, n
    from ._damped import damped_pencil
    return damped_pencil(pencil, M, D, springs), n


def _elastic(model: Any, params: Mapping[str, Any] | None, what: str
             ) -> tuple[DeflatedPencil, int, FloatArray, FloatArray | None, FloatArray]:
    """:func:`_pencil`'s undamped pencil, with ``M``, the damping ``D`` (None: none) and
    the springs of the model: the dashpots of the description plus, for a numeric model
    without ``params``, its own ``D``; the modal damping ``zeta`` of the parameters
    (of ``params``, or the numeric model's) on the structure ``(M, springs)``."""
    from ..model._damping import modal_damping
    from ..model._parameters import DAMPING_RATIO

    own: FloatArray | None = None
    zeta: Any = None
    if isinstance(model, NumericRocket):
        if model.description is None:
            raise ArgumentTypeError(
                f"{what} needs the model's description to vary the thrust: this "
                f"NumericRocket has none (build it with segrocket.rocket_matrices or "
                f"Multibody.numeric, or pass the number of segments and the parameters)")
        if params is None:
            own = model.D
        zeta = model.params.get(DAMPING_RATIO)
        model = model.description
    if isinstance(model, Multibody):
        if params is not None:
            model = model.with_values(params)
        if model.thrust is None:
            raise DescriptionError(f"{what} needs a thrust: the description has none")
        parts = linear_parts_of(model)
        n = parts.M.shape[0]
        if n < 2:
            raise DescriptionError(f"{what} needs an elastic coordinate: the description is "
                                   f"a single rigid body")
        free = [name for name, k in zip(parts.coordinates[1:], np.diag(parts.springs)[1:],
                                        strict=True) if not k > 0]
        if free:
            raise DescriptionError(
                f"{what} needs a spring on every coordinate but the root's attitude; "
                f"{', '.join(map(repr, free))} have none (a pendulum slosh mass is restored "
                f"by the thrust itself, so the thrust-free pencil is singular)")
        B = parts.B_rest
        rocket = LinearParts(parts.M, parts.springs, parts.K_thrust,
                             np.zeros(n) if parts.b_thrust is None else parts.b_thrust, B,
                             parts.C, {})
        D = parts.D
        if own is not None:
            D = own
        elif zeta is not None:
            D = D + modal_damping(parts.M, parts.springs, zeta)
        return deflated_pencil(rocket), n, parts.M, D, parts.springs
    n = check_segments(model)
    if n < 2:
        raise SegmentCountError(f"n_segments must be >= 2 for {what} (N = {n} is a single "
                                f"rigid body: it has no elastic mode to lose)")
    split = linear_parts(n, params)
    joints = np.zeros((n, n)) if split.D is None else split.D
    if DAMPING_RATIO in split.params:
        joints = joints + modal_damping(split.M, split.springs, split.params[DAMPING_RATIO])
    return deflated_pencil(split), n, split.M, joints, split.springs


def search_critical(pencil: Any, n: int, accuracy: float = ACCURACY
                    ) -> CriticalThrust:
    """The first loss of stability of an elastic pencil (the search of :func:`critical_thrust`;
    ``n`` is the number of modes, rigid ones included, for the result), certified to the
    relative ``accuracy`` (else an :class:`IllConditionedError`). The dense kernels run with
    one BLAS thread (:func:`segrocket._threads.blas_threads`). A damped pencil
    (:class:`~segrocket.core._damped.DampedPencil`) goes to
    :func:`~segrocket.core._damped.search_damped`."""
    if not isinstance(pencil, DeflatedPencil):
        from ._damped import search_damped
        return search_damped(pencil, n, accuracy)
    with blas_threads(pencil.size):
        return _search(pencil, n, accuracy)


def _search(pencil: DeflatedPencil, n: int, accuracy: float) -> CriticalThrust:
    levels = tuple(d for d in _CERTIFY if d <= accuracy)
    divergence = _first_divergence(pencil)
    scale = 1.0 / max(pencil.norms[1], float(np.finfo(float).tiny))
    t_max = divergence[0] if divergence else 1e4 * scale
    path_t, path_l = [0.0], [pencil.eigenvalues(0.0)]
    t, step = 0.0, 0.02 * min(scale, t_max)
    previous_gaps: FloatArray | None = None
    unstable_at: float | None = None
    while t < t_max:
        t_next = min(t + step, t_max)
        lam = pencil.eigenvalues(t_next)
        path_t.append(t_next)
        path_l.append(lam)
        if not _is_stable(lam):
            unstable_at = t_next
            break
        gaps = np.diff(lam.real) ** 2
        step_next = 1.5 * (t_next - t)
        if previous_gaps is not None and gaps.size:
            falling = gaps < previous_gaps
            if falling.any():  # f = gap^2 is nearly linear in T near a meeting point
                ahead = gaps[falling] * (t_next - t) / (previous_gaps[falling] - gaps[falling])
                step_next = min(step_next, max(1.2 * float(ahead.min()), 1e-6 * t_next))
        previous_gaps, t, step = gaps, t_next, step_next
    if unstable_at is None:  # reached t_max while stable
        if divergence is None:
            raise SpectrumError(f"no divergence or flutter found for thrusts up to "
                                f"{t_max:.6g} N (1e4 times the model's thrust scale)")
        return _certify_divergence(pencil, n, divergence, path_t, path_l, levels)
    # narrow the bracket by bisection until it isolates the loss of stability: a
    # divergence root, or one complex pair whose window (below) holds the two meeting
    # eigenvalues at both ends (away from the root the verdict is unambiguous)
    t_lo, t_hi = path_t[-2], unstable_at
    lam_lo, lam_hi = path_l[-2], path_l[-1]
    while True:
        complex_pair = np.abs(lam_hi.imag) > 1e-7 * np.abs(lam_hi)
        if not complex_pair.any() and divergence and divergence[0] <= t_hi:
            return _certify_divergence(pencil, n, divergence, path_t, path_l, levels)
        if np.count_nonzero(complex_pair) == 2 and _flutter_window(lam_lo, lam_hi)[2]:
            break
        if t_hi - t_lo <= 1e-3 * t_hi:
            if not complex_pair.any():   # unstable by a negative eigenvalue, yet before
                return _refine(         # the divergence root: the double route is lost
                    pencil, n, t_hi, levels, path_t, path_l,
                    f"an eigenvalue is negative at T = {t_hi:.10g} N, below the first root "
                    f"of det K(T) found in double precision")
            break
        mid = (t_lo + t_hi) / 2
        lam = pencil.eigenvalues(mid)
        path_t.append(mid)
        path_l.append(lam)
        if _is_stable(lam):
            t_lo, lam_lo = mid, lam
        else:
            t_hi, lam_hi = mid, lam
    return _refine_flutter(pencil, n, (t_lo, t_hi), (lam_lo, lam_hi), path_t, path_l,
                           divergence, levels)


def _flutter_window(lam_lo: npt.NDArray[np.complex128], lam_hi: npt.NDArray[np.complex128]
                    ) -> tuple[int, tuple[float, float], bool]:
    """The real pair below a bracket that meets above it: ``(i, window, isolated)``.

    ``i`` indexes the pair in ``lam_lo`` (the neighbouring real pair whose
    midpoint is nearest the complex pair of ``lam_hi``), ``window`` the real
    parts between it and its neighbours (midpoints), and ``isolated`` whether
    exactly two eigenvalues lie in the window at both ends of the bracket.
    """
    pair = int(np.argmax(np.abs(lam_hi.imag)))
    centre = lam_hi[pair].real
    mids = (lam_lo.real[:-1] + lam_lo.real[1:]) / 2
    if not mids.size:                # one eigenvalue: no pair to meet
        return 0, (-math.inf, math.inf), False
    i = int(np.argmin(np.abs(mids - centre)))
    lo = (lam_lo.real[i - 1] + lam_lo.real[i]) / 2 if i > 0 else -np.inf
    hi = (lam_lo.real[i + 1] + lam_lo.real[i + 2]) / 2 if i + 2 < lam_lo.size else np.inf

    def count(lam: npt.NDArray[np.complex128]) -> int:
        return int(np.count_nonzero((lam.real > lo) & (lam.real < hi)))

    return i, (float(lo), float(hi)), count(lam_lo) == 2 and count(lam_hi) == 2


def _result(n: int, thrust: float, kind: str, modes: tuple[int, ...], eigenvalue: float,
            accuracy: float, path_t: list[float], path_l: list[npt.NDArray[np.complex128]],
            rigid: int) -> CriticalThrust:
    order = np.argsort(path_t, kind="stable")
    thrusts = np.asarray(path_t)[order]
    values = np.array([np.concatenate([np.zeros(rigid), path_l[i]]) for i in order])
    return CriticalThrust(float(thrust), kind, modes, float(eigenvalue), float(accuracy),
                          thrusts, values, n)


def _certify_divergence(pencil: DeflatedPencil, n: int, root: tuple[float, float],
                        path_t: list[float], path_l: list[npt.NDArray[np.complex128]],
                        levels: tuple[float, ...]) -> CriticalThrust:
    """Certify the divergence: at ``T (1 -+ d)`` the lowest eigenvalue, alone in a window
    below the others, is positive, respectively negative, by more than its error bound
    (the sign of ``mu = 1 / lambda`` against :meth:`DeflatedPencil.cluster`'s bound)."""
    thrust, error = root
    # the window's edge halfway to the second eigenvalue, read where the first is still
    # well away from 0 (at the root B is unbounded and the others are lost in its norm)
    times = np.asarray(path_t)
    earlier = np.flatnonzero(times <= thrust * (1 - 1e-3))
    away = (path_l[int(earlier[np.argmax(times[earlier])])] if earlier.size
            else pencil.eigenvalues(thrust * (1 - 1e-3))).real
    window = (-math.inf, float(away[1]) / 2 if away.size > 1 else math.inf)
    for d in levels:
        if d < 4 * error:
            continue
        try:
            below = pencil.cluster(thrust * (1 - d), window)
            above = pencil.cluster(thrust * (1 + d), window)
        except SpectrumError:
            continue
        if below.block.shape != (1, 1) or above.block.shape != (1, 1):
            continue
        if _is_stable(below.eigenvalues) and below.block[0, 0] > below.bound \
                and above.block[0, 0] < -above.bound:
            path_t += [thrust * (1 - d), thrust * (1 + d)]
            path_l += [below.eigenvalues, above.eigenvalues]
            return _result(n, thrust, "divergence", (pencil.rigid + 1,), 0.0, d, path_t,
                           path_l, pencil.rigid)
    return _refine(pencil, n, thrust, levels, path_t, path_l,
                   f"the divergence at T = {thrust:.10g} N could not be certified in double "
                   f"precision to a relative accuracy of {levels[-1]:g} (eigenvalue "
                   f"condition bound {error:.2g})")


def _refine(pencil: DeflatedPencil, n: int, estimate: float, levels: tuple[float, ...],
            path_t: list[float], path_l: list[npt.NDArray[np.complex128]], why: str
            ) -> CriticalThrust:
    """Locate and certify the loss of stability near ``estimate`` in :data:`_DPS`-digit
    arithmetic, on the pencil formed again from the model's matrices (``pencil.source``).

    The rigid rotation is eliminated and the stability decided on the spectrum of
    ``S^-1 (K_s + T G)`` (mpmath's QR algorithm, rounding about ``10^-50`` of its
    norm): stable when every eigenvalue is real and positive, unstable when one has
    a negative real part or an imaginary part, each beyond ``10^-(dps - 10)`` of the
    largest. A divergence is the exact root ``1 / nu`` of ``det(K_s + T G)`` (``nu``
    an eigenvalue of ``-K_s^-1 G``); a flutter the root of the discriminant
    ``prod (lambda_i - lambda_j)^2`` (analytic in T) by the Illinois method, bisection
    where it does not change sign. The bracket is accepted where that verdict holds for
    every model within the data's rounding too (``robust`` below: first-order discs of
    the critical eigenvalues). Raises :class:`IllConditionedError` (naming ``why``, the
    double-precision failure) where the pencil has no source or is larger than
    :data:`_REFINE_SIZE`, the estimate does not bracket a loss of stability, or the
    data's rounding may move it by more than the accuracy.
    """
    if pencil.source is None or pencil.size > _REFINE_SIZE:
        raise IllConditionedError(
            f"{why}; a {pencil.size}-mode pencil is not refined in higher precision (at "
            f"most {_REFINE_SIZE} modes, of a rocket's own matrices)")
    import mpmath  # here: only this refinement needs it

    with mpmath.workdps(_DPS):
        return _refine_mp(mpmath, pencil, n, estimate, levels, path_t, path_l, why)


def _refine_mp(mp: Any, pencil: DeflatedPencil, n: int, estimate: float,
               levels: tuple[float, ...], path_t: list[float],
               path_l: list[npt.NDArray[np.complex128]], why: str) -> CriticalThrust:
    assert pencil.source is not None
    M, K1, springs = (mp.matrix(np.asarray(a, dtype=float).tolist()) for a in pencil.source)
    p = pencil.size
    S, G, Ks = mp.matrix(p, p), mp.matrix(p, p), mp.matrix(p, p)
    for i in range(p):
        Ks[i, i] = springs[1 + i, 1 + i]
        for j in range(p):
            S[i, j] = M[1 + i, 1 + j] - M[1 + i, 0] * M[0, 1 + j] / M[0, 0]
            G[i, j] = K1[1 + i, 1 + j] - M[1 + i, 0] * K1[0, 1 + j] / M[0, 0]
    S_inv = mp.inverse(S)
    tol = mp.mpf(10) ** (10 - _DPS)
    # the data's rounding (DATA_ROUNDING eps per entry of M, K_thrust and the springs)
    # moves S, G and K_s componentwise by at most E_S, E_G, E_s (first order)
    data = mp.mpf(DATA_ROUNDING) * mp.mpf(_EPS)
    E_S, E_G, E_s = mp.matrix(p, p), mp.matrix(p, p), mp.matrix(p, p)
    for i in range(p):
        E_s[i, i] = data * abs(Ks[i, i])
        for j in range(p):
            E_S[i, j] = data * (abs(M[1 + i, 1 + j]) + 3 * abs(M[1 + i, 0] * M[0, 1 + j] / M[0, 0]))
            E_G[i, j] = data * (abs(K1[1 + i, 1 + j])
                                + 3 * abs(M[1 + i, 0] * K1[0, 1 + j] / M[0, 0]))

    def eig(A: Any) -> list[Any]:
        if A.rows == 1:
            return [A[0, 0]]
        return list(mp.eig(A, left=False, right=False))

    def spectrum(t: Any) -> list[Any]:
        return sorted(eig(S_inv * (Ks + t * G)), key=lambda v: (mp.re(v), mp.im(v)))

    def verdict(values: list[Any]) -> bool | None:
        """True stable, False unstable, None undecided."""
        top = max(abs(v) for v in values)
        if any(mp.re(v) < -tol * top or abs(mp.im(v)) > tol * top for v in values):
            return False
        if all(mp.re(v) > tol * top for v in values):
            return True
        return None

    def robust(t: Any, kind: str) -> bool | None:
        """The verdict at ``t`` for every model within the data's rounding of this one.

        The critical eigenvalues (the one nearest 0 for a divergence, the nearest pair
        for a flutter) move, to first order, within the discs ``|mu' - mu| <= 2 |mu|^2
        |y^T S^-1| (E_K + |lambda| E_S) |x| / |y^T x|`` of ``mu = 1 / lambda`` (y, x the
        left and right eigenvectors of ``S^-1 K``; in ``mu`` the high modes, whose
        ``lambda`` the cancellation in ``S`` leaves loose, stay small discs near 0); a
        disc disjoint from the others holds one eigenvalue, a real one where it is
        centred on the real axis. True: the spectrum stable and the critical discs in
        the right half-plane; False: a critical disc in the left half-plane or off the
        real axis; None otherwise.
        """
        A = S_inv * (Ks + t * G)
        if p == 1:
            values, left, right = [A[0, 0]], mp.matrix([[1]]), mp.matrix([[1]])
        else:
            values, left, right = mp.eig(A, left=True, right=True)
        E_K = E_s + t * E_G
        mu, radius = [], []
        for i, v in enumerate(values):
            y = [abs(w) for w in (left[i, :] * S_inv)]
            x = [abs(right[k, i]) for k in range(p)]
            dot = abs(sum(left[i, k] * right[k, i] for k in range(p)))
            size = mp.fsum(y[j] * (E_K[j, k] + abs(v) * E_S[j, k]) * x[k]
                           for j in range(p) for k in range(p))
            mu.append(1 / v)
            radius.append(2 * size / (dot * abs(v) ** 2) if dot > 0 else mp.inf)
        order = sorted(range(p), key=lambda i: (mp.re(values[i]), mp.im(values[i])))
        if kind == "divergence":
            critical = [max(range(p), key=lambda i: abs(mu[i]))]
        else:
            j = min(range(p - 1), key=lambda j: abs(values[order[j]] - values[order[j + 1]])
                    / (abs(values[order[j]]) + abs(values[order[j + 1]])))
            critical = order[j:j + 2]
        alone = {i: all(abs(mu[i] - mu[k]) > radius[i] + radius[k] for k in range(p)
                        if k != i) for i in critical}
        if verdict(values) is True and all(
                alone[i] and mp.re(mu[i]) > radius[i] for i in critical):
            return True
        if any(alone[i] and (mp.re(mu[i]) < -radius[i] or abs(mp.im(mu[i])) > radius[i])
               for i in critical):
            return False
        return None

    nu = eig(-(mp.inverse(Ks) * G))
    real = [mp.re(v) for v in nu if mp.re(v) > 0 and abs(mp.im(v)) <= tol * abs(v)]
    t_div = 1 / max(real) if real else None
    t_est = mp.mpf(estimate)
    for spread in (1e-6, 1e-4, 1e-2, 0.1, 0.5):
        lo, hi = t_est * (1 - spread), t_est * (1 + spread)
        if verdict(spectrum(lo)) is True and verdict(spectrum(hi)) is False:
            break
    else:
        raise IllConditionedError(
            f"{why}; and in {_DPS}-digit arithmetic the spectrum does not change from "
            f"stable to unstable within a factor 1.5 of T = {estimate:.10g} N")
    if t_div is not None and lo < t_div <= hi and verdict(
            spectrum(t_div * (1 - mp.mpf(10) ** -20))) is True:
        kind, root = "divergence", t_div
    else:
        kind = "flutter"

        def disc(t: Any) -> Any:
            values = spectrum(t)
            out = mp.mpf(1)
            for a in range(len(values)):
                for b in range(a + 1, len(values)):
                    out *= (values[a] - values[b]) ** 2
            return mp.re(out)

        root = _bracket_root(mp, disc, lambda t: verdict(spectrum(t)) is True, lo, hi)
    as_assembled = False
    for d in levels:
        below_t, above_t = float(root * (1 - d)), float(root * (1 + d))
        below, above = spectrum(mp.mpf(below_t)), spectrum(mp.mpf(above_t))
        if verdict(below) is True and verdict(above) is False:
            as_assembled = True
            if robust(mp.mpf(below_t), kind) is True \
                    and robust(mp.mpf(above_t), kind) is False:
                break
    else:
        if as_assembled:
            raise IllConditionedError(
                f"{why}; in {_DPS}-digit arithmetic the {kind} at T = {float(root):.10g} N "
                f"of the model as assembled is certified, but it is ill-conditioned with "
                f"respect to the model's own data: a relative change of {DATA_ROUNDING:g} "
                f"eps in the entries of M and K (the rounding of their assembly) may move "
                f"it by more than {levels[-1]:g}")
        raise IllConditionedError(
            f"{why}; and in {_DPS}-digit arithmetic the {kind} at T = {float(root):.10g} N "
            f"could not be certified to {levels[-1]:g} either")
    as_complex = [np.array([complex(v) for v in values]) for values in (below, above)]
    path_t += [below_t, above_t]
    path_l += as_complex
    if kind == "divergence":
        return _result(n, float(root), kind, (pencil.rigid + 1,), 0.0, d, path_t, path_l,
                       pencil.rigid)
    pair = np.argsort(-np.abs(as_complex[1].imag), kind="stable")[:2]
    low = int(min(pair))
    meet = float(np.mean(as_complex[1][pair].real))
    return _result(n, float(root), kind, (pencil.rigid + low + 1, pencil.rigid + low + 2),
                   meet, d, path_t, path_l, pencil.rigid)


def _bracket_root(mp: Any, f: Any, stable: Any, lo: Any, hi: Any) -> Any:
    """The root of ``f`` in ``[lo, hi]`` (stable at ``lo``, unstable at ``hi``) to 30
    digits: Illinois where ``f`` changes sign, else bisection on ``stable``."""
    rel = mp.mpf(10) ** -30
    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi >= 0:
        for _ in range(120):
            if hi - lo <= rel * hi:
                break
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if stable(mid) else (lo, mid)
        return (lo + hi) / 2
    side = 0
    for _ in range(200):
        if hi - lo <= rel * hi:
            break
        mid = (f_hi * lo - f_lo * hi) / (f_hi - f_lo)
        if not lo < mid < hi:
            mid = (lo + hi) / 2
        f_mid = f(mid)
        if f_mid == 0:
            return mid
        if f_mid * f_hi > 0:
            hi, f_hi = mid, f_mid
            if side == -1:
                f_lo /= 2
            side = -1
        else:
            lo, f_lo = mid, f_mid
            if side == 1:
                f_hi /= 2
            side = 1
    return (lo + hi) / 2


def _refine_flutter(pencil: DeflatedPencil, n: int, bracket: tuple[float, float],
                    spectra: tuple[npt.NDArray[np.complex128], npt.NDArray[np.complex128]],
                    path_t: list[float], path_l: list[npt.NDArray[np.complex128]],
                    divergence: tuple[float, float] | None, levels: tuple[float, ...]
                    ) -> CriticalThrust:
    i, window, isolated = _flutter_window(*spectra)
    try:
        return _certify_flutter(pencil, n, bracket, spectra, path_t, path_l, divergence,
                                levels, i, window, isolated)
    except _UncertifiedError as failure:
        return _refine(pencil, n, failure.thrust, levels, path_t, path_l, str(failure))


class _UncertifiedError(Exception):
    """The double-precision certificate of a flutter could not be established (why, and the
    best estimate of the critical thrust)."""

    def __init__(self, message: str, thrust: float) -> None:
        super().__init__(message)
        self.thrust = thrust


def _certify_flutter(pencil: DeflatedPencil, n: int, bracket: tuple[float, float],
                     spectra: tuple[npt.NDArray[np.complex128], npt.NDArray[np.complex128]],
                     path_t: list[float], path_l: list[npt.NDArray[np.complex128]],
                     divergence: tuple[float, float] | None, levels: tuple[float, ...],
                     i: int, window: tuple[float, float], isolated: bool) -> CriticalThrust:
    (t_lo, t_hi), (lam_lo, lam_hi) = bracket, spectra
    evaluated: dict[float, float] = {}
    if isolated:  # far from the root the eigenvalues give f to working accuracy
        for t, lam in ((t_lo, lam_lo), (t_hi, lam_hi)):
            a, b = lam[(lam.real > window[0]) & (lam.real < window[1])]
            evaluated[t] = float(((a - b) ** 2).real)

    def f(thrust: float) -> float:
        if thrust not in evaluated:
            try:
                evaluated[thrust] = pencil.pair_gap2(thrust, window, bound=False)[0]
            except SpectrumError as error:
                raise _UncertifiedError(f"the flutter between {t_lo:.10g} and {t_hi:.10g} N "
                                   f"could not be located in double precision ({error})",
                                   (t_lo + t_hi) / 2) from None
        return evaluated[thrust]

    f_lo, f_hi = f(t_lo), f(t_hi)
    if not f_lo > 0 > f_hi:
        raise _UncertifiedError(f"the flutter function (the squared gap of the meeting pair) "
                           f"does not change sign between {t_lo:.10g} and {t_hi:.10g} N in "
                           f"double precision", (t_lo + t_hi) / 2)
    from scipy.optimize import brentq  # here: importing scipy.optimize costs 0.3 s
    root = float(brentq(f, t_lo, t_hi, xtol=0.1 * levels[0] * t_lo, rtol=4 * _EPS,
                        maxiter=200))
    if divergence and divergence[0] < root:
        return _certify_divergence(pencil, n, divergence, path_t, path_l, levels)
    reachable = 0.0
    for d in levels:
        if d < reachable:
            continue
        below_t, above_t = root * (1 - d), root * (1 + d)
        try:
            below, above = pencil.cluster(below_t, window), pencil.cluster(above_t, window)
        except SpectrumError:
            continue
        if below.block.shape != (2, 2) or above.block.shape != (2, 2):
            continue
        (g_below, err_below), (g_above, err_above) = below.gap2(), above.gap2()
        if g_below > err_below and g_above < -err_above and _is_stable(below.eigenvalues):
            path_t += [below_t, above_t]
            path_l += [below.eigenvalues, above.eigenvalues]
            # the pair's mean real part, tr / (2 det) of the block, is analytic in T: the
            # average over T (1 -+ d) is its value at the root to O(d^2)
            meet = (below.mean() + above.mean()) / 2
            return _result(n, root, "flutter", (pencil.rigid + i + 1, pencil.rigid + i + 2),
                           meet, d, path_t, path_l, pencil.rigid)
        # f is nearly linear near the root: the smallest accuracy these bounds can certify
        drop = g_below - g_above
        reachable = 2 * d * max(err_below, err_above) / drop if drop > 0 else 0.0
    raise _UncertifiedError(f"the flutter at T = {root:.10g} N could not be certified in double "
                       f"precision to a relative accuracy of {levels[-1]:g}", root)


@dataclass(frozen=True, eq=False)
class StabilityMap(Tables):
    """Eigenvalue loci of a rocket against its thrust (the data of the stability map figure).

    Made by :func:`stability_map`. The arrays are read-only.

    Attributes
    ----------
    thrusts : ndarray, shape (k,)
        Thrusts [N], ascending.
    eigenvalues : ndarray, shape (k, N) or (k, 2 N), complex
        The eigenvalues ``omega^2`` [1/s^2] at each thrust: the rigid 0
        first, then the elastic ones sorted by real part. Above the
        critical thrust a complex pair (flutter) or a negative eigenvalue
        (divergence) appears. With damping (``critical.damped``): the 2 N
        eigenvalues ``lambda`` [1/s] of ``lambda^2 M + lambda D + K``, the
        rigid double 0 first, then sorted by real part; above the critical
        thrust one has a positive real part.
    critical : CriticalThrust
        The first loss of stability.
    n_segments : int

    See Also
    --------
    stability_map, critical_thrust, segrocket.plotting.plot_stability_map

    Examples
    --------
    >>> from segrocket import stability_map
    >>> smap = stability_map(4, n_thrusts=11)
    >>> smap.eigenvalues.shape, smap.critical.kind
    ((12, 4), 'flutter')
    >>> bool(smap.stable[0]), bool(smap.stable[-1])
    (True, False)
    """

    thrusts: FloatArray
    eigenvalues: npt.NDArray[np.complex128]
    critical: CriticalThrust
    n_segments: int

    def __post_init__(self) -> None:
        freeze(self, arrays=("thrusts",))
        values = np.array(self.eigenvalues, dtype=complex)
        values.flags.writeable = False
        object.__setattr__(self, "eigenvalues", values)

    @property
    def stable(self) -> npt.NDArray[np.bool_]:
        """Per thrust: below the critical thrust (every elastic eigenvalue real, positive;
        with damping, every eigenvalue ``lambda`` in the open left half-plane)."""
        return np.asarray(self.thrusts < self.critical.thrust)

    def to_pandas(self) -> Any:
        """One row per thrust (index ``T`` [N]): the complex eigenvalue of each mode
        (``lambda1, ...`` [1/s^2]) and ``stable``; ``attrs["critical"]`` the critical thrust.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> from segrocket import stability_map
        >>> frame = stability_map(4, n_thrusts=11).to_pandas()
        >>> frame.shape, frame.index.name
        ((12, 5), 'T')
        """
        from .._io import import_pandas
        pd = import_pandas()
        columns: dict[str, Any] = {f"lambda{i + 1}": self.eigenvalues[:, i]
                                   for i in range(self.eigenvalues.shape[1])}
        frame = pd.DataFrame({**columns, "stable": self.stable},
                             index=pd.Index(np.asarray(self.thrusts), name="T"))
        frame.attrs["critical"] = self.critical.to_dict()
        return frame

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: thrusts, real and imaginary parts, the critical thrust."""
        return {"thrusts": self.thrusts.tolist(), "real": self.eigenvalues.real.tolist(),
                "imag": self.eigenvalues.imag.tolist(), "critical": self.critical.to_dict()}

    def __repr__(self) -> str:
        return (f"StabilityMap(N={self.n_segments}, {self.thrusts.size} thrusts from "
                f"{self.thrusts[0]:.4g} to {self.thrusts[-1]:.4g} N; {self.critical!r})")

    def _repr_html_(self) -> str:
        from .._display import html_table
        crit = self.critical
        rows: list[list[object]] = [
            ["quantity", "value"],
            ["thrusts [N]", (f"{self.thrusts.size} from {self.thrusts[0]:.4g} to "
                            f"{self.thrusts[-1]:.4g}")],
            ["stable thrusts", int(np.sum(self.stable))],
            ["first loss of stability", (f"{crit.kind} at T = {crit.thrust:.8g} N (modes "
                                        f"{', '.join(map(str, crit.modes))})")],
            ["eigenvalues ω² [1/s²] at T = 0", ", ".join(
                f"{v.real:.4g}" for v in self.eigenvalues[0, :6])
             + (", ..." if self.eigenvalues.shape[1] > 6 else "")]]
        return html_table(rows, f"StabilityMap of the {self.n_segments}-segment rocket "
                                f"(plot with segrocket.plotting.plot_stability_map)")


def stability_map(n_segments: int | NumericRocket | Multibody,
                  params: Mapping[str, Any] | None = None, *,
                  thrusts: npt.ArrayLike | None = None, n_thrusts: int = 201) -> StabilityMap:
    """The eigenvalues of a rocket along a range of thrusts, with its critical thrust.

    Parameters
    ----------
    n_segments : int, Multibody or NumericRocket
        Number of segments N >= 2, or a description or a model built from one
        (as for :func:`critical_thrust`).
    params : mapping, optional
        As for :func:`critical_thrust` (the thrust in it is ignored).
    thrusts : array_like, optional
        Thrusts [N] (>= 0). Default: ``n_thrusts`` values from 0 to 1.5
        times the critical thrust; the critical thrust itself is always
        added.
    n_thrusts : int, default 201
        Number of default thrusts.

    Returns
    -------
    StabilityMap

    Raises
    ------
    SegmentCountError, ParameterError, SpectrumError, DescriptionError
        As for :func:`critical_thrust`.
    DataError, ShapeError, ArgumentTypeError
        Thrusts that are not a 1-D array of finite values >= 0.

    See Also
    --------
    critical_thrust, segrocket.plotting.plot_stability_map

    Examples
    --------
    >>> from segrocket import stability_map
    >>> smap = stability_map(3, thrusts=[0.0, 1e7, 4e7])
    >>> smap.critical.kind, [bool(s) for s in smap.stable]
    ('divergence', [True, True, False, False])
    """
    if thrusts is None:
        count = integer("n_thrusts", n_thrusts, low=2, high=MAX_MAP_POINTS, error=ParameterError,
                        rule="one eigenvalue problem per thrust")
    else:
        given = as_finite_vector("thrusts", thrusts)
        if given.size > MAX_MAP_POINTS:
            raise ParameterError(f"thrusts must hold at most {MAX_MAP_POINTS} values (one "
                                 f"eigenvalue problem per thrust), got {given.size}")
        if (given < 0).any():
            raise DataError(f"thrusts must be >= 0 [N], got {float(given.min())!r}")
    pencil, n = _pencil(n_segments, params, "a stability map")
    critical = search_critical(pencil, n)
    grid = np.linspace(0.0, 1.5 * critical.thrust, count) if thrusts is None else given
    grid = np.unique(np.concatenate([grid, [critical.thrust]]))
    with blas_threads(pencil.size):
        if isinstance(pencil, DeflatedPencil):
            values = np.array([np.concatenate([[0.0], pencil.eigenvalues(float(t))])
                               for t in grid])
        else:   # damped: the 2 N eigenvalues lambda, the rigid double 0 first
            values = np.array([np.concatenate([[0.0, 0.0], _sorted(scipy.linalg.eigvals(
                pencil.matrix(float(t)), overwrite_a=True, check_finite=False))])
                for t in grid])
    return StabilityMap(grid, values, critical, n)
