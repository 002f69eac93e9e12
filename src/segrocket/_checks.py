"""Input checks shared by the numeric core (private)."""

from __future__ import annotations

import numpy as np

from .errors import ShapeError

__all__ = ["as_finite_vector", "as_finite_matrix", "describe_entries"]


def describe_entries(indices, values, limit: int = 5) -> str:
    """``"entries [3, 7] are [nan, -1.0]"``, shortened to ``limit`` entries."""
    idx = [int(i) for i in indices]
    vals = [float(v) for v in np.asarray(values)[idx]]
    more = f" (and {len(idx) - limit} more)" if len(idx) > limit else ""
    return f"entries {idx[:limit]} are {vals[:limit]}{more}"


def _float_array(name: str, value, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a {ndim}-D array of real numbers, got {value!r}") from None
    if arr.ndim != ndim:
        raise ShapeError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    return arr


def as_finite_vector(name: str, value, length: int | None = None) -> np.ndarray:
    """A 1-D float array, finite, of the given length; otherwise a clear error."""
    arr = _float_array(name, value, 1)
    if length is not None and arr.shape[0] != length:
        raise ShapeError(f"{name} must have length {length}, got {arr.shape[0]}")
    if arr.shape[0] == 0:
        raise ShapeError(f"{name} must not be empty")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name} must be finite; {describe_entries(bad, arr)}")
    return arr


def as_finite_matrix(name: str, value, shape=None) -> np.ndarray:
    """A 2-D float array, finite, of the given shape (None entries are free)."""
    arr = _float_array(name, value, 2)
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and arr.shape[axis] != want:
                raise ShapeError(f"{name} must have shape "
                                 f"{tuple('any' if s is None else s for s in shape)}, "
                                 f"got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; it holds NaN or inf")
    return arr
