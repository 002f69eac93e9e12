"""One vehicle split into N rigid segments: the per-segment parameters of a beam (no SymPy).

The discretisation (``derivation/MODEL.md``, section "The same rocket at any
N") is a Hencky bar-chain with distributed mass: N rigid segments of height
h = L / N carrying the mass of their slice of the beam, joined by torsional
springs that carry the bending flexibility between the segment mid-points.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import ArgumentTypeError, ParameterError, SegmentCountError
from .._validation import (
    FloatArray,
    FrozenDict,
    check_choice,
    check_work,
    positive_number,
    real_number,
)
from ._parameters import POSITION, check_segments, resolve_position
from ._profile import Profile

__all__ = ["beam_parameters", "segment_mass_properties", "ROTARY_INERTIA",
           "ADAPTIVE_RTOL", "ADAPTIVE_ROUNDS"]

#: The named choices of ``rotary_inertia`` (a number or sequence is also accepted).
ROTARY_INERTIA = ("rod",)

#: Gauss-Legendre points per segment for a distribution given as a function (exact for
#: polynomials of degree 15 on each segment).
_QUADRATURE = np.polynomial.legendre.leggauss(8)

#: The 8-point Gauss-Lobatto rule (exact to degree 13), whose end nodes sample a function
#: next to the ends of a piece, where the Gauss nodes leave a gap (2 % of the piece).
_LOBATTO_ROOTS = np.polynomial.legendre.Legendre.basis(7).deriv().roots()
# the roots are real; NumPy >= 2.5 returns them as a complex array
assert float(np.abs(np.imag(_LOBATTO_ROOTS)).max()) < 1e-12
_LOBATTO_NODES = np.concatenate([[-1.0], np.sort(np.real(_LOBATTO_ROOTS)), [1.0]])
_LOBATTO = (_LOBATTO_NODES,
            2.0 / (56.0 * np.polynomial.legendre.Legendre.basis(7)(_LOBATTO_NODES) ** 2))

#: The Lobatto end nodes sit this fraction of the piece inside it (at least one ulp), so
#: that a jump at the very end of a piece, where the next one starts, is not sampled.
_INSET = 2.0**-40

#: A piece is split this fraction of its width from its lower end. Off the centre: every
#: symmetric rule (Gauss, Lobatto, the two halves) puts half its weight on either side of
#: the central gap between nodes, so their differences cannot see a jump there. With this
#: split, over every position of a jump inside a piece, the Gauss error is at most 2.1
#: times the estimate below (checked on a grid of 2e5 positions; 0.44 to 0.46 give < 2.4).
_SPLIT = 0.45

#: A function's integral over a piece is accepted when its 8-point Gauss value differs
#: from the sum of those of its two parts, plus its difference to the Gauss-Lobatto value,
#: by less than this fraction of the segment's integral (summed over its pieces): a
#: hundredfold margin under the 1e-8 relative accuracy promised per segment.
ADAPTIVE_RTOL = 1e-10

#: The most rounds of splitting of the adaptive integration (a piece is split at most this
#: many times: 0.55^60 = 3e-16 of a segment is below the rounding of its position).
ADAPTIVE_ROUNDS = 60

#: The most pieces the adaptive integration may hold at once, beyond 8 per interval.
_MAX_EXTRA_PIECES = 20_000

Distribution = float | Sequence[float] | Profile | Callable[[FloatArray], Any]
PointMasses = Sequence[Sequence[float] | Mapping[str, float] | npt.NDArray[Any]]

Moments = tuple[FloatArray, FloatArray, FloatArray]


def _nodes(a: npt.NDArray[Any], b: npt.NDArray[Any], rule: tuple[FloatArray, FloatArray]
           ) -> tuple[FloatArray, FloatArray]:
    """``(s, weights)``, shape (n, points): the rule mapped onto each [a_i, b_i]."""
    x, w = rule
    mid, half = (a + b) / 2, (b - a) / 2
    return mid[:, None] + half[:, None] * x[None, :], half[:, None] * w[None, :]


def _values(func: Callable[[FloatArray], Any], s: FloatArray, name: str, unit: str
            ) -> FloatArray:
    """``func(s)``, checked: one positive finite value per position."""
    try:
        values = np.asarray(func(s), dtype=float)
    except Exception as exc:  # the user's function failed on an array of positions
        raise ParameterError(f"{name}(s) failed on an array of positions s [m]: {exc!r}; "
                             f"it must accept a numpy array and return one value per "
                             f"position") from exc
    if values.shape != s.shape:
        try:
            values = np.broadcast_to(values, s.shape)
        except ValueError:
            raise ParameterError(f"{name}(s) must return one value per position: an array "
                                 f"of shape {s.shape} gave shape {values.shape}") from None
    bad = ~np.isfinite(values) | (values <= 0)
    if bad.any():
        where = s[bad][0]
        raise ParameterError(f"{name}(s) must be positive and finite ({unit}) along the "
                             f"rocket; at s = {where:.6g} m it is {values[bad][0]!r}")
    return values


def _sums(values: FloatArray, weights: FloatArray, s: FloatArray, centre: npt.NDArray[Any]
          ) -> Moments:
    """``(sum of w f, of w f (s - c), of w f (s - c)^2)`` per row."""
    offset = s - centre[:, None]
    return ((values * weights).sum(axis=1), (values * weights * offset).sum(axis=1),
            (values * weights * offset ** 2).sum(axis=1))


def _gauss(func: Callable[[FloatArray], Any], a: npt.NDArray[Any], b: npt.NDArray[Any],
           centre: npt.NDArray[Any], name: str, unit: str) -> Moments:
    """``(integral of f, of f (s - c), of f (s - c)^2)`` over each [a_i, b_i], c = centre_i:
    8-point Gauss-Legendre, the values checked positive and finite."""
    s, weights = _nodes(a, b, _QUADRATURE)
    return _sums(_values(func, s, name, unit), weights, s, centre)


def _checks(func: Callable[[FloatArray], Any], lo: FloatArray, hi: FloatArray,
            centre: FloatArray, name: str, unit: str) -> tuple[Moments, Moments, Moments]:
    """The Gauss moments of the lower and of the upper part of every piece (split at
    ``_SPLIT``) and its Gauss-Lobatto moments (end nodes just inside it), from one call."""
    k = lo.size
    mid = lo + _SPLIT * (hi - lo)
    s_part, w_part = _nodes(np.concatenate([lo, mid]), np.concatenate([mid, hi]), _QUADRATURE)
    s_lob, w_lob = _nodes(lo, hi, _LOBATTO)
    inset = (hi - lo) * _INSET
    s_lob[:, 0] = np.maximum(lo + inset, np.nextafter(lo, hi))
    s_lob[:, -1] = np.minimum(hi - inset, np.nextafter(hi, lo))
    values = _values(func, np.concatenate([s_part, s_lob]), name, unit)
    parts = _sums(values[:2 * k], w_part, s_part, np.concatenate([centre, centre]))
    lobatto = _sums(values[2 * k:], w_lob, s_lob, centre)
    lower, upper = (tuple(m[:k] for m in parts)), (tuple(m[k:] for m in parts))
    return (lower[0], lower[1], lower[2]), (upper[0], upper[1], upper[2]), lobatto


def _initial_pieces(a: npt.NDArray[Any], b: npt.NDArray[Any], breakpoints: FloatArray
                    ) -> tuple[npt.NDArray[np.intp], FloatArray, FloatArray]:
    """``(owner, lo, hi)``: every interval [a_i, b_i] cut at the breakpoints inside it."""
    n = a.size
    inside = (breakpoints[None, :] > a[:, None]) & (breakpoints[None, :] < b[:, None])
    cuts = inside.sum(axis=1)
    start = np.concatenate([[0], np.cumsum(cuts + 1)[:-1]])
    owner = np.repeat(np.arange(n), cuts + 1)
    lo, hi = np.empty(owner.size), np.empty(owner.size)
    lo[start], hi[start + cuts] = a, b
    rows, cols = np.nonzero(inside)
    rank = np.arange(rows.size) - np.repeat(np.concatenate([[0], np.cumsum(cuts)[:-1]]), cuts)
    at = start[rows] + rank
    hi[at], lo[at + 1] = breakpoints[cols], breakpoints[cols]
    return owner, lo, hi


def _adaptive(func: Callable[[FloatArray], Any], a: npt.NDArray[Any], b: npt.NDArray[Any],
              name: str, unit: str, breakpoints: FloatArray) -> Moments:
    """The moments of ``func`` over each [a_i, b_i] about its mid-point, each integral and
    second moment to a relative accuracy of 1e-8 (estimated error below ADAPTIVE_RTOL).

    Every interval, cut at the breakpoints inside it, is a list of pieces, each valued by
    8-point Gauss-Legendre; its error is estimated by the differences to the sum over its
    two parts (split at ``_SPLIT``) and to the 8-point Gauss-Lobatto value (whose end
    nodes, just inside the piece, see a jump in the 1 % at either end that no Gauss node
    of the parts samples). While the estimated errors of an interval add up to more than
    ``ADAPTIVE_RTOL`` times its integral (or its second moment), the pieces carrying more
    than half that tolerance per piece are split in their two parts. An interval that
    passes at once keeps the 8-point Gauss value of the whole interval. A feature narrower
    than the gaps between the nodes can still go unseen: breakpoints remove the doubt.
    """
    n = a.size
    centre = (a + b) / 2
    owner, lo, hi = _initial_pieces(a, b, breakpoints)
    value = _gauss(func, lo, hi, centre[owner], name, unit)
    left, right, lobatto = _checks(func, lo, hi, centre[owner], name, unit)
    budget = owner.size + _MAX_EXTRA_PIECES
    for _ in range(ADAPTIVE_ROUNDS):
        err0 = (np.abs(value[0] - left[0] - right[0]) + np.abs(value[0] - lobatto[0]))
        err2 = (np.abs(value[2] - left[2] - right[2]) + np.abs(value[2] - lobatto[2]))
        tol0 = ADAPTIVE_RTOL * _sum(owner, value[0], n)
        tol2 = ADAPTIVE_RTOL * _sum(owner, value[2], n)
        failing = (_sum(owner, err0, n) > tol0) | (_sum(owner, err2, n) > tol2)
        if not failing.any():
            if owner.size == n:  # one piece per interval, in order
                return value
            return _sum(owner, value[0], n), _sum(owner, value[1], n), _sum(owner, value[2], n)
        share = 2 * np.bincount(owner, minlength=n)[owner]
        split = failing[owner] & ((err0 > tol0[owner] / share) | (err2 > tol2[owner] / share))
        if owner.size + int(split.sum()) > budget:
            break
        keep = ~split
        mid = lo[split] + _SPLIT * (hi[split] - lo[split])
        new_owner = np.concatenate([owner[split], owner[split]])
        new_lo = np.concatenate([lo[split], mid])
        new_hi = np.concatenate([mid, hi[split]])
        checks = _checks(func, new_lo, new_hi, centre[new_owner], name, unit)
        owner = np.concatenate([owner[keep], new_owner])
        lo, hi = np.concatenate([lo[keep], new_lo]), np.concatenate([hi[keep], new_hi])
        # the parts of a split piece are valued already: they become two pieces
        value = _join(value, keep, _join(left, split, right, split))
        left, right, lobatto = (_join(old, keep, new) for old, new
                                in zip((left, right, lobatto), checks, strict=True))
    i = int(np.flatnonzero(failing)[0])
    raise ParameterError(
        f"{name}(s): the adaptive integration did not reach a relative accuracy of 1e-8 on "
        f"[{a[i]:.6g}, {b[i]:.6g}] m within {ADAPTIVE_ROUNDS} rounds of splitting and "
        f"{budget} pieces; {name}(s) may be singular or erratic there: give the heights where "
        f"it jumps as breakpoints=, or describe it by segrocket.piecewise")


def _sum(owner: npt.NDArray[np.intp], weights: FloatArray, n: int) -> FloatArray:
    """The sum of ``weights`` over the pieces of each of the ``n`` intervals."""
    return np.asarray(np.bincount(owner, weights, n), dtype=float)


def _join(first: Moments, take_first: npt.NDArray[np.bool_], second: Moments,
          take_second: npt.NDArray[np.bool_] | None = None) -> Moments:
    """The moments ``first[take_first]`` followed by ``second`` (or ``second[take_second]``)."""
    rest = second if take_second is None else tuple(m[take_second] for m in second)
    zeroth, one, two = (np.concatenate([f[take_first], r])
                        for f, r in zip(first, rest, strict=True))
    return zeroth, one, two


def _per_segment(name: str, value: object, count: int, unit: str) -> FloatArray | None:
    """A sequence of ``count`` positive values as an array; ``None`` for a scalar."""
    if callable(value) or not isinstance(value, (Sequence, np.ndarray)) \
            or isinstance(value, (str, bytes)):
        return None
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf" or arr.ndim != 1 or arr.shape[0] != count:
        raise ParameterError(f"{name} must be a number, a function of the position s [m] or "
                             f"a sequence of {count} values (one per segment, bottom first); "
                             f"got {type(value).__name__} of shape {arr.shape}")
    return np.array([positive_number(f"{name}[{i}]", v, error=ParameterError, unit=unit)
                     for i, v in enumerate(arr)])


def _check_cover(name: str, profile: Profile, length: float) -> None:
    """A profile for the vehicle must run from s = 0 to s = length."""
    if profile.start != 0.0 or profile.end != length:
        raise ParameterError(f"{name}: a piecewise profile must cover the vehicle, its "
                             f"stations from 0 to length = {length!r} m; they run from "
                             f"{profile.start!r} to {profile.end!r} m")


def _breakpoints(value: Sequence[float] | None, length: float) -> FloatArray:
    """The breakpoints as a sorted array of heights in [0, length]."""
    if value is None:
        return np.zeros(0)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ParameterError(f"breakpoints must be a sequence of heights [m], got "
                             f"{type(value).__name__}")
    points = [real_number(f"breakpoints[{i}]", v, error=ParameterError)
              for i, v in enumerate(np.ravel(np.asarray(value, dtype=object)))]
    for i, s in enumerate(points):
        if not 0.0 <= s <= length:
            raise ParameterError(f"breakpoints[{i}] must lie on the vehicle, in [0, length] = "
                                 f"[0, {length!r}] m; got {s!r}")
    return np.unique(np.array(points, dtype=float))


def _point_masses(value: PointMasses | None, length: float
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(positions, masses, inertias)`` of the point masses, each checked."""
    if value is None:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ParameterError(f"point_masses must be a sequence of (position, mass[, inertia]) "
                             f"or of {{'at', 'mass'[, 'inertia']}}, got {type(value).__name__}")
    rows = []
    for i, item in enumerate(value):
        where = f"point_masses[{i}]"
        if isinstance(item, Mapping):
            unknown = set(item) - {"at", "mass", "inertia"}
            if unknown or not {"at", "mass"} <= set(item):
                raise ParameterError(f"{where} must have the keys 'at' and 'mass' (and "
                                     f"optionally 'inertia'), got {sorted(map(str, item))}")
            entries = (item["at"], item["mass"], item.get("inertia", 0.0))
        elif isinstance(item, (Sequence, np.ndarray)) and not isinstance(item, (str, bytes)) \
                and len(item) in (2, 3):
            entries = (item[0], item[1], item[2] if len(item) == 3 else 0.0)
        else:
            raise ParameterError(f"{where} must be (position, mass) or (position, mass, "
                                 f"inertia), got {item!r}")
        at = real_number(f"{where} position", entries[0], error=ParameterError)
        if not 0.0 <= at <= length:
            raise ParameterError(f"{where} position must lie on the vehicle, in [0, length] = "
                                 f"[0, {length!r}] m; got {at!r}")
        rows.append((at, positive_number(f"{where} mass", entries[1], error=ParameterError,
                                         unit="kg"),
                     positive_number(f"{where} inertia", entries[2], error=ParameterError,
                                     allow_zero=True, unit="kg m^2")))
    arr = np.array(rows, dtype=float).reshape(-1, 3)
    return arr[:, 0], arr[:, 1], arr[:, 2]


