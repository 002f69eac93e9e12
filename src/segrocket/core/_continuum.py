"""The continuum the segmented rocket converges to: a free-free Euler-Bernoulli beam under an
end follower thrust, by finite elements (an independent check of the segment chains).

The beam, of length L, mass per unit length mu(s) and bending stiffness EI(s)
(s measured from the base), is pushed at its base by a thrust T that follows
the tangent there; it accelerates at a = T / M, so the part above s, of mass
M - m(s), is pushed by the axial compression ``C(s) = T (1 - m(s) / M)``
(zero at the free top). Lateral motion w(s, t) (Beal 1965):

    (EI w'')'' + (C w')' + mu w_tt = 0,   w'' = (EI w'')' = 0 at both ends

(at the base the lateral component ``T w'`` of the follower thrust cancels
that of the axial force, so the shear vanishes there too). In weak form,

    int EI w'' v'' - int C w' v' - T w'(0) v(0) + int mu w_tt v = 0,

discretised with cubic Hermite elements (nodal w and w'; consistent mass;
8-point Gauss quadrature per element). The rigid motions (translation, and
the rotation, which the thrust turns into a lateral acceleration) are
eliminated exactly (:func:`segrocket.core._stability.elastic_pencil`), and the
eigenvalues ``lambda = omega^2`` and the critical thrust are computed as for
the chains. The element error of the eigenvalues falls like ``h^4``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import text_table
from .._errors import ParameterError, SpectrumError
from .._validation import FloatArray, freeze, integer, positive_number
from ._stability import CriticalThrust, elastic_pencil, search_critical

__all__ = ["ContinuumBeam", "continuum_beam", "beam_matrices"]

_GAUSS = np.polynomial.legendre.leggauss(8)

#: Published roots beta L of the free-free Euler-Bernoulli beam, cos(bL) cosh(bL) = 1
#: (R. D. Blevins, Formulas for Natural Frequency and Mode Shape, 1979, Table 8-1);
#: omega_i = (beta_i L)^2 sqrt(EI / (mu L^4)).
FREE_FREE_BETA_L = (4.73004074, 7.85320462, 10.9956078, 14.1371655, 17.2787597)
#: Critical (flutter) follower thrust P L^2 / EI of the uniform free-free beam (Beal 1965).
BEAL_FLUTTER = 109.69

Distribution = float | Callable[[FloatArray], Any]


def _values(func: Distribution, s: FloatArray, name: str, unit: str) -> FloatArray:
    if not callable(func):
        return np.full(s.shape, positive_number(name, func, error=ParameterError, unit=unit))
    try:
        out = np.broadcast_to(np.asarray(func(s), dtype=float), s.shape)
    except Exception as exc:
        raise ParameterError(f"{name}(s) failed on an array of positions s [m]: {exc!r}") \
            from exc
    bad = ~np.isfinite(out) | (out <= 0)
    if bad.any():
        raise ParameterError(f"{name}(s) must be positive and finite ({unit}); at s = "
                             f"{s[bad][0]:.6g} m it is {out[bad][0]!r}")
    return np.array(out)


def beam_matrices(length: float, mass: Distribution, EI: Distribution, n_elements: int
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(M, K0, K1, R)``: mass, bending stiffness, stiffness per unit thrust, rigid modes.

    Degrees of freedom ``(w_0, w'_0, w_1, w'_1, ...)`` at ``n_elements + 1``
    equally spaced nodes; ``K(T) = K0 + T K1``. ``mass`` is the total mass
    [kg] of a uniform beam or a function ``mu(s)`` [kg/m]; ``EI`` a number or
    a function of s [N m^2].
    """
    L = positive_number("length", length, error=ParameterError, unit="m")
    ne = int(n_elements)
    ell = L / ne
    x, w = _GAUSS
    xi = (x + 1) / 2                                   # on [0, 1]
    s = (np.arange(ne)[:, None] + xi[None, :]) * ell   # quadrature points, (ne, 8)
    weights = w / 2 * ell
    density = (_values(mass, s, "mass", "kg/m") if callable(mass)
               else np.full(s.shape, positive_number("mass", mass, error=ParameterError,
                                                      unit="kg") / L))
    stiffness = _values(EI, s, "EI", "N m^2")
    # mass below each quadrature point: whole elements below, then the part of its element
    per_element = (density * weights).sum(axis=1)
    below = np.concatenate([[0.0], np.cumsum(per_element)[:-1]])
    if callable(mass):
        sub = (np.arange(ne)[:, None, None] + xi[None, :, None] * xi[None, None, :]) * ell
        partial = (_values(mass, sub, "mass", "kg/m") * (w / 2)[None, None, :]).sum(axis=2)
        partial *= xi[None, :] * ell
    else:
        partial = density * xi[None, :] * ell
    total = float(per_element.sum())
    compression = 1.0 - (below[:, None] + partial) / total   # C(s) / T
    # Hermite cubics on [0, 1] and their derivatives in s
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, ell * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, ell * (-(xi**2) + xi**3)])
    dN = np.array([-6 * xi + 6 * xi**2, ell * (1 - 4 * xi + 3 * xi**2),
                   6 * xi - 6 * xi**2, ell * (-2 * xi + 3 * xi**2)]) / ell
    ddN = np.array([-6 + 12 * xi, ell * (-4 + 6 * xi), 6 - 12 * xi, ell * (-2 + 6 * xi)]) / ell**2
    size = 2 * (ne + 1)
    M, Kb, Kg = (np.zeros((size, size)) for _ in range(3))
    for e in range(ne):
        dofs = slice(2 * e, 2 * e + 4)
        M[dofs, dofs] += np.einsum("iq,jq,q->ij", N, N, density[e] * weights)
        Kb[dofs, dofs] += np.einsum("iq,jq,q->ij", ddN, ddN, stiffness[e] * weights)
        Kg[dofs, dofs] += np.einsum("iq,jq,q->ij", dN, dN, compression[e] * weights)
    follower = np.zeros((size, size))
    follower[0, 1] = 1.0   # T w'(0) v(0)
    nodes = np.arange(ne + 1) * ell
    R = np.zeros((size, 2))
    R[0::2, 0] = 1.0               # translation
    R[0::2, 1], R[1::2, 1] = nodes, 1.0   # rotation
    return M, Kb, -(Kg + follower), R


