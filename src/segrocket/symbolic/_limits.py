"""Size limits of the symbolic derivations (checked before any symbol is built)."""

from __future__ import annotations

from .._errors import SegmentCountError

__all__ = ["MAX_SEGMENTS", "MAX_NONLINEAR_SEGMENTS", "MAX_DERIVATION_BYTES",
           "estimated_derivation_bytes", "check_model_size"]

#: The largest N :func:`segrocket.derive` derives symbolically (beyond it the derivation
#: would run for hours: its time grows as about N^2.5-3).
MAX_SEGMENTS = 200

#: The largest N whose SymPy expressions :func:`segrocket.derive_nonlinear` derives (on
#: first access to ``mass_matrix``, ``forcing``, ...), ``{uniform: N}``: the largest N whose
#: derivation takes at most about 10 minutes (its numeric model needs no derivation).
#: Measured (SymPy 1.14, one core): uniform 2.8 s at N = 5, 25 s at N = 10, about 9 min at
#: N = 20 (time about N^4.4); per-segment 2.3 s at N = 3, 9.2 s at N = 4, 36-53 s at N = 5,
#: so x4-6 per segment: 2.5-5 min at N = 6, 10-25 min at N = 7.
MAX_NONLINEAR_SEGMENTS = {True: 20, False: 6}

#: The largest estimated peak memory of one linear derivation (see estimated_derivation_bytes).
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


def check_model_size(n_segments: int, uniform: bool, *, nonlinear: bool = False) -> None:
    """Raise a :class:`SegmentCountError` if the model is beyond the symbolic size limits.

    Cheap (integer arithmetic only): called before any symbol is built.

    Parameters
    ----------
    n_segments : int
        N >= 1 (already validated).
    uniform : bool
        Whether the model has shared parameters.
    nonlinear : bool, default False
        ``False``: the limits of :func:`segrocket.derive` (N <= :data:`MAX_SEGMENTS` and
        an estimated peak memory of at most :data:`MAX_DERIVATION_BYTES`); ``True``: those
        of the SymPy expressions of :func:`segrocket.derive_nonlinear` (N <=
        :data:`MAX_NONLINEAR_SEGMENTS`).

    Raises
    ------
    SegmentCountError
        Naming the call, N, the limit, the reason and the SymPy-free numeric route.

    Examples
    --------
    >>> from segrocket import SegmentCountError
    >>> from segrocket.symbolic._limits import check_model_size
    >>> check_model_size(20, True, nonlinear=True)
    >>> try:
    ...     check_model_size(21, True, nonlinear=True)
    ... except SegmentCountError as error:
    ...     print(str(error).split(" (")[0])
    derive_nonlinear(21): the symbolic nonlinear derivation is limited to N <= 20 segments
    """
    n = n_segments
    kind = "" if uniform else ", uniform=False"
    shown = n if n < 10**12 else f"{n:.3e}"
    if nonlinear:
        cap = MAX_NONLINEAR_SEGMENTS[uniform]
        if n <= cap:
            return
        raise SegmentCountError(
            f"derive_nonlinear({shown}{kind}): the symbolic nonlinear derivation is limited "
            f"to N <= {cap} segments{kind and ' with per-segment parameters'} (its time "
            f"grows steeply with N, to minutes at N = {cap}), so its SymPy expressions "
            f"(mass_matrix, forcing, polynomials, linear_trees) are not derived; the "
            f"numeric model derive_nonlinear(n_segments).numeric(params) needs no "
            f"derivation at any N")
    need = estimated_derivation_bytes(n, uniform)
    if n <= MAX_SEGMENTS and need <= MAX_DERIVATION_BYTES:
        return
    if n > MAX_SEGMENTS:
        why = (f"symbolic derivation is limited to N <= {MAX_SEGMENTS} segments (its time "
               f"grows as about N^2.5-3)")
    else:
        why = (f"the derivation would need an estimated {need / 2**30:.3g} GiB of memory, "
               f"more than the limit of {MAX_DERIVATION_BYTES / 2**30:.3g} GiB")
    raise SegmentCountError(
        f"derive({shown}{kind}): {why}; for a large N use the numeric route "
        f"segrocket.rocket_matrices(n_segments, params), which needs no SymPy")