def _mass_moments(n: int, length: float, mass: Distribution, point_masses: PointMasses | None,
                  breakpoints: FloatArray) -> tuple[Moments, bool]:
    """``((m, first, second), uniform)``: the segments' masses and their first and second
    moments about the segment mid-points; ``uniform`` if every segment is the same slice of
    a uniform rocket (mass a number, no point masses)."""
    h = length / n
    bases = np.arange(n) * h
    tops = bases + h
    masses = _per_segment("mass", mass, n, "kg")
    first = second = None
    if isinstance(mass, Profile):
        _check_cover("mass", mass, length)
        edges = np.append(bases, length)  # the segments tile [0, L] exactly
        masses, first, second = mass.moments(edges[:-1], edges[1:], (bases + tops) / 2)
    elif callable(mass):
        masses, first, second = _adaptive(mass, bases, tops, "mass", "kg/m", breakpoints)
    uniform = masses is None
    if masses is None:
        total = positive_number("mass", mass, error=ParameterError, unit="kg")
        masses = np.full(n, total / n)
    if first is None or second is None:
        first, second = np.zeros(n), masses * h**2 / 12  # a uniform slice: a slender rod
    at, pm, pj = _point_masses(point_masses, length)
    if at.size:
        uniform = False
        # a point on a segment boundary belongs to the segment above it (the top to the last)
        seg = np.minimum(np.searchsorted(bases, at, side="right") - 1, n - 1)
        arm = at - ((bases + tops) / 2)[seg]
        masses, first, second = masses.copy(), first.copy(), second.copy()
        np.add.at(masses, seg, pm)
        np.add.at(first, seg, pm * arm)
        np.add.at(second, seg, pm * arm**2 + pj)
    return (masses, first, second), uniform


