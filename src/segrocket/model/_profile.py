"""Piecewise profiles along the vehicle, integrated exactly (no SymPy).

A launcher's mass per unit length and bending stiffness are stepped at the
stage joints and roughly linear in between. :func:`piecewise` describes such
a distribution by its stations and values; :class:`Profile` integrates it in
closed form over any interval (the mass, its first and second moments, and
the flexibility ``integral of ds / EI``), so that a segment boundary or a
step inside a segment costs no accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import ParameterError
from .._validation import FloatArray, check_choice, freeze

__all__ = ["Profile", "piecewise", "PROFILE_KINDS"]

#: The kinds of :func:`piecewise` profile: values at the stations, or one per interval.
PROFILE_KINDS = ("linear", "constant")


@dataclass(frozen=True, eq=False)
class Profile:
    """A distribution along the vehicle, linear between stations, with steps.

    Made by :func:`piecewise`; accepted by :func:`segrocket.beam_parameters`
    wherever a distribution is (``mass``, ``EI``) and integrated exactly there.
    Calling it, ``profile(s)``, evaluates it (at a step, the value above it).
    The arrays are read-only.

    Attributes
    ----------
    stations : ndarray, shape (m,)
        The stations [m from the base], non-decreasing (a station given twice
        is a step of the linear kind).
    values : ndarray, shape (m,) or (m - 1,)
        The values at the stations (``"linear"``) or on the intervals between
        them (``"constant"``), in the unit of the distribution.
    kind : str
        ``"linear"`` or ``"constant"``.

    See Also
    --------
    piecewise, segrocket.beam_parameters

    Examples
    --------
    >>> from segrocket import piecewise
    >>> mu = piecewise([0.0, 10.0, 10.0, 20.0], [500.0, 300.0, 200.0, 200.0])
    >>> float(mu.integral(0.0, 20.0))  # 10 m averaging 400 kg/m, 10 m of 200 kg/m
    6000.0
    >>> mu([5.0, 10.0]).tolist()  # at the step: the value above it
    [400.0, 200.0]
    """

    stations: FloatArray
    values: FloatArray
    kind: str
    # The pieces of positive width: [lo, hi] with the values f_lo, f_hi at their ends.
    _lo: FloatArray = field(init=False, repr=False)
    _hi: FloatArray = field(init=False, repr=False)
    _f_lo: FloatArray = field(init=False, repr=False)
    _f_hi: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        freeze(self, arrays=("stations", "values"))
        s, v = self.stations, self.values
        if self.kind == "constant":
            lo, hi, f_lo, f_hi = s[:-1], s[1:], v, v
        else:
            wide = s[1:] > s[:-1]
            lo, hi, f_lo, f_hi = s[:-1][wide], s[1:][wide], v[:-1][wide], v[1:][wide]
        for name, arr in (("_lo", lo), ("_hi", hi), ("_f_lo", f_lo), ("_f_hi", f_hi)):
            object.__setattr__(self, name, np.array(arr, dtype=float))
        freeze(self, arrays=("_lo", "_hi", "_f_lo", "_f_hi"))

    @property
    def start(self) -> float:
        """The first station [m]."""
        return float(self.stations[0])

    @property
    def end(self) -> float:
        """The last station [m]."""
        return float(self.stations[-1])

    def __call__(self, s: npt.ArrayLike) -> FloatArray:
        """The profile at the heights ``s`` [m] (an array of any shape), the value above a
        step at its station; a :class:`ParameterError` outside [start, end]."""
        x = np.asarray(s, dtype=float)
        outside = ~((x >= self.start) & (x <= self.end))
        if outside.any():
            raise ParameterError(f"the profile is defined on [{self.start:g}, {self.end:g}] m; "
                                 f"got s = {float(x[outside].flat[0])!r}")
        k = np.clip(np.searchsorted(self._lo, x, side="right") - 1, 0, self._lo.size - 1)
        t = (x - self._lo[k]) / (self._hi[k] - self._lo[k])
        return np.asarray(self._f_lo[k] * (1 - t) + self._f_hi[k] * t, dtype=float)

    def _pieces(self, a: npt.ArrayLike, b: npt.ArrayLike
                ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Every piece clipped to every interval: ``(lo, hi, f_lo, f_hi)`` of shape
        ``(intervals, pieces)``; a piece outside an interval has zero width."""
        a2 = np.asarray(a, dtype=float).reshape(-1)[:, None]
        b2 = np.asarray(b, dtype=float).reshape(-1)[:, None]
        if np.any(a2 < self.start) or np.any(b2 > self.end) or np.any(b2 < a2):
            raise ParameterError(f"the intervals [a, b] must satisfy {self.start:g} <= a <= b "
                                 f"<= {self.end:g} m (the profile's stations)")
        lo = np.clip(self._lo[None, :], a2, b2)
        hi = np.clip(self._hi[None, :], a2, b2)
        width = self._hi - self._lo
        # a piece outside the interval has zero width: clipping t keeps its values finite
        t_lo = np.clip((lo - self._lo) / width, 0.0, 1.0)
        t_hi = np.clip((hi - self._lo) / width, 0.0, 1.0)
        f_lo = self._f_lo * (1 - t_lo) + self._f_hi * t_lo
        f_hi = self._f_lo * (1 - t_hi) + self._f_hi * t_hi
        return lo, hi, f_lo, f_hi

    def moments(self, a: npt.ArrayLike, b: npt.ArrayLike, about: npt.ArrayLike
                ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The integrals of ``f``, ``f (s - c)`` and ``f (s - c)^2`` over each interval.

        Parameters
        ----------
        a, b : array_like
            The interval ends [m], ``start <= a <= b <= end`` (broadcast
            together with ``about``).
        about : array_like
            The point ``c`` [m] the moments are taken about.

        Returns
        -------
        tuple of ndarray
            ``(integral f, integral f (s - c), integral f (s - c)^2)``, each of
            the broadcast shape of the arguments (numpy scalars for scalars).

        Notes
        -----
        On a piece of width w, mid-point p and values ``f = f_p + g (s - p)``
        (``f_p`` the mean of its end values, g the slope), with ``d = p - c``:
        ``integral f = f_p w``, ``integral f (s - c) = f_p d w + g w^3 / 12``
        and ``integral f (s - c)^2 = f_p (w^3 / 12 + d^2 w) + g d w^3 / 6``
        (the odd powers of ``s - p`` integrate to zero); a sum of such terms,
        exact up to rounding.
        """
        a, b, c = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, about)))
        shape = a.shape
        lo, hi, f_lo, f_hi = self._pieces(a, b)
        c = c.reshape(-1)[:, None]
        w = hi - lo
        mean = (f_lo + f_hi) / 2
        slope_w3 = (f_hi - f_lo) * w**2   # g w^3
        d = (lo + hi) / 2 - c
        zeroth = (mean * w).sum(axis=1)
        first = (mean * d * w + slope_w3 / 12).sum(axis=1)
        second = (mean * (w**3 / 12 + d**2 * w) + slope_w3 * d / 6).sum(axis=1)
        return zeroth.reshape(shape)[()], first.reshape(shape)[()], second.reshape(shape)[()]

    def integral(self, a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
        """The integral of the profile over each interval ``[a, b]`` [m] (exact).

        Parameters
        ----------
        a, b : array_like
            The ends of the intervals [m], broadcast together.
        """
        return self.moments(a, b, 0.0)[0]

    def reciprocal_integral(self, a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
        """The integral of ``1 / f`` over each interval ``[a, b]`` [m] (exact).

        On a linear piece from ``f_0`` to ``f_1`` over a width w the integral
        is ``w log(f_1 / f_0) / (f_1 - f_0)``, evaluated as ``(w / f_0)
        log1p(x) / x`` with ``x = (f_1 - f_0) / f_0`` (``w / f_0`` at ``x =
        0``): accurate to rounding also when ``f_1`` is close to ``f_0``.

        Parameters
        ----------
        a, b : array_like
            The ends of the intervals [m], broadcast together.
        """
        a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        lo, hi, f_lo, f_hi = self._pieces(a, b)
        x = (f_hi - f_lo) / f_lo
        flat = x == 0
        ratio = np.log1p(x) / np.where(flat, 1.0, x)
        ratio = np.where(flat, 1.0, ratio)
        result: FloatArray = ((hi - lo) / f_lo * ratio).sum(axis=1).reshape(a.shape)[()]
        return result

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"stations", "values", "kind"}`` (lists of floats)."""
        return {"stations": self.stations.tolist(), "values": self.values.tolist(),
                "kind": self.kind}

    def __repr__(self) -> str:
        from .._display import short_array
        return (f"Profile(kind={self.kind!r}, stations={short_array(self.stations)}, "
                f"values={short_array(self.values)})")

    def _repr_html_(self) -> str:
        from .._display import html_table
        if self.kind == "constant":
            rows: list[list[object]] = [["from [m]", "to [m]", "value"]]
            rows += [[f"{lo:.6g}", f"{hi:.6g}", f"{v:.6g}"] for lo, hi, v
                     in zip(self.stations[:-1], self.stations[1:], self.values, strict=True)]
        else:
            rows = [["station [m]", "value"]]
            rows += [[f"{s:.6g}", f"{v:.6g}"]
                     for s, v in zip(self.stations, self.values, strict=True)]
        return html_table(rows[:65], caption=f"Profile ({self.kind}, {self._lo.size} pieces)")


def piecewise(stations: npt.ArrayLike, values: npt.ArrayLike, kind: str = "linear") -> Profile:
    """A stepped, piecewise-linear (or piecewise-constant) distribution along the vehicle.

    For :func:`segrocket.beam_parameters`' ``mass`` (per unit length) and
    ``EI``: it integrates a profile exactly over every segment, however the
    segments fall on the steps.

    Parameters
    ----------
    stations : array_like, shape (m,)
        Heights s_0 <= s_1 <= ... [m] from the base, m >= 2, finite. For
        :func:`segrocket.beam_parameters`, ``s_0 = 0`` and the last station
        is the vehicle's length.
    values : array_like, shape (m,) or (m - 1,)
        Positive finite values: one per station, linear in between
        (``kind="linear"``; a station given twice, with the value below and
        the value above, is a step), or one per interval between successive
        stations (``kind="constant"``; the stations then strictly increase).
    kind : {"linear", "constant"}, default "linear"
        How the values are read.

    Returns
    -------
    Profile
        The profile; ``profile(s)`` evaluates it.

    Raises
    ------
    ParameterError
        Non-finite or decreasing stations (a station more than twice, a step
        at the first or last station, a repeated station in a constant
        profile), values of the wrong number, non-positive or non-finite.
    OptionError
        An unknown ``kind``.

    See Also
    --------
    segrocket.beam_parameters, segrocket.segment_mass_properties

    References
    ----------
    The moments of a linear function over an interval and ``integral of ds
    / (a + b s) = log(a + b s) / b`` (e.g. Abramowitz & Stegun, Handbook of
    Mathematical Functions, 3.3.15).

    Examples
    --------
    A stage joint at 27 m: 8500 kg/m tapering to 7500 kg/m, then 7000 kg/m
    tapering to 6000 kg/m at 40 m.

    >>> from segrocket import piecewise
    >>> mu = piecewise([0.0, 27.0, 27.0, 40.0], [8500.0, 7500.0, 7000.0, 6000.0])
    >>> float(mu.integral(0.0, 40.0))  # 27 * 8000 + 13 * 6500
    300500.0
    >>> ei = piecewise([0.0, 27.0, 40.0], [9e9, 4e9], kind="constant")
    >>> f"{ei.reciprocal_integral(20.0, 30.0):.6g}"  # 7 / 9e9 + 3 / 4e9
    '1.52778e-09'
    """
    check_choice("kind", kind, PROFILE_KINDS)
    s = _real_vector("stations", stations)
    v = _real_vector("values", values)
    if s.size < 2:
        raise ParameterError(f"stations must hold at least 2 heights [m], got {s.size}")
    expected = s.size if kind == "linear" else s.size - 1
    if v.size != expected:
        what = "one per station" if kind == "linear" else "one per interval between stations"
        raise ParameterError(f"values must hold {expected} numbers ({what}, kind={kind!r}), "
                             f"got {v.size}")
    step = np.diff(s)
    if np.any(step < 0):
        i = int(np.flatnonzero(step < 0)[0])
        raise ParameterError(f"stations must not decrease: stations[{i + 1}] = {float(s[i + 1])!r} "
                             f"is below stations[{i}] = {float(s[i])!r}")
    repeated = np.flatnonzero(step == 0)
    if repeated.size:
        i = int(repeated[0])
        if kind == "constant":
            raise ParameterError(f"stations of a constant profile must increase (a step is "
                                 f"the change of value at a station); stations[{i}] = "
                                 f"stations[{i + 1}] = {float(s[i])!r}")
        if np.any(np.diff(repeated) == 1):
            j = int(repeated[np.flatnonzero(np.diff(repeated) == 1)[0]])
            raise ParameterError(f"a station may appear at most twice (the values below and "
                                 f"above a step); {float(s[j])!r} appears three times or more")
        if repeated[0] == 0 or repeated[-1] == s.size - 2:
            raise ParameterError(f"a step must lie inside the profile, not at its first or "
                                 f"last station; {float(s[0] if repeated[0] == 0 else s[-1])!r} "
                                 f"is given twice")
    bad = v <= 0
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"values must be positive, got values[{i}] = {float(v[i])!r}")
    return Profile(s, v, kind)


def _real_vector(name: str, value: npt.ArrayLike) -> FloatArray:
    """``value`` as a 1-D finite float array, or a :class:`ParameterError` naming it."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):    # ragged nested sequences
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":
        flat = raw.ravel()
        imaginary: Any = np.flatnonzero(flat.imag != 0) if raw.dtype.kind == "c" else []
        what = (f"the complex {name}[{int(imaginary[0])}] = {complex(flat[imaginary[0]])!r}"
                if len(imaginary) else f"{type(value).__name__} of dtype {raw.dtype}")
        raise ParameterError(f"{name} must be a sequence of real numbers, got {what}")
    arr = raw.astype(float)
    if arr.ndim != 1:
        raise ParameterError(f"{name} must be one-dimensional, got shape {arr.shape}")
    finite = np.isfinite(arr)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise ParameterError(f"{name} must be finite, got {name}[{i}] = {float(arr[i])!r}")
    return arr
