"""Size limits of the symbolic derivation (checked before any symbol is built)."""

from __future__ import annotations

from .._errors import SegmentCountError

__all__ = ["MAX_SEGMENTS", "MAX_DERIVATION_BYTES", "estimated_derivation_bytes",
           "check_model_size"]

#: The largest N :func:`segrocket.derive` derives symbolically (beyond it the derivation
#: would run for hours: its time grows as about N^2.5-3).
MAX_SEGMENTS = 200

#: The largest estimated peak memory of one derivation (see estimated_derivation_bytes).
MAX_DERIVATION_BYTES = 4 * 2**30


def estimated_derivation_bytes(n_segments: int, uniform: bool) -> int:
    """Estimated peak memory [bytes] of deriving an N-segment model (an upper estimate).

    Measured (Kane's method, SymPy 1.14): uniform +15 MB at N = 20 and +35 MB at
    N = 30 (about 40 kB N^2: every entry is a short polynomial); non-uniform +9 MB at
    N = 7 and +14 MB at N = 8 (the entries hold about 2 N^5 terms in all, ~200 B each).
    The estimate is twice those fits, in exact integers (no overflow for any N).
    """
    n = int(n_segments)
    return 80_000 * n**2 if uniform else 900 * n**5


def check_model_size(n_segments: int, uniform: bool) -> None:
    """Raise a :class:`SegmentCountError` if the model is beyond the symbolic size limits.

    Cheap (integer arithmetic only): called before any symbol is built.
    """
    n = n_segments
    need = estimated_derivation_bytes(n, uniform)
    if n <= MAX_SEGMENTS and need <= MAX_DERIVATION_BYTES:
        return
    kind = "" if uniform else ", uniform=False"
    if n > MAX_SEGMENTS:
        why = (f"symbolic derivation is limited to N <= {MAX_SEGMENTS} segments (its time "
               f"grows as about N^2.5-3)")
    else:
        why = (f"the derivation would need an estimated {need / 2**30:.3g} GiB of memory, "
               f"more than the limit of {MAX_DERIVATION_BYTES / 2**30:.3g} GiB")
    shown = n if n < 10**12 else f"{n:.3e}"
    raise SegmentCountError(
        f"derive({shown}{kind}): {why}; for a large N use the numeric route "
        f"segrocket.rocket_matrices(n_segments, params), which needs no SymPy")
