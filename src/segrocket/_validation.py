"""Input checks and immutable containers shared by every layer (private).

The public entry points validate their arguments here, so that every
message has the same shape: the argument's name, the value received and the
rule it breaks.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, SupportsFloat, TypeVar, cast

import numpy as np
import numpy.typing as npt

from ._errors import (
    ArgumentTypeError,
    DataError,
    NameLookupError,
    OptionError,
    SegrocketError,
    ShapeError,
    SpectrumError,
)

__all__ = [
    "FloatArray",
    "FrozenDict",
    "freeze",
    "as_finite_matrix",
    "as_finite_vector",
    "check_bool",
    "check_choice",
    "check_work",
    "integer",
    "check_pencil",
    "check_products",
    "check_scales",
    "check_type",
    "describe_entries",
    "lookup_name",
    "parse_signed_name",
    "positive_number",
    "readonly",
    "real_number",
]

#: A float64 numpy array (the type of every numeric result).
FloatArray = npt.NDArray[np.float64]

_V = TypeVar("_V")
_T = TypeVar("_T")


class FrozenDict(Mapping[str, _V]):
    """A read-only mapping (a result's named values). Picklable, unlike ``MappingProxyType``."""

    __slots__ = ("_data",)
    _data: dict[str, _V]

    def __init__(self, data: Mapping[str, _V] | None = None) -> None:
        object.__setattr__(self, "_data", dict(data or {}))

    def __getitem__(self, key: str) -> _V:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("FrozenDict is read-only")

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenDict, (dict(self._data),))

    def __repr__(self) -> str:
        return repr(self._data)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return dict(self._data) == dict(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]  # mutable values: not hashable, like dict


def freeze(obj: object, arrays: Sequence[str] = (), names: Sequence[str] = (),
           mappings: Sequence[str] = ()) -> None:
    """In a frozen dataclass's ``__post_init__``: make the fields ``arrays`` read-only float
    arrays (``None`` stays ``None``), ``names`` tuples and ``mappings`` :class:`FrozenDict`."""
    for name in arrays:
        value = getattr(obj, name)
        object.__setattr__(obj, name, None if value is None else readonly(value))
    for name in names:
        object.__setattr__(obj, name, tuple(getattr(obj, name)))
    for name in mappings:
        object.__setattr__(obj, name, FrozenDict(getattr(obj, name)))


def readonly(array: npt.ArrayLike) -> FloatArray:
    """A float64 copy-free view of ``array`` that cannot be written to."""
    arr = np.asarray(array, dtype=float)
    if arr.flags.writeable:
        arr = arr.view()
        arr.flags.writeable = False
    return arr


def describe_entries(indices: npt.ArrayLike, values: npt.ArrayLike, limit: int = 5) -> str:
    """``"entries [3, 7] are [nan, -1.0]"``, shortened to ``limit`` entries."""
    idx = [int(i) for i in np.asarray(indices).ravel()]
    vals = [float(v) for v in np.asarray(values)[idx]]
    more = f" (and {len(idx) - limit} more)" if len(idx) > limit else ""
    return f"entries {idx[:limit]} are {vals[:limit]}{more}"


def check_type(name: str, value: _T, kind: type | tuple[type, ...], hint: str = "") -> _T:
    """``value`` if it is an instance of ``kind``; otherwise an :class:`ArgumentTypeError`."""
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise ArgumentTypeError(f"{name} must be a {names}{hint}, got {type(value).__name__}")
    return value


def check_bool(name: str, value: object) -> bool:
    """``value`` as a ``bool``; only ``True``/``False`` (and numpy booleans) are accepted."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ArgumentTypeError(f"{name} must be True or False, got {value!r}")


def check_choice(name: str, value: object, choices: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``choices``; otherwise an :class:`OptionError`."""
    if isinstance(value, str) and value in choices:
        return value
    raise OptionError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")


