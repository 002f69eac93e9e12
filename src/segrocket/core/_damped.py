"""The critical thrust of a damped rocket: where an eigenvalue of the quadratic pencil crosses
the imaginary axis.

With a damping matrix ``D`` (modal damping ``zeta``, joint dashpots ``c``) the elastic motion
``S phi'' + D~ phi' + K~(T) phi = 0`` (the rigid rotation eliminated as in
:mod:`segrocket.core._stability`; ``D e_1 = 0``: the rigid rotation is not damped) is
asymptotically stable when every eigenvalue of the quadratic pencil

    Q(lambda) = lambda^2 S + lambda D~ + K~(T),    K~(T) = K0 + T K1,

has a negative real part. The follower thrust makes ``K1`` nonsymmetric; the system loses
stability where an eigenvalue crosses the imaginary axis: through 0 (divergence, at a root of
``det K~(T)``, as without damping) or as a complex pair through ``+- i omega`` (flutter, a
Hopf bifurcation). Small damping can lower the flutter thrust well below the undamped one
(the destabilisation paradox: H. Ziegler, "Die Stabilitaetskriterien der Elastomechanik",
Ing.-Arch. 20 (1952) 49-56; V. V. Bolotin, "Nonconservative Problems of the Theory of
Elastic Stability", Pergamon, 1963; O. N. Kirillov, "Nonconservative Stability Problems of
Modern Physics", De Gruyter, 2013).

The spectrum at a thrust is that of the first-order linearisation in the coordinates
``z = [phi, L^T phi']`` (``S = L L^T``, in the pencil scaled to ``K0 = 1``):

    A(T) = [[0, L^-T], [-L^-1 K~(T), -L^-1 D~ L^-T]],

whose norm is about the highest elastic frequency (the companion form ``[[0, 1], [-S^-1 K,
-S^-1 D]]`` has its square), solved by the LAPACK QR algorithm (``geev``) with left and right
eigenvectors. Each eigenvalue carries a first-order error radius (doubled for the neglected
terms): the backward error of the QR algorithm (``2n eps ||A||_F``) and of forming ``A``
(componentwise bounds of the triangular solves, Higham, "Accuracy and Stability of Numerical
Algorithms", 2nd ed., ch. 8) through the eigenvalue's condition number ``||w|| ||u|| / |w^H
u|``, plus the rounding of the pencil itself (the Cholesky factor, the formation of ``S``,
``D~``, ``K~(T)`` from the model's matrices, and the data's own rounding,
:data:`~segrocket.core._stability.DATA_ROUNDING` eps per entry) through the condition of the
quadratic eigenvalue: ``|y|^T (|lambda|^2 E_S + |lambda| E_D + E_K) |x| / |y^H (2 lambda S +
D~) x|`` (F. Tisseur, "Backward error and condition of polynomial eigenvalue problems",
Linear Algebra Appl. 309 (2000) 339-361). A spectrum is *stable* when every eigenvalue's disc
lies in the open left half-plane, *unstable* when one disc, disjoint from the others, lies in
the right half-plane.

The search marches in T from 0 with steps limited by a linear prediction of where each
eigenvalue's real part reaches 0 (its derivative ``d lambda / dT = -y^H K1 x / y^H (2 lambda S
+ D~) x``), brackets the first loss of stability, locates the root of the spectral abscissa
``max Re lambda(T)`` in it (Brent's method) or takes the divergence root ``det K~(T) = 0``
when a real eigenvalue crosses, and certifies it: stable at ``T (1 - d)``, unstable at ``T (1
+ d)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._errors import IllConditionedError, ParameterError, SpectrumError
from .._threads import blas_threads
from .._validation import FloatArray
from ._stability import (
    _CERTIFY,
    _EPS,
    ACCURACY,
    CriticalThrust,
    DeflatedPencil,
    _first_divergence,
    _gamma,
)

__all__ = ["DampedPencil", "DampedSpectrum", "damped_pencil", "search_damped"]

#: The accuracy the damped search certifies at worst: with light damping the crossing
#: eigenvalue's real part moves slowly with the thrust (its slope is about the damping),
#: so the rounding of the model's data moves the critical thrust by more than without.
DAMPED_ACCURACY = 1e-6
#: The least damping ratio at zero thrust that the damped search accepts: a mode the damping
#: leaves undamped has no margin to lose.
_LEAST_DECAY = 1e-12


@dataclass(frozen=True)
class DampedSpectrum:
    """The eigenvalues ``lambda`` [1/s] of the damped elastic pencil at one thrust.

    ``values`` sorted by real part (then imaginary), ``radius`` their first-order error
    bounds (``nan`` when not computed), ``slope`` their derivatives ``d lambda / dT``.
    """

    thrust: float
    values: npt.NDArray[np.complex128]
    radius: FloatArray
    slope: npt.NDArray[np.complex128]

    @property
    def abscissa(self) -> float:
        """The largest real part (the spectral abscissa)."""
        return float(self.values.real.max())

    def stable(self) -> bool:
        """Every eigenvalue's disc in the open left half-plane."""
        return bool(np.all(self.values.real + self.radius < 0))

    def unstable(self) -> int | None:
        """The index of an eigenvalue whose disc lies in the right half-plane, disjoint from
        the others' (so that it holds one eigenvalue of the exact pencil), or None."""
        v, r = self.values, self.radius
        for i in np.flatnonzero(v.real - r > 0)[::-1]:
            others = np.delete(np.arange(v.size), i)
            if np.all(np.abs(v[others] - v[i]) > r[others] + r[i]):
                return int(i)
        return None


