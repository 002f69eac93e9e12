"""The distributions of a Monte-Carlo campaign: :class:`Normal`, :class:`Uniform`,
:class:`LogNormal` and :class:`Fixed` (public as ``segrocket.<Name>``).

A distribution describes one dispersed parameter. Its numbers are scalars or arrays that
broadcast to the parameter's shape (a scalar such as the thrust ``T``, or one value per
segment for ``m, I, h`` and per joint for ``k``), so a per-segment parameter gets one
independent draw per segment. Each is absolute (``Normal(6e7, 3e6)``) or relative to the
nominal value (``Normal(rel=0.05)``: a standard deviation of 5 % of the nominal), where the
nominal comes from the model given to :func:`segrocket.monte_carlo` (or an explicit
``mean=``/``median=``/``value=``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .._display import html_table
from .._errors import ParameterError, ShapeError
from .._validation import FloatArray

__all__ = ["Distribution", "Normal", "Uniform", "LogNormal", "Fixed"]


def _numbers(name: str, value: object, *, positive: bool = False,
             allow_zero: bool = True) -> FloatArray | None:
    """``value`` as a finite float array (``None`` stays ``None``); a ParameterError else."""
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number or an array of them, got "
                             f"{value!r}") from None
    if arr.ndim > 1 or isinstance(value, (bool, np.bool_, str)):
        raise ParameterError(f"{name} must be a real number or a 1-D array of them (one per "
                             f"segment), got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {arr.tolist()}")
    if positive and (np.any(arr < 0) or (not allow_zero and np.any(arr == 0))):
        rule = ">= 0" if allow_zero else "positive"
        raise ParameterError(f"{name} must be {rule}, got {arr.tolist()}")
    arr.flags.writeable = False
    return arr


def _text(value: FloatArray | None) -> str:
    if value is None:
        return "nominal"
    return f"{float(value):.6g}" if value.ndim == 0 else \
        "[" + ", ".join(f"{v:.4g}" for v in value) + "]"


@dataclass(frozen=True, eq=False)
class Distribution:
    """Base class of the dispersions (not instantiated itself).

    Attributes
    ----------
    rel : float or None
        The relative form's scatter (see the subclasses), ``None`` for the absolute form.

    Examples
    --------
    >>> from segrocket import Normal
    >>> from segrocket.app._dispersions import Distribution
    >>> isinstance(Normal(rel=0.1), Distribution)
    True
    """

    rel: Any = None

    def _fields(self) -> dict[str, FloatArray | None]:
        raise NotImplementedError

    def center(self, nominal: FloatArray | None) -> FloatArray:
        """The distribution's centre (mean, midpoint, median or value) for a nominal value.

        Parameters
        ----------
        nominal : ndarray or None
            The model's nominal value of the parameter (``None``: none is known).

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError
            If the centre is the nominal value and none is known.
        """
        raise NotImplementedError

    def draw(self, rng: np.random.Generator, nominal: FloatArray | None,
             shape: tuple[int, ...]) -> FloatArray:
        """One draw of the parameter, of ``shape`` (the same numbers of ``rng`` every time).

        Parameters
        ----------
        rng : numpy.random.Generator
            The sample's generator.
        nominal : ndarray or None
            The nominal value (for the relative form and a default centre).
        shape : tuple of int
            The parameter's shape: ``()`` or ``(n,)``.

        Returns
        -------
        ndarray of shape ``shape``

        Raises
        ------
        ParameterError, ShapeError
            No nominal value where one is needed, or numbers that do not broadcast.
        """
        raise NotImplementedError

    def _centre_or_nominal(self, value: FloatArray | None, nominal: FloatArray | None,
                           name: str) -> FloatArray:
        if value is not None:
            return value
        if nominal is None:
            raise ParameterError(f"{type(self).__name__} without {name} needs the nominal "
                                 f"value from the model; give {name}= (a callable model has "
                                 f"no nominal values)")
        return nominal

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description: ``{"kind": "Normal", "mean": ..., ...}``.

        Returns
        -------
        dict

        Examples
        --------
        >>> from segrocket import Uniform
        >>> Uniform(0.0, 0.005).to_dict()
        {'kind': 'Uniform', 'low': 0.0, 'high': 0.005, 'rel': None}
        """
        out: dict[str, Any] = {"kind": type(self).__name__}
        for key, value in self._fields().items():
            out[key] = None if value is None else value.tolist()
        return out

    def __repr__(self) -> str:
        parts = [f"{k}={_text(v)}" for k, v in self._fields().items()
                 if v is not None or k in ("mean", "median", "value")]
        return f"{type(self).__name__}({', '.join(parts)})"

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["field", "value"]]
        rows += [[k, _text(v) if v is not None else "-"] for k, v in self._fields().items()]
        return html_table(rows, f"{type(self).__name__} dispersion")


