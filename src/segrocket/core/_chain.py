"""Equivalent mass-spring chains (paper Section 2; Table 2, Eq. 36).

Given ``q'' + Lambda q = b u``, ``y = c^T q`` with distinct eigenvalues
``0 <= lambda_1 < ... < lambda_n`` and ``b_i c_i`` of one sign, find masses,
springs and ``x = P q`` such that ``M x'' + K x = e_1 u``, ``y = x_1``.

The formulas used (with the corrections of the paper's misprints):

* ``S = sum_i b_i c_i``; ``m_1 = 1 / S`` (Eq. 28 prints a square root);
* ``x_{i1} = sign(c_i) sqrt(b_i c_i / S)`` (the sign of x_1 follows c);
* ``a_i = sqrt(b_i / c_i)``, so ``A^-1 b = A c = x_1 / sqrt(m_1)`` (Eq. 26, 27);
* J from the eigenvalues and the weights ``x_{i1}^2`` (Section 2.2);
* masses and springs by products of co-diagonal ratios of J and of its dual
  ``G G^T`` (:mod:`segrocket.core._qd`): free-free (``lambda_1 = 0``; ``sqrt(m)``
  spans the null space of J, Eq. 24) or grounded (``lambda_1 > 0``: spring
  ``k_0 = 1 / sum_i (b_i c_i / lambda_i)`` from mass 1 to ground, far end
  free) -- never the row-by-row recurrence or the null vector, which lose
  the digits of weak springs;
* ``P = M^-1/2 U A^-1`` (Eq. 29) with U the eigenvectors of the chain's J.

Every chain is checked a posteriori (:mod:`segrocket.core._certify`, which
states what the default check and the full certificate, ``certify=True``,
guarantee): the Jacobi matrix of the data and the chain's own Jacobi matrix
must reproduce the eigenvalues and weights, else
:class:`~segrocket.IllConditionedError`; the sensitivity of the chain to the
data is measured by solving again with the data perturbed by 2**-30 relative
(``condition``), and ``error_bound = 8 n eps condition`` bounds the relative
error of the masses and springs (all in doubles; the round trips against
mpmath references stay within it). The solves and checks:
:func:`segrocket.core._qd.certified_chain`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._display import html_table, short_array
from .._errors import DataError, IllConditionedError, ShapeError, SignConditionError
from .._validation import (
    FloatArray,
    FrozenDict,
    as_finite_vector,
    check_bool,
    check_choice,
    check_products,
    freeze,
    positive_number,
)
from ._certify import jacobi_norm
from ._jacobi import JACOBI_METHODS
from ._qd import certified_chain
from ._screening import sign_condition
from ._spectrum import checked_spectrum
from ._weights import blend_spec

__all__ = ["EquivalentChain", "equivalent_chain"]


@dataclass(frozen=True, eq=False)
class EquivalentChain:
    """A free-free (or grounded) mass-spring chain with force and sensor on mass 1.

    Made by :func:`equivalent_chain` and :func:`rocket_chain`. The arrays are
    read-only.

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
    d, e : ndarray, shapes (n,), (n - 1,)
        The Jacobi matrix ``J = diag(d) - diag(e, 1) - diag(e, -1)``.
    U : ndarray, shape (n, n)
        Orthogonal eigenvectors of J (column i for ``eigenvalues[i]``), first
        row ``x_1``.
    a : ndarray, shape (n,)
        Diagonal of the scaling ``A`` (Section 2.1), in the caller's order of
        modes.
    P : ndarray, shape (n, N)
        ``x = P q`` for the N coordinates named in :attr:`coordinates` (``N = n``
        unless the chain was built on some of the modes only, see
        :func:`rocket_chain`'s ``modes``).
    coordinates : tuple of str
        What ``P`` multiplies: modal ``q1..qn`` (from :func:`equivalent_chain`)
        or the rocket's physical ones (from :func:`rocket_chain`).
    modes : ndarray, shape (N, n), or None
        The mode shapes V of the chain's modes when :attr:`coordinates` are physical
        (``P = P_modal`` times the rows of ``V^-1`` of those modes), ``None`` when they
        are modal.
    residuals : mapping
        ``"spectrum"``: ``max |eig(M^-1 K) - eigenvalues| / max eigenvalue``;
        ``"weights"``: ``max |log w_chain - log w|`` over the modes checked
        (the chain's squared first eigenvector components at the given
        eigenvalues against ``w_i = b_i c_i / sum_j b_j c_j``; every mode
        with ``certify=True`` or up to 32 modes, else the sample of the
        default check);
        ``"rows"``: ``max |J_chain - J| / ||J||``, the agreement of the chain's
        Jacobi matrix with the one reconstructed from the data;
        ``"io"``: the input/output mapping error (``M^1/2 U A^-1 b = e_1``
        and ``c^T = e_1^T P_modal``).
    condition : float
        Measured relative sensitivity of the masses and springs to relative
        perturbations of the data (eigenvalues and ``b_i c_i``), the same at
        both levels of the check.
    error_bound : float
        ``8 n eps condition``: the stated relative accuracy of the masses
        and springs (``eps = 2**-53``).
    input, output : str
        Names of the pair ("" when built from raw arrays); for a blend its
        label, e.g. ``"delta=1,f3=-0.2"`` (the normalised weights).
    input_weights, output_weights : mapping of str to float
        The normalised blend of inputs and outputs (``{"delta": 1.0}`` for a
        single pair; empty when built from raw arrays): the rocket is driven
        by ``sign * f * w_k`` on each input ``k`` for the chain force ``f``,
        and the sensor reads ``sum_i v_i alpha_i``.
    stations : mapping of str to float or None
        Station [m] along the vehicle of every weighted input and output (None for one
        without, e.g. the engine), when the model has stations
        (:mod:`segrocket.model._stations`); empty otherwise. :func:`rocket_plant` moves
        the pair by these to another model of the vehicle.
    length : float
        The vehicle's length [m] when it has stations, else NaN.

    See Also
    --------
    equivalent_chain, rocket_chain, wbc

    Examples
    --------
    >>> from segrocket import equivalent_chain
    >>> chain = equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0])
    >>> chain.n, chain.grounded, [round(float(k), 12) for k in chain.springs]
    (2, False, [1.0])
    """

    eigenvalues: FloatArray
    masses: FloatArray
    springs: FloatArray
    ground_spring: float
    sign: int
    d: FloatArray
    e: FloatArray
    U: FloatArray
    a: FloatArray
    P: FloatArray
    coordinates: tuple[str, ...]
    residuals: Mapping[str, float]
    input: str = ""
    output: str = ""
    modes: FloatArray | None = None
    condition: float = float("nan")
    error_bound: float = float("nan")
    input_weights: Mapping[str, float] = field(default_factory=FrozenDict)
    output_weights: Mapping[str, float] = field(default_factory=FrozenDict)
    stations: Mapping[str, float | None] = field(default_factory=FrozenDict)
    length: float = float("nan")

    def __post_init__(self) -> None:
        freeze(self, arrays=("eigenvalues", "masses", "springs", "d", "e", "U", "a", "P", "modes"),
               names=("coordinates",),
               mappings=("residuals", "input_weights", "output_weights", "stations"))

    @property
    def signed_input(self) -> str:
        """The input with the sign of Eq. 31 applied: ``"-f2"``, ``"delta=-1,f3=0.2"``."""
        return blend_spec(self.input_weights, self.sign) if self.input_weights else ""

    @property
    def n(self) -> int:
        """Number of masses."""
        return int(self.masses.shape[0])

    @property
    def J(self) -> FloatArray:
        """Dense Jacobi matrix, shape (n, n)."""
        return np.diag(self.d) - np.diag(self.e, 1) - np.diag(self.e, -1)

    @property
    def P_modal(self) -> FloatArray:
        """``M^-1/2 U A^-1``: chain positions from the chain's modal coordinates (Eq. 29),
        shape (n, n)."""
        return self.P if self.modes is None else self.P @ self.modes

    @property
    def residual(self) -> float:
        """The largest of :attr:`residuals`."""
        return max(self.residuals.values())

    @property
    def grounded(self) -> bool:
        """Whether mass 1 is tied to ground by ``k_0 > 0`` (smallest eigenvalue > 0)."""
        return self.ground_spring > 0

    def mass_matrix(self) -> FloatArray:
        """Diagonal M of Eq. 7, shape (n, n)."""
        return np.diag(self.masses)

    def stiffness_matrix(self) -> FloatArray:
        """Tridiagonal K of Eq. 7 (with ``k_0`` at mass 1 and ``k_n = 0``), shape (n, n)."""
        k = np.concatenate([[self.ground_spring], self.springs, [0.0]])
        return np.asarray(np.diag(k[:-1] + k[1:]) - np.diag(self.springs, 1)
                          - np.diag(self.springs, -1), dtype=float)

    def transfer(self, s: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """``e_1^T (M s^2 + K)^-1 e_1`` at complex frequencies ``s`` (array, shape (n_s,))."""
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        M, K = self.mass_matrix(), self.stiffness_matrix()
        e1 = np.zeros(self.n)
        e1[0] = 1.0
        return np.array([np.linalg.solve(M * si**2 + K, e1)[0] for si in s_arr])

    def _first_order(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(A, B, C, D)``: states ``[x, x']``, force on mass 1, every position."""
        from .._control import second_order
        e1 = np.zeros((self.n, 1))
        e1[0, 0] = 1.0 / self.masses[0]
        return second_order(self.stiffness_matrix() / self.masses[:, None], e1, np.eye(self.n))

    def to_statespace(self) -> Any:
        """``scipy.signal.StateSpace``: states ``[x, x']``, input force on mass 1, output x_1."""
        from scipy.signal import StateSpace
        A, B, C, D = self._first_order()
        return StateSpace(A, B, C[:1], D[:1])

    def to_control(self) -> Any:
        """The chain as a named ``control.StateSpace`` (python-control).

        ``M x'' + K x = e_1 f0`` with states ``x1..xn, x1_dot..xn_dot``, the input
        ``f0`` (the force on mass 1, i.e. ``sign`` times the rocket input) and
        every position ``x1..xn`` as outputs (``x1`` is the sensor); system
        name ``"chain"``. With :meth:`segrocket.WBCController.to_control`,
        :func:`control.interconnect` closes the WBC loop by these names.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.WBCController.to_control, segrocket.ClosedLoop.to_control

        Examples
        --------
        >>> from segrocket import equivalent_chain
        >>> sys = equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0]).to_control()
        >>> sys.input_labels, sys.output_labels, sys.nstates
        (['f0'], ['x1', 'x2'], 4)
        """
        from .._control import statespace, velocity_names
        names = tuple(f"x{i + 1}" for i in range(self.n))
        return statespace(*self._first_order(), inputs=("f0",), outputs=names,
                          states=velocity_names(names), name="chain")

    @property
    def units(self) -> tuple[str, str]:
        """``(mass unit, spring unit)`` of a rocket pair's chain, ``("", "")`` if unknown.

        The chain is ``M x'' + K x = e_1 u`` with ``x_1`` the sensor output
        [rad] and ``u`` the input (``delta`` [rad] or ``f_i`` [N]): masses are
        in ``[u] s^2 / rad`` (``s^2`` or ``N s^2/rad``), springs in ``[u] / rad``
        (``rad/rad`` or ``N/rad``).
        """
        units = {_INPUT_UNITS.get(name.rstrip("0123456789"), "") for name in self.input_weights}
        unit = units.pop() if len(units) == 1 else ""
        if not unit or not all(y.startswith("alpha") for y in self.output_weights):
            return "", ""
        return (("s^2", "rad/rad") if unit == "rad" else (f"{unit} s^2/rad", f"{unit}/rad"))

    def ratios(self) -> tuple[FloatArray, FloatArray]:
        """``(masses / masses[0], springs / springs[0])``, as discussed in Section 5."""
        return self.masses / self.masses[0], (self.springs / self.springs[0]
                                              if self.springs.size else self.springs)

    def _label(self) -> str:
        pair = f"{self.signed_input}, {self.output}" if self.input else ""
        kind = "grounded" if self.grounded else "free-free"
        return f"EquivalentChain({pair + '; ' if pair else ''}n={self.n}, {kind})"

    def __repr__(self) -> str:
        mass_unit, spring_unit = self.units
        text = (f"{self._label()}\n  masses  = {short_array(self.masses)} {mass_unit}".rstrip()
                + f"\n  springs = {short_array(self.springs)} {spring_unit}".rstrip())
        if self.grounded:
            text += f"\n  ground spring k0 = {self.ground_spring:.6g} {spring_unit}".rstrip()
        return text + f"\n  residual = {self.residual:.2e}"

    def _repr_html_(self) -> str:
        mass_unit, spring_unit = self.units
        rows: list[list[object]] = [
            ["i", f"mass m_i [{mass_unit or 'force s²/position'}]",
             f"spring k_i to mass i + 1 [{spring_unit or 'force/position'}]"]]
        limit = 40
        for i, m in enumerate(self.masses[:limit]):
            k = f"{self.springs[i]:.5g}" if i < self.springs.size else ""
            rows.append([i + 1, f"{m:.5g}", k])
        more = f" (first {limit} of {self.n} masses shown)" if self.n > limit else ""
        ground = f", k0 = {self.ground_spring:.5g} {spring_unit}".rstrip() if self.grounded else ""
        return html_table(rows, f"{self._label()}{ground}; residual {self.residual:.2e}, "
                                f"estimated relative error {self.error_bound:.1e}{more}")


