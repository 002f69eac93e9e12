"""Physical parameters of the segmented rocket and their validation (no SymPy).

Every parameter is a finite real number (not a bool or a string), and positive, except
the thrust ``T``, which may be 0: a coasting rocket (engine off) is a free chain of rigid
bodies, whose thrust terms vanish, and whose gimbal input ``delta`` then has no effect
(its column of ``B`` is zero). Values whose matrices overflow or underflow the double
range are reported as such (:func:`check_matrices`).

One more, optional parameter places the lateral thrusters: ``s``, the height of thruster
``f_i`` above the base of its segment as a fraction of the segment height (``0 <= s <= 1``;
1, the segment top, is the paper's model and the default). It is not in :data:`VEGA`, and a
model derived without thruster positions accepts only ``s = 1``.

Two more, optional parameters damp the linear model ``M q'' + D q' + K q = B u``:
``zeta``, the modal damping ratios of the elastic modes (one value, or one per elastic mode,
lowest frequency first; see :func:`segrocket.rocket_matrices`), and ``c``, the joint
dashpots [N m s/rad] (one value, or one per joint, bottom first). Both are >= 0 and absent
by default (the paper's undamped rocket).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._errors import ParameterError, SegmentCountError
from .._validation import FrozenDict, check_work, positive_number, real_number

__all__ = ["VEGA", "PARAMETER_NAMES", "UNITS", "POSITION", "DAMPING_RATIO", "DASHPOT",
           "DAMPING_NAMES", "check_segments", "parameter_names", "resolve_parameters",
           "resolve_parameter_batch", "resolve_position", "resolve_damping",
           "check_no_positions", "check_matrices", "resolve_any"]

#: A resolved parameter set: floats (uniform) or tuples of floats per segment.
Resolved = dict[str, Any]

#: Table 1 of the paper: parameters representative of the Vega launcher.
#: ``m`` segment mass [kg], ``I`` segment moment of inertia about its own mass
#: centre [kg m^2], ``h`` segment height [m], ``k`` torsional spring stiffness
#: [N m / rad], ``T`` engine thrust [N] (>= 0; 0 is a coasting rocket).
VEGA: Mapping[str, float] = FrozenDict(
    {"m": 5.0e4, "I": 5.0e5, "h": 10.0, "k": 6.0e7, "T": 2.3e6})

#: Parameter keys, in the order used everywhere in segrocket.
PARAMETER_NAMES = ("m", "I", "h", "k", "T")

#: The key of the optional thruster position (a fraction of the segment height from its
#: base, in [0, 1]; default 1, the top). Not in :data:`VEGA` or :data:`PARAMETER_NAMES`.
POSITION = "s"

#: The key of the modal damping ratios of the elastic modes (dimensionless, >= 0).
DAMPING_RATIO = "zeta"

#: The key of the joint dashpots [N m s/rad] (>= 0).
DASHPOT = "c"

#: The optional damping keys, in order. Not in :data:`VEGA` or :data:`PARAMETER_NAMES`.
DAMPING_NAMES = (DAMPING_RATIO, DASHPOT)

#: What a model without thruster positions tells a caller who gives ``s != 1``.
_POSITIONS_HINT = ("use segrocket.derive(N, thruster_positions=True) or "
                   "segrocket.rocket_matrices(N, params)")

#: Units of the parameters.
UNITS: Mapping[str, str] = FrozenDict(
    {"m": "kg", "I": "kg m^2", "h": "m", "k": "N m/rad", "T": "N", DASHPOT: "N m s/rad"})


def parameter_names(n_segments: int, uniform: bool,
                    positions: bool = False) -> tuple[str, ...]:
    """Names of a model's parameter symbols in their canonical order (no SymPy needed).

    Uniform: ``m, I, h, k, T`` (no ``k`` for N = 1). Non-uniform:
    ``m_1..m_N, I_1..I_N, h_1..h_N, k_1..k_{N-1}, T``. With ``positions``
    (thruster positions), then ``s`` (uniform) or ``s_1..s_N``.
    """
    n = n_segments
    if uniform:
        names: tuple[str, ...] = ("m", "I", "h", "k", "T") if n > 1 else ("m", "I", "h", "T")
        return (*names, "s") if positions else names
    return (*(f"{p}_{i}" for p in "mIh" for i in range(1, n + 1)),
            *(f"k_{j}" for j in range(1, n)), "T",
            *((f"s_{i}" for i in range(1, n + 1)) if positions else ()))


def check_segments(n_segments: object) -> int:
    """Return ``n_segments`` as an ``int`` after checking it is an integer >= 1.

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer (``bool`` and non-integral floats
        are rejected) or is smaller than 1.
    """
    if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)):
        if isinstance(n_segments, (float, np.floating)) and float(n_segments).is_integer():
            raise SegmentCountError(
                f"n_segments must be an integer, got the float {n_segments!r}; "
                f"pass int({n_segments!r}) if that is what you mean"
            )
        raise SegmentCountError(
            f"n_segments must be an integer >= 1, got {n_segments!r} "
            f"of type {type(n_segments).__name__}"
        )
    n = int(n_segments)
    if n < 1:
        raise SegmentCountError(f"n_segments must be >= 1 (at least one rigid segment), got {n}")
    return n


def _positive_finite(name: str, value: object, where: str = "") -> float:
    return positive_number(f"parameter {name + where!r}", value, error=ParameterError,
                           unit=UNITS[name], allow_zero=name == "T")


def resolve_parameters(params: Mapping[str, Any] | None, n_segments: int, *,
                       uniform: bool, positions: bool = False) -> Resolved:
    """Validate a parameter mapping and fill in the Table 1 defaults.

    Parameters
    ----------
    params : mapping or None
        Keys among ``m, I, h, k, T``. Missing keys take their :data:`VEGA`
        value. For ``uniform=True`` every value is a scalar. For
        ``uniform=False`` ``m``, ``I``, ``h`` are scalars or sequences of
        length ``n_segments`` (bottom segment first), ``k`` a scalar or a
        sequence of length ``n_segments - 1`` (spring between segments j and
        j+1), ``T`` a scalar; scalars are broadcast to every segment.
    n_segments : int
        Number of segments N.
    uniform : bool
        Whether the model has one value per parameter.
    positions : bool, default False
        Whether the model has thruster positions ``s`` (a scalar for a uniform
        model, else a scalar or a sequence of length N; default 1). Without,
        ``s`` may only be given as 1.

    Returns
    -------
    dict
        ``{"m": ..., "I": ..., "h": ..., "k": ..., "T": ...}`` with floats
        (uniform) or tuples of floats of the right lengths (non-uniform);
        ``"s"`` too when the model has positions or ``s`` was given; ``"zeta"``
        and ``"c"`` (damping, see :func:`resolve_damping`) when given.

    Raises
    ------
    ParameterError
        For unknown keys, values that are not finite real numbers, non-positive
        values (negative for ``T``: 0 is allowed), sequences given to a uniform
        model, sequences of the wrong length, ``s`` outside [0, 1],
        ``s != 1`` for a model without positions, or bad damping
        (:func:`resolve_damping`).
    """
    n = check_segments(n_segments)
    if params is None:
        params = {}
    _check_keys(params)
    damping = resolve_damping(params, n)
    lengths = {"m": n, "I": n, "h": n, "k": n - 1}
    out: Resolved = {}
    if positions:
        s = resolve_position(params.get(POSITION, 1.0), n, uniform=uniform)
        out_s: Any = s if uniform or isinstance(s, tuple) else (s,) * n
    elif POSITION in params:
        out_s = check_no_positions(params, n, _POSITIONS_HINT)
    for name in PARAMETER_NAMES:
        value = params.get(name, VEGA[name])
        is_seq = isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
        shape = _shape(value) if is_seq else ()
        if is_seq and shape == ():
            value, is_seq = np.asarray(value).item(), False
        if not is_seq:
            x = _positive_finite(name, value)
            out[name] = x if uniform or name == "T" else (x,) * lengths[name]
            continue
        if uniform:
            raise ParameterError(
                f"parameter {name!r} is a sequence, but the model is uniform (one value per "
                f"parameter); derive it with uniform=False for per-segment values"
            )
        if name == "T":
            raise ParameterError("parameter 'T' (thrust) must be a scalar, got a sequence")
        if shape is None or len(shape) != 1 or len(value) != lengths[name]:
            what = "N - 1 springs" if name == "k" else "N segments"
            got = "a ragged or too deeply nested sequence" if shape is None else f"shape {shape}"
            raise ParameterError(
                f"parameter {name!r} must have length {lengths[name]} ({what}, N = {n}), "
                f"got {got}"
            )
        out[name] = tuple(_positive_finite(name, v, f"[{i}]") for i, v in enumerate(value))
    if positions or POSITION in params:
        out[POSITION] = out_s
    out.update(damping)
    return out


def _damping_value(name: str, value: object, where: str = "") -> float:
    what = "modal damping ratio" if name == DAMPING_RATIO else "joint dashpot"
    return positive_number(f"parameter {name + where!r} ({what})", value, error=ParameterError,
                           allow_zero=True, unit=UNITS.get(name, ""))


def resolve_damping(params: Mapping[str, Any], n_segments: int
                    ) -> dict[str, float | tuple[float, ...]]:
    """Validate the damping parameters ``zeta`` and ``c`` of a parameter mapping.

    Parameters
    ----------
    params : mapping
        May hold ``"zeta"``, the modal damping ratios of the N - 1 elastic
        modes (one value for every mode, or a sequence of length N - 1, the
        lowest frequency first), and ``"c"``, the joint dashpots [N m s/rad]
        (one value for every joint, or a sequence of length N - 1, bottom
        joint first). Other keys are ignored here.
    n_segments : int

    Returns
    -------
    dict
        The given keys only: a float for a scalar, a tuple for a sequence.

    Raises
    ------
    ParameterError
        A value that is not a finite real number >= 0, or a sequence whose
        length is not N - 1.
    """
    n = n_segments
    out: dict[str, float | tuple[float, ...]] = {}
    for name in DAMPING_NAMES:
        if name not in params:
            continue
        value = params[name]
        is_seq = isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
        shape = _shape(value) if is_seq else ()
        if is_seq and shape == ():
            value, is_seq = np.asarray(value).item(), False
        if not is_seq:
            out[name] = _damping_value(name, value)
            continue
        if shape is None or len(shape) != 1 or shape[0] != n - 1:
            what = "elastic modes" if name == DAMPING_RATIO else "joints"
            got = "a ragged or too deeply nested sequence" if shape is None else f"shape {shape}"
            raise ParameterError(f"parameter {name!r} must be a scalar or have length {n - 1} "
                                 f"(N - 1 {what}, N = {n}), got {got}")
        items: Sequence[Any] = value
        out[name] = tuple(_damping_value(name, v, f"[{i}]") for i, v in enumerate(items))
    return out


def _fraction(value: object, where: str = "") -> float:
    """One thruster position: a finite real number in [0, 1]."""
    name = f"parameter {POSITION + where!r} (thruster position)"
    x = real_number(name, value, error=ParameterError)
    if not 0.0 <= x <= 1.0:
        raise ParameterError(f"{name} must be in [0, 1] (a fraction of the segment height "
                             f"from its base; 1 is the top), got {x!r}")
    return x


def resolve_position(value: object, n_segments: int, *,
                     uniform: bool = False) -> float | tuple[float, ...]:
    """Validate a thruster position ``s``: a float for a scalar, a tuple for a sequence.

    Parameters
    ----------
    value : float or sequence of float
        One fraction in [0, 1] for every thruster, or one per segment (length
        N, bottom first).
    n_segments : int
    uniform : bool, default False
        ``True``: only a scalar is accepted (a uniform symbolic model has one
        symbol ``s``).

    Returns
    -------
    float or tuple of float

    Raises
    ------
    ParameterError
        A value that is not a real number (bools, strings, NaN), outside
        [0, 1], a sequence of the wrong length, or a sequence for ``uniform``.
    """
    n = n_segments
    is_seq = isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
    shape = _shape(value) if is_seq else ()
    if is_seq and shape == ():
        value, is_seq = np.asarray(value).item(), False
    if not is_seq:
        return _fraction(value)
    if uniform:
        raise ParameterError(
            f"parameter {POSITION!r} (thruster position) is a sequence, but the model is "
            f"uniform (one position for every thruster); derive it with uniform=False for "
            f"per-segment positions")
    if shape is None or len(shape) != 1 or shape[0] != n:
        got = "a ragged or too deeply nested sequence" if shape is None else f"shape {shape}"
        raise ParameterError(f"parameter {POSITION!r} (thruster position) must be a scalar "
                             f"or have length {n} (N segments), got {got}")
    items: Sequence[Any] = value  # type: ignore[assignment]
    return tuple(_fraction(v, f"[{i}]") for i, v in enumerate(items))


def check_no_positions(params: Mapping[str, Any], n_segments: int,
                       hint: str) -> float | tuple[float, ...]:
    """``params["s"]`` validated, for a model whose thrusters are at the segment tops: only
    ``s = 1`` is accepted (the value is returned); otherwise a :class:`ParameterError`
    ending with ``hint`` (what to use instead)."""
    s = resolve_position(params[POSITION], n_segments)
    if np.all(np.asarray(s) == 1.0):
        return s
    raise ParameterError(
        f"parameter {POSITION!r} (thruster position) is {s!r}, but this model has its "
        f"thrusters at the segment tops (s = 1); {hint}")


def resolve_parameter_batch(params: Mapping[str, Any], n_segments: int, *, uniform: bool,
                            positions: bool = False
                            ) -> tuple[dict[str, np.ndarray], tuple[int, ...]]:
    """Validate a mapping of parameter *arrays* (many parameter sets at once), vectorised.

    Parameters
    ----------
    params : mapping
        Keys among ``m, I, h, k, T``; missing keys take their :data:`VEGA`
        value. Uniform model: each value is a scalar or an array, and all
        broadcast together to the batch shape ``S``. Non-uniform model:
        ``m, I, h`` have shape ``S' + (N,)`` and ``k`` shape ``S' + (N - 1,)``
        (the last axis runs over segments or springs; a scalar or a shape
        ``(N,)`` value is the same for every set), ``T`` has shape ``S'``;
        the ``S'`` broadcast to ``S``. ``s`` (thruster positions, only for
        ``positions``; default 1) is shaped like ``T`` (uniform) or like ``m``.
    n_segments : int
    uniform : bool
    positions : bool, default False
        Whether the model has thruster positions; without, ``s`` may only be 1.

    Returns
    -------
    resolved : dict of ndarray
        Float arrays broadcast to ``S`` (uniform) or ``S + (N,)``,
        ``S + (N - 1,)``, ``S`` (non-uniform).
    batch_shape : tuple of int
        ``S``.

    Raises
    ------
    ParameterError
        Unknown keys, values that are not real numbers, shapes that do not
        broadcast or whose last axis is not the number of segments/springs,
        and any non-finite or non-positive value (negative for ``T``, outside
        [0, 1] for ``s``; the message names the parameter, the first offending
        parameter set and the value).
    """
    n = check_segments(n_segments)
    _check_keys(params)
    given = [name for name in DAMPING_NAMES if name in params]
    if given:
        raise ParameterError(
            f"parameter(s) {', '.join(map(repr, given))} (damping) are not taken by a batch of "
            f"parameter sets: a batch holds M, K, B, C only; build the damped models one set "
            f"at a time with numeric(params) or segrocket.rocket_matrices(N, params)")
    lengths = {"m": n, "I": n, "h": n, "k": n - 1, POSITION: n}
    arrays: dict[str, np.ndarray] = {}
    batch_shapes: list[tuple[int, ...]] = []
    if not positions and POSITION in params:
        _check_batch_ones(params[POSITION])
    for name in (*PARAMETER_NAMES, POSITION) if positions else PARAMETER_NAMES:
        if name == "k" and n == 1 and name not in params:
            arrays[name] = np.zeros((0,)) if not uniform else np.asarray(VEGA[name])
            continue
        value = params.get(name, 1.0 if name == POSITION else VEGA[name])
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":  # bool, complex, strings, objects
            raise ParameterError(f"parameter {name!r} must be an array of real numbers, "
                                 f"got dtype {raw.dtype}")
        arr = raw.astype(float)
        if not uniform and name != "T":
            if arr.ndim == 0:
                arr = np.broadcast_to(arr, (lengths[name],))
            if arr.shape[-1] != lengths[name]:
                what = "N - 1 springs" if name == "k" else "N segments"
                raise ParameterError(
                    f"parameter {name!r} must have last axis of length {lengths[name]} "
                    f"({what}, N = {n}), got shape {arr.shape}")
            batch_shapes.append(arr.shape[:-1])
        else:
            batch_shapes.append(arr.shape)
        arrays[name] = arr
    try:
        batch = np.broadcast_shapes(*batch_shapes)
    except ValueError:
        shapes = ", ".join(f"{k}: {a.shape}" for k, a in arrays.items())
        raise ParameterError(f"parameter arrays do not broadcast to one batch shape ({shapes})") \
            from None
    sets = float(np.prod(batch, dtype=float))
    # the evaluated M, K, B, C of every set, twice (the terms and their sum)
    check_work(f"a batch of {sets:.6g} parameter sets {batch} (N = {n})",
               2 * 8 * sets * (4 * n * n + n), error=ParameterError)
    out = {}
    for name, arr in arrays.items():
        tail = arr.shape[-1:] if (not uniform and name != "T") else ()
        arr = np.broadcast_to(arr, batch + tail)
        if arr.size:
            _check_positive_finite_array(name, arr, tail)
        out[name] = arr
    return out, batch


def _check_batch_ones(value: object) -> None:
    """``s`` given to a batch of a model without positions: only ones are accepted."""
    raw = np.asarray(value)
    if raw.dtype.kind not in "iuf":
        raise ParameterError(f"parameter {POSITION!r} must be an array of real numbers, "
                             f"got dtype {raw.dtype}")
    if not np.all(raw == 1.0):
        raise ParameterError(
            f"parameter {POSITION!r} (thruster position) has values other than 1, but this "
            f"model has its thrusters at the segment tops (s = 1); {_POSITIONS_HINT}")


def _shape(value: object) -> tuple[int, ...] | None:
    """``np.shape(value)``, or ``None`` for a ragged or too deeply nested sequence."""
    try:
        return tuple(np.shape(value))  # type: ignore[call-overload]
    except (ValueError, TypeError, RecursionError):
        return None


def _check_keys(params: object) -> None:
    if not isinstance(params, Mapping):
        raise ParameterError(
            f"parameters must be a mapping with keys {', '.join(PARAMETER_NAMES)}, "
            f"got {type(params).__name__}"
        )
    unknown = sorted(set(params) - {*PARAMETER_NAMES, POSITION, *DAMPING_NAMES}, key=str)
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(map(repr, unknown))}; "
            f"the parameters are {', '.join(PARAMETER_NAMES)} (and {POSITION}, the "
            f"thruster position; {DAMPING_RATIO}, the modal damping ratios; {DASHPOT}, the "
            f"joint dashpots)"
        )


def _check_positive_finite_array(name: str, arr: np.ndarray, tail: tuple[int, ...]) -> None:
    if name == POSITION:
        sign = ((arr < 0.0) | (arr > 1.0), "in [0, 1] (thruster position)")
    elif name == "T":
        sign = (arr < 0.0, f">= 0 ({UNITS[name]})")
    else:
        sign = (arr <= 0.0, f"positive ({UNITS[name]})")
    for bad, rule in ((~np.isfinite(arr), "finite"), sign):
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            count = int(bad.sum())
            batch_index = index[:len(index) - len(tail)]
            if not batch_index:
                where = "every parameter set"
            else:
                where = f"parameter set {batch_index[0] if len(batch_index) == 1 else batch_index}"
            seg = f"[{index[-1]}]" if tail else ""
            raise ParameterError(
                f"parameter {name + seg!r} must be {rule}; {where} has {float(arr[index])!r}"
                f" ({count} offending value{'s' if count > 1 else ''})")


def check_matrices(matrices: Mapping[str, np.ndarray], params: Mapping[str, Any]) -> None:
    """Raise a :class:`ParameterError` if evaluated matrices overflowed or underflowed.

    ``matrices`` holds ``M, K, B, C`` (one model or a batch, ``S + (rows, cols)``)
    evaluated at valid ``params``. An entry that is inf or NaN is an overflow of the
    double range (e.g. ``m = 1e300, h = 1e10``: ``m h^2`` exceeds 1.8e308); a diagonal
    entry of ``M`` (a sum of positive terms) that is 0 is an underflow (e.g. ``m = I =
    1e-300``). The message names the entry and the parameter values and suggests
    other units.
    """
    for name, value in matrices.items():
        arr = np.asarray(value)
        with np.errstate(over="ignore", invalid="ignore"):
            if np.isfinite(np.sum(arr)):  # fast path: one pass, no temporaries
                continue
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            idx = [int(i) for i in bad[0]]
            raise ParameterError(
                f"the parameters overflow the double range: {name}{_where(idx[:-2], idx[-2:])} "
                f"is {float(arr[tuple(idx)])!r} (a magnitude above 1.8e308) for "
                f"{_shown(params, idx[:-2])}; "
                f"rescale the units (e.g. t, km, MN)")
    diagonal = np.diagonal(np.asarray(matrices["M"]), axis1=-2, axis2=-1)
    if diagonal.size and float(np.min(diagonal)) > 0:
        return
    bad = np.argwhere(~(diagonal > 0))
    if bad.size:
        idx = [int(i) for i in bad[0]]
        raise ParameterError(
            f"the parameters underflow the double range: M{_where(idx[:-1], idx[-1:] * 2)} "
            f"is {float(diagonal[tuple(idx)])!r} (a sum of positive terms below 2.2e-308) "
            f"for {_shown(params, idx[:-1])}; rescale the units (e.g. g, mm)")


def _shown(params: Mapping[str, Any], batch: list[int]) -> str:
    """``"m = 1e+300, h = 1e+10, ..."``: the values of one parameter set (of a batch)."""
    parts = []
    for key, value in params.items():
        arr = np.asarray(value, dtype=float)
        if batch and arr.ndim >= len(batch):
            arr = arr[tuple(batch)]
        values = [f"{float(x):.3g}" for x in arr.ravel()[:4]]
        more = ", ..." if arr.size > 4 else ""
        parts.append(f"{key} = {values[0]}" if arr.ndim == 0 else
                     f"{key} = [{', '.join(values)}{more}]")
    return ", ".join(parts)


def _where(batch: list[int], entry: list[int]) -> str:
    """``"[0, 1]"`` for one model, ``"[0, 1] of parameter set 7"`` in a batch."""
    text = f"[{', '.join(map(str, entry))}]"
    if batch:
        text += f" of parameter set {batch[0] if len(batch) == 1 else tuple(batch)}"
    return text


def resolve_any(params: Mapping[str, Any] | None, n_segments: int) -> Resolved:
    """Validate a parameter mapping for the numeric route: uniform when every value is a
    scalar, per-segment (tuples) as soon as one of ``m, I, h, k`` is a sequence. The
    thrust may be 0 here (a rocket without thrust: a free-free chain). The thruster
    position ``s`` (a scalar or one per segment, in [0, 1]) is kept as given (a float or
    a tuple) and only when given; it does not make the other parameters per-segment. So are
    the damping parameters ``zeta`` and ``c`` (:func:`resolve_damping`)."""
    n = check_segments(n_segments)
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ParameterError(f"parameters must be a mapping with keys m, I, h, k, T, got "
                             f"{type(params).__name__}")
    rest = {key: value for key, value in params.items()
            if key not in ("T", POSITION, *DAMPING_NAMES)}
    per_segment = any(isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, (str, bytes))
                      and np.ndim(v) > 0 for v in rest.values())
    resolved = resolve_parameters(rest, n, uniform=not per_segment)
    resolved["T"] = positive_number("parameter 'T'", params.get("T", VEGA["T"]),
                                    error=ParameterError, allow_zero=True, unit=UNITS["T"])
    if POSITION in params:
        resolved[POSITION] = resolve_position(params[POSITION], n)
    resolved.update(resolve_damping(params, n))
    return resolved
