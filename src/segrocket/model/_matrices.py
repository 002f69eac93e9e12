"""The rocket's matrices without SymPy, in O(N^2): the fast numeric route for large N.

:func:`rocket_matrices` evaluates the same linear model as
:func:`segrocket.derive` (``M q'' + K q = B u``, ``alpha = C q``) directly
from the parameters, for any number of segments. The symbolic derivation
stays the reference; the tests check this route against it to 1e-12.

The formulas (derivation in ``derivation/MODEL.md``, section "Numeric
route"), with segments i = 0..N-1 bottom first, z_i the height of the base
of segment i, zc_i = z_i + h_i / 2 its mass centre, M_t the total mass and
the suffix moments about the base of segment b

    Q1_b = sum_{i >= b} m_i (zc_i - z_b),    Q2_b = sum_{i >= b} m_i (zc_i - z_b)^2,

computed by an O(N) recurrence from the top (all terms positive, no
cancellation):

* ``M[a, b] = sum_{i >= c} I_i + Q2_c + Q1_c (z_c - z_a - Q1_a / M_t)`` for
  ``a <= b``, ``c = b`` (the inertia, about the system mass centre, of the
  motion that coordinate a and coordinate b generate);
* with ``r_a = Q1_a / M_t`` (the lever of the system mass centre above joint
  a): ``K[a, 0] = 0``, ``K[a, b] = -T r_max(a, b) + k_{b-1} [a = b]``;
* ``B[a, 0] = T r_a``, ``B[a, 1 + i] = r_a - max(p_i - z_a, 0)`` with
  ``p_i = z_i + s_i h_i`` the height of thruster i (``s_i = 1``, the top
  ``z_{i+1}``, by default);
* ``C[i, j] = 1`` for ``j <= i``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._validation import FloatArray, positive_number
from ._numeric import NumericRocket, rocket_names
from ._parameters import (
    POSITION,
    UNITS,
    VEGA,
    Resolved,
    check_segments,
    resolve_parameters,
    resolve_position,
)

__all__ = ["rocket_matrices", "LinearParts", "linear_parts", "resolve_any"]


@dataclass(frozen=True, eq=False)
class LinearParts:
    """The model split by its dependence on the thrust (plain arrays, for internal use).

    ``K = springs + T * K_thrust`` and ``B = [T * b_thrust, B_thrusters]``.
    """

    M: FloatArray
    springs: FloatArray
    K_thrust: FloatArray
    b_thrust: FloatArray
    B_thrusters: FloatArray
    C: FloatArray
    params: Resolved

    def matrices(self, thrust: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(M, K, B, C)`` at the thrust ``thrust``."""
        K = self.springs + thrust * self.K_thrust
        B = np.column_stack([thrust * self.b_thrust, self.B_thrusters])
        return self.M, K, B, self.C


def resolve_any(params: Mapping[str, Any] | None, n_segments: int) -> Resolved:
    """Validate a parameter mapping for the numeric route: uniform when every value is a
    scalar, per-segment (tuples) as soon as one of ``m, I, h, k`` is a sequence. The
    thrust may be 0 here (a rocket without thrust: a free-free chain). The thruster
    position ``s`` (a scalar or one per segment, in [0, 1]) is kept as given (a float or
    a tuple) and only when given; it does not make the other parameters per-segment."""
    n = check_segments(n_segments)
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ParameterError(f"parameters must be a mapping with keys m, I, h, k, T, got "
                             f"{type(params).__name__}")
    rest = {key: value for key, value in params.items() if key not in ("T", POSITION)}
    per_segment = any(isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, (str, bytes))
                      and np.ndim(v) > 0 for v in rest.values())
    resolved = resolve_parameters(rest, n, uniform=not per_segment)
    resolved["T"] = positive_number("parameter 'T'", params.get("T", VEGA["T"]),
                                    error=ParameterError, allow_zero=True, unit=UNITS["T"])
    if POSITION in params:
        resolved[POSITION] = resolve_position(params[POSITION], n)
    return resolved


def _per_segment(resolved: Resolved, name: str, count: int) -> FloatArray:
    value = resolved[name]
    return np.asarray(value if isinstance(value, tuple) else (value,) * count, dtype=float)


