"""Equivalent mass-spring chains (paper Section 2; Table 2, Eq. 36).

Given ``q'' + Lambda q = b u``, ``y = c^T q`` with distinct eigenvalues
``0 <= lambda_1 < ... < lambda_n`` and ``b_i c_i`` of one sign, find masses,
springs and ``x = P q`` such that ``M x'' + K x = e_1 u``, ``y = x_1``.

The formulas used (with the corrections of the paper's misprints):

* ``S = sum_i b_i c_i``; ``m_1 = 1 / S`` (Eq. 28 prints a square root);
* ``x_{i1} = sign(c_i) sqrt(b_i c_i / S)`` (the sign of x_1 follows c);
* ``a_i = sqrt(b_i / c_i)``, so ``A^-1 b = A c = x_1 / sqrt(m_1)`` (Eq. 26, 27);
* J from the eigenvalues and the weights ``x_{i1}^2`` (Section 2.2);
* free-free (``lambda_1 = 0``): ``sqrt(m)`` spans the null space of J (Eq. 24),
  taken from the eigenvector of J for ``lambda_1`` (not from the unstable
  row-by-row recurrence);
* grounded (``lambda_1 > 0``: spring ``k_0`` from mass 1 to ground, far end
  free): ``K 1 = k_0 e_1`` gives ``J sqrt(m) = (k_0 / sqrt(m_1)) e_1``, hence
  ``sqrt(m) ∝ J^-1 e_1 = U Lambda^-1 x_1`` and
  ``k_0 = 1 / sum_i (b_i c_i / lambda_i)`` (the inverse static compliance);
* ``k_i = e_i sqrt(m_i m_{i+1})`` and ``P = M^-1/2 U A^-1`` (Eq. 29).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._checks import as_finite_vector
from .errors import ShapeError, SignConditionError, SpectrumError
from .jacobi import jacobi_from_spectrum
from .modal import DEFAULT_RTOL, ModalSystem, modal_form
from .numeric_rocket import NumericRocket, parse_signed_name
from .screening import ZERO_RTOL, sign_condition

__all__ = ["EquivalentChain", "equivalent_chain", "rocket_chain"]


@dataclass(frozen=True, eq=False)
class EquivalentChain:
    """A free-free (or grounded) mass-spring chain with force and sensor on mass 1.

    Attributes
    ----------
    eigenvalues : ndarray, shape (n,)
        Ascending.
    masses : ndarray, shape (n,)
    springs : ndarray, shape (n - 1,)
        ``springs[i]`` couples masses i and i + 1 (0-based).
    ground_spring : float
        ``k_0`` from mass 1 to ground; 0 for a free-free chain.
    sign : int
        +1, or -1 when the original input had to be negated (Eq. 31):
        the original input is ``u = sign * f`` for the chain force ``f``.
    d, e : ndarray
        The Jacobi matrix ``J = diag(d) - diag(e, 1) - diag(e, -1)``.
    U : ndarray, shape (n, n)
        Orthogonal eigenvectors of J (column i for ``eigenvalues[i]``), first
        row ``x_1``.
    a : ndarray, shape (n,)
        Diagonal of the scaling ``A`` (Section 2.1).
    P : ndarray, shape (n, n)
        ``x = P q`` for the coordinates named in ``coordinates``.
    P_modal : ndarray, shape (n, n)
        ``M^-1/2 U A^-1``: chain positions from modal coordinates (Eq. 29).
    coordinates : tuple of str
        What ``P`` multiplies: modal ``q1..qn`` or the rocket's physical ones.
    residuals : dict
        ``"spectrum"``: max |eig(M^-1 K) - eigenvalues| / max eigenvalue;
        ``"rows"``: max |m_i d_i - (k_{i-1} + k_i)| / max spring, the
        consistency of ``K = M^1/2 J M^1/2`` with a chain;
        ``"io"``: max |P_modal^-T e_1 - c|, |M P_modal A ... | input/output
        mapping error (``M^1/2 U A^-1 b = e_1`` and ``c^T = e_1^T P_modal``).
    input, output : str
        Names of the pair ("" when built from raw arrays).
    """

    eigenvalues: np.ndarray
    masses: np.ndarray
    springs: np.ndarray
    ground_spring: float
    sign: int
    d: np.ndarray
    e: np.ndarray
    U: np.ndarray
    a: np.ndarray
    P: np.ndarray
    P_modal: np.ndarray
    coordinates: tuple
    residuals: dict
    input: str = ""
    output: str = ""

    @property
    def n(self) -> int:
        return self.masses.shape[0]

    @property
    def J(self) -> np.ndarray:
        """Dense Jacobi matrix, shape (n, n)."""
        return np.diag(self.d) - np.diag(self.e, 1) - np.diag(self.e, -1)

    @property
    def A(self) -> np.ndarray:
        """Dense scaling matrix ``diag(a)``."""
        return np.diag(self.a)

    @property
    def residual(self) -> float:
        """The largest of :attr:`residuals`."""
        return max(self.residuals.values())

    @property
    def grounded(self) -> bool:
        return self.ground_spring > 0

    def mass_matrix(self) -> np.ndarray:
        return np.diag(self.masses)

    def stiffness_matrix(self) -> np.ndarray:
        """Tridiagonal K of Eq. 7 (with ``k_0`` at mass 1 and ``k_n = 0``)."""
        k = np.concatenate([[self.ground_spring], self.springs, [0.0]])
        return np.diag(k[:-1] + k[1:]) - np.diag(self.springs, 1) - np.diag(self.springs, -1)

    def transfer(self, s):
        """``e_1^T (M s^2 + K)^-1 e_1`` at complex frequencies ``s`` (array)."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        M, K = self.mass_matrix(), self.stiffness_matrix()
        e1 = np.zeros(self.n)
        e1[0] = 1.0
        return np.array([np.linalg.solve(M * si**2 + K, e1)[0] for si in s])

    def to_statespace(self):
        """``scipy.signal.StateSpace`` with states ``[x, x']``, input force on mass 1, output x_1."""
        from scipy.signal import StateSpace
        n = self.n
        Minv_K = self.stiffness_matrix() / self.masses[:, None]
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, np.zeros((n, n))]])
        B = np.zeros((2 * n, 1))
        B[n, 0] = 1.0 / self.masses[0]
        C = np.zeros((1, 2 * n))
        C[0, 0] = 1.0
        return StateSpace(A, B, C, np.zeros((1, 1)))

    def ratios(self):
        """``(masses / masses[0], springs / springs[0])``, as discussed in Section 5."""
        return self.masses / self.masses[0], (self.springs / self.springs[0]
                                              if self.springs.size else self.springs)

    def _label(self):
        pair = f"{'-' if self.sign < 0 else ''}{self.input}, {self.output}" if self.input else ""
        kind = "grounded" if self.grounded else "free-free"
        return f"EquivalentChain({pair + '; ' if pair else ''}n={self.n}, {kind})"

    def __repr__(self) -> str:
        with np.printoptions(precision=5, linewidth=100):
            text = (f"{self._label()}\n  masses  = {self.masses}\n  springs = {self.springs}")
            if self.grounded:
                text += f"\n  ground spring k0 = {self.ground_spring:.6g}"
            return text + f"\n  residual = {self.residual:.2e}"

    def _repr_html_(self) -> str:
        cells = "".join(f"<td>m<sub>{i + 1}</sub> = {m:.5g}</td>" for i, m in enumerate(self.masses))
        springs = "".join(f"<td>k<sub>{i + 1}</sub> = {k:.5g}</td>" for i, k in enumerate(self.springs))
        return (f"<p>{self._label()}</p><table><tr>{cells}</tr><tr>{springs}</tr></table>"
                f"<p>residual {self.residual:.2e}</p>")