@dataclass(frozen=True, eq=False)
class DampedPencil:
    """``lambda^2 S + lambda D + (K0 + T K1)``: an elastic pencil with its damping.

    ``elastic`` holds ``K0, K1, S`` (scaled, rigid modes eliminated: see
    :class:`~segrocket.core._stability.DeflatedPencil`) and their formation bounds; ``D`` is
    the damping in the same coordinates and ``ED`` bounds, componentwise, its rounding (the
    data's included).
    """

    elastic: DeflatedPencil
    D: FloatArray
    ED: FloatArray

    @property
    def size(self) -> int:
        return self.elastic.size

    @property
    def rigid(self) -> int:
        return self.elastic.rigid

    @cached_property
    def _factors(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``L``, ``L^-1``, its componentwise error bound and ``L^-1 D L^-T``."""
        L = self.elastic.cholesky
        p = self.size
        Li = scipy.linalg.solve_triangular(L, np.eye(p), lower=True, check_finite=False)
        # |Li_hat - Li| <= gamma_p |Li| |L| |Li| (Higham, Thm 8.5 and sec. 14.2)
        E_inv = _gamma(p) * (np.abs(Li) @ (np.abs(L) @ np.abs(Li)))
        LDL = Li @ self.D @ Li.T
        return L, Li, E_inv, LDL

    def matrix(self, thrust: float) -> FloatArray:
        """The first-order form ``A(T)`` (2p x 2p) in the coordinates ``[phi, L^T phi']``."""
        _, Li, _, LDL = self._factors
        p = self.size
        K = self.elastic.K0 + thrust * self.elastic.K1
        A = np.zeros((2 * p, 2 * p))
        A[:p, p:] = Li.T
        A[p:, :p] = -(Li @ K)
        A[p:, p:] = -LDL
        return A

    def abscissa(self, thrust: float) -> float:
        """The spectral abscissa ``max Re lambda`` at ``thrust`` (no bounds)."""
        lam = scipy.linalg.eigvals(self.matrix(thrust), overwrite_a=True, check_finite=False)
        return float(lam.real.max())

    def spectrum(self, thrust: float, *, reciprocal: bool = False) -> DampedSpectrum:
        """The eigenvalues at ``thrust`` with their error radii and derivatives in T.

        From ``A(T)``, or with ``reciprocal`` from its inverse ``A^-1 = [[-K^-1 D, -K^-1 L],
        [L^T, 0]]`` (eigenvalues ``mu = 1 / lambda``: the low modes, which cross first, are
        its largest eigenvalues, resolved to the precision of ``||A^-1||``, about the inverse
        of the lowest frequency).

        Raises
        ------
        SpectrumError
            With ``reciprocal``, if ``K0 + T K1`` is exactly singular.
        """
        L, Li, E_inv, _ = self._factors
        el = self.elastic
        p = self.size
        K = el.K0 + thrust * el.K1
        aL, aLi, aK, aD = np.abs(L), np.abs(Li), np.abs(K), np.abs(self.D)
        if reciprocal:
            getrf, getrs = scipy.linalg.get_lapack_funcs(("getrf", "getrs"), (K,))
            lu, piv, info = getrf(K)
            if info > 0:
                raise SpectrumError(f"the stiffness K0 + T K1 is exactly singular at "
                                    f"T = {thrust:.17g} N")
            right = np.hstack([self.D, L])
            X = getrs(lu, piv, right)[0]
            Kinv = getrs(lu, piv, np.eye(p))[0]
            A = np.zeros((2 * p, 2 * p))
            A[:p] = -X
            A[p:, :p] = L.T
            # X = K^-1 ([D, L] - R) exactly, R the residual: computed, it is within
            # gamma_(p+1) (|K| |X| + |[D, L]|) of the exact one (Higham sec. 9.4)
            aX = np.abs(X)
            E_top = np.abs(Kinv) @ (np.abs(K @ X - right)
                                    + _gamma(p + 1) * (aK @ aX + np.abs(right)))
        else:
            A = self.matrix(thrust)
            E_top = np.hstack([np.zeros((p, p)), E_inv.T])
            E_bottom = np.hstack([_gamma(p) * (aLi @ aK) + E_inv @ aK,
                                  _gamma(2 * p) * (aLi @ aD @ aLi.T) + E_inv @ aD @ aLi.T
                                  + aLi @ aD @ E_inv.T])
        values, wl, vr = scipy.linalg.eig(A, left=True, right=True, check_finite=False)
        dot = np.abs(np.sum(wl.conj() * vr, axis=0))
        au, aw = np.abs(vr), np.abs(wl)
        # first order in the rounding of forming A, componentwise through the eigenvectors
        # (|w|^T |dA| |u| / |w^H u|), and of the QR algorithm, normwise (2p eps ||A||_F)
        formed = np.sum(aw[:p] * (E_top @ au), axis=0)
        if not reciprocal:
            formed = formed + np.sum(aw[p:] * (E_bottom @ au), axis=0)
        qr = 2 * p * _EPS * float(np.linalg.norm(A)) * (
            np.linalg.norm(wl, axis=0) * np.linalg.norm(vr, axis=0))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            shift = (formed + qr) / dot
            lam = 1.0 / values if reciprocal else values
            if reciprocal:            # d lambda = -lambda^2 d mu
                shift = shift * np.abs(lam) ** 2
        x = vr[:p]
        y = scipy.linalg.solve_triangular(L, wl[p:], lower=True, trans="T",
                                          check_finite=False)   # y^H Q(lambda) = 0
        # the pencil: Cholesky (L L^T = S + F), formation and data bounds of S, D, K(T)
        E_K = _gamma(2) * (np.abs(el.K0) + abs(thrust) * np.abs(el.K1))
        E_S = _gamma(p + 1) * (aL @ aL.T)
        if el.formation is not None:
            E0, E1, ES = el.formation
            E_K = E_K + E0 + abs(thrust) * E1
            E_S = E_S + ES
        size = np.abs(lam)
        ay, ax = np.abs(y), np.abs(x)
        numerator = (size ** 2 * np.sum(ay * (E_S @ ax), axis=0)
                     + size * np.sum(ay * (self.ED @ ax), axis=0)
                     + np.sum(ay * (E_K @ ax), axis=0))
        dQ = 2 * lam[None, :] * (el.S @ x) + self.D @ x      # Q'(lambda) x
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            derivative = np.sum(y.conj() * dQ, axis=0)
            radius = 2.0 * (shift + numerator / np.abs(derivative))
            slope = -np.sum(y.conj() * (el.K1 @ x), axis=0) / derivative
        radius = np.where(np.isfinite(radius), radius, np.inf)
        order = np.lexsort((lam.imag, lam.real))
        return DampedSpectrum(float(thrust), lam[order], radius[order], slope[order])


def damped_pencil(elastic: DeflatedPencil, M: FloatArray, D: FloatArray,
                  springs: FloatArray) -> DampedPencil:
    """The damped elastic pencil of a rocket whose rigid rotation is coordinate 0.

    ``D~ = D_pp - M_p0 D_0p / M_00`` (the rigid acceleration eliminated by the first row),
    scaled by ``diag(k)^(-1/2)`` as ``elastic`` is (:func:`deflated_pencil`).

    Raises
    ------
    ParameterError
        If ``D`` damps the rigid rotation (``D e_1`` not zero to 1e-12 of ``|D|``): the
        deflation needs the rigid rotation free.
    """
    from ._stability import DATA_ROUNDING

    top = float(np.abs(D).max())
    rigid = max(float(np.abs(D[:, 0]).max()), float(np.abs(D[0, :]).max()))
    if rigid > 1e-12 * top:
        raise ParameterError(f"the damping matrix D damps the rigid rotation: |D e_1| = "
                             f"{rigid:.3g} of max |D| = {top:.3g} (it must act on the elastic "
                             f"coordinates only)")
    m00, m0p = M[0, 0], M[0, 1:]
    Dt = D[1:, 1:] - np.outer(m0p, D[0, 1:]) / m00
    d = 1.0 / np.sqrt(np.diag(springs)[1:])
    scale = d[:, None] * d[None, :]
    data = DATA_ROUNDING * _EPS
    ED = ((_gamma(5) + data) * np.abs(D[1:, 1:])
          + (_gamma(3) + 3 * data) * np.abs(np.outer(m0p, D[0, 1:]) / m00)) * scale
    return DampedPencil(elastic, (Dt + Dt.T) / 2 * scale, ED)


def search_damped(pencil: DampedPencil, n: int, accuracy: float = ACCURACY) -> CriticalThrust:
    """The first loss of stability of a damped elastic pencil, certified to the smallest
    relative accuracy of :data:`~segrocket.core._stability._CERTIFY` the bounds reach, at
    most ``accuracy`` or :data:`DAMPED_ACCURACY`, whichever is larger.

    Raises
    ------
    ParameterError
        If the damping leaves an elastic mode undamped at zero thrust (not asymptotically
        stable there: no margin to lose).
    SpectrumError
        If the pencil stays stable up to 1e4 times its thrust scale.
    IllConditionedError
        If the loss of stability cannot be certified in double precision.
    """
    with blas_threads(2 * pencil.size):
        return _search(pencil, n, accuracy)


def _search(pencil: DampedPencil, n: int, accuracy: float) -> CriticalThrust:
    levels = tuple(d for d in _CERTIFY if d <= max(accuracy, DAMPED_ACCURACY))
    divergence = _first_divergence(pencil.elastic)
    scale = 1.0 / max(pencil.elastic.norms[1], float(np.finfo(float).tiny))
    t_max = divergence[0] if divergence else 1e4 * scale
    start = pencil.spectrum(0.0)
    if not start.stable():
        raise ParameterError(
            f"the damping leaves an elastic mode without decay at zero thrust (least damping "
            f"ratio {_least_ratio(start):.3g}, within its error bound of 0): give every "
            f"elastic mode some damping (zeta > 0, or dashpots c > 0 on the joints that move "
            f"it)")
    if _least_ratio(start) < _LEAST_DECAY:
        raise ParameterError(
            f"the damping leaves an elastic mode without decay at zero thrust (least damping "
            f"ratio {_least_ratio(start):.3g} < {_LEAST_DECAY:g})")
    path = [start]
    t, step = 0.0, 0.02 * min(scale, t_max)
    unstable: DampedSpectrum | None = None
    while t < t_max:
        t_next = min(t + step, t_max)
        here = pencil.spectrum(t_next)
        path.append(here)
        if here.abscissa >= 0:
            unstable = here
            break
        # where each rising real part would reach 0 on its tangent
        rising = here.slope.real > 0
        step_next = 1.5 * (t_next - t)
        if rising.any():
            ahead = -here.values.real[rising] / here.slope.real[rising]
            step_next = min(step_next, max(0.5 * float(ahead.min()), 1e-6 * t_next))
        t, step = t_next, step_next
    if unstable is None:
        if divergence is None:
            raise SpectrumError(f"no divergence or flutter found for thrusts up to "
                                f"{t_max:.6g} N (1e4 times the model's thrust scale)")
        return _certify(pencil, n, divergence[0], "divergence", path, levels)
    t_lo, t_hi = path[-2].thrust, unstable.thrust
    top = unstable.values[-1]
    if divergence and t_lo < divergence[0] <= t_hi \
            and abs(top.imag) <= 1e-7 * max(abs(top), float(np.abs(unstable.values).max())):
        return _certify(pencil, n, divergence[0], "divergence", path, levels)
    from scipy.optimize import brentq  # here: importing scipy.optimize costs 0.3 s
    root = float(brentq(pencil.abscissa, t_lo, t_hi, xtol=0.1 * levels[0] * t_lo,
                        rtol=4 * _EPS, maxiter=200))
    return _certify(pencil, n, root, "flutter", path, levels)


def _least_ratio(spectrum: DampedSpectrum) -> float:
    """The least damping ratio ``-Re lambda / |lambda|`` of a spectrum."""
    v = spectrum.values
    return float(np.min(-v.real / np.abs(v)))


def _certify(pencil: DampedPencil, n: int, root: float, kind: str, path: list[DampedSpectrum],
             levels: tuple[float, ...]) -> CriticalThrust:
    """Stable at ``root (1 - d)``, unstable at ``root (1 + d)`` for the smallest level ``d``
    these bounds decide; else an :class:`IllConditionedError`."""
    forms = (False,) if kind == "divergence" else (True, False)
    for d in levels:
        below, above, crossing = _verdicts(pencil, root * (1 - d), root * (1 + d), forms)
        if below is None or above is None or crossing is None:
            continue
        lam = above.values[crossing]
        if kind == "flutter" and abs(lam.imag) <= above.radius[crossing]:
            kind = "divergence"          # a real eigenvalue crossed (through 0)
        path += [below, above]
        if kind == "divergence":
            return _result(pencil, n, root, kind, (pencil.rigid + 1,), 0.0, d, path)
        # the crossing mode: numbered by the frequency |Im lambda| of the oscillating modes
        upper = above.values[above.values.imag > 0]
        rank = int(np.count_nonzero(np.abs(upper.imag) < abs(lam.imag)))
        omega = (abs(lam.imag) + float(np.abs(below.values.imag[
            np.argmin(np.abs(below.values - lam))]))) / 2
        return _result(pencil, n, root, "flutter", (pencil.rigid + rank + 1,), omega ** 2, d,
                       path)
    raise IllConditionedError(
        f"the loss of stability of the damped rocket at T = {root:.10g} N could not be "
        f"certified in double precision to a relative accuracy of {levels[-1]:g}: the "
        f"eigenvalues' error bounds exceed their distance to the imaginary axis at T (1 -+ d)")


def _verdicts(pencil: DampedPencil, low: float, high: float, forms: tuple[bool, ...]
              ) -> tuple[DampedSpectrum | None, DampedSpectrum | None, int | None]:
    """A spectrum certified stable at ``low``, one certified unstable at ``high`` with the
    index of its crossing eigenvalue, each from the first of ``forms`` (reciprocal or not)
    that decides it (None where none does)."""
    below = above = None
    crossing = None
    for reciprocal in forms:
        try:
            if below is None:
                here = pencil.spectrum(low, reciprocal=reciprocal)
                below = here if here.stable() else None
            if above is None:
                here = pencil.spectrum(high, reciprocal=reciprocal)
                crossing = here.unstable()
                above = here if crossing is not None else None
        except SpectrumError:
            continue
    return below, above, crossing


def _result(pencil: DampedPencil, n: int, thrust: float, kind: str, modes: tuple[int, ...],
            eigenvalue: float, accuracy: float, path: list[DampedSpectrum]) -> CriticalThrust:
    order = sorted(range(len(path)), key=lambda i: path[i].thrust)
    rigid = np.zeros(2 * pencil.rigid, dtype=complex)
    values = np.array([np.concatenate([rigid, path[i].values]) for i in order])
    thrusts = np.array([path[i].thrust for i in order])
    return CriticalThrust(float(thrust), kind, modes, float(eigenvalue), float(accuracy),
                          thrusts, values, n, damped=True)