def integer(name: str, value: object, *, low: int | None = None, high: int | None = None,
            error: type[SegrocketError] = OptionError, rule: str = "") -> int:
    """``value`` as an ``int``: a Python or numpy integer (not a bool, a float or a string)
    in ``low..high`` (either bound optional); otherwise ``error`` naming ``name``, the value
    and the range (``rule`` adds why the range is what it is)."""
    if low is None:
        bounds = "" if high is None else f" <= {high}"
    else:
        bounds = f" >= {low}" if high is None else f" in {low}..{high}"
    why = f" ({rule})" if rule else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        hint = (f"; pass int({value!r}) if that is what you mean"
                if isinstance(value, (float, np.floating)) and float(value).is_integer() else "")
        raise error(f"{name} must be an integer{bounds}{why}, got {_short(value)} of type "
                    f"{type(value).__name__}{hint}")
    number = int(value)
    if (low is not None and number < low) or (high is not None and number > high):
        raise error(f"{name} must be an integer{bounds}{why}, got {_short(number)}")
    return number


#: The memory a call may plan to use [bytes]: a call whose estimate is larger refuses before
#: it starts (:func:`check_work`), instead of running out of memory or for hours.
MAX_WORK_BYTES = 4 * 2**30


def check_work(what: str, n_bytes: float, *, hint: str = "",
               error: type[SegrocketError] = OptionError) -> None:
    """Refuse, before any work, a call whose arrays would take more than
    :data:`MAX_WORK_BYTES`.

    ``what`` names the call and the size that drives it (``"rocket_matrices(N = 100000)"``),
    ``n_bytes`` its estimate (the largest arrays it allocates at once), ``hint`` what to do
    instead.
    """
    if not n_bytes <= MAX_WORK_BYTES:
        more = f"; {hint}" if hint else ""
        raise error(f"{what} would need about {_bytes(n_bytes)} of memory, more than the "
                    f"{_bytes(MAX_WORK_BYTES)} a call may plan for{more}")


def _bytes(n: float) -> str:
    if not math.isfinite(n) or n >= 2**80:
        return f"{n:.3g} bytes"
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.3g} bytes"


def real_number(name: str, value: object, *, error: type[SegrocketError] = DataError,
                finite: bool = True) -> float:
    """``value`` as a float: a real number, not a bool, a string or a complex number."""
    if type(value) is float:  # the common case, without the abstract-class checks
        if finite and not math.isfinite(value):
            raise error(f"{name} must be finite, got {value!r}")
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            value = value.item()
        else:
            raise error(f"{name} must be a real number, got {value!r} "
                        f"of type {type(value).__name__}")
    try:
        x = float(cast(SupportsFloat, value))
    except OverflowError:  # a huge int
        raise error(f"{name} must be a real number within the double range, got "
                    f"{_short(value)}") from None
    if finite and not math.isfinite(x):
        raise error(f"{name} must be finite, got {x!r}")
    return x


def positive_number(name: str, value: object, *, error: type[SegrocketError] = DataError,
                    allow_zero: bool = False, unit: str = "") -> float:
    """A finite real number > 0 (or >= 0 with ``allow_zero``)."""
    x = real_number(name, value, error=error)
    if x < 0 or (x == 0 and not allow_zero):
        rule = ">= 0" if allow_zero else "positive"
        raise error(f"{name} must be {rule}{f' ({unit})' if unit else ''}, got {x!r}")
    return x


#: The largest double (about 1.8e308) and the smallest normal one (about 2.2e-308).
_HUGE = float(np.finfo(float).max)
_TINY = float(np.finfo(float).tiny)


