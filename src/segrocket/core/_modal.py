"""Modal form of an undamped linear system (paper Eqs. 1-3; Eq. 34, 35 for the rocket).

The modal form knows its own accuracy (the tolerance design of the numerical notes of
the documentation). A symmetric positive definite M is reduced by its Cholesky factor
(``M = L L^T``, ``A = L^-1 K L^-T``, nonsymmetric under a follower thrust) to a standard
eigenproblem; any other M by ``A = M^-1 K``. The bounds are a posteriori and
component-wise, from the residuals ``r_j = K x_j - lambda_j M x_j`` of the computed
unit right eigenvectors ``x_j`` (``M X`` to twice the working precision by an
error-free splitting, so that its rounding does not hide them) and the left ones
``Y = M^-1 X^-T``:

* eigenvalue i: ``lambda* - lambda_i = y*^T r_i / (y*^T M x_i)`` exactly for the exact
  left eigenvector ``y*``; the bound is ``|y_i^T r_i|`` plus the rounding of ``r_i``
  entry by entry, plus the second-order term of ``y* - y_i`` (below), over
  ``y_i^T M x_i``;
* right eigenvector j: ``x_j* = x_j + sum_i a_ij x_i`` with ``|a_ij| <= T_ij /
  (|lambda_i - lambda_j| |y_i^T M x_i|)``, ``T_ij >= |y_i^T r_j|``; so ``c_kj = C_k x_j``
  moves by at most ``sum_i |c_ki| |a_ij|`` and ``b = (M X)^-1 B`` by ``|a| |b|``, plus
  the defect of ``Y^T M X = I`` and the rounding of the products.

These are ``ModalSystem.eigenvalue_bound``, ``b_bound`` and ``c_bound`` (first order
in the residuals; the scale of each mode cancels in the products ``b_i c_i`` they are
for): screening and chains decide "zero" and "repeated" against them, not against a
fixed relative threshold.

References: N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
SIAM (2002), Ch. 3 (rounding of products, ``gamma_n``); J. H. Wilkinson, *The
Algebraic Eigenvalue Problem*, Oxford (1965), Ch. 2 (first-order perturbation of
eigenpairs); K. Ozaki, T. Ogita, S. Oishi, S. M. Rump, Numer. Algorithms 59 (2012)
95-118 (error-free splitting of matrix products).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.linalg.lapack

from .._display import html_table, indent, name_list, short_array
from .._errors import ArgumentTypeError, DataError, ShapeError, SpectrumError
from .._threads import blas_threads
from .._validation import (
    FloatArray,
    as_finite_matrix,
    check_pencil,
    check_type,
    freeze,
    positive_number,
)
from ..model._numeric import NumericRocket
from ..model._stations import Stations, stations_of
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
    stations : Stations or None
        Where the inputs and outputs sit along the vehicle, for a model of a stack
        (a segmented rocket): names such as ``"alpha@4.5"`` are then accepted
        (see :mod:`segrocket.model._stations`).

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
    stations: Stations | None = None

    def __post_init__(self) -> None:
        for name, like in (("eigenvalue_bound", "eigenvalues"), ("b_bound", "b"),
                           ("c_bound", "c")):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.zeros(np.shape(getattr(self, like))))
        freeze(self, arrays=("eigenvalues", "modes", "b", "c", "eigenvalue_bound", "b_bound",
                             "c_bound"),
               names=("inputs", "outputs", "coordinates"))
        if self.stations is not None:
            check_type("stations", self.stations, Stations,
                       " (from modal_form of a segmented rocket) or None")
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
        sign, w = input_blend(input, self.inputs, self.stations)
        return sign, w, output_blend(output, self.outputs, self.stations)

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


_U = float(np.finfo(float).eps) / 2  # unit roundoff


def _gamma(m: int) -> float:
    """``m u / (1 - m u)``: the rounding bound of an m-term sum of products (Higham, Ch. 3)."""
    return m * _U / (1.0 - m * _U)


def _row_norms(A: FloatArray) -> FloatArray:
    """2-norms of the rows, without overflow of the squares."""
    scale = np.abs(A).max(axis=1, initial=0.0)
    safe = np.where(scale > 0, scale, 1.0)
    return np.asarray(scale * np.linalg.norm(A / safe[:, None], axis=1), dtype=float)


def _is_symmetric(A: FloatArray) -> bool:
    """Symmetric to rounding: ``|A - A^T| <= 4 u max(|A|, |A^T|)`` entrywise."""
    with np.errstate(over="ignore", invalid="ignore"):  # beyond the double range: not
        return bool(np.all(np.abs(A - A.T) <= 4 * _U * np.maximum(np.abs(A), np.abs(A.T))))


def _cholesky(Mf: FloatArray) -> FloatArray | None:
    """The lower Cholesky factor of M if M is symmetric (to rounding) positive definite."""
    if not _is_symmetric(Mf):
        return None
    try:
        return np.asarray(np.linalg.cholesky(Mf / 2 + Mf.T / 2), dtype=float)
    except np.linalg.LinAlgError:
        return None


def _safely_scaled(L: FloatArray, Mf: FloatArray, Kf: FloatArray, Bf: FloatArray,
                   Cf: FloatArray) -> bool:
    """Whether the checks of ``check_pencil`` (singular M, overflow) surely pass.

    From the Cholesky factor: LAPACK's estimate ``rc`` of ``1 / (||M||_1 ||M^-1||_1)``
    (an overestimate by more than 10 is not known in practice) bounds
    ``s_min(M) >= rc ||M||_1 / 10`` and ``s_max(M) <= ||M||_1``; singular means
    ``s_min <= eps s_max`` there. The margins are 10 eps and ten decades.
    """
    norm1 = float(np.abs(Mf).sum(axis=0).max())
    rc, info = scipy.linalg.lapack.dpocon(L, norm1, uplo="L")
    if info != 0 or not rc >= 100 * float(np.finfo(float).eps) or norm1 < 1e-290:
        return False
    s_min = float(rc) * norm1 / 10
    for A, by in ((Kf, s_min), (Bf, s_min), (Cf, 1.0)):
        top = float(np.abs(A).max(initial=0.0))
        if top and np.log10(top) + 0.5 * np.log10(A.size) - np.log10(by) > 296:
            return False
    return True


def _eigenvectors(Mf: FloatArray, Kf: FloatArray, L: FloatArray | None
                  ) -> tuple[npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any]]:
    """``(eigenvalues, X, Y)``: unit right eigenvectors X of ``K x = lambda M x`` and left
    ones ``Y = M^-1 X^-T`` (so ``Y^T M X = I`` up to rounding).

    A symmetric positive definite M (to rounding) is reduced by its Cholesky factor,
    ``M = L L^T``, to the standard problem of ``A = L^-1 K L^-T`` (nonsymmetric under a
    follower thrust): ``X = L^-T Z`` and ``Y = L^-T Z^-T`` up to the column scaling of X.
    Any other M by ``A = M^-1 K``. The bounds of :func:`_bounds` are a posteriori: they
    do not depend on the route.
    """
    try:
        if L is not None:
            S = scipy.linalg.solve_triangular(L, Kf, lower=True, check_finite=False)
            A = scipy.linalg.solve_triangular(L, S.T, lower=True, check_finite=False).T
            vals, Z = scipy.linalg.eig(A, check_finite=False)
            if not np.all(np.isfinite(vals)):
                raise FloatingPointError("overflow")
            X = scipy.linalg.solve_triangular(L, Z, lower=True, trans="T", check_finite=False)
            s = np.linalg.norm(X, axis=0)
            X = X / s
            Zi = np.linalg.inv(Z)
            Y = scipy.linalg.solve_triangular(L, Zi.T * s, lower=True, trans="T",
                                              check_finite=False)
        else:
            A = np.linalg.solve(Mf, Kf)
            vals, X = scipy.linalg.eig(A, check_finite=False)
            if not np.all(np.isfinite(vals)):
                raise FloatingPointError("overflow")
            X = X / np.linalg.norm(X, axis=0)
            Y = np.linalg.solve(Mf.T, np.linalg.inv(X).T)
    except (np.linalg.LinAlgError, ValueError):
        raise SpectrumError("the eigenvectors of K v = lambda M v are not independent to "
                            "working precision (a defective or nearly defective pencil: "
                            "repeated eigenvalues); the system has no modal form") from None
    return vals, X, Y


def _split(A: FloatArray, axis: int, beta: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``A = A1 + A2`` exactly: ``A1`` on the grid ``2^(e - beta)`` of its row (``axis=1``) or
    column (``axis=0``), ``2^e >= max |A|`` there; returns ``A1, A2`` and the grid steps."""
    top = np.abs(A).max(axis=axis, keepdims=True)
    step = np.exp2(np.ceil(np.log2(np.where(top > 0, top, 1.0))) - beta)
    A1 = np.round(A / step) * step
    return A1, A - A1, step