def segment_mass_properties(n_segments: int, *, length: float, mass: Distribution,
                            point_masses: PointMasses | None = None,
                            breakpoints: Sequence[float] | None = None) -> FrozenDict[Any]:
    """The mass, mass centre and inertia of each of N segments of one vehicle.

    What :func:`beam_parameters` puts into the chain, and where each
    segment's mass centre truly lies: the rigid-segment model puts it at the
    segment's mid-point, so ``centre - (i + 1/2) h`` is the offset that the
    model neglects (O(h^2) for a smooth distribution; up to h / 2 for a
    heavy point mass at a segment's end).

    Parameters
    ----------
    n_segments : int
        Number of segments N >= 1, each of height h = L / N.
    length : float
        Length L of the vehicle [m].
    mass : float, sequence, Profile or callable
        The distributed mass, as for :func:`beam_parameters`: the total
        [kg] of a uniform vehicle, N segment masses [kg] (uniform slices),
        a :func:`segrocket.piecewise` profile of the mass per unit length
        [kg/m] (integrated exactly) or a function ``mu(s)`` [kg/m]
        (integrated adaptively, each segment to 1e-8 relative).
    point_masses : sequence, optional
        Concentrated masses (engines, payload) on top of ``mass``: items
        ``(position, mass)`` or ``(position, mass, inertia)``, or mappings
        ``{"at": position, "mass": mass, "inertia": inertia}``; position [m]
        from the base in [0, L], mass [kg] > 0, inertia [kg m^2] >= 0 about
        the point's own mass centre (default 0). A point on the boundary
        between two segments belongs to the upper one (at s = L: the top
        segment).
    breakpoints : sequence of float, optional
        Heights [m] in [0, L] where a function ``mass`` jumps or kinks; the
        adaptive integration starts from pieces cut there (then exact to
        rounding for a function smooth between them). Ignored for other
        kinds of ``mass``.

    Returns
    -------
    FrozenDict
        ``"m"``: the N segment masses [kg]; ``"centre"``: the N mass-centre
        heights [m from the base]; ``"I"``: the N second moments of mass
        [kg m^2] about the segment mid-points (the ``"rod"`` inertia of
        :func:`beam_parameters`, point masses included by the parallel-axis
        rule ``m d^2 + J``); ``"h"``: the segment height [m]. ``m``,
        ``centre`` and ``I`` are tuples, bottom first.

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1.
    ParameterError
        As :func:`beam_parameters` for ``length`` and ``mass``; a profile
        that does not run from 0 to L; point masses or breakpoints off the
        vehicle, of the wrong form or with non-positive masses or negative
        inertias; a function whose integral does not converge within the
        budget (``ADAPTIVE_ROUNDS`` = 60 rounds of splitting).

    See Also
    --------
    segrocket.beam_parameters, segrocket.piecewise

    References
    ----------
    The parallel-axis (Huygens-Steiner) theorem; the closed-form moments of
    ``Profile.moments``; R. Piessens et al., QUADPACK (Springer, 1983)
    for the subdivision on local error estimates.

    Examples
    --------
    A 40 m, 300 t vehicle in 4 segments: 2 t of engines at the base, a 1 t
    payload at the top.

    >>> from segrocket import segment_mass_properties
    >>> p = segment_mass_properties(4, length=40.0, mass=3e5,
    ...                             point_masses=[(0.0, 2000.0), (40.0, 1000.0)])
    >>> p["m"]
    (77000.0, 75000.0, 75000.0, 76000.0)
    >>> [round(c, 3) for c in p["centre"]]  # the engines pull segment 1's centre down
    [4.87, 15.0, 25.0, 35.066]
    """
    n = check_segments(n_segments)
    L = positive_number("length", length, error=ParameterError, unit="m")
    (masses, first, second), _ = _mass_moments(n, L, mass, point_masses, _breakpoints(
        breakpoints, L))
    h = L / n
    bases = np.arange(n) * h
    centre = (bases + (bases + h)) / 2 + first / masses
    return FrozenDict({"m": tuple(map(float, masses)), "centre": tuple(map(float, centre)),
                       "I": tuple(map(float, second)), "h": h})