def equivalent_chain(eigenvalues, b, c, *, method="rkpw", allow_sign_flip=False,
                     rtol=DEFAULT_RTOL, zero_rtol=ZERO_RTOL):
    """Equivalent mass-spring chain of a SISO modal system (Section 2).

    Parameters
    ----------
    eigenvalues : array_like, shape (n,)
        Distinct, non-negative (any order; P keeps the given order of modes).
        ``lambda_min <= rtol * lambda_max`` counts as the rigid mode 0
        (free-free chain); a positive smallest eigenvalue gives a chain
        grounded at mass 1 by a spring ``k_0``.
    b, c : array_like, shape (n,)
        Modal input and output vectors (Eqs. 1-3).
    method : {"rkpw", "lanczos", "dense"}
        Solver of the inverse eigenvalue problem, see
        :func:`jacobi_from_spectrum`.
    allow_sign_flip : bool, default False
        When every ``b_i c_i < 0`` (Eq. 31), negate the input and return
        ``sign = -1`` instead of raising.
    rtol, zero_rtol : float
        Zero/repeated eigenvalue tolerance and zero-product tolerance.

    Returns
    -------
    EquivalentChain

    Raises
    ------
    SignConditionError
        Some ``b_i c_i`` are zero, or their signs differ (names the modes),
        or all are negative and ``allow_sign_flip`` is False.
    SpectrumError
        Negative or repeated eigenvalues.
    ShapeError, ValueError
        Mismatched lengths, non-finite values.

    References
    ----------
    Eqs. 4-31 of the paper; Gladwell, *Inverse Problems in Vibration* (1986).

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import equivalent_chain
    >>> chain = equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0])  # two unit masses, k = 1
    >>> np.round(chain.masses, 12), np.round(chain.springs, 12)
    (array([1., 1.]), array([1.]))
    """
    lam = as_finite_vector("eigenvalues", eigenvalues)
    n = lam.shape[0]
    b = as_finite_vector("b", b)
    c = as_finite_vector("c", c)
    if b.shape[0] != n or c.shape[0] != n:
        raise ShapeError(f"eigenvalues, b and c must have the same length, got {n}, "
                         f"{b.shape[0]} and {c.shape[0]}")
    scale = np.abs(lam).max()
    tol = rtol * scale if scale > 0 else 0.0
    neg = np.flatnonzero(lam < -tol)
    if neg.size:
        raise SpectrumError(f"eigenvalues must be >= 0 (Eq. 10); mode(s) "
                            f"{', '.join(str(i + 1) for i in neg)} have {lam[neg].tolist()}")
    lam = np.where(np.abs(lam) <= tol, 0.0, lam)
    order = np.argsort(lam, kind="stable")
    lam_s, b_s, c_s = lam[order], b[order], c[order]
    dup = np.flatnonzero(np.diff(lam_s) <= tol)
    if dup.size:
        i = int(dup[0])
        raise SpectrumError(f"eigenvalues must be distinct (Eq. 10); {lam_s[i]!r} and "
                            f"{lam_s[i + 1]!r} coincide within rtol = {rtol:g}")

    products = b_s * c_s
    sign, reason, *_ = sign_condition(products, zero_rtol)
    if sign == 0:
        raise SignConditionError(_renumber(reason, order))
    if sign < 0 and not allow_sign_flip:
        raise SignConditionError(
            "every b_i c_i is negative (Eq. 31): the chain exists for the negated input -u; "
            "pass -b (or allow_sign_flip=True) to get it with sign = -1")
    b_s = sign * b_s
    products = sign * products

    total = products.sum()
    m1 = 1.0 / total  # corrected Eq. 28
    x1 = np.sign(c_s) * np.sqrt(products / total)
    a = np.sqrt(b_s / c_s)
    d, e = jacobi_from_spectrum(lam_s, x1**2, method=method)

    vals, U = scipy.linalg.eigh_tridiagonal(d, -e) if n > 1 else (d.copy(), np.ones((1, 1)))
    U = U * np.where(U[0] * x1 < 0, -1.0, 1.0)  # first row must be x_1 (signs follow c)
    free = lam_s[0] == 0.0
    if free:
        root_m = U[:, 0] / U[0, 0] * np.sqrt(m1)
        ground = 0.0
    else:
        v = U @ (x1 / lam_s)  # J^-1 e_1
        ground = 1.0 / np.sum(products / lam_s)
        root_m = v / v[0] * np.sqrt(m1)
    if np.any(root_m <= 0):
        raise SpectrumError("mass reconstruction failed: the null vector of J changes sign "
                            "(the spectral data are too ill-conditioned)")
    masses = root_m**2
    springs = e * root_m[:-1] * root_m[1:]
    P_modal = (U / root_m[:, None]) / a[None, :]

    k_all = np.concatenate([[ground], springs, [0.0]])
    k_scale = max(np.abs(k_all).max(), np.finfo(float).tiny)
    J2_d = (k_all[:-1] + k_all[1:]) / masses
    J2_e = springs / (root_m[:-1] * root_m[1:])
    spec = scipy.linalg.eigvalsh_tridiagonal(J2_d, -J2_e) if n > 1 else J2_d
    lam_scale = max(lam_s[-1], np.finfo(float).tiny)
    e1 = np.zeros(n)
    e1[0] = 1.0
    residuals = {
        "spectrum": float(np.abs(spec - lam_s).max() / lam_scale),
        "rows": float(np.abs(masses * d - (k_all[:-1] + k_all[1:])).max() / k_scale),
        "io": float(max(np.abs(root_m * (U @ (b_s / a)) - e1).max(),
                        np.abs(P_modal[0] - c_s).max() / np.abs(c_s).max())),
    }
    inverse = np.argsort(order)
    return EquivalentChain(
        eigenvalues=lam_s, masses=masses, springs=springs, ground_spring=float(ground),
        sign=int(sign), d=d, e=e, U=U, a=a[inverse], P=P_modal[:, inverse],
        P_modal=P_modal[:, inverse], coordinates=tuple(f"q{i + 1}" for i in range(n)),
        residuals=residuals)