def _accurate_product(M: FloatArray, X: FloatArray
                      ) -> tuple[FloatArray, list[tuple[FloatArray, FloatArray]]]:
    """``M X`` to about twice the working precision: ``(P, terms)`` with ``|M X - P| <=
    sum_k outer(u_k, v_k) + u |P|`` over the rank-one ``terms`` ``(u_k, v_k)``.

    Ozaki's error-free splitting: ``M = M1 + M2`` by rows, ``X = X1 + X2`` by columns,
    with ``M1``, ``X1`` on grids coarse enough (``beta`` bits, ``n 2^(2 beta) <= 2^53``)
    that every partial sum of ``M1 X1`` is exact in floating point (any order, any
    BLAS); ``M1 X2 + M2 X`` is of relative size ``2^-beta`` and its rounding is bounded
    by norms. Where the grids would leave the normal range, the plain product and its
    rounding bound ``gamma_n ||M_i|| ||X_j||`` (Higham, Eq. 3.5).
    """
    n = M.shape[1]
    beta = (53 - int(np.ceil(np.log2(max(n, 2))))) // 2
    M1, M2, sm = _split(M, 1, beta)
    X1, X2, sx = _split(X, 0, beta)
    if float(sm.min()) * float(sx.min()) < 2.0 ** -960:  # the exact part would underflow
        return M @ X, [(_gamma(n) * _row_norms(M), _row_norms(X.T))]
    P = M1 @ X1 + (M1 @ X2 + M2 @ X)  # the first product is exact
    g = _gamma(n + 1)
    return P, [(g * np.abs(M1).sum(axis=1), sx[0] / 2),
               (g * sm[:, 0] / 2, np.abs(X).sum(axis=0))]


