"""The rocket's matrices without SymPy: the segmented rocket through the multibody engine.

:func:`rocket_matrices` evaluates the same linear model as
:func:`segrocket.derive` (``M q'' + K q = B u``, ``alpha = C q``) for any
number of segments, by the numeric engine of :class:`segrocket.Multibody`
on :func:`segrocket.segmented_rocket`'s description (O(N^2) assembly). The
symbolic derivation and the closed formulas of ``derivation/MODEL.md``
(section "Numeric route") are the tests' references: equal to 1e-12.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import SegmentCountError
from .._validation import FloatArray
from ._damping import modal_damping
from ._engine import check_model_work, linear_model_bytes, linear_parts_of
from ._multibody import Multibody
from ._numeric import NumericRocket, rocket_names
from ._parameters import DAMPING_RATIO, Resolved, check_segments, resolve_any
from ._presets import rocket_description

__all__ = ["rocket_matrices", "LinearParts", "linear_parts", "resolve_any"]


@dataclass(frozen=True, eq=False)
class LinearParts:
    """The model split by its dependence on the thrust (plain arrays, for internal use).

    ``K = springs + T * K_thrust`` and ``B = [T * b_thrust, B_thrusters]``; ``D`` the
    joint dashpots (the modal damping is added by :func:`rocket_matrices`).
    """

    M: FloatArray
    springs: FloatArray
    K_thrust: FloatArray
    b_thrust: FloatArray
    B_thrusters: FloatArray
    C: FloatArray
    params: Resolved
    D: FloatArray | None = None

    def matrices(self, thrust: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(M, K, B, C)`` at the thrust ``thrust``."""
        K = self.springs + thrust * self.K_thrust
        B = np.column_stack([thrust * self.b_thrust, self.B_thrusters])
        return self.M, K, B, self.C


def linear_parts(n_segments: int, params: Mapping[str, Any] | None = None) -> LinearParts:
    """The matrices of :func:`rocket_matrices`, split by their dependence on the thrust.

    Same parameters and errors as :func:`rocket_matrices`.
    """
    return _split(n_segments, params)[0]


def _split(n_segments: int, params: Mapping[str, Any] | None) -> tuple[LinearParts, Multibody]:
    n = check_segments(n_segments)
    check_model_work(f"rocket_matrices(N = {n})", linear_model_bytes(n), SegmentCountError)
    resolved = resolve_any(params, n)
    description = rocket_description(n, resolved)
    parts = linear_parts_of(description)
    assert parts.b_thrust is not None
    return LinearParts(parts.M, parts.springs, parts.K_thrust, parts.b_thrust, parts.B_rest,
                       parts.C, resolved, parts.D), description


def rocket_matrices(n_segments: int, params: Mapping[str, Any] | None = None) -> NumericRocket:
    """The linear rocket model as numbers, without SymPy, in O(N^2) time (any N).

    ``M q'' + D q' + K q = B u``, ``alpha = C q``; ``D = 0`` (the paper's
    rocket) unless damping is given.

    The same model as ``segrocket.derive(N).numeric(params)`` (uniform) or
    ``segrocket.derive(N, uniform=False).numeric(params)`` (per-segment
    values), built by the numeric engine of :class:`segrocket.Multibody` on
    :func:`segrocket.segmented_rocket`'s description instead of a symbolic
    derivation: use it for large N and for sweeps. The symbolic route stays
    the reference (the tests compare the two to 1e-12).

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

        Damping (optional, none by default): ``zeta``, the modal damping
        ratios of the N - 1 elastic modes (a scalar, or a sequence of
        length N - 1, the lowest frequency first), and ``c``, the joint
        dashpots [N m s/rad] (a scalar, or a sequence of length N - 1, the
        bottom joint first); both >= 0. ``D = D_modal + diag(0, c)``:
        ``D_modal = M Phi diag(2 zeta_i omega_i) Phi^T M`` over the
        mass-normalised elastic modes ``Phi`` of the structure, the rocket
        at zero thrust ``(M, K(0))``, so that each of them has the ratio
        ``zeta_i`` at ``T = 0``; the rigid mode is not damped. ``D`` is
        symmetric positive semidefinite and the same at every thrust; under
        thrust (nonsymmetric ``K``) the damped modes' ratios are near,
        not equal to, ``zeta_i``. Cost: one symmetric eigensolve, O(N^3),
        when ``zeta`` is given.

    Returns
    -------
    NumericRocket
        ``M`` (N, N), ``K`` (N, N), ``B`` (N, N + 1), ``C`` (N, N), ``D``
        (N, N), the resolved parameters (floats, or tuples when any is
        per-segment) and ``.description``, the :class:`segrocket.Multibody`
        it was built from (with the dashpots ``c``; it has no modal damping).

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1.
    ParameterError
        Unknown keys, values that are not positive finite real numbers
        (``T``: not >= 0; ``s``: not in [0, 1]; ``zeta``, ``c``: not >= 0),
        or sequences of the wrong length.

    See Also
    --------
    segrocket.derive, segrocket.beam_parameters, segrocket.critical_thrust,
    segrocket.segmented_rocket

    References
    ----------
    Eq. 32 and 33 of the paper (N = 3); ``derivation/MODEL.md`` for the
    formulas. The modal damping matrix: A. K. Chopra, *Dynamics of
    Structures*, Prentice Hall, ch. 11 ("superposition of modal damping
    matrices"); R. R. Craig and A. J. Kurdila, *Fundamentals of Structural
    Dynamics*, 2nd ed., Wiley (2006), the mode-superposition chapter.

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

    Two percent of critical damping in every elastic mode; at zero thrust each
    mode ``eta'' + 2 zeta omega eta' + omega^2 eta = 0`` has ``zeta = 0.02``:

    >>> damped = rocket_matrices(3, {"zeta": 0.02, "T": 0})
    >>> A = damped.to_control().A
    >>> lam = np.linalg.eigvals(A)
    >>> lam = lam[np.abs(lam) > 1e-6]                     # drop the rigid mode
    >>> np.round(-lam.real / np.abs(lam), 12).tolist()    # the ratios of the damped modes
    [0.02, 0.02, 0.02, 0.02]
    """
    parts, description = _split(n_segments, params)
    M, K, B, C = parts.matrices(float(parts.params["T"]))
    assert parts.D is not None
    D = parts.D
    if DAMPING_RATIO in parts.params:
        D = D + modal_damping(M, parts.springs, parts.params[DAMPING_RATIO])
    return NumericRocket(M, K, B, C, *rocket_names(M.shape[0]), parts.params, D=D,
                         description=description)
