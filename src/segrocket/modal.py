"""Modal form of an undamped linear system (paper Eqs. 1-3; Eq. 34, 35 for the rocket)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._checks import as_finite_matrix
from .errors import NameLookupError, ShapeError, SpectrumError
from .numeric_rocket import NumericRocket, parse_signed_name

__all__ = ["ModalSystem", "modal_form", "DEFAULT_RTOL"]

#: Default relative tolerance (relative to the largest |eigenvalue|) below which an
#: imaginary part or a negative real part is treated as round-off, an eigenvalue as
#: zero (rigid-body mode), and two eigenvalues as equal.
DEFAULT_RTOL = 1e-8


@dataclass(frozen=True, eq=False)
class ModalSystem:
    """``q'' + diag(eigenvalues) q = b u``, ``y = c q`` (paper Eqs. 1-3, MIMO).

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
    """

    eigenvalues: np.ndarray
    modes: np.ndarray
    b: np.ndarray
    c: np.ndarray
    inputs: tuple
    outputs: tuple

    @property
    def n_modes(self) -> int:
        return self.eigenvalues.shape[0]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies sqrt(lambda) / (2 pi) in Hz."""
        return np.sqrt(self.eigenvalues) / (2 * np.pi)

    def pair(self, input, output):
        """``(sign, b_column, c_row)`` for names such as ``"-f2"`` and ``"alpha2"``."""
        sign, name = parse_signed_name(input)
        j = _index(name, self.inputs, "input")
        i = _index(output, self.outputs, "output")
        return sign, sign * self.b[:, j], self.c[i, :]

    def to_statespace(self):
        """``scipy.signal.StateSpace`` with states ``[q, q']`` and every input and output."""
        from scipy.signal import StateSpace
        n = self.n_modes
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(self.eigenvalues), np.zeros((n, n))]])
        Bs = np.vstack([np.zeros_like(self.b), self.b])
        Cs = np.hstack([self.c, np.zeros_like(self.c)])
        return StateSpace(A, Bs, Cs, np.zeros((Cs.shape[0], Bs.shape[1])))

    def __repr__(self) -> str:
        with np.printoptions(precision=4, linewidth=100):
            return (f"ModalSystem(n={self.n_modes}, inputs={list(self.inputs)}, "
                    f"outputs={list(self.outputs)})\n  eigenvalues = {self.eigenvalues}\n"
                    f"  b =\n{_indent(np.array2string(self.b))}\n"
                    f"  c =\n{_indent(np.array2string(self.c))}")

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{name}</th>" for name in self.inputs)
        rows = "".join(
            f"<tr><td>{i + 1}</td><td>{lam:.6g}</td>" + "".join(f"<td>{v:.4g}</td>" for v in self.b[i])
            + "</tr>" for i, lam in enumerate(self.eigenvalues))
        return (f"<p>ModalSystem, {self.n_modes} modes (rows of b)</p><table><tr><th>mode</th>"
                f"<th>&lambda;</th>{head}</tr>{rows}</table>")


def _indent(text, pad="    "):
    return "\n".join(pad + line for line in text.splitlines())


def _index(name, names, kind):
    if name in names:
        return names.index(name)
    raise NameLookupError(f"unknown {kind} {name!r}; the {kind}s are {', '.join(names)}")