def _broadcast(value: FloatArray, shape: tuple[int, ...], what: str) -> FloatArray:
    try:
        return np.broadcast_to(value, shape)
    except ValueError:
        raise ShapeError(f"{what} of shape {value.shape} does not fit the parameter's shape "
                         f"{shape}") from None


@dataclass(frozen=True, eq=False, repr=False)
class Normal(Distribution):
    """A normal (Gaussian) dispersion: ``X = mean + std Z``, ``Z ~ N(0, 1)``.

    Parameters
    ----------
    mean : float or array_like, optional
        The mean (default: the nominal value of the model).
    std : float or array_like, optional
        Absolute standard deviation, >= 0. Give ``std`` or ``rel``.
    rel : float or array_like, optional
        Relative standard deviation: ``std = rel * |mean|``.

    Attributes
    ----------
    mean, std, rel : ndarray or None

    Raises
    ------
    ParameterError
        Neither or both of ``std`` and ``rel``, or non-finite or negative numbers.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import Normal
    >>> d = Normal(rel=0.1)
    >>> d
    Normal(mean=nominal, rel=0.1)
    >>> x = d.draw(np.random.default_rng(0), np.array([1.0, 2.0]), (2,))
    >>> x.shape
    (2,)
    """

    mean: Any = None
    std: Any = None

    def __init__(self, mean: npt.ArrayLike | None = None, std: npt.ArrayLike | None = None,
                 *, rel: npt.ArrayLike | None = None) -> None:
        if (std is None) == (rel is None):
            raise ParameterError(f"Normal needs exactly one of std (absolute) and rel "
                                 f"(relative), got std={std!r}, rel={rel!r}")
        object.__setattr__(self, "mean", _numbers("Normal mean", mean))
        object.__setattr__(self, "std", _numbers("Normal std", std, positive=True))
        object.__setattr__(self, "rel", _numbers("Normal rel", rel, positive=True))

    def _fields(self) -> dict[str, FloatArray | None]:
        return {"mean": self.mean, "std": self.std, "rel": self.rel}

    def center(self, nominal: FloatArray | None) -> FloatArray:
        """The mean (the nominal value unless given).

        Parameters
        ----------
        nominal : ndarray or None

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError
            If no mean is given and no nominal value is known.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import Normal
        >>> float(Normal(rel=0.1).center(np.array(3.0)))
        3.0
        """
        return self._centre_or_nominal(self.mean, nominal, "mean")

    def draw(self, rng: np.random.Generator, nominal: FloatArray | None,
             shape: tuple[int, ...]) -> FloatArray:
        """One draw, ``mean + std * rng.standard_normal(shape)``.

        Parameters
        ----------
        rng : numpy.random.Generator
        nominal : ndarray or None
        shape : tuple of int

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError, ShapeError
            As for :meth:`Distribution.draw`.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import Normal
        >>> float(Normal(2.0, 0.0).draw(np.random.default_rng(1), None, ()))
        2.0
        """
        mean = _broadcast(self.center(nominal), shape, "Normal mean")
        std = self.std if self.rel is None else self.rel * np.abs(mean)
        assert std is not None
        return np.asarray(mean + _broadcast(std, shape, "Normal std")
                          * rng.standard_normal(shape), dtype=float)