@dataclass(frozen=True, eq=False)
class ContinuumBeam:
    """Finite-element reference values of the free-free beam under an end follower thrust.

    Made by :func:`continuum_beam`. Every value is Richardson-extrapolated
    from ``n_elements / 2`` and ``n_elements`` cubic elements with their
    theoretical order ``h^4``. The arrays are read-only.

    Attributes
    ----------
    thrust : float
        The thrust [N] of :attr:`eigenvalues`.
    eigenvalues : ndarray, shape (n_modes,)
        The first elastic eigenvalues ``omega^2`` [1/s^2] at :attr:`thrust`.
    free_eigenvalues : ndarray, shape (n_modes,)
        The same without thrust (the free-free beam).
    critical_thrust : float
        The critical thrust [N].
    critical_kind : str
        ``"flutter"`` or ``"divergence"``.
    critical_modes : tuple of int
        The modes involved (elastic modes numbered from 1).
    n_elements : int
    errors : mapping
        Estimated relative errors (the extrapolation's change of the
        finer value, an upper estimate): ``"eigenvalues"``,
        ``"free_eigenvalues"`` (arrays), ``"critical_thrust"`` (float).

    See Also
    --------
    continuum_beam, segrocket.convergence

    Examples
    --------
    >>> from segrocket import continuum_beam
    >>> beam = continuum_beam(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    >>> round(beam.critical_thrust * 30.0**2 / 6e8, 2)  # Beal (1965): P L^2 / EI = 109.69
    109.69
    """

    thrust: float
    eigenvalues: FloatArray
    free_eigenvalues: FloatArray
    critical_thrust: float
    critical_kind: str
    critical_modes: tuple[int, ...]
    n_elements: int
    errors: Any

    def __post_init__(self) -> None:
        errors = {}
        for key, value in dict(self.errors).items():
            if isinstance(value, np.ndarray):
                value = np.array(value, dtype=float)
                value.flags.writeable = False
            errors[key] = value
        object.__setattr__(self, "errors", errors)
        freeze(self, arrays=("eigenvalues", "free_eigenvalues"), names=("critical_modes",),
               mappings=("errors",))

    def __repr__(self) -> str:
        rows = [["elastic mode", "lambda(T) [1/s^2]", "lambda(0) [1/s^2]"]]
        for i, (a, b) in enumerate(zip(self.eigenvalues, self.free_eigenvalues, strict=True)):
            rows.append([str(i + 1), f"{a:.8g}", f"{b:.8g}"])
        return (f"ContinuumBeam({self.n_elements} elements, T = {self.thrust:.6g} N; "
                f"{self.critical_kind} at {self.critical_thrust:.8g} N)\n{text_table(rows)}")

    def _repr_html_(self) -> str:
        from .._display import html_table
        rows: list[list[object]] = [["elastic mode", "λ(T) [1/s²]", "λ(0) [1/s²]"]]
        for i, (a, b) in enumerate(zip(self.eigenvalues, self.free_eigenvalues, strict=True)):
            rows.append([i + 1, f"{a:.8g}", f"{b:.8g}"])
        return html_table(rows, f"ContinuumBeam ({self.n_elements} cubic elements, "
                                f"extrapolated), T = {self.thrust:.6g} N; {self.critical_kind} "
                                f"at {self.critical_thrust:.8g} N (elastic modes "
                                f"{', '.join(map(str, self.critical_modes))})")