def beam_parameters(n_segments: int, *, length: float, mass: Distribution,
                    EI: Distribution, thrust: float,
                    rotary_inertia: str | float | Sequence[float] = "rod",
                    thruster_position: float | Sequence[float] | None = None,
                    point_masses: PointMasses | None = None,
                    breakpoints: Sequence[float] | None = None) -> FrozenDict[Any]:
    """The per-segment parameters that split one vehicle into N rigid segments.

    The rocket is a free-free beam of length L, mass M and bending stiffness
    EI, pushed by a follower thrust at its base. It is cut into N rigid
    segments of height h = L / N (a Hencky bar-chain): segment i carries the
    mass of its slice, and the torsional spring between segments j and j + 1
    carries the bending flexibility of the beam between their mid-points,
    ``1 / k_j = integral of ds / EI(s)`` from mid-point j to mid-point j + 1,
    so ``k = EI / h`` for a uniform beam. The eigenvalues and the critical
    thrust converge to those of the Euler-Bernoulli beam with an error
    proportional to 1 / N^2 (see ``derivation/MODEL.md``).

    The model puts each segment's mass centre at its mid-point; its inertia
    is the second moment of the segment's mass about that mid-point (the
    point where the model puts the mass). The true mass centre of a segment,
    off the mid-point for a varying distribution or a point mass, is given
    by :func:`segment_mass_properties`.

    Parameters
    ----------
    n_segments : int
        Number of segments N >= 1.
    length : float
        Length L of the rocket [m].
    mass : float, sequence, Profile or callable
        The total mass M [kg] of a uniform rocket; or N segment masses [kg]
        (bottom first); or a :func:`segrocket.piecewise` profile of the mass
        per unit length [kg/m] from s = 0 to L, integrated exactly over each
        segment (steps and all); or a function ``mu(s)`` returning the mass
        per unit length [kg/m] at the heights ``s`` (a numpy array, metres
        from the base), integrated adaptively over each segment: 8-point
        Gauss-Legendre, checked against the sum over two unequal parts and
        against 8-point Gauss-Lobatto, and split where they differ (at a
        jump), to 1e-8 relative per segment (a feature narrower than the
        gaps between the nodes, about h / 16, can go unseen: give
        ``breakpoints`` or a profile).
    EI : float, sequence, Profile or callable
        Bending stiffness [N m^2]: one value; N values (one per segment,
        the springs then in series: ``1 / k_j = h / (2 EI_j) + h / (2
        EI_{j+1})``); a :func:`segrocket.piecewise` profile from 0 to L
        (``integral of ds / EI`` exact: a logarithm on a linear piece); or a
        function ``EI(s)`` of the heights (an array), ``1 / EI`` integrated
        adaptively like ``mass``.
    thrust : float
        Engine thrust T >= 0 [N] (``T = 0`` is accepted by
        :func:`segrocket.rocket_matrices`, not by ``SymbolicRocket.numeric``).
    rotary_inertia : "rod", float or sequence, default "rod"
        Moment of inertia of a segment about its own mass centre. ``"rod"``:
        the segment's slice of the beam, ``m h^2 / 12`` for a uniform
        segment (``integral of mu (s - s_mid)^2 ds`` for a distribution,
        plus ``m_p (s_p - s_mid)^2 + J_p`` for each point mass); it
        vanishes like ``h^2``, so the chain converges to the
        Euler-Bernoulli beam. A number or N numbers [kg m^2] give the
        inertia explicitly (e.g. Table 1's ``5e5``, which is not ``m h^2 /
        12``; a fixed inertia per segment adds rotary inertia that grows
        with N, so it does not converge to a beam); point masses then add
        their mass only.
    thruster_position : float or sequence, optional
        Passed through as ``"s"``: the position of the lateral thrusters, a
        fraction in [0, 1] of the segment height from its base (one for
        all, or N values). ``None`` (default): no ``"s"`` (the segment tops).
    point_masses : sequence, optional
        Concentrated masses on top of ``mass`` (engines, payload): items
        ``(position, mass)`` or ``(position, mass, inertia)``, or mappings
        ``{"at": position, "mass": mass, "inertia": inertia}``; position [m]
        in [0, L], mass [kg] > 0, inertia [kg m^2] >= 0 about the point's own
        mass centre (default 0). Each is added to the segment that contains
        it; a point on the boundary between two segments belongs to the
        upper one (at s = L: the top segment).
    breakpoints : sequence of float, optional
        Heights [m] in [0, L] where a function ``mass`` or ``EI`` jumps (the
        stage joints): the adaptive integration starts from pieces cut
        there, exact to rounding for a function smooth between them.
        Ignored for the other kinds of distribution.

    Returns
    -------
    FrozenDict
        ``{"m", "I", "h", "k", "T"}`` (and ``"s"`` if given) for
        :meth:`SymbolicRocket.numeric` and :func:`segrocket.rocket_matrices`:
        floats for a uniform rocket (mass and EI given as numbers, no point
        masses), else tuples of N values for ``m`` and ``I`` and of N - 1
        values for ``k`` (``h`` stays a float; ``s`` as given, a float or a
        tuple).

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1.
    ParameterError
        Non-positive or non-finite values, sequences of the wrong length, a
        distribution that fails or is not positive along the rocket, a
        profile that does not run from 0 to L, a function whose integrals do
        not converge within ``ADAPTIVE_ROUNDS`` = 60 rounds of splitting, a negative
        thrust, a thruster position outside [0, 1], point masses or
        breakpoints off the vehicle or of the wrong form.
    OptionError
        An unknown ``rotary_inertia`` name.
    ArgumentTypeError
        A ``rotary_inertia`` that is neither a name, a number nor a sequence.

    See Also
    --------
    segrocket.rocket_matrices, segrocket.critical_thrust, segrocket.convergence,
    segrocket.piecewise, segrocket.segment_mass_properties

    References
    ----------
    H. Hencky, "Über die angenäherte Lösung von Stabilitätsproblemen im
    Raum mittels der elastischen Gelenkkette", Der Eisenbau 11 (1920)
    437-452 (the rigid-link chain with elastic joints); Table 1 of the paper
    (Vega: 30 m, 1.5e5 kg, EI = k h = 6e8 N m^2); the parallel-axis theorem
    for the point masses; R. Piessens et al., QUADPACK (Springer, 1983) for
    the adaptive subdivision.

    Examples
    --------
    >>> from segrocket import beam_parameters, piecewise
    >>> p = beam_parameters(3, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    >>> p["m"], p["h"], p["k"]  # Table 1: m = 5e4 kg, h = 10 m, k = 6e7 N m/rad
    (50000.0, 10.0, 60000000.0)
    >>> round(p["I"])  # m h^2 / 12; Table 1 has 5e5 (see derivation/MODEL.md)
    416667
    >>> tapered = beam_parameters(4, length=30.0, mass=lambda s: 6000.0 - 50.0 * s,
    ...                           EI=6e8, thrust=2.3e6)
    >>> [round(m) for m in tapered["m"]]
    [43594, 40781, 37969, 35156]

    A two-stage vehicle: a stage joint at 20 m (mass and stiffness step
    down), a 4 t engine at the base and a 1 t payload at the top.

    >>> mu = piecewise([0.0, 20.0, 30.0], [6000.0, 3000.0], kind="constant")
    >>> ei = piecewise([0.0, 20.0, 30.0], [8e8, 4e8], kind="constant")
    >>> stages = beam_parameters(3, length=30.0, mass=mu, EI=ei, thrust=2.3e6,
    ...                          point_masses=[(0.0, 4000.0), (30.0, 1000.0)])
    >>> stages["m"]
    (64000.0, 60000.0, 31000.0)
    >>> [round(k) for k in stages["k"]]  # 1 / k = 5 / 8e8 + 5 / 8e8, 5 / 8e8 + 5 / 4e8
    [80000000, 53333333]
    """
    n = check_segments(n_segments)
    check_work(f"beam_parameters(N = {n})", _SEGMENT_BYTES * float(n), error=SegmentCountError)
    L = positive_number("length", length, error=ParameterError, unit="m")
    T = positive_number("thrust", thrust, error=ParameterError, allow_zero=True, unit="N")
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        result = _beam(n, L, T, mass, EI, rotary_inertia, thruster_position, point_masses,
                       breakpoints)
    _check_range(result, L, mass, EI)
    return result