def check_pencil(M: FloatArray, K: FloatArray, B: FloatArray, C: FloatArray) -> None:
    """Before solving ``K v = lambda M v`` (finite square ``M``, ``K``, ``B`` with n rows, ``C``
    with n columns): a :class:`SpectrumError` if ``M`` is singular to working precision
    (condition number above 1 / eps), a :class:`DataError` if ``M`` underflows or if the
    eigenvalues (at most ``||K|| / s_min(M)``), the modal inputs (scale ``||B|| / s_min(M)``)
    or outputs (``||C||``, unit mode shapes) overflow the double range, so that an overflow
    is never reported as a singular mass matrix. One SVD of ``M``; logarithms."""
    try:
        s = np.linalg.svd(M, compute_uv=False)
    except np.linalg.LinAlgError:
        s = np.zeros(1)
    if s[0] == 0 or s[-1] <= np.finfo(float).eps * s[0]:
        cond = "inf" if s[-1] == 0 else f"1e{math.log10(s[0]) - math.log10(s[-1]):.0f}"
        raise SpectrumError(f"the mass matrix is singular to working precision (condition "
                            f"number {cond}): it has no inverse, so no modal form")
    if s[0] < _TINY:
        raise DataError(f"the mass matrix underflows the double range: its largest singular "
                        f"value is {float(s[0]):.3g}, below {_TINY:.3g}; rescale M (other units)")
    room = math.log10(_HUGE) - 1
    for name, X, what, by in (("K", K, "the eigenvalues of K v = λ M v", float(s[-1])),
                              ("B", B, "the modal inputs b = V^-1 M^-1 B", float(s[-1])),
                              ("C", C, "the modal outputs c = C V", 1.0)):
        top = float(np.abs(X).max(initial=0.0))
        if top == 0.0:
            continue
        scale = math.log10(top) + 0.5 * math.log10(X.size) - math.log10(by)
        if scale > room:
            raise DataError(
                f"{what} overflow the double range: max |{name}| = {top:.3g}"
                + (f" against the smallest singular value of M, {by:.3g}" if name != "C" else "")
                + f" (a scale of 1e{scale:.0f}); rescale {name} (other units)")


def check_products(b: FloatArray, c: FloatArray, *, where: Any = None,
                   eigenvalues: FloatArray | None = None) -> None:
    """A :class:`DataError` if a product ``b_i c_i`` (arrays broadcast together, modes on
    the last axis) overflows to inf or underflows to 0 from non-zero factors.

    With ``eigenvalues`` (1-D data of one chain, Section 2): also if the chain's
    quantities built from them leave the double range: ``a_i = sqrt(b_i / c_i)``, the
    first mass ``1 / sum b_i c_i`` and, for ``lambda_i > 0``, the static compliance
    ``sum b_i c_i / lambda_i`` and its inverse (the ground spring). ``where(index)``
    names an offending entry (default ``"mode i"``). Logarithms: nothing overflows here.
    """
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        products = b * c
        over = ~np.isfinite(products)
        under = (products == 0) & (b != 0) & (c != 0)
    name = where or (lambda index: f"mode {index[-1] + 1}")
    for bad, kind in ((over, "overflows"), (under, "underflows")):
        hits = np.argwhere(bad)
        if hits.size:
            index = tuple(int(i) for i in hits[0])
            bi, ci = np.broadcast_arrays(b, c)
            raise DataError(
                f"b_i c_i {kind} the double range for {name(index)}: b_i = "
                f"{float(bi[index]):.3g}, c_i = {float(ci[index]):.3g} (the product is "
                f"{'not zero' if kind == 'underflows' else 'finite'} in exact arithmetic); "
                f"rescale b and c (only the products b_i c_i matter)")
    if eigenvalues is None:
        return
    usable = (b != 0) & (c != 0)
    log_b = np.log10(np.abs(np.where(usable, b, 1.0)))
    log_c = np.log10(np.abs(np.where(usable, c, 1.0)))
    ratio = log_b - log_c
    bad_ratio = np.flatnonzero(np.abs(ratio) > _LOG_RANGE)
    if bad_ratio.size:
        i = int(bad_ratio[0])
        raise DataError(
            f"b_i / c_i = 1e{ratio[i]:.0f} for {name((i,))} is outside the double range, so "
            f"the chain's scaling a_i = sqrt(b_i / c_i) (Section 2.1) cannot be represented; "
            f"scale b by s and c by 1/s (the chain is the same)")
    log_p = np.where(usable, log_b + log_c, -np.inf)
    total = _log_sum(log_p)
    if usable.any() and abs(total) > _LOG_RANGE:
        raise DataError(
            f"sum of |b_i c_i| = 1e{total:.0f} is outside the double range of its inverse, the "
            f"chain's first mass 1 / sum b_i c_i; rescale b and c")
    lam = np.asarray(eigenvalues, dtype=float)
    positive = usable & (lam > 0)
    if lam.size and float(lam.min()) > 0 and positive.any():
        compliance = _log_sum(np.where(positive, log_p - np.log10(np.where(lam > 0, lam, 1.0)),
                                       -np.inf))
        if abs(compliance) > _LOG_RANGE:
            raise DataError(
                f"sum of b_i c_i / lambda_i = 1e{compliance:.0f} (the static compliance of the "
                f"grounded chain) is outside the double range of its inverse, the ground "
                f"spring k0; rescale the eigenvalues or b and c")