def _solve(length: float, mass: Distribution, EI: Distribution, thrust: float, n_modes: int,
           n_elements: int) -> tuple[FloatArray, FloatArray, CriticalThrust]:
    M, K0, K1, R = beam_matrices(length, mass, EI, n_elements)
    pencil = elastic_pencil(M, K0, K1, R)
    at = pencil.eigenvalues(thrust)[:n_modes].real
    free = pencil.eigenvalues(0.0)[:n_modes].real
    # the element matrices' conditioning (~ (L/h)^4) limits the low eigenvalues to about
    # eps (L/h)^4 relative accuracy: certify the critical thrust to 1e-6
    return at, free, search_critical(pencil, M.shape[0], accuracy=1e-6)


def continuum_beam(*, length: float, mass: Distribution, EI: Distribution, thrust: float,
                   n_modes: int = 3, n_elements: int = 32) -> ContinuumBeam:
    """The beam the segment chains converge to, by finite elements (independent reference).

    Parameters
    ----------
    length : float
        Length L [m].
    mass : float or callable
        Total mass M [kg] of a uniform beam, or the mass per unit length
        ``mu(s)`` [kg/m] as a function of the heights s (a numpy array).
    EI : float or callable
        Bending stiffness [N m^2], a number or a function of s.
    thrust : float
        Thrust T >= 0 [N] at which :attr:`ContinuumBeam.eigenvalues` are
        computed.
    n_modes : int, default 3
        Number of elastic eigenvalues reported.
    n_elements : int, default 32
        Cubic Hermite elements (an even number from 4 to 64; the double
        precision conditioning of finer meshes, about ``eps (L/h)^4``, stops
        paying); the run is repeated with half as many and the two are
        extrapolated (order ``h^4``).

    Returns
    -------
    ContinuumBeam

    Raises
    ------
    ParameterError
        Non-positive or non-finite inputs, a distribution that fails.
    SpectrumError
        If the thrust is above the critical thrust (the eigenvalues are then
        not real) or the critical thrust cannot be certified.

    See Also
    --------
    segrocket.convergence, segrocket.critical_thrust

    References
    ----------
    T. R. Beal, "Dynamic stability of a flexible missile under constant and
    pulsating thrusts", AIAA J. 3 (1965) 486-494; R. D. Blevins, "Formulas
    for Natural Frequency and Mode Shape" (1979), Table 8-1 (free-free
    beam: ``(beta L)^2 = 22.373, 61.673, 120.903``).

    Examples
    --------
    >>> from segrocket import continuum_beam
    >>> beam = continuum_beam(length=1.0, mass=1.0, EI=1.0, thrust=0.0)
    >>> [round(float(x) ** 0.5, 4) for x in beam.free_eigenvalues]  # (beta L)^2
    [22.3733, 61.6728, 120.9034]
    """
    T = positive_number("thrust", thrust, error=ParameterError, allow_zero=True, unit="N")
    n_modes = integer("n_modes", n_modes, low=1, error=ParameterError)
    n_elements = integer("n_elements", n_elements, low=4, high=64, error=ParameterError,
                         rule="an even number")
    if n_elements % 2:
        raise ParameterError(f"n_elements must be an even integer in 4..64, got {n_elements}")
    fine = _solve(length, mass, EI, T, int(n_modes), int(n_elements))
    coarse = _solve(length, mass, EI, T, int(n_modes), int(n_elements) // 2)
    if fine[2].thrust <= T:
        raise SpectrumError(f"thrust {T:.6g} N is above the beam's critical thrust "
                            f"{fine[2].thrust:.6g} N ({fine[2].kind}): no real eigenvalues")

    def extrapolate(a: Any, b: Any) -> tuple[Any, Any]:
        value = b + (b - a) / 15.0   # h^4: (2^4 - 1)
        return value, np.abs(value - b) / np.abs(value)

    at, err_at = extrapolate(coarse[0], fine[0])
    free, err_free = extrapolate(coarse[1], fine[1])
    crit, err_crit = extrapolate(coarse[2].thrust, fine[2].thrust)
    modes = tuple(m - 2 for m in fine[2].modes)
    return ContinuumBeam(T, at, free, float(crit), fine[2].kind, modes, int(n_elements),
                         {"eigenvalues": err_at, "free_eigenvalues": err_free,
                          "critical_thrust": float(err_crit)})
