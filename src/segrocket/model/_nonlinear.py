"""The nonlinear rocket at one parameter set, evaluated by the numeric engine (no SymPy).

:class:`NonlinearNumericRocket` is what :meth:`segrocket.NonlinearRocket.numeric` returns:
the nonlinear model of :func:`segrocket.segmented_rocket`'s description at those
parameters, in the structured form of the multibody engine
(:class:`~segrocket.NonlinearMultibody`: ``M_alpha = diag(I) + G o cos(alpha_j - alpha_k)``
turned to the relative coordinates, a few dense products a call), with the rocket's
vectorised interface. Building it needs the parameters only: nothing is derived, so
nothing is cached on disk.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .._display import html_table, name_list, quantity
from .._errors import SegmentCountError, ShapeError
from .._validation import FloatArray, FrozenDict
from ._engine import NonlinearMultibody, check_model_work, nonlinear_model_bytes
from ._matrices import rocket_matrices
from ._numeric import NumericRocket, rocket_names
from ._parameters import POSITION, UNITS, check_no_positions, resolve_parameters
from ._presets import _refuse_modal

__all__ = ["NonlinearNumericRocket", "nonlinear_variables", "check_nonlinear_size"]


def nonlinear_variables(n_segments: int) -> tuple[str, ...]:
    """The polynomial variables of the nonlinear N-segment model's SymPy derivation.

    ``cos_alpha1..N, sin_alpha1..N``, the speeds ``theta_dot, phi1_dot, ...``,
    ``cos_delta, sin_delta``, the forces ``f1..fN`` and the coordinates ``theta, phi1, ...``.
    """
    n = n_segments
    coordinates = rocket_names(n)[0]
    return (*(f"cos_alpha{i}" for i in range(1, n + 1)),
            *(f"sin_alpha{i}" for i in range(1, n + 1)),
            *(f"{c}_dot" for c in coordinates), "cos_delta", "sin_delta",
            *(f"f{i}" for i in range(1, n + 1)), *coordinates)


def check_nonlinear_size(n_segments: int) -> None:
    """A :class:`SegmentCountError` (before any work) if the numeric nonlinear model of N
    segments would take more memory to build than a call may plan for
    (:func:`~segrocket.model._engine.nonlinear_model_bytes`)."""
    n = n_segments
    shown = n if n < 10**12 else f"{n:.3e}"
    check_model_work(f"derive_nonlinear({shown})", nonlinear_model_bytes(n), SegmentCountError)


@dataclass(frozen=True, eq=False)
class NonlinearNumericRocket:
    """``M(q) u' = F(q, u, r)`` at one parameter set, evaluated with numpy.

    Made by :meth:`segrocket.NonlinearRocket.numeric`. The equations are those of the
    numeric engine on the rocket's description (``segmented_rocket(N, params).nonlinear()``:
    the absolute-angle model ``M_alpha = diag(I) + G o cos(alpha_j - alpha_k)`` in the
    relative coordinates, exact at any angle and rate), the same as Kane's equations of
    :attr:`segrocket.NonlinearRocket.mass_matrix` and
    :attr:`~segrocket.NonlinearRocket.forcing` (tested to 1e-12). Every method takes
    batches of states: arrays of shape ``S + (N,)`` (coordinates, speeds), ``S + (N + 1,)``
    (inputs) or ``S + (2 N,)`` (states ``x = [q, u]``) give results with the batch shape
    ``S`` (evaluated state by state; one state is the fast path, as an ODE solver calls it).

    Attributes
    ----------
    n_segments : int
    coordinates, speeds, inputs, outputs : tuple of str
        As for :class:`segrocket.NonlinearRocket`.
    params : mapping
        The parameter values (``m, I, h, k, T`` and the joint dashpots ``c`` if given).

    See Also
    --------
    segrocket.derive_nonlinear, segrocket.NonlinearMultibody, segrocket.simulate

    References
    ----------
    ``derivation/MODEL.md``, "Nonlinear model" (the absolute-angle Lagrange model); T. R.
    Kane and D. A. Levinson, *Dynamics: Theory and Applications*, McGraw-Hill (1985) (the
    symbolic derivation it is tested against).

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive_nonlinear
    >>> plant = derive_nonlinear(2).numeric({"T": 0.0})
    >>> x = np.array([0.1, 0.2, 0.0, 0.0])  # theta, phi1, theta', phi1'
    >>> plant.rhs(0.0, x).shape
    (4,)
    """

    n_segments: int
    coordinates: tuple[str, ...]
    speeds: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    params: FrozenDict[Any]
    _uniform: bool = field(repr=False)
    _engine: NonlinearMultibody = field(repr=False)
    _linear: NumericRocket = field(repr=False)
    #: ``q''(x, u)`` of one state without checks (the WBC loop calls it directly)
    _rates: Callable[[FloatArray, FloatArray], FloatArray] = field(repr=False)

    @classmethod
    def build(cls, n: int, uniform: bool, params: Any) -> NonlinearNumericRocket:
        """The model of N segments at ``params`` (validated as for ``derive(N, uniform)``).

        Raises
        ------
        ParameterError
            As for :meth:`segrocket.SymbolicRocket.numeric`; thruster positions ``s``
            other than 1 (the thrusters are at the segment tops) and the modal damping
            ratios ``zeta`` (a property of the linear model) are refused.
        SegmentCountError
            If the model would take more memory than a call may plan for.
        """
        check_nonlinear_size(n)
        if isinstance(params, Mapping) and POSITION in params:
            check_no_positions(params, n, "the nonlinear model (derive_nonlinear) has no "
                               "thruster positions; for the linear model use "
                               "segrocket.derive(N, thruster_positions=True) or "
                               "segrocket.rocket_matrices(N, params)")
        _refuse_modal(params, "derive_nonlinear(N).numeric")
        resolved = resolve_parameters(params, n, uniform=uniform)
        linear = rocket_matrices(n, resolved)
        assert linear.description is not None
        engine = NonlinearMultibody(linear.description)
        coordinates, inputs, outputs = rocket_names(n)
        return cls(n, coordinates, tuple(f"{c}_dot" for c in coordinates), inputs, outputs,
                   FrozenDict(linear.params), uniform, engine, linear, engine._rates)

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuilt from its parameters (the engine holds compiled closures)
        return (NonlinearNumericRocket.build,
                (self.n_segments, self._uniform, dict(self.params)))

    def __repr__(self) -> str:
        return (f"NonlinearNumericRocket(N={self.n_segments}; M(q) u' = F(q, u, r), "
                f"q={name_list(self.coordinates)}, u={name_list(self.inputs)})\n"
                f"  {self._linear._parameter_text()}")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["parameter", "value"]]
        rows += [[k, quantity(v, UNITS.get(k, ""))] for k, v in self.params.items()]
        q = name_list(self.coordinates, 4, quoted=False)
        return html_table(rows, f"NonlinearNumericRocket: {self.n_segments} segments, "
                                f"M(q) u' = F(q, u, r); q: {q} [rad], u = q' [rad/s]; "
                                f"inputs delta [rad], f_i [N]")

    # --- states --------------------------------------------------------------------------
    def _array(self, name: str, value: npt.ArrayLike, length: int) -> FloatArray:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != length:
            raise ShapeError(f"{name} must have last axis of length {length}, got shape "
                             f"{arr.shape}")
        return arr

    def _inputs(self, r: npt.ArrayLike | None) -> FloatArray:
        n = self.n_segments
        return np.zeros(n + 1) if r is None else self._array("r", r, n + 1)

    @staticmethod
    def _each(arrays: list[FloatArray], tail: list[tuple[int, ...]],
              one: Callable[..., Any]) -> FloatArray:
        """``one(*states)`` over the broadcast batch of ``arrays`` (trailing shapes ``tail``
        are the state axes), stacked into ``batch + shape of one result``."""
        batch = np.broadcast_shapes(*(a.shape[:a.ndim - len(t)] for a, t in
                                      zip(arrays, tail, strict=True)))
        if not batch:           # one state
            return np.asarray(one(*arrays))[()]
        full = [np.broadcast_to(a, batch + t) for a, t in zip(arrays, tail, strict=True)]
        first = np.asarray(one(*(a[(0,) * len(batch)] for a in full)))
        out = np.empty(batch + first.shape)
        for index in np.ndindex(*batch):
            out[index] = one(*(a[index] for a in full))
        return out

    # --- the equations -------------------------------------------------------------------
    def mass_matrix(self, q: npt.ArrayLike) -> FloatArray:
        """``M(q)``: shape ``S + (N, N)`` for coordinates of shape ``S + (N,)``."""
        n = self.n_segments
        return self._each([self._array("q", q, n)], [(n,)], self._engine.mass_matrix)

    def forcing(self, q: npt.ArrayLike, u: npt.ArrayLike,
                r: npt.ArrayLike | None = None) -> FloatArray:
        """The forcing ``F(q, u, r)`` of Kane's equations ``M(q) u' = F``.

        Parameters
        ----------
        q, u : array_like, shape S + (N,)
            Coordinates and speeds.
        r : array_like, shape S + (N + 1,), optional
            The inputs ``delta, f1..fN`` (default 0).

        Returns
        -------
        ndarray, shape S + (N,)
        """
        n = self.n_segments
        return self._each([self._array("q", q, n), self._array("u", u, n), self._inputs(r)],
                          [(n,), (n,), (n + 1,)], self._engine.forcing)

    def rhs(self, t: float, x: npt.ArrayLike, u: npt.ArrayLike | None = None) -> FloatArray:
        """``x' = [u, M(q)^-1 F(q, u, r)]`` for ``x = [q, u]`` (the inputs ``u`` here are ``r``).

        Parameters
        ----------
        t : float
            Time (unused: the equations are autonomous; kept for ODE solvers).
        x : array_like, shape S + (2 N,)
            Coordinates then speeds.
        u : array_like, shape S + (N + 1,), optional
            The inputs ``delta, f1..fN`` (default 0).

        Returns
        -------
        ndarray, shape S + (2 N,)

        Raises
        ------
        ShapeError
            ``x`` or ``u`` with a last axis of the wrong length.
        DescriptionError
            If ``M(q)`` is not positive definite (it is at every ``q`` of a rocket with
            positive masses and inertias; only a value beyond the double range makes it
            fail).
        """
        n = self.n_segments
        xs = np.asarray(x, dtype=float)
        r = np.zeros(n + 1) if u is None else np.asarray(u, dtype=float)
        if xs.shape == (2 * n,) and r.shape == (n + 1,):    # one state: the ODE solver's call
            return np.concatenate((xs[n:], self._rates(xs, r)))
        xs, r = self._array("x", xs, 2 * n), self._array("u", r, n + 1)
        rates = self._rates

        def one(x1: FloatArray, r1: FloatArray) -> FloatArray:
            return np.concatenate((x1[n:], rates(x1, r1)))
        return self._each([xs, r], [(2 * n,), (n + 1,)], one)

    def attitudes(self, q: npt.ArrayLike) -> FloatArray:
        """The outputs ``alpha = C q`` (exact): shape ``S + (N,)``."""
        return np.cumsum(self._array("q", q, self.n_segments), axis=-1)

    def energy(self, x: npt.ArrayLike) -> FloatArray:
        """Kinetic energy about the mass centre plus spring energy [J], shape ``S``."""
        n = self.n_segments
        return self._each([self._array("x", x, 2 * n)], [(2 * n,)],
                          lambda x1: self._engine.energy(x1[:n], x1[n:]))

    def angular_momentum(self, x: npt.ArrayLike) -> FloatArray:
        """Angular momentum about the system mass centre [kg m^2/s], shape ``S``."""
        n = self.n_segments
        return self._each([self._array("x", x, 2 * n)], [(2 * n,)],
                          lambda x1: self._engine.angular_momentum(x1[:n], x1[n:]))

    def linearized(self) -> NumericRocket:
        """The linearisation at rest: equals ``derive(N).numeric(params)`` (to 1e-12).

        Returns
        -------
        NumericRocket
            ``M q'' + D q' + K q = B u``, ``alpha = C q``: the linear model of the same
            description by the same engine (:func:`segrocket.rocket_matrices`), whose
            nonlinear equations linearise to it.
        """
        return self._linear