def check_scales(what: str, factors: Sequence[tuple[str, float, float]], *,
                 error: type[SegrocketError] = DataError) -> None:
    """An ``error`` if a product of the given magnitudes may leave the double range.

    ``factors`` are ``(label, value, power)``: ``value**power`` enters the entries of
    ``what`` (e.g. ``("omega", w, 2)``). Their log10, added over the factors above 1 (and
    over those below 1), bound every product of them; beyond :data:`_LOG_RANGE` the
    message names the largest contributors. Logarithms: nothing overflows here.
    """
    logs = [(label, power * math.log10(value)) for label, value, power in factors if value > 0]
    for direction, sign in (("overflow", 1.0), ("underflow", -1.0)):
        parts = sorted(((label, v) for label, v in logs if sign * v > 0),
                       key=lambda item: -abs(item[1]))
        total = sum(abs(v) for _, v in parts)
        if total > _LOG_RANGE:
            shown = ", ".join(f"{label} = 1e{v:.0f}" for label, v in parts[:3])
            raise error(f"{what} would {direction} the double range: {shown} (together "
                        f"1e{sign * total:.0f}); choose values of more moderate magnitude "
                        f"(other units)")


#: log10 of the double range, with room for sums of a few hundred terms.
_LOG_RANGE = math.log10(_HUGE) - 3


def _log_sum(logs: FloatArray) -> float:
    """``log10(sum(10**logs))`` without overflow (``-inf`` for an empty sum)."""
    top = float(np.max(logs, initial=-np.inf))
    if not math.isfinite(top):
        return top
    return top + math.log10(float(np.sum(10.0 ** (logs - top))))


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"


def _float_array(name: str, value: object, ndim: int) -> FloatArray:
    try:
        raw = np.asarray(value)
    except (ValueError, TypeError):  # ragged nested sequences
        raw = np.asarray(None)
    if raw.dtype.kind not in "iuf":
        raise ArgumentTypeError(f"{name} must be a {ndim}-D array of real numbers, got "
                                f"{_short(value)} (dtype {raw.dtype})")
    arr = raw.astype(float)
    if arr.ndim != ndim:
        raise ShapeError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    return arr


def as_finite_vector(name: str, value: object, length: int | None = None) -> FloatArray:
    """A 1-D float array, finite, non-empty, of the given length; otherwise a clear error."""
    arr = _float_array(name, value, 1)
    if length is not None and arr.shape[0] != length:
        raise ShapeError(f"{name} must have length {length}, got {arr.shape[0]}")
    if arr.shape[0] == 0:
        raise ShapeError(f"{name} must not be empty")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise DataError(f"{name} must be finite; {describe_entries(bad, arr)}")
    return arr


def as_finite_matrix(name: str, value: object,
                     shape: tuple[int | None, int | None] | None = None) -> FloatArray:
    """A 2-D float array, finite, of the given shape (``None`` entries are free)."""
    arr = _float_array(name, value, 2)
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and arr.shape[axis] != want:
                wanted = tuple("any" if s is None else s for s in shape)
                raise ShapeError(f"{name} must have shape {wanted}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{name} must be finite; it holds NaN or inf")
    return arr


def parse_signed_name(name: object) -> tuple[int, str]:
    """Split ``"-f2"`` into ``(-1, "f2")`` and ``"delta"`` into ``(1, "delta")``."""
    if not isinstance(name, str):
        raise NameLookupError(f"a name must be a string, got {name!r}")
    text = name.strip()
    if text.startswith("-"):
        return -1, text[1:].strip()
    if text.startswith("+"):
        return 1, text[1:].strip()
    return 1, text


def lookup_name(name: object, names: Sequence[str], kind: str) -> int:
    """Index of ``name`` in ``names``; a :class:`NameLookupError` listing them otherwise."""
    if isinstance(name, str) and name in names:
        return list(names).index(name)
    raise NameLookupError(f"unknown {kind} {name!r}; the {kind}s are {', '.join(names)}")
