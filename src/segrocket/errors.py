"""Exception classes raised by segrocket.

Every error that segrocket raises on bad input derives from
:class:`SegrocketError`, and also from the built-in class that best
describes it (``ValueError`` for a bad value, ``KeyError`` for an unknown
name), so that code written against the standard library keeps working.
"""

__all__ = [
    "SegrocketError",
    "ParameterError",
    "SegmentCountError",
    "NameLookupError",
    "ShapeError",
    "SpectrumError",
    "SignConditionError",
    "TuningError",
]


class SegrocketError(Exception):
    """Base class of every segrocket error."""


class ParameterError(SegrocketError, ValueError):
    """A physical parameter is missing, unknown, non-finite, non-positive or of the wrong length."""


class SegmentCountError(SegrocketError, ValueError):
    """The number of segments is not an integer >= 1."""


class NameLookupError(SegrocketError, KeyError):
    """An input, output or coordinate name is not part of the model."""

    def __str__(self):  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""


class ShapeError(SegrocketError, ValueError):
    """Arrays passed together have incompatible shapes."""


class SpectrumError(SegrocketError, ValueError):
    """Eigenvalues are not real, distinct and non-negative (flutter, divergence, repeated modes)."""


class SignConditionError(SegrocketError, ValueError):
    """The sign condition of Eq. 30/31 fails: no equivalent mass-spring chain exists."""


class TuningError(SegrocketError, ValueError):
    """A controller tuning value (omega, k0, delay, lag) is invalid."""