#: Units of the rocket inputs, by name without the segment number.
_INPUT_UNITS = {"delta": "rad", "f": "N"}


def equivalent_chain(eigenvalues: npt.ArrayLike, b: npt.ArrayLike, c: npt.ArrayLike, *,
                     method: str = "rkpw", allow_sign_flip: bool = False,
                     rtol: float = 0.0, zero_rtol: float = 0.0,
                     eigenvalue_bound: npt.ArrayLike | None = None,
                     product_bound: npt.ArrayLike | None = None,
                     max_error: float = 1e-6, certify: bool = False) -> EquivalentChain:
    """Equivalent mass-spring chain of a SISO modal system (Section 2).

    Decisions on the data are exact unless bounds are given: a rigid mode is an eigenvalue given
    as 0, "repeated" means equal, a product ``b_i c_i`` is zero only when it
    is 0. :func:`rocket_chain` passes the accuracy bounds of the modal form.

    Parameters
    ----------
    eigenvalues : array_like, shape (n,)
        Distinct, non-negative (any order; P keeps the given order of modes).
        An eigenvalue 0 (or within its bound of 0) is the rigid mode
        (free-free chain); a positive smallest eigenvalue gives a chain
        grounded at mass 1 by a spring ``k_0``.
    b, c : array_like, shape (n,)
        Modal input and output vectors (Eqs. 1-3).
    method : {"rkpw", "lanczos", "dense"}, default "rkpw"
        Solver of the inverse eigenvalue problem, see
        :func:`jacobi_from_spectrum`.
    allow_sign_flip : bool, default False
        When every ``b_i c_i < 0`` (Eq. 31), negate the input and return
        ``sign = -1`` instead of raising.
    rtol : float, default 0
        Adds ``rtol * max eigenvalue`` to every eigenvalue's bound (an
        override: eigenvalues that close to 0 become 0, that close to each
        other are repeated).
    zero_rtol : float, default 0
        Adds ``zero_rtol * max |b_j c_j|`` to every product's bound (an
        override).
    eigenvalue_bound : array_like, shape (n,), optional
        Absolute accuracy of each eigenvalue (e.g.
        :attr:`ModalSystem.eigenvalue_bound`); default 0, exact data.
    product_bound : array_like, shape (n,), optional
        Absolute accuracy of each ``b_i c_i`` (e.g.
        :meth:`ModalSystem.product_bound`); default 0, exact data.
    max_error : float, default 1e-6
        Refuse (:class:`IllConditionedError`) a chain whose estimated relative
        error (:attr:`EquivalentChain.error_bound`) is larger.
    certify : bool, default False
        The full certificate (every weight of the data's, the dual and the
        chain's own Jacobi matrix) instead of the default check; the levels:
        :mod:`segrocket.core._certify`.

    Returns
    -------
    EquivalentChain
        ``P`` maps the modal coordinates ``q1..qn`` to chain positions.

    Raises
    ------
    SignConditionError
        Some ``b_i c_i`` are zero (within their bounds), or their signs
        differ (names the modes), or all are negative and
        ``allow_sign_flip`` is False.
    SpectrumError
        Negative or repeated eigenvalues (within their bounds).
    IllConditionedError
        The chain does not reproduce the data within the bounds of its
        check, or its estimated error exceeds ``max_error`` (the message
        gives the measured residual or condition and the bound).
    ShapeError, DataError
        Mismatched lengths, non-finite values, bad tolerances, or products
        ``b_i c_i`` (or their sum's inverse, the first mass) outside the double
        range.

    See Also
    --------
    rocket_chain, jacobi_from_spectrum, wbc

    References
    ----------
    Eqs. 4-31 of the paper; G. M. L. Gladwell, *Inverse Problems in
    Vibration*, Nijhoff (1986); W. B. Gragg and W. J. Harrod, Numer. Math. 44
    (1984) 317-335.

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
    bv = as_finite_vector("b", b)
    cv = as_finite_vector("c", c)
    if bv.shape[0] != n or cv.shape[0] != n:
        raise ShapeError(f"eigenvalues, b and c must have the same length, got {n}, "
                         f"{bv.shape[0]} and {cv.shape[0]}")
    method = check_choice("method", method, JACOBI_METHODS)
    allow_sign_flip = check_bool("allow_sign_flip", allow_sign_flip)
    certify = check_bool("certify", certify)
    rtol = positive_number("rtol", rtol, allow_zero=True)
    zero_rtol = positive_number("zero_rtol", zero_rtol, allow_zero=True)
    max_error = positive_number("max_error", max_error)
    check_products(bv, cv, eigenvalues=lam)  # overflow/underflow to 0, not "b_i c_i = 0"
    lam_bound = _bound("eigenvalue_bound", eigenvalue_bound, n) + rtol * float(np.abs(lam).max())
    products = bv * cv
    lost = np.flatnonzero((np.abs(products) < np.finfo(float).tiny) & (bv != 0) & (cv != 0))
    if lost.size:
        i = int(lost[0])
        raise IllConditionedError(
            f"equivalent_chain: b_i c_i of mode {i + 1} (b = {bv[i]:.3g}, c = {cv[i]:.3g}) is "
            f"below the normal double range ({products[i]:.3g}): its weight cannot be "
            f"represented, so neither can the chain")
    prod_bound = (_bound("product_bound", product_bound, n)
                  + zero_rtol * float(np.abs(products).max()))
    source = ("modal-form" if product_bound is not None
              else f"zero_rtol = {zero_rtol:g} relative" if zero_rtol else "given")
    lam = checked_spectrum(lam, lam_bound,
                           source="modal-form" if eigenvalue_bound is not None else "given")
    order = np.argsort(lam, kind="stable")
    lam_s, b_s, c_s = lam[order], bv[order], cv[order]
    products, prod_bound = products[order], prod_bound[order]

    sign, reason, *_ = sign_condition(products, prod_bound, source=source)
    if sign == 0:
        raise SignConditionError(_renumber(reason, order))
    if sign < 0 and not allow_sign_flip:
        raise SignConditionError(
            "every b_i c_i is negative (Eq. 31): the chain exists for the negated input -u; "
            "pass -b (or allow_sign_flip=True) to get it with sign = -1")
    b_s = sign * b_s
    products = sign * products

    total = float(products.sum())
    w = products / total
    x1 = np.sign(c_s) * np.sqrt(w)
    a = np.sqrt(b_s / c_s)
    chain = certified_chain(lam_s, w, 1.0 / total, method, max_error,  # m1: Eq. 28
                            certify=certify)
    masses, springs, ground, d, e, d2, e2, scale = chain[:8]
    vals, U = (scipy.linalg.eigh_tridiagonal(d2, -e2) if n > 1
               else (d2.copy(), np.ones((1, 1))))
    U = U * np.where(U[0] * x1 < 0, -1.0, 1.0)  # first row must be x_1 (signs follow c)
    root_m = np.sqrt(masses)
    P_modal = (U / root_m[:, None]) / a[None, :]
    residuals = _residuals(lam_s / scale, b_s, c_s, a, d / scale, e / scale, d2, e2, vals, U,
                           root_m, P_modal, chain.check)
    inverse = np.argsort(order)
    return EquivalentChain(
        eigenvalues=lam_s, masses=masses, springs=springs, ground_spring=float(ground),
        sign=int(sign), d=d, e=e, U=U, a=a[inverse], P=P_modal[:, inverse],
        coordinates=tuple(f"q{i + 1}" for i in range(n)), residuals=residuals,
        condition=chain.condition, error_bound=chain.error_bound)


def _bound(name: str, value: npt.ArrayLike | None, n: int) -> FloatArray:
    if value is None:
        return np.zeros(n)
    arr = as_finite_vector(name, np.broadcast_to(np.asarray(value, dtype=float), (n,)))
    if np.any(arr < 0):
        raise DataError(f"{name} must be >= 0, got {arr.tolist()}")
    return arr


def _residuals(x: FloatArray, b: FloatArray, c: FloatArray, a: FloatArray, d: FloatArray,
               e: FloatArray, d2: FloatArray, e2: FloatArray, vals: FloatArray, U: FloatArray,
               root_m: FloatArray, P_modal: FloatArray,
               checks: Mapping[str, tuple[float, float, int]]) -> dict[str, float]:
    """A posteriori residuals of a chain (see :attr:`EquivalentChain.residuals`), scaled data.

    ``vals, U``: the eigenvalues and eigenvectors of the chain's own J (LAPACK);
    ``checks``: :func:`~segrocket.core._certify.jacobi_check` of that J against the
    data (no entry error).
    """
    n = x.shape[0]
    norm = jacobi_norm(d2, e2)
    e1 = np.zeros(n)
    e1[0] = 1.0
    return {
        "spectrum": float(np.abs(vals - x).max()) / max(float(np.abs(x).max()),
                                                        float(np.finfo(float).tiny)),
        "weights": checks["weights"][0],
        "rows": float(max(np.abs(d2 - d).max(), np.abs(e2 - e).max() if n > 1 else 0.0)
                      / norm),
        "io": float(max(np.abs(root_m * (U @ (b / a)) - e1).max(),
                        np.abs(P_modal[0] - c).max() / np.abs(c).max())),
    }


def _renumber(reason: str, order: npt.NDArray[np.intp]) -> str:
    """Mode numbers in a sorted-order message -> say they refer to ascending order."""
    if np.all(order == np.arange(order.size)):
        return reason
    return reason + " (mode numbers refer to ascending eigenvalue order)"
