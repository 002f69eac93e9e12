"""The nonlinear rocket: :func:`derive_nonlinear` and :class:`NonlinearRocket`.

The numeric model (:meth:`NonlinearRocket.numeric`) is the multibody engine's on the
rocket's description: it is built from the parameters alone (milliseconds for tens of
segments), without SymPy and without a disk cache (nothing is derived). Kane's equations
as SymPy expressions (:attr:`NonlinearRocket.mass_matrix`, ``forcing``, ``polynomials``,
``linear_trees``) are derived on first access (:mod:`segrocket.symbolic._nonlinear`) and
kept with the object.
"""

from __future__ import annotations

import functools
from typing import Any

from .._display import html_table, name_list
from .._validation import check_bool
from ..model._nonlinear import (
    NonlinearNumericRocket,
    check_nonlinear_size,
    nonlinear_variables,
)
from ..model._numeric import rocket_names
from ..model._parameters import check_segments, parameter_names
from ..model._polynomial import PolynomialMatrices
from ._limits import check_model_size

__all__ = ["NonlinearRocket", "derive_nonlinear"]


class NonlinearRocket:
    """Kane's equations ``M(q) u' = F(q, u, r)`` of the planar N-segment rocket (exact).

    Made by :func:`derive_nonlinear`; immutable. :meth:`numeric` evaluates the equations
    by the numeric engine (no SymPy, no size limit but memory); the symbolic attributes
    are derived with Kane's method on first access (seconds at N = 5, minutes at N = 20;
    refused beyond :data:`~segrocket.symbolic._limits.MAX_NONLINEAR_SEGMENTS`) and kept
    with the object.

    Attributes
    ----------
    n_segments : int
    uniform : bool
    coordinates : tuple of str
        ``theta, phi1, ...`` as for :func:`segrocket.derive`.
    speeds : tuple of str
        ``theta_dot, phi1_dot, ...``: ``u = q'``.
    inputs, outputs : tuple of str
        ``delta, f1, ...`` and ``alpha1, ...``.
    parameter_names : tuple of str
        In the order of the symbolic parameters (as for ``derive``).
    variables : tuple of str
        ``cos_alpha1..N, sin_alpha1..N``, the speeds, ``cos_delta, sin_delta``, the
        thruster forces and the coordinates (the last only in the spring energy): the
        variables of :attr:`polynomials`.
    polynomials : PolynomialMatrices
        ``M`` (N, N), ``F`` (N, 1), the energy ``E`` and the angular momentum about the
        mass centre ``H`` (1, 1) as polynomials in :attr:`variables` (derived on first
        access).
    linear_trees : mapping
        ``{"M", "K", "B", "C"}``: the exact linearisation at rest as expression trees
        (derived on first access).
    mass_matrix, forcing : sympy.Matrix
        ``M(q)`` and ``F(q, u, r)`` with ``cos``/``sin`` of the absolute angles (derived on
        first access).

    See Also
    --------
    derive_nonlinear, NonlinearNumericRocket

    Examples
    --------
    >>> from segrocket import derive_nonlinear
    >>> rocket = derive_nonlinear(2)
    >>> rocket.coordinates, rocket.speeds
    (('theta', 'phi1'), ('theta_dot', 'phi1_dot'))
    """

    __slots__ = ("__weakref__", "_cached", "_n", "_uniform")
    _n: int
    _uniform: bool
    _cached: dict[str, Any]

    def __init__(self, n: int, uniform: bool) -> None:
        init = object.__setattr__
        init(self, "_n", n)
        init(self, "_uniform", uniform)
        init(self, "_cached", {})

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("NonlinearRocket is immutable")

    def __reduce__(self) -> tuple[Any, ...]:
        return (NonlinearRocket, (self._n, self._uniform))

    n_segments = property(lambda self: self._n, doc="Number of segments N.")
    uniform = property(lambda self: self._uniform, doc="Whether the parameters are shared.")

    @property
    def polynomials(self) -> PolynomialMatrices:
        """M, F, E, H as polynomials (derived with SymPy on first access)."""
        return self._derivation()[0]

    @property
    def linear_trees(self) -> dict[str, Any]:
        """The exact linearisation M, K, B, C as expression trees (derived on first access)."""
        return dict(self._derivation()[1])

    def _derivation(self) -> tuple[PolynomialMatrices, dict[str, Any]]:
        """Kane's equations in polynomial form and their linearisation (SymPy, once)."""
        if "derivation" not in self._cached:
            check_model_size(self._n, self._uniform, nonlinear=True)
            from ._nonlinear import derive_polynomials  # SymPy: only when asked for
            self._cached["derivation"] = derive_polynomials(self._n, self._uniform)
        return self._cached["derivation"]  # type: ignore[no-any-return]

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the coordinates q."""
        return rocket_names(self._n)[0]

    @property
    def speeds(self) -> tuple[str, ...]:
        """Names of the speeds u = q'."""
        return tuple(f"{c}_dot" for c in self.coordinates)

    @property
    def inputs(self) -> tuple[str, ...]:
        """Names of the inputs."""
        return rocket_names(self._n)[1]

    @property
    def outputs(self) -> tuple[str, ...]:
        """Names of the outputs (absolute attitudes, exactly ``C q``)."""
        return rocket_names(self._n)[2]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Parameter names in call-signature order."""
        return parameter_names(self._n, self._uniform)

    @property
    def variables(self) -> tuple[str, ...]:
        """Names of the polynomial variables (see the class docstring)."""
        return nonlinear_variables(self._n)

    def _sympy(self) -> dict[str, Any]:
        if "sympy" not in self._cached:
            self._cached["sympy"] = self._build_sympy()
        return self._cached["sympy"]  # type: ignore[no-any-return]

    def _build_sympy(self) -> dict[str, Any]:
        import sympy as sp

        from ._symbols import model_symbols
        from ._trees import to_sympy
        sym = model_symbols(self._n, self._uniform)
        alphas = [sum(sym.q[:i + 1]) for i in range(self._n)]
        values: dict[str, Any] = {p.name: p for p in sym.parameters}
        for i, a in enumerate(alphas):
            values[f"cos_alpha{i + 1}"] = sp.cos(a)
            values[f"sin_alpha{i + 1}"] = sp.sin(a)
        values.update(zip(self.speeds, sym.u, strict=True))
        values.update(zip(self.coordinates, sym.q, strict=True))
        values["cos_delta"], values["sin_delta"] = sp.cos(sym.inputs[0]), sp.sin(sym.inputs[0])
        values.update(zip(self.inputs[1:], sym.inputs[1:], strict=True))
        polynomials = self.polynomials
        names = polynomials.variables
        out = {}
        for block, ((rows, cols), terms) in polynomials.blocks.items():
            entries = [sp.S.Zero] * (rows * cols)
            for entry, mono, tree in terms:
                power = sp.Mul(*(values[names[v]] ** int(e) for v, e in
                                 enumerate(polynomials.monomials[mono]) if e))
                entries[entry] += to_sympy(tree, values) * power
            out[block] = sp.Matrix(rows, cols, entries)
        return out

    @property
    def mass_matrix(self) -> Any:
        """``M(q)``, sympy.Matrix (N, N), in ``cos``/``sin`` of the absolute angles."""
        return self._sympy()["M"]

    @property
    def forcing(self) -> Any:
        """``F(q, u, r)``, sympy.Matrix (N, 1)."""
        return self._sympy()["F"]

    def numeric(self, params: Any = None) -> NonlinearNumericRocket:
        """The equations at one parameter set, evaluated by the numeric engine (no SymPy).

        Parameters
        ----------
        params : mapping, optional
            As for :meth:`segrocket.SymbolicRocket.numeric` (default Table 1), with the
            joint dashpots ``c`` (they act in the nonlinear equations too); without the
            thruster positions ``s`` (the thrusters are at the segment tops) and the
            modal damping ratios ``zeta`` (a property of the linear model only).

        Returns
        -------
        NonlinearNumericRocket

        Raises
        ------
        ParameterError
            As for :meth:`segrocket.SymbolicRocket.numeric`; ``s`` other than 1, or
            ``zeta``.

        Examples
        --------
        >>> from segrocket import derive_nonlinear
        >>> plant = derive_nonlinear(3).numeric()
        >>> plant.mass_matrix([0.0, 0.0, 0.0]).shape
        (3, 3)
        """
        return NonlinearNumericRocket.build(self._n, self._uniform, params)

    def __repr__(self) -> str:
        kind = "uniform" if self._uniform else "non-uniform"
        return (f"NonlinearRocket(N={self._n}, {kind}; M(q) u' = F(q, u, r))\n"
                f"  q = {name_list(self.coordinates)}\n  u = {name_list(self.speeds)}\n"
                f"  inputs = {name_list(self.inputs)}\n"
                f"  parameters = {name_list(self.parameter_names, 8)}")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["", "names"]]
        for what, names in (("coordinates q [rad]", self.coordinates),
                            ("speeds u = q' [rad/s]", self.speeds),
                            ("inputs [rad, N]", self.inputs), ("parameters", self.parameter_names)):
            rows.append([what, name_list(names, 8, quoted=False)])
        kind = "uniform" if self._uniform else "non-uniform"
        return html_table(rows, f"NonlinearRocket: {self._n} segments ({kind}), "
                                f"M(q) u' = F(q, u, r)")


@functools.lru_cache(maxsize=16)
def _shared(n: int, uniform: bool) -> NonlinearRocket:
    """One model object per (N, uniform) in this process (it keeps what it derives)."""
    return NonlinearRocket(n, uniform)


def derive_nonlinear(n_segments: int, *, uniform: bool = True,
                     cache: bool = True) -> NonlinearRocket:
    """The nonlinear planar N-segment rocket: Kane's equations, evaluated by the engine.

    Nothing is derived here: ``.numeric(params)`` builds the numeric model from the
    parameters (milliseconds for tens of segments, no SymPy), and the SymPy expressions
    (``mass_matrix``, ``forcing``, ``polynomials``, ``linear_trees``) are derived with
    Kane's method when first asked for, and kept with the object. There is no disk
    cache: the numeric model needs nothing stored, and the expressions are not stored.

    Parameters
    ----------
    n_segments : int
        Number of rigid segments N >= 1 (N = 1: a single rigid body).
    uniform : bool, default True
        As for :func:`segrocket.derive`: one value per parameter, or per-segment
        values (``m, I, h, k`` as sequences in ``.numeric(params)``).
    cache : bool, default True
        Return the one object of this N and ``uniform`` in this process (so the SymPy
        expressions are derived at most once); ``False`` gives a new object.

    Returns
    -------
    NonlinearRocket
        ``M(q) u' = F(q, u, r)`` with ``u = q'``; ``.numeric(params)`` evaluates it.

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1, or its numeric model would take more
        memory than a call may plan for (about N > 4000; checked before any work). The
        SymPy expressions are refused (when asked for, before any work) beyond N = 20,
        and N = 6 for ``uniform=False``, where one derivation takes minutes.
    ArgumentTypeError
        If ``uniform`` or ``cache`` is not a bool.

    See Also
    --------
    segrocket.derive : the linearised model (equal to ``.numeric(params).linearized()``).
    segrocket.Multibody.nonlinear : the nonlinear model of any description (the engine).
    NonlinearNumericRocket

    References
    ----------
    T. R. Kane and D. A. Levinson, *Dynamics: Theory and Applications*, McGraw-Hill (1985);
    W. J. O'Connor and A. Fumagalli, "Refined wave-based control applied to nonlinear,
    bending, and slewing flexible systems", J. Appl. Mech. 76 (2009) 041005 (the paper's
    ref. [8]); ``derivation/MODEL.md``, "Nonlinear model" (the engine's form).

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive, derive_nonlinear
    >>> plant = derive_nonlinear(3).numeric()
    >>> bool(np.allclose(plant.linearized().K, derive(3).numeric().K, rtol=1e-12))
    True
    """
    n = check_segments(n_segments)
    uniform = check_bool("uniform", uniform)
    use_cache = check_bool("cache", cache)
    check_nonlinear_size(n)
    return _shared(n, uniform) if use_cache else NonlinearRocket(n, uniform)
