"""The one check of a spectrum shared by the modal form and the chain reconstruction.

Tolerance design (see also :mod:`segrocket.core._modal` and the numerical notes of
the documentation): every decision "zero", "real", "non-negative" or "repeated" is taken
against an *absolute bound per eigenvalue*:

* for data the user gives (:func:`~segrocket.equivalent_chain` on arrays) the
  bound is 0 unless the user passes one: a rigid mode is an eigenvalue given as
  exactly 0, repeated means exactly equal, negative means below 0;
* for data a computation produced (:func:`~segrocket.modal_form`) the bound is
  that computation's first-order error bound (backward error of the
  eigensolver times the eigenvalue's condition number), carried in
  ``ModalSystem.eigenvalue_bound``.

Messages give the values and the bounds they were compared with, never "0"
for a number that is not 0.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._errors import SpectrumError
from .._validation import FloatArray

__all__ = ["checked_spectrum", "DEFAULT_RTOL"]

#: A fixed relative tolerance for the ``rtol`` overrides: ``modal_form(...,
#: rtol=DEFAULT_RTOL)`` judges eigenvalues by ``rtol * max |eigenvalue|`` instead of
#: their error bounds.
DEFAULT_RTOL = 1e-8


def checked_spectrum(values: npt.ArrayLike, bound: npt.ArrayLike, *,
                     source: str = "given") -> FloatArray:
    """Real, non-negative, distinct eigenvalues (given order kept), or a :class:`SpectrumError`.

    ``bound`` (scalar or per value, absolute, >= 0): imaginary parts and
    negative real parts within it are round-off and dropped, values within it
    of zero become exactly 0 (rigid modes), and two values whose distance is
    at most the sum of their bounds (or that are equal) are repeated.
    ``source`` names where the bound comes from in messages.
    """
    vals = np.asarray(values)
    tol = np.broadcast_to(np.asarray(bound, dtype=float), vals.shape).copy()
    complex_ = (np.flatnonzero(np.abs(vals.imag) > tol) if np.iscomplexobj(vals)
                else np.zeros(0, dtype=int))
    if complex_.size:
        listed = ", ".join(f"{vals[i]:.6g} (bound {tol[i]:.2g})" for i in complex_)
        raise SpectrumError(
            f"eigenvalues {listed} are complex: flutter (a dynamic instability of the follower "
            f"thrust; imaginary parts beyond their {source} accuracy bounds); the system has "
            f"no real modal form and no equivalent mass-spring chain")
    lam = np.array(vals.real, dtype=float)
    negative = np.flatnonzero(lam < -tol)
    if negative.size:
        listed = ", ".join(f"{lam[i]:.6g}" for i in negative)
        modes = ", ".join(str(i + 1) for i in negative)
        bounds = "" if not np.any(tol[negative]) else (
            f" (beyond the {source} accuracy bound "
            f"{', '.join(f'{tol[i]:.2g}' for i in negative)})")
        raise SpectrumError(
            f"eigenvalue(s) {listed} (mode(s) {modes}) are negative{bounds}: a mass-spring "
            f"chain needs eigenvalues >= 0 (Eq. 10); for a rocket this is divergence, a static "
            f"instability (e.g. thrust too high for the joint stiffness)")
    lam[np.abs(lam) <= tol] = 0.0
    order = np.argsort(lam, kind="stable")
    srt, tsrt = lam[order], tol[order]
    gaps = np.diff(srt)
    close = np.flatnonzero(gaps <= tsrt[:-1] + tsrt[1:])
    if close.size:
        i = int(close[0])
        a, b = int(order[i]), int(order[i + 1])
        if gaps[i] == 0:
            detail = "equal" if srt[i] != 0 else "both 0: two rigid modes"
        else:
            detail = (f"they differ by {gaps[i]:.3g}, within the sum "
                      f"{tsrt[i] + tsrt[i + 1]:.3g} of their {source} accuracy bounds")
        raise SpectrumError(
            f"eigenvalues {srt[i]:.10g} and {srt[i + 1]:.10g} (modes {min(a, b) + 1} and "
            f"{max(a, b) + 1}) are repeated ({detail}): Eq. 10 needs distinct eigenvalues for "
            f"a unique chain")
    return lam
