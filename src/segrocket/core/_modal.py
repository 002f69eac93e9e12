"""Modal form of an undamped linear system (paper Eqs. 1-3; Eq. 34, 35 for the rocket).

The modal form knows its own accuracy (the tolerance design of the numerical
notes of the documentation). The QZ algorithm returns eigenpairs that are exact for
``(K + E, M + F)`` with ``||E|| <= c n eps ||K||``, ``||F|| <= c n eps ||M||``;
to first order this moves

* eigenvalue i by at most ``eta_i kappa_i`` with ``eta_i = 8 n eps (||K|| +
  |lambda_i| ||M||)`` (Frobenius norms) and the condition number ``kappa_i =
  ||y_i|| ||x_i|| / |y_i^H M x_i|`` (left and right eigenvectors);
* the right eigenvector ``x_i`` by ``sum_j x_j (y_j^H E_i x_i) / ((lambda_i -
  lambda_j) y_j^H M x_j)``, so ``c_ki = C_k x_i`` by at most ``eta_i sum_(j != i)
  |c_kj| kappa'_j / |lambda_i - lambda_j|`` (``kappa'_j = ||y_j|| /
  |y_j^H M x_j|`` for unit ``x_j``), and likewise ``b_i``;

plus the rounding of the products ``C V`` and ``(M V)^-1 B``. These bounds are
``ModalSystem.eigenvalue_bound``, ``b_bound`` and ``c_bound``: screening and
chains decide "zero" and "repeated" against them, not against a fixed
relative threshold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from .._display import html_table, indent, name_list, short_array
from .._errors import ArgumentTypeError, DataError, ShapeError, SpectrumError
from .._validation import (
    FloatArray,
    as_finite_matrix,
    check_pencil,
    freeze,
    positive_number,
)
from ..model._numeric import NumericRocket
from ._spectrum import DEFAULT_RTOL, checked_spectrum
from ._weights import Blend, BlendSpec, blended_pair, input_blend, output_blend

__all__ = ["ModalSystem", "modal_form", "DEFAULT_RTOL"]


@dataclass(frozen=True, eq=False)
class ModalSystem:
    """``q'' + diag(eigenvalues) q = b u``, ``y = c q`` (paper Eqs. 1-3, MIMO).

    Made by :func:`modal_form`. The arrays are read-only.

    Attributes
    ----------
    eigenvalues : ndarray, shape (n,)
        Ascending, real, distinct, non-negative (exact zeros for rigid modes).
    modes : ndarray, shape (n, n)
        V: columns are the mode shapes in physical coordinates, unit 2-norm,
        the last non-zero component positive (the paper's signs).
    b : ndarray, shape (n, n_inputs)
        ``V^-1 M^-1 B``.
    c : ndarray, shape (n_outputs, n)
        ``C V``.
    inputs, outputs : tuple of str
        Names of the columns of ``b`` and the rows of ``c``.
    coordinates : tuple of str
        Names of the physical coordinates the mode shapes are written in.
    eigenvalue_bound : ndarray, shape (n,)
        Absolute first-order error bound of each eigenvalue (zeros, i.e.
        exact data, when not given).
    b_bound, c_bound : ndarray, shapes of ``b`` and ``c``
        Absolute first-order error bounds of the entries of ``b`` and ``c``
        (zeros when not given).

    See Also
    --------
    modal_form, screen, rocket_chain

    Examples
    --------
    >>> from segrocket import derive, modal_form
    >>> modal = modal_form(derive(3).numeric())
    >>> [round(float(v), 4) for v in modal.eigenvalues]  # Eq. 34: 0, 674/11, 5244/17
    [0.0, 61.2727, 308.4706]
    >>> sign, b, c = modal.pair("-f2", "alpha2")
    >>> sign, b.shape, c.shape
    (-1, (3,), (3,))
    """

    eigenvalues: FloatArray
    modes: FloatArray
    b: FloatArray
    c: FloatArray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    coordinates: tuple[str, ...] = ()
    eigenvalue_bound: FloatArray | None = None
    b_bound: FloatArray | None = None
    c_bound: FloatArray | None = None

    def __post_init__(self) -> None:
        for name, like in (("eigenvalue_bound", "eigenvalues"), ("b_bound", "b"),
                           ("c_bound", "c")):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.zeros(np.shape(getattr(self, like))))
        freeze(self, arrays=("eigenvalues", "modes", "b", "c", "eigenvalue_bound", "b_bound",
                             "c_bound"),
               names=("inputs", "outputs", "coordinates"))
        if not self.coordinates:
            object.__setattr__(self, "coordinates",
                               tuple(f"x{i + 1}" for i in range(self.n_modes)))

    @property
    def n_modes(self) -> int:
        """Number of modes n."""
        return int(self.eigenvalues.shape[0])

    def pair(self, input: BlendSpec, output: BlendSpec) -> tuple[int, FloatArray, FloatArray]:
        """The SISO system of one actuator/sensor pair, or of a blend.

        Parameters
        ----------
        input : str or mapping of str to float
            An input name; a leading ``-`` (``"-f2"``) negates it. A blend
            ``{"delta": 1.0, "f3": -0.2}`` (or ``"delta=1,f3=-0.2"``) drives
            several inputs with fixed weights, normalised so that the
            largest is ``+1`` (see :mod:`segrocket.core._weights`).
        output : str or mapping of str to float
            An output name, or a blend of outputs (weights normalised to sum 1).

        Returns
        -------
        sign : int
            -1 if the input was written with a leading ``-`` (or the blend's
            largest weight is negative), else +1.
        b : ndarray, shape (n,)
            ``sign`` times ``b w`` (the input's column of :attr:`b` for a name).
        c : ndarray, shape (n,)
            ``v c`` (the output's row of :attr:`c` for a name).

        Raises
        ------
        NameLookupError
            Unknown input or output name.
        DataError
            A malformed blend (see :func:`segrocket.rocket_chain`).
        """
        sign, w, v = self.blends(input, output)
        return sign, sign * (self.b @ w.vector), np.asarray(v.vector @ self.c)

    def blends(self, input: BlendSpec, output: BlendSpec) -> tuple[int, Blend, Blend]:
        """``(sign, input blend, output blend)``: the normalised weights of a pair.

        Parameters
        ----------
        input, output : str or mapping of str to float
            As for :meth:`pair`.

        Returns
        -------
        sign : int
            The explicit sign of the input (see :meth:`pair`).
        input, output : Blend
            ``.weights`` (the normalised non-zero weights), ``.vector`` (over
            :attr:`inputs` or :attr:`outputs`) and ``.label``.

        Raises
        ------
        NameLookupError, DataError
            As for :meth:`pair`.
        """
        sign, w = input_blend(input, self.inputs)
        return sign, w, output_blend(output, self.outputs)

    def blend_bound(self, input: Blend, output: Blend) -> FloatArray:
        """Absolute error bound of the products ``b_i c_i`` of a blended pair, per mode.

        Parameters
        ----------
        input, output : Blend
            From :meth:`blends`.

        Returns
        -------
        ndarray, shape (n,)
            The bounds of :meth:`product_bound` carried through the weights,
            plus the rounding of the weighted sums.
        """
        return blended_pair(self.b, self.c, np.asarray(self.b_bound), np.asarray(self.c_bound),
                            input.vector, output.vector)[2]

    def product_bound(self, input: int, output: int) -> FloatArray:
        """Absolute error bound of the products ``b_i c_i`` of one pair, per mode.

        Parameters
        ----------
        input : int
            Index of the input (column of :attr:`b`).
        output : int
            Index of the output (row of :attr:`c`).

        Returns
        -------
        ndarray, shape (n,)
            ``|b| c_bound + b_bound |c| + b_bound c_bound`` (first order, plus
            the product of the bounds); zeros for exact data.
        """
        b, c = self.b[:, input], self.c[output, :]
        bb, cb = np.asarray(self.b_bound)[:, input], np.asarray(self.c_bound)[output, :]
        return np.asarray(np.abs(b) * cb + bb * np.abs(c) + bb * cb, dtype=float)

    def _first_order(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        from .._control import second_order
        return second_order(np.diag(self.eigenvalues), self.b, self.c)

    def to_statespace(self) -> Any:
        """``scipy.signal.StateSpace`` with states ``[q, q']`` and every input and output."""
        from scipy.signal import StateSpace
        return StateSpace(*self._first_order())

    def to_control(self) -> Any:
        """The modal form as a named ``control.StateSpace`` (python-control).

        States ``[q, q']`` named ``q1..qn, q1_dot..qn_dot`` (modal coordinates,
        mode i has eigenvalue ``eigenvalues[i]``), ``A = [[0, I], [-diag(lambda),
        0]]``, ``B = [0; b]``, ``C = [c, 0]``; inputs and outputs named as
        :attr:`inputs` and :attr:`outputs`; system name ``"modal"``.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.NumericRocket.to_control, to_statespace

        Examples
        --------
        >>> from segrocket import derive, modal_form
        >>> sys = modal_form(derive(3).numeric()).to_control()
        >>> sys.state_labels[:3], sys.output_labels
        (['q1', 'q2', 'q3'], ['alpha1', 'alpha2', 'alpha3'])
        """
        from .._control import statespace, velocity_names
        names = tuple(f"q{i + 1}" for i in range(self.n_modes))
        return statespace(*self._first_order(), inputs=self.inputs, outputs=self.outputs,
                          states=velocity_names(names), name="modal")

    def __repr__(self) -> str:
        return (f"ModalSystem(n={self.n_modes}, inputs={name_list(self.inputs)}, "
                f"outputs={name_list(self.outputs)})\n"
                f"  eigenvalues [1/s^2] = {short_array(self.eigenvalues, 4)}\n"
                f"  b =\n{indent(short_array(self.b, 4))}\n"
                f"  c =\n{indent(short_array(self.c, 4))}")

    def _repr_html_(self) -> str:
        limit = 12  # modes, inputs and outputs shown
        inputs, outputs = self.inputs[:limit], self.outputs[:limit]
        rows: list[list[object]] = [["mode", "λ [1/s²]", "ω [rad/s]", "f [Hz]",
                                     *(f"b[{u}]" for u in inputs),
                                     *(f"c[{y}]" for y in outputs)]]
        for i, lam in enumerate(self.eigenvalues[:limit]):
            omega = float(np.sqrt(lam))
            rows.append([i + 1, f"{lam:.6g}", f"{omega:.4g}", f"{omega / (2 * np.pi):.4g}",
                         *(f"{v:.4g}" for v in self.b[i, :limit]),
                         *(f"{v:.4g}" for v in self.c[:limit, i])])
        shown = (f" (first {limit} modes, inputs and outputs shown)"
                 if max(self.n_modes, len(self.inputs), len(self.outputs)) > limit else "")
        return html_table(rows, f"ModalSystem, {self.n_modes} modes: q'' + Λ q = b u, "
                                f"y = c q{shown}")


def _scaled_norm(A: FloatArray) -> float:
    """Frobenius norm without overflow of the squares (entries up to the double range)."""
    scale = float(np.abs(A).max()) if A.size else 0.0
    return 0.0 if scale == 0 else scale * float(np.linalg.norm(A / scale))


def _diagonalise(Mf: FloatArray, Kf: FloatArray, Bf: FloatArray, Cf: FloatArray,
                 rtol: float | None) -> tuple[FloatArray, ...]:
    """Eigenvalues, unit modes, b, c and their first-order bounds (see modal_form)."""
    n = Mf.shape[0]
    vals, left, vecs = scipy.linalg.eig(Kf, Mf, left=True, right=True)
    if not np.all(np.isfinite(vals)):
        raise SpectrumError("the mass matrix is singular: some eigenvalues are infinite")
    eps = float(np.finfo(float).eps) / 2
    norm_k, norm_m = _scaled_norm(Kf), _scaled_norm(Mf)
    x = vecs / np.linalg.norm(vecs, axis=0)
    ym = np.abs(np.einsum("ij,ik->j", left.conj(), Mf @ x))  # |y_i^H M x_i|
    kappa1 = np.linalg.norm(left, axis=0) / np.maximum(ym, np.finfo(float).tiny)  # kappa'_i
    eta = 8.0 * n * eps * (norm_k + np.abs(vals) * norm_m)
    lam_bound = eta * kappa1
    if rtol is None:
        lam = checked_spectrum(vals, lam_bound, source="modal-form")
    else:
        lam = checked_spectrum(vals, rtol * max(float(np.abs(vals).max()),
                                                float(np.finfo(float).tiny)),
                               source=f"rtol = {rtol:g} relative")
    order = np.argsort(lam)
    lam, lam_bound, eta, kappa1 = lam[order], lam_bound[order], eta[order], kappa1[order]
    V = np.real(x[:, order])
    V /= np.linalg.norm(V, axis=0)
    for j in range(n):  # sign: last non-zero component positive (the paper's convention)
        col = V[:, j]
        nz = np.flatnonzero(np.abs(col) > 1e-12 * np.abs(col).max())
        if col[nz[-1]] < 0:
            V[:, j] = -col
    MV = Mf @ V
    b = np.linalg.solve(MV, Bf)
    c = Cf @ V
    # first-order bounds (module notes): G_ij = eta_i / |lambda_i - lambda_j|, i != j
    with np.errstate(divide="ignore", invalid="ignore"):  # the diagonal (and 0/0) is 0
        G = eta[:, None] / np.abs(lam[:, None] - lam[None, :])
    np.fill_diagonal(G, 0.0)
    G[~np.isfinite(G)] = 0.0
    W = np.linalg.inv(MV)
    c_bound = (np.abs(c) * kappa1[None, :]) @ G.T + n * eps * (np.abs(Cf) @ np.abs(V))
    b_bound = (kappa1[:, None] * (G @ np.abs(b))
               + n * eps * (np.abs(b) + np.abs(W) @ np.abs(Bf)))
    return lam, V, b, c, lam_bound, b_bound, c_bound


def modal_form(M: NumericRocket | npt.ArrayLike, K: npt.ArrayLike | None = None,
               B: npt.ArrayLike | None = None, C: npt.ArrayLike | None = None, *,
               inputs: tuple[str, ...] | list[str] | None = None,
               outputs: tuple[str, ...] | list[str] | None = None,
               rtol: float | None = None) -> ModalSystem:
    r"""Diagonalise ``M q'' + K q = B u``, ``y = C q`` to the modal form of Eqs. 1-3.

    Parameters
    ----------
    M : array_like, shape (n, n), or NumericRocket
        Mass matrix (invertible). A :class:`NumericRocket` may be passed
        alone; its matrices and names are used.
    K : array_like, shape (n, n)
        Stiffness matrix; need not be symmetric (follower forces), so the
        general eigenproblem ``K v = lambda M v`` is solved.
    B : array_like, shape (n, p) or (n,)
        Input matrix.
    C : array_like, shape (r, n) or (n,)
        Output matrix.
    inputs, outputs : sequence of str, optional
        Names (default ``u1..up``, ``y1..yr``).
    rtol : float, optional
        By default every eigenvalue is judged against its own error bound
        (:attr:`ModalSystem.eigenvalue_bound`, see the module notes):
        imaginary parts and negative parts within it are round-off
        (dropped), an eigenvalue within it of zero is set to 0 (a rigid
        mode), and two eigenvalues closer than the sum of their bounds are
        "repeated". A number overrides the bounds with the fixed rule
        ``rtol * max |eigenvalue|`` (e.g. ``DEFAULT_RTOL = 1e-8``).

    Returns
    -------
    ModalSystem

    Raises
    ------
    SpectrumError
        A complex pair (flutter: the follower thrust feeds energy into an
        oscillation), a negative eigenvalue (divergence: e.g. thrust above
        the buckling load), repeated eigenvalues, or a mass matrix singular
        to working precision; the message names them.
    ShapeError, DataError
        Mismatched shapes or non-finite entries, or magnitudes whose eigenvalues
        or modal inputs overflow the double range (e.g. ``K`` near 1e308 with
        ``M`` near 1).
    ArgumentTypeError
        Missing matrices, or arrays that are not real numbers.

    See Also
    --------
    screen, equivalent_chain, rocket_chain
    scipy.linalg.eig : The generalised eigensolver (QZ) behind it.

    Notes
    -----
    With the eigenvectors :math:`V` of :math:`K v = \lambda M v` (unit 2-norm,
    the last non-zero component positive), the modal coordinates
    :math:`\xi = V^{-1} q` decouple:

    .. math::

        \ddot\xi_i + \lambda_i \xi_i = b_i^{\mathsf T} u, \qquad
        y = \sum_i c_i \xi_i,

    with :math:`b = (M V)^{-1} B` (row :math:`i` is mode :math:`i`) and
    :math:`c = C V` (column :math:`i` is mode :math:`i`). Each eigenvalue
    :math:`\lambda_i = \omega_i^2` carries the error bound
    :math:`\eta_i \kappa_i` of the module notes, and every entry of ``b`` and
    ``c`` its first-order perturbation bound.

    References
    ----------
    Eqs. 1-3 and 34-35 of the paper.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import modal_form
    >>> sys = modal_form(np.eye(2), np.array([[1.0, -1.0], [-1.0, 1.0]]),
    ...                  np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]))
    >>> sys.eigenvalues
    array([0., 2.])
    """
    coordinates: tuple[str, ...] = ()
    if isinstance(M, NumericRocket):
        rocket = M
        M, K, B, C = rocket.M, rocket.K, rocket.B, rocket.C
        inputs, outputs, coordinates = rocket.inputs, rocket.outputs, rocket.coordinates
    if K is None or B is None or C is None:
        raise ArgumentTypeError("modal_form needs M, K, B and C, or a NumericRocket alone; "
                                f"got M of type {type(M).__name__} and "
                                f"{sum(x is None for x in (K, B, C))} of K, B, C missing")
    if rtol is not None:
        rtol = positive_number("rtol", rtol)
    Mf = as_finite_matrix("M", M)
    n = Mf.shape[0]
    if Mf.shape != (n, n) or n == 0:
        raise ShapeError(f"M must be square and non-empty, got shape {Mf.shape}")
    Kf = as_finite_matrix("K", K, (n, n))
    Bf = as_finite_matrix("B", np.reshape(B, (-1, 1)) if np.ndim(B) == 1 else B, (n, None))
    Cf = as_finite_matrix("C", np.reshape(C, (1, -1)) if np.ndim(C) == 1 else C, (None, n))
    check_pencil(Mf, Kf, Bf, Cf)  # singular M, or an overflow (not reported as "singular")
    names_in = (tuple(inputs) if inputs is not None
                else tuple(f"u{j + 1}" for j in range(Bf.shape[1])))
    names_out = (tuple(outputs) if outputs is not None
                 else tuple(f"y{i + 1}" for i in range(Cf.shape[0])))
    if len(names_in) != Bf.shape[1] or len(names_out) != Cf.shape[0]:
        raise ShapeError(f"{len(names_in)} input names for {Bf.shape[1]} columns of B and "
                         f"{len(names_out)} output names for {Cf.shape[0]} rows of C")

    try:
        with np.errstate(over="raise", invalid="raise", divide="ignore", under="ignore"):
            lam, V, b, c, lam_bound, b_bound, c_bound = _diagonalise(Mf, Kf, Bf, Cf, rtol)
    except FloatingPointError as exc:
        raise DataError(f"modal_form: {exc} while diagonalising: the matrices (largest "
                        f"entries {np.abs(Kf).max():.3g} in K, {np.abs(Mf).max():.3g} in M) "
                        f"reach the limits of double precision; rescale them (e.g. time or "
                        f"length units)") from None
    return ModalSystem(lam, V, b, c, names_in, names_out, coordinates, lam_bound, b_bound,
                       c_bound)