def _diagonalise(Mf: FloatArray, Kf: FloatArray, Bf: FloatArray, Cf: FloatArray,
                 rtol: float | None, L: FloatArray | None) -> tuple[FloatArray, ...]:
    """Eigenvalues, unit modes, b, c and their first-order bounds (see the module notes)."""
    n = Mf.shape[0]
    vals, X, Y = _eigenvectors(Mf, Kf, L)
    cplx = np.iscomplexobj(X) or np.iscomplexobj(Y)
    aY = np.abs(Y)
    ny = np.linalg.norm(Y, axis=0)
    KX = Kf @ X
    if cplx:  # only to classify (a complex pair is refused below): plain rounding bounds
        MX: npt.NDArray[Any] = Mf @ X
        terms = [(4 * _gamma(n) * _row_norms(Mf), np.ones(n))]
        lam_c: npt.NDArray[Any] = vals
    else:
        MX, terms = _accurate_product(Mf, X)
        lam_c = vals.real
    # residuals R = K X - M X diag(lambda); dR bounds their rounding, entry by entry
    R = KX - MX * lam_c
    al = np.abs(vals)
    e_mx = sum(np.outer(u, v) for u, v in terms) + _U * np.abs(MX)
    g = (4 if cplx else 1) * _gamma(n)
    gK = g * _row_norms(Kf)
    rest = _gamma(3) * (np.abs(KX) + al * np.abs(MX))
    dR = gK[:, None] + al * e_mx + rest
    # T[i, j] >= |y_i^T r_j| (exact residual of the stored x_j), to first order; the
    # rounding parts through their rank-one factors and Cauchy-Schwarz
    YdR = (np.outer(aY.T @ gK, np.ones(n))
           + sum(np.outer(aY.T @ u, al * v) for u, v in terms)
           + np.outer(ny, _U * np.linalg.norm(al * MX, axis=0)
                      + np.linalg.norm(rest, axis=0) + g * np.linalg.norm(R, axis=0)))
    T = (np.abs(Y.T @ R) + YdR) * (1 + 2 * n * _U)
    G = Y.T @ MX  # Y^T M X = diag(d) + E
    d = np.diagonal(G).copy()
    ad = np.maximum(np.abs(d), np.finfo(float).tiny)
    E = np.abs(G)
    np.fill_diagonal(E, 0.0)
    E += (sum(np.outer(aY.T @ u, v) for u, v in terms)
          + np.outer(ny, (_U + g) * np.linalg.norm(MX, axis=0)))
    # eigenvalues: lambda* - lambda_i = y*^T r_i / y*^T M x_i exactly (y* the exact left
    # eigenvector); y* = y_i + sum_k beta_ki y_k, |beta_ki| <= Bt[k, i] (first order)
    with np.errstate(divide="ignore", invalid="ignore"):
        Bt = (T.T / np.abs(vals[None, :] - vals[:, None]) + E.T) / ad[:, None]
    np.fill_diagonal(Bt, 0.0)
    Bt[~np.isfinite(Bt)] = 0.0  # equal eigenvalues: refused as repeated below
    first = (np.abs(np.einsum("ij,ij->j", Y, R)) + np.einsum("ij,ij->j", aY, dR)
             + g * ny * np.linalg.norm(R, axis=0))
    second = np.einsum("ki,ki->i", Bt, T)
    denominator = ad - np.einsum("ki,ki->i", Bt, E)
    lam_bound = np.where(denominator > 0, (first + second) / np.maximum(
        denominator, np.finfo(float).tiny), np.inf).real
    if rtol is None:
        lam = checked_spectrum(vals, lam_bound, source="modal-form")
    else:
        lam = checked_spectrum(vals, rtol * max(float(np.abs(vals).max()),
                                                float(np.finfo(float).tiny)),
                               source=f"rtol = {rtol:g} relative")
    # every eigenvalue is real and distinct now (a complex pair is refused: flutter, or
    # repeated real parts), so are the eigenvectors
    order = np.argsort(lam)
    lam, lam_bound, d, ad = lam[order], lam_bound[order], d[order].real, ad[order]
    X, Y = np.real(X[:, order]), np.real(Y[:, order])
    T, E = T[np.ix_(order, order)], E[np.ix_(order, order)]
    # sign: last non-zero component positive (the paper's convention)
    big = np.abs(X) > 1e-12 * np.abs(X).max(axis=0)
    last = n - 1 - np.argmax(big[::-1], axis=0)
    flip = np.where(X[last, np.arange(n)] < 0, -1.0, 1.0)
    X, Y = X * flip, Y * flip
    c = Cf @ X
    b = (Y.T @ Bf) / d[:, None]
    # eigenvector errors, first order: x_j* = x_j + sum_i A_ij x_i, |A_ij| <= Ga[i, j]
    with np.errstate(divide="ignore", invalid="ignore"):  # the diagonal is 0
        Ga = T / (np.abs(lam[:, None] - lam[None, :]) * ad[:, None])
    np.fill_diagonal(Ga, 0.0)
    Ga[~np.isfinite(Ga)] = 0.0
    ab = np.abs(b)
    c_bound = np.abs(c) @ Ga + _gamma(n) * _row_norms(Cf)[:, None]
    b_round = _gamma(n) * np.outer(np.linalg.norm(Y, axis=0), _row_norms(Bf.T))
    b_bound = (Ga + E / ad[:, None]) @ ab + b_round / ad[:, None] + 2 * _U * ab
    out = (lam, X, b, c, lam_bound, b_bound, c_bound)
    if not all(np.all(np.isfinite(a)) for a in out):
        raise FloatingPointError("overflow")
    return out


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
        Stiffness matrix; need not be symmetric (follower forces): the
        eigenproblem ``K v = lambda M v`` is reduced by the Cholesky factor
        of a symmetric positive definite ``M`` (else by ``M^-1``) to a
        standard nonsymmetric one.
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
    scipy.linalg.eig : The eigensolver behind it.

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
    stations = None
    if isinstance(M, NumericRocket):
        rocket = M
        stations = stations_of(rocket.description)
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
    L = _cholesky(Mf)
    if L is None or not _safely_scaled(L, Mf, Kf, Bf, Cf):
        check_pencil(Mf, Kf, Bf, Cf)  # singular M, or an overflow (not "singular")
    names_in = (tuple(inputs) if inputs is not None
                else tuple(f"u{j + 1}" for j in range(Bf.shape[1])))
    names_out = (tuple(outputs) if outputs is not None
                 else tuple(f"y{i + 1}" for i in range(Cf.shape[0])))
    if len(names_in) != Bf.shape[1] or len(names_out) != Cf.shape[0]:
        raise ShapeError(f"{len(names_in)} input names for {Bf.shape[1]} columns of B and "
                         f"{len(names_out)} output names for {Cf.shape[0]} rows of C")

    try:
        with np.errstate(over="raise", invalid="raise", divide="ignore", under="ignore"), \
                blas_threads(n):
            lam, V, b, c, lam_bound, b_bound, c_bound = _diagonalise(Mf, Kf, Bf, Cf, rtol, L)
    except FloatingPointError as exc:
        raise DataError(f"modal_form: {exc} while diagonalising: the matrices (largest "
                        f"entries {np.abs(Kf).max():.3g} in K, {np.abs(Mf).max():.3g} in M) "
                        f"reach the limits of double precision; rescale them (e.g. time or "
                        f"length units)") from None
    return ModalSystem(lam, V, b, c, names_in, names_out, coordinates, lam_bound, b_bound,
                       c_bound, stations)