@dataclass(frozen=True, eq=False, repr=False)
class Uniform(Distribution):
    """A uniform dispersion on ``[low, high]``, or ``nominal (1 +- rel)``.

    Parameters
    ----------
    low, high : float or array_like, optional
        The bounds (absolute form), ``low <= high``.
    rel : float or array_like, optional
        Relative half-width instead: ``[c - rel |c|, c + rel |c|]`` around the nominal
        value ``c`` (``rel=0.1``: +-10 %).

    Attributes
    ----------
    low, high, rel : ndarray or None

    Raises
    ------
    ParameterError
        Neither or both forms, ``low > high``, non-finite or negative ``rel``.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import Uniform
    >>> x = Uniform(rel=0.1).draw(np.random.default_rng(0), np.full(3, 6e7), (3,))
    >>> bool(np.all((5.4e7 <= x) & (x <= 6.6e7)))
    True
    """

    low: Any = None
    high: Any = None

    def __init__(self, low: npt.ArrayLike | None = None, high: npt.ArrayLike | None = None,
                 *, rel: npt.ArrayLike | None = None) -> None:
        absolute = low is not None or high is not None
        if absolute == (rel is not None) or (absolute and (low is None or high is None)):
            raise ParameterError(f"Uniform needs low and high (absolute) or rel (relative), "
                                 f"got low={low!r}, high={high!r}, rel={rel!r}")
        lo, hi = _numbers("Uniform low", low), _numbers("Uniform high", high)
        if lo is not None and hi is not None:
            try:
                bad = bool(np.any(lo > hi))
            except ValueError:
                raise ShapeError(f"Uniform low {lo.tolist()} and high {hi.tolist()} have "
                                 f"different lengths") from None
            if bad:
                raise ParameterError(f"Uniform needs low <= high, got low={lo.tolist()}, "
                                     f"high={hi.tolist()}")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        object.__setattr__(self, "rel", _numbers("Uniform rel", rel, positive=True))

    def _fields(self) -> dict[str, FloatArray | None]:
        return {"low": self.low, "high": self.high, "rel": self.rel}

    def _bounds(self, nominal: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        if self.rel is None:
            assert self.low is not None and self.high is not None
            return self.low, self.high
        c = self._centre_or_nominal(None, nominal, "low and high")
        return c - self.rel * np.abs(c), c + self.rel * np.abs(c)

    def center(self, nominal: FloatArray | None) -> FloatArray:
        """The midpoint ``(low + high) / 2`` (the nominal value in the relative form).

        Parameters
        ----------
        nominal : ndarray or None

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError
            The relative form without a nominal value.

        Examples
        --------
        >>> from segrocket import Uniform
        >>> float(Uniform(0.0, 0.005).center(None))
        0.0025
        """
        if self.rel is not None:
            return self._centre_or_nominal(None, nominal, "low and high")
        lo, hi = self._bounds(nominal)
        return np.asarray(0.5 * (lo + hi))

    def draw(self, rng: np.random.Generator, nominal: FloatArray | None,
             shape: tuple[int, ...]) -> FloatArray:
        """One draw, ``low + (high - low) * rng.random(shape)``.

        Parameters
        ----------
        rng : numpy.random.Generator
        nominal : ndarray or None
        shape : tuple of int

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError, ShapeError
            As for :meth:`Distribution.draw`.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import Uniform
        >>> float(Uniform(1.0, 1.0).draw(np.random.default_rng(0), None, ()))
        1.0
        """
        lo, hi = self._bounds(nominal)
        lo, hi = _broadcast(lo, shape, "Uniform low"), _broadcast(hi, shape, "Uniform high")
        return np.asarray(lo + (hi - lo) * rng.random(shape), dtype=float)


@dataclass(frozen=True, eq=False, repr=False)
class LogNormal(Distribution):
    """A log-normal dispersion: ``ln X ~ N(ln median, sigma^2)`` (always positive).

    Parameters
    ----------
    median : float or array_like, optional
        The median, > 0 (default: the nominal value).
    sigma : float or array_like, optional
        Standard deviation of ``ln X``, >= 0. Give ``sigma`` or ``rel``.
    rel : float or array_like, optional
        One standard deviation is a factor ``1 + rel``: ``sigma = ln(1 + rel)``.

    Attributes
    ----------
    median, sigma, rel : ndarray or None

    Raises
    ------
    ParameterError
        Neither or both of ``sigma`` and ``rel``, a median <= 0, negative numbers.

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import LogNormal
    >>> x = LogNormal(rel=0.2).draw(np.random.default_rng(0), np.array(5e4), ())
    >>> bool(x > 0)
    True
    """

    median: Any = None
    sigma: Any = None

    def __init__(self, median: npt.ArrayLike | None = None,
                 sigma: npt.ArrayLike | None = None, *,
                 rel: npt.ArrayLike | None = None) -> None:
        if (sigma is None) == (rel is None):
            raise ParameterError(f"LogNormal needs exactly one of sigma and rel, got "
                                 f"sigma={sigma!r}, rel={rel!r}")
        object.__setattr__(self, "median", _numbers("LogNormal median", median, positive=True,
                                                    allow_zero=False))
        object.__setattr__(self, "sigma", _numbers("LogNormal sigma", sigma, positive=True))
        object.__setattr__(self, "rel", _numbers("LogNormal rel", rel, positive=True))

    def _fields(self) -> dict[str, FloatArray | None]:
        return {"median": self.median, "sigma": self.sigma, "rel": self.rel}

    def center(self, nominal: FloatArray | None) -> FloatArray:
        """The median (the nominal value unless given).

        Parameters
        ----------
        nominal : ndarray or None

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError
            No median and no nominal value, or a nominal value <= 0.

        Examples
        --------
        >>> from segrocket import LogNormal
        >>> float(LogNormal(2.0, 0.1).center(None))
        2.0
        """
        c = self._centre_or_nominal(self.median, nominal, "median")
        if np.any(c <= 0):
            raise ParameterError(f"LogNormal needs a positive median, got {c.tolist()}")
        return c

    def draw(self, rng: np.random.Generator, nominal: FloatArray | None,
             shape: tuple[int, ...]) -> FloatArray:
        """One draw, ``median * exp(sigma * rng.standard_normal(shape))``.

        Parameters
        ----------
        rng : numpy.random.Generator
        nominal : ndarray or None
        shape : tuple of int

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError, ShapeError
            As for :meth:`Distribution.draw`.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import LogNormal
        >>> float(LogNormal(3.0, 0.0).draw(np.random.default_rng(0), None, ()))
        3.0
        """
        median = _broadcast(self.center(nominal), shape, "LogNormal median")
        sigma = self.sigma if self.rel is None else np.log1p(self.rel)
        assert sigma is not None
        return np.asarray(median * np.exp(_broadcast(sigma, shape, "LogNormal sigma")
                                          * rng.standard_normal(shape)), dtype=float)


@dataclass(frozen=True, eq=False, repr=False)
class Fixed(Distribution):
    """No dispersion: the parameter takes ``value`` (default the nominal) in every sample.

    Draws nothing from the sample's generator, so fixing a parameter leaves the draws of
    the others unchanged.

    Parameters
    ----------
    value : float or array_like, optional
        The value (default: the nominal value of the model).

    Attributes
    ----------
    value : ndarray or None
    rel : None

    Raises
    ------
    ParameterError
        Non-finite numbers.

    Examples
    --------
    >>> from segrocket import Fixed
    >>> Fixed(0.002)
    Fixed(value=0.002)
    """

    value: Any = None

    def __init__(self, value: npt.ArrayLike | None = None) -> None:
        object.__setattr__(self, "value", _numbers("Fixed value", value))
        object.__setattr__(self, "rel", None)

    def _fields(self) -> dict[str, FloatArray | None]:
        return {"value": self.value}

    def center(self, nominal: FloatArray | None) -> FloatArray:
        """The value (the nominal unless given).

        Parameters
        ----------
        nominal : ndarray or None

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError
            No value and no nominal value.

        Examples
        --------
        >>> from segrocket import Fixed
        >>> float(Fixed(4.0).center(None))
        4.0
        """
        return self._centre_or_nominal(self.value, nominal, "value")

    def draw(self, rng: np.random.Generator, nominal: FloatArray | None,
             shape: tuple[int, ...]) -> FloatArray:
        """The value broadcast to ``shape`` (``rng`` is not used).

        Parameters
        ----------
        rng : numpy.random.Generator
        nominal : ndarray or None
        shape : tuple of int

        Returns
        -------
        ndarray

        Raises
        ------
        ParameterError, ShapeError
            As for :meth:`Distribution.draw`.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import Fixed
        >>> Fixed(1.5).draw(np.random.default_rng(0), None, (2,)).tolist()
        [1.5, 1.5]
        """
        return np.array(_broadcast(self.center(nominal), shape, "Fixed value"), dtype=float)