#: The memory beam_parameters works in per segment [bytes] (measured: a peak of 141 doubles
#: per segment integrating a callable profile at N = 200000).
_SEGMENT_BYTES = 160 * 8


def _check_range(result: Mapping[str, Any], length: float, mass: Any, EI: Any) -> None:
    """A :class:`ParameterError` if a segment's value left the double range (``I`` or ``h``
    0, ``k`` inf...): the profile's scale does not fit the number of segments."""
    for key in ("m", "I", "h", "k"):
        values = np.atleast_1d(np.asarray(result.get(key, ()), dtype=float))
        bad = np.flatnonzero(~(np.isfinite(values) & (values > 0)))
        if bad.size:
            i = int(bad[0])
            where = f"{key}[{i}]" if values.size > 1 else key
            shown = ", ".join(f"{name} = {_short_value(v)}"
                              for name, v in (("length", length), ("mass", mass), ("EI", EI)))
            raise ParameterError(
                f"beam_parameters: the segment value {where} = {float(values[i])!r} is outside "
                f"the double range (it must be positive and finite) for {shown}; rescale the "
                f"units (e.g. t, km, MN)")


def _short_value(value: Any) -> str:
    return repr(value) if isinstance(value, (int, float)) else type(value).__name__


def _beam(n: int, L: float, T: float, mass: Distribution, EI: Distribution,
          rotary_inertia: str | float | Sequence[float], thruster_position: Any,
          point_masses: PointMasses | None, breakpoints: Sequence[float] | None
          ) -> FrozenDict[Any]:
    """The values of :func:`beam_parameters` (arguments checked but the range)."""
    h = L / n
    bases = np.arange(n) * h
    tops = bases + h
    mids = bases + h / 2
    points = _breakpoints(breakpoints, L)
    (masses, _, second_moment), uniform_mass = _mass_moments(n, L, mass, point_masses, points)

    stiffness = _per_segment("EI", EI, n, "N m^2")
    uniform_ei = stiffness is None and not callable(EI)
    if isinstance(EI, Profile):
        _check_cover("EI", EI, L)
        springs = 1.0 / EI.reciprocal_integral(mids[:-1], mids[1:]) if n > 1 else np.zeros(0)
    elif n == 1:
        springs = np.zeros(0)
        if callable(EI):
            _gauss(EI, bases, tops, mids, "EI", "N m^2")  # still validate it
        elif stiffness is None:
            positive_number("EI", EI, error=ParameterError, unit="N m^2")
    elif callable(EI):
        _gauss(EI, bases, tops, mids, "EI", "N m^2")  # positive and finite along the rocket
        flex = _adaptive(lambda s: 1.0 / np.asarray(EI(s), dtype=float), mids[:-1], mids[1:],
                         "1/EI", "1/(N m^2)", points)[0]
        springs = 1.0 / flex
    elif stiffness is not None:
        springs = 1.0 / (h / (2 * stiffness[:-1]) + h / (2 * stiffness[1:]))
    else:
        springs = np.full(n - 1, positive_number("EI", EI, error=ParameterError,
                                                 unit="N m^2") / h)
    inertias, uniform_inertia = _rotary_inertia(rotary_inertia, second_moment, n)
    position = ({} if thruster_position is None
                else {POSITION: resolve_position(thruster_position, n)})

    if uniform_mass and uniform_ei and uniform_inertia:
        k = float(springs[0]) if n > 1 else positive_number("EI", EI, error=ParameterError) / h
        return FrozenDict({"m": float(masses[0]), "I": float(inertias[0]), "h": h, "k": k,
                           "T": T, **position})
    return FrozenDict({"m": tuple(map(float, masses)), "I": tuple(map(float, inertias)),
                       "h": h, "k": tuple(map(float, springs)), "T": T, **position})


def _rotary_inertia(option: object, rod: FloatArray, n: int) -> tuple[FloatArray, bool]:
    """The segment inertias and whether they are one number for all segments."""
    if isinstance(option, str):
        check_choice("rotary_inertia", option, ROTARY_INERTIA)
        return rod, bool(np.all(rod == rod[0]))
    per_segment = _per_segment("rotary_inertia", option, n, "kg m^2")
    if per_segment is not None:
        return per_segment, False
    if isinstance(option, (bool, np.bool_)) or not isinstance(option, (int, float, np.number)):
        raise ArgumentTypeError(f"rotary_inertia must be 'rod', a number or a sequence of {n} "
                                f"numbers [kg m^2], got {type(option).__name__}")
    value = positive_number("rotary_inertia", option, error=ParameterError, unit="kg m^2")
    return np.full(n, value), True