def modal_form(M, K=None, B=None, C=None, *, inputs=None, outputs=None, rtol=DEFAULT_RTOL):
    """Diagonalise ``M q'' + K q = B u``, ``y = C q`` to the modal form of Eqs. 1-3.

    Parameters
    ----------
    M : array_like, shape (n, n), or NumericRocket
        Mass matrix (invertible). A :class:`NumericRocket` may be passed
        alone; its matrices and names are used.
    K : array_like, shape (n, n)
        Stiffness matrix; need not be symmetric (follower forces), so the
        general eigenproblem ``K v = lambda M v`` is solved.
    B : array_like, shape (n, p)
    C : array_like, shape (r, n)
    inputs, outputs : sequence of str, optional
        Names (default ``u1..up``, ``y1..yr``).
    rtol : float, default 1e-8
        Relative to the largest |eigenvalue|: imaginary parts and negative
        parts up to ``rtol`` are round-off (dropped), eigenvalues within it
        of zero are set to 0, and eigenvalues closer than it are "repeated".

    Returns
    -------
    ModalSystem

    Raises
    ------
    SpectrumError
        A complex pair (flutter: the follower thrust feeds energy into an
        oscillation), a negative eigenvalue (divergence: e.g. thrust above
        the buckling load), or repeated eigenvalues; the message names them.
    ShapeError, ValueError
        Mismatched shapes or non-finite entries.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import modal_form
    >>> sys = modal_form(np.eye(2), np.array([[1.0, -1.0], [-1.0, 1.0]]),
    ...                  np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]))
    >>> sys.eigenvalues
    array([0., 2.])
    """
    if isinstance(M, NumericRocket):
        rocket = M
        M, K, B, C = rocket.M, rocket.K, rocket.B, rocket.C
        inputs, outputs = rocket.inputs, rocket.outputs
    if K is None or B is None or C is None:
        raise TypeError("modal_form needs M, K, B and C (or a NumericRocket)")
    M = as_finite_matrix("M", M)
    n = M.shape[0]
    if M.shape != (n, n):
        raise ShapeError(f"M must be square, got shape {M.shape}")
    K = as_finite_matrix("K", K, (n, n))
    B = as_finite_matrix("B", np.reshape(B, (-1, 1)) if np.ndim(B) == 1 else B, (n, None))
    C = as_finite_matrix("C", np.reshape(C, (1, -1)) if np.ndim(C) == 1 else C, (None, n))
    inputs = tuple(inputs) if inputs is not None else tuple(f"u{j + 1}" for j in range(B.shape[1]))
    outputs = tuple(outputs) if outputs is not None else tuple(f"y{i + 1}" for i in range(C.shape[0]))
    if len(inputs) != B.shape[1] or len(outputs) != C.shape[0]:
        raise ShapeError(f"{len(inputs)} input names for {B.shape[1]} columns of B and "
                         f"{len(outputs)} output names for {C.shape[0]} rows of C")
    if not (rtol > 0 and np.isfinite(rtol)):
        raise ValueError(f"rtol must be a positive finite number, got {rtol!r}")

    vals, vecs = scipy.linalg.eig(K, M)
    if not np.all(np.isfinite(vals)):
        raise SpectrumError("the mass matrix is singular: some eigenvalues are infinite")
    lam = _check_spectrum(vals, rtol)
    order = np.argsort(lam)
    lam = lam[order]
    V = np.real(vecs[:, order])
    V /= np.linalg.norm(V, axis=0)
    for j in range(n):  # sign: last non-zero component positive (the paper's convention)
        col = V[:, j]
        nz = np.flatnonzero(np.abs(col) > 1e-12 * np.abs(col).max())
        if col[nz[-1]] < 0:
            V[:, j] = -col
    b = np.linalg.solve(M @ V, B)
    c = C @ V
    return ModalSystem(lam, V, b, c, inputs, outputs)


def _check_spectrum(vals, rtol):
    scale = max(np.abs(vals).max(), np.finfo(float).tiny)
    tol = rtol * scale
    complex_ = np.flatnonzero(np.abs(vals.imag) > tol)
    if complex_.size:
        listed = ", ".join(f"{vals[i]:.6g}" for i in complex_)
        raise SpectrumError(
            f"eigenvalues {listed} are complex: flutter (a dynamic instability of the follower "
            f"thrust); the system has no real modal form and no equivalent mass-spring chain")
    lam = vals.real.copy()
    negative = np.flatnonzero(lam < -tol)
    if negative.size:
        listed = ", ".join(f"{lam[i]:.6g}" for i in negative)
        raise SpectrumError(
            f"eigenvalue(s) {listed} are negative: divergence (static instability, e.g. thrust "
            f"too high for the joint stiffness); a mass-spring chain needs eigenvalues >= 0")
    lam[np.abs(lam) <= tol] = 0.0
    srt = np.sort(lam)
    close = np.flatnonzero(np.diff(srt) <= tol)
    if close.size:
        i = int(close[0])
        raise SpectrumError(
            f"eigenvalues {srt[i]:.6g} and {srt[i + 1]:.6g} are repeated (within rtol = {rtol:g} "
            f"of the largest): Eq. 10 needs distinct eigenvalues for a unique chain")
    return lam