def linear_parts(n_segments: int, params: Mapping[str, Any] | None = None) -> LinearParts:
    """The matrices of :func:`rocket_matrices`, split by their dependence on the thrust.

    Same parameters and errors as :func:`rocket_matrices`.
    """
    n = check_segments(n_segments)
    resolved = resolve_any(params, n)
    m, I, h = (_per_segment(resolved, x, n) for x in ("m", "I", "h"))
    k = _per_segment(resolved, "k", n - 1) if n > 1 else np.zeros(0)
    z = np.concatenate([[0.0], np.cumsum(h)])            # bases, then the top
    total = float(m.sum())
    Q1, Q2 = np.zeros(n + 1), np.zeros(n + 1)
    above = 0.0                                          # sum of m_i for i > b
    for b in range(n - 1, -1, -1):
        Q1[b] = m[b] * h[b] / 2 + Q1[b + 1] + h[b] * above
        Q2[b] = m[b] * h[b] ** 2 / 4 + Q2[b + 1] + 2 * h[b] * Q1[b + 1] + h[b] ** 2 * above
        above += m[b]
    Q1, Q2 = Q1[:n], Q2[:n]
    r = Q1 / total
    inertia_above = np.cumsum(I[::-1])[::-1]
    # M[a, b] for a <= b (row a, column b): one broadcast expression, then mirrored
    upper = (inertia_above + Q2)[None, :] + Q1[None, :] * (z[None, :n] - (z[:n] + r)[:, None])
    M = np.triu(upper)
    M += np.triu(upper, 1).T
    K_thrust = -np.minimum.outer(r, r)     # r decreases up the stack: r[max(a, b)]
    K_thrust[:, 0] = 0.0
    index = np.arange(n)
    springs = np.zeros((n, n))
    springs[index[1:], index[1:]] = k
    # thruster i at p_i = z_i + s_i h_i: its lever above joint a is p_i - z_a for a <= i
    # (>= 0) and 0 above (p_i - z_a <= z_{i+1} - z_a <= 0 there)
    thrusters = z[1:] if POSITION not in resolved else z[:n] + _per_segment(resolved, POSITION,
                                                                                n) * h
    B_thrusters = r[:, None] - np.maximum(thrusters[None, :] - z[:n, None], 0.0)
    C = np.tril(np.ones((n, n)))
    return LinearParts(M, springs, K_thrust, r.copy(), B_thrusters, C, resolved)


def rocket_matrices(n_segments: int, params: Mapping[str, Any] | None = None) -> NumericRocket:
    """The linear rocket model as numbers, without SymPy, in O(N^2) time (any N).

    The same model as ``segrocket.derive(N).numeric(params)`` (uniform) or
    ``segrocket.derive(N, uniform=False).numeric(params)`` (per-segment
    values), evaluated from closed formulas instead of a symbolic
    derivation: use it for large N (thousands of segments) and for sweeps.
    The symbolic route stays the reference (the tests compare the two to
    1e-12).

    Parameters
    ----------
    n_segments : int
        Number of segments N >= 1.
    params : mapping, optional
        Keys among ``m, I, h, k, T`` (missing keys take the Table 1 value of
        :data:`segrocket.VEGA`). ``m, I, h`` are scalars or sequences of
        length N (bottom segment first), ``k`` a scalar or a sequence of
        length N - 1 (the spring between segments j and j + 1), ``T`` a
        scalar; ``T`` may be 0 (no thrust: a free chain of rigid bodies), as
        in :meth:`segrocket.SymbolicRocket.numeric`. Optional ``s``: the
        position of the lateral thrusters, a fraction in [0, 1] of the
        segment height from its base, a scalar (every thruster) or a
        sequence of length N; default 1 (the top, the paper's model). Only
        the thruster columns of ``B`` depend on it (affinely). The output of
        :func:`segrocket.beam_parameters` fits here.

    Returns
    -------
    NumericRocket
        ``M`` (N, N), ``K`` (N, N), ``B`` (N, N + 1), ``C`` (N, N), and the
        resolved parameters (floats, or tuples when any is per-segment).

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1.
    ParameterError
        Unknown keys, values that are not positive finite real numbers
        (``T``: not >= 0; ``s``: not in [0, 1]), or sequences of the wrong
        length.

    See Also
    --------
    segrocket.derive, segrocket.beam_parameters, segrocket.critical_thrust

    References
    ----------
    Eq. 32 and 33 of the paper (N = 3); ``derivation/MODEL.md`` for the
    formulas.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive, rocket_matrices
    >>> fast = rocket_matrices(3)
    >>> float(fast.M[0, 0])  # 3 I + 2 h^2 m (Eq. 32)
    11500000.0
    >>> bool(np.allclose(fast.K, derive(3).numeric().K, rtol=1e-14, atol=0))
    True
    >>> rocket_matrices(1000).M.shape
    (1000, 1000)

    Thrusters half-way up their segments (``f3`` at 25 m instead of 30 m):

    >>> mid = rocket_matrices(3, {"s": 0.5})
    >>> float(mid.B[0, 3]), float(fast.B[0, 3])  # lever about the mass centre at 15 m
    (-10.0, -15.0)
    """
    parts = linear_parts(n_segments, params)
    M, K, B, C = parts.matrices(float(parts.params["T"]))
    return NumericRocket(M, K, B, C, *rocket_names(M.shape[0]), parts.params)
