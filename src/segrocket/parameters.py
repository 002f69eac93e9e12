"""Physical parameters of the segmented rocket and their validation.

This module is numeric only (no SymPy) so that the numeric core can use it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np

from .errors import ParameterError, SegmentCountError

__all__ = ["VEGA", "PARAMETER_NAMES", "check_segments", "resolve_parameters"]

#: Table 1 of the paper: parameters representative of the Vega launcher.
#: ``m`` segment mass [kg], ``I`` segment moment of inertia about its own mass
#: centre [kg m^2], ``h`` segment height [m], ``k`` torsional spring stiffness
#: [N m / rad], ``T`` engine thrust [N].
VEGA = MappingProxyType({"m": 5.0e4, "I": 5.0e5, "h": 10.0, "k": 6.0e7, "T": 2.3e6})

#: Parameter keys, in the order used everywhere in segrocket.
PARAMETER_NAMES = ("m", "I", "h", "k", "T")

_UNITS = {"m": "kg", "I": "kg m^2", "h": "m", "k": "N m/rad", "T": "N"}


def check_segments(n_segments) -> int:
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


def _positive_finite(name: str, value, where: str = "") -> float:
    label = f"{name}{where}"
    if isinstance(value, bool):
        raise ParameterError(f"parameter {label!r} must be a positive finite number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"parameter {label!r} must be a positive finite number, got {value!r}"
        ) from None
    if not math.isfinite(x):
        raise ParameterError(f"parameter {label!r} must be finite, got {x!r}")
    if x <= 0.0:
        raise ParameterError(
            f"parameter {label!r} must be positive ({_UNITS[name]}), got {x!r}"
        )
    return x


def resolve_parameters(params: Mapping | None, n_segments: int, *, uniform: bool) -> dict:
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

    Returns
    -------
    dict
        ``{"m": ..., "I": ..., "h": ..., "k": ..., "T": ...}`` with floats
        (uniform) or tuples of floats of the right lengths (non-uniform).

    Raises
    ------
    ParameterError
        For unknown keys, non-finite or non-positive values, sequences given
        to a uniform model, or sequences of the wrong length.
    """
    n = check_segments(n_segments)
    if params is None:
        params = {}
    if not isinstance(params, Mapping):
        raise ParameterError(
            f"parameters must be a mapping with keys {', '.join(PARAMETER_NAMES)}, "
            f"got {type(params).__name__}"
        )
    unknown = sorted(set(params) - set(PARAMETER_NAMES), key=str)
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(map(repr, unknown))}; "
            f"the parameters are {', '.join(PARAMETER_NAMES)}"
        )
    lengths = {"m": n, "I": n, "h": n, "k": n - 1}
    out = {}
    for name in PARAMETER_NAMES:
        value = params.get(name, VEGA[name])
        is_seq = isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
        if is_seq and np.ndim(value) == 0:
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
        if np.ndim(value) != 1 or len(value) != lengths[name]:
            what = "N - 1 springs" if name == "k" else "N segments"
            raise ParameterError(
                f"parameter {name!r} must have length {lengths[name]} ({what}, N = {n}), "
                f"got shape {np.shape(value)}"
            )
        out[name] = tuple(_positive_finite(name, v, f"[{i}]") for i, v in enumerate(value))
    return out