def _renumber(reason, order):
    """Mode numbers in a sorted-order message -> the caller's order (1-based)."""
    if np.all(order == np.arange(order.size)):
        return reason
    return reason + " (mode numbers refer to ascending eigenvalue order)"


def rocket_chain(rocket, input, output, *, method="rkpw", modal=None):
    """Equivalent chain of one actuator/sensor pair of a rocket model (Table 2, Eq. 36).

    Parameters
    ----------
    rocket : NumericRocket or ModalSystem
        The model (``modal_form`` is applied to a NumericRocket).
    input : str
        ``"delta"``, ``"f1"``, ...; a leading ``-`` (``"-f2"``) negates it.
        An input that needs the sign flip of Eq. 31 gets it automatically
        (``chain.sign == -1``).
    output : str
        ``"alpha1"``, ...
    method : str
        Inverse-eigenvalue solver (see :func:`jacobi_from_spectrum`).
    modal : ModalSystem, optional
        Reuse an existing modal form of ``rocket``.

    Returns
    -------
    EquivalentChain
        ``P`` maps the rocket's physical coordinates (``theta, phi1, ...``)
        to chain positions: ``P = M^-1/2 U A^-1 V^-1`` (Eq. 36); its first
        row is the sensor row of C.

    Raises
    ------
    NameLookupError
        Unknown input or output name.
    SignConditionError
        The pair fails Eq. 30/31 (the message names the modes).

    Examples
    --------
    >>> from segrocket import derive, rocket_chain
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> [round(float(m), 5) for m in chain.masses]  # Table 2, first row
    [0.05607, 0.06851, 0.24228]
    """
    if isinstance(rocket, NumericRocket):
        modal = modal if modal is not None else modal_form(rocket)
    elif isinstance(rocket, ModalSystem):
        modal = rocket
    else:
        raise TypeError(f"rocket must be a NumericRocket or ModalSystem, got {type(rocket).__name__}")
    explicit, name = parse_signed_name(input)
    sign0, b, c = modal.pair(input, output)
    try:
        chain = equivalent_chain(modal.eigenvalues, b, c, method=method, allow_sign_flip=True)
    except SignConditionError as exc:
        raise SignConditionError(f"pair ({input}, {output}): {exc}") from None
    P_phys = np.linalg.solve(modal.modes.T, chain.P_modal.T).T  # P_modal V^-1
    sign = explicit * chain.sign
    coords = getattr(rocket, "coordinates", None) or tuple(f"x{i + 1}" for i in range(modal.n_modes))
    return EquivalentChain(
        eigenvalues=chain.eigenvalues, masses=chain.masses, springs=chain.springs,
        ground_spring=chain.ground_spring, sign=sign, d=chain.d, e=chain.e, U=chain.U,
        a=chain.a, P=P_phys, P_modal=chain.P_modal, coordinates=tuple(coords),
        residuals=chain.residuals, input=name, output=output)
