"""The nonlinear rocket: :func:`derive_nonlinear` and :class:`NonlinearRocket`.

The derivation itself (:mod:`segrocket.symbolic._nonlinear`) imports SymPy; a model found in
the memory or disk cache does not, and is evaluated from its stored polynomial form.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from .._display import html_table, name_list
from .._validation import check_bool
from ..model import _cache as cache
from ..model._nonlinear import (
    NonlinearNumericRocket,
    nonlinear_from_payload,
    nonlinear_payload,
)
from ..model._numeric import rocket_names
from ..model._parameters import check_segments, parameter_names
from ..model._polynomial import PolynomialMatrices
from ._limits import check_model_size

__all__ = ["NonlinearRocket", "derive_nonlinear", "CACHE_METHOD"]

#: The method name of the nonlinear model in the disk cache's key.
CACHE_METHOD = "nonlinear"


class NonlinearRocket:
    """Kane's equations ``M(q) u' = F(q, u, r)`` of the planar N-segment rocket (exact).

    Made by :func:`derive_nonlinear`; immutable.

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
        In the order of the numeric call signature (as for ``derive``).
    polynomials : PolynomialMatrices
        ``M`` (N, N), ``F`` (N, 1), the energy ``E`` and the angular momentum about the
        mass centre ``H`` (1, 1) as polynomials in :attr:`variables`.
    variables : tuple of str
        ``cos_alpha1..N, sin_alpha1..N``, the speeds, ``cos_delta, sin_delta``, the
        thruster forces and the coordinates (the last only in the spring energy).
    linear_trees : mapping
        ``{"M", "K", "B", "C"}``: the exact linearisation at rest as expression trees.
    mass_matrix, forcing : sympy.Matrix
        ``M(q)`` and ``F(q, u, r)`` with ``cos``/``sin`` of the absolute angles (built on
        first access).
    loaded_from : pathlib.Path or None
        The disk-cache file the model was read from; ``None`` if derived in this process.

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

    __slots__ = ("__weakref__", "_cached", "_linear", "_loaded_from", "_n", "_polynomials",
                 "_uniform")
    _n: int
    _uniform: bool
    _polynomials: PolynomialMatrices
    _linear: dict[str, Any]
    _cached: dict[str, Any]
    _loaded_from: Path | None

    def __init__(self, n: int, uniform: bool, polynomials: PolynomialMatrices,
                 linear_trees: dict[str, Any], loaded_from: Path | None = None) -> None:
        init = object.__setattr__
        init(self, "_n", n)
        init(self, "_uniform", uniform)
        init(self, "_polynomials", polynomials)
        init(self, "_linear", dict(linear_trees))
        init(self, "_cached", {})
        init(self, "_loaded_from", loaded_from)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("NonlinearRocket is immutable")

    def __reduce__(self) -> tuple[Any, ...]:
        return (NonlinearRocket, (self._n, self._uniform, self._polynomials, self._linear,
                                  self._loaded_from))

    n_segments = property(lambda self: self._n, doc="Number of segments N.")
    uniform = property(lambda self: self._uniform, doc="Whether the parameters are shared.")
    polynomials = property(lambda self: self._polynomials,
                           doc="M, F, E, H as polynomials (PolynomialMatrices).")
    linear_trees = property(lambda self: dict(self._linear),
                            doc="The exact linearisation M, K, B, C as expression trees.")
    loaded_from = property(lambda self: self._loaded_from,
                           doc="The disk-cache file the model was read from, or None.")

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
        return self._polynomials.variables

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
        names = self._polynomials.variables
        out = {}
        for block, ((rows, cols), terms) in self._polynomials.blocks.items():
            entries = [sp.S.Zero] * (rows * cols)
            for entry, mono, tree in terms:
                power = sp.Mul(*(values[names[v]] ** int(e) for v, e in
                                 enumerate(self._polynomials.monomials[mono]) if e))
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
        """The equations at one parameter set, compiled to numpy.

        Parameters
        ----------
        params : mapping, optional
            As for :meth:`segrocket.SymbolicRocket.numeric` (default Table 1).

        Returns
        -------
        NonlinearNumericRocket

        Raises
        ------
        ParameterError
            As for :meth:`segrocket.SymbolicRocket.numeric`.

        Examples
        --------
        >>> from segrocket import derive_nonlinear
        >>> plant = derive_nonlinear(3).numeric()
        >>> plant.mass_matrix([0.0, 0.0, 0.0]).shape
        (3, 3)
        """
        return NonlinearNumericRocket.build(self._n, self._uniform, self._polynomials,
                                            self._linear, params)

    def __repr__(self) -> str:
        kind = "uniform" if self._uniform else "non-uniform"
        sizes = ", ".join(f"{name}: {len(terms)} terms" for name, (_, terms) in
                          self._polynomials.blocks.items())
        return (f"NonlinearRocket(N={self._n}, {kind}; M(q) u' = F(q, u, r))\n"
                f"  q = {name_list(self.coordinates)}\n  u = {name_list(self.speeds)}\n"
                f"  inputs = {name_list(self.inputs)}\n"
                f"  parameters = {name_list(self.parameter_names, 8)}\n"
                f"  {len(self._polynomials.monomials)} monomials in "
                f"{len(self._polynomials.variables)} variables ({sizes})")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["", "names"]]
        for what, names in (("coordinates q [rad]", self.coordinates),
                            ("speeds u = q' [rad/s]", self.speeds),
                            ("inputs [rad, N]", self.inputs), ("parameters", self.parameter_names)):
            rows.append([what, name_list(names, 8, quoted=False)])
        kind = "uniform" if self._uniform else "non-uniform"
        return html_table(rows, f"NonlinearRocket: {self._n} segments ({kind}), "
                                f"M(q) u' = F(q, u, r), {len(self._polynomials.monomials)} "
                                f"monomials")



def _derive_uncached(n: int, uniform: bool) -> NonlinearRocket:
    from ._nonlinear import derive_polynomials  # SymPy: only when the model is derived
    polynomials, linear_trees = derive_polynomials(n, uniform)
    return NonlinearRocket(n, uniform, polynomials, linear_trees)


@functools.lru_cache(maxsize=16)
def _derive_cached(n: int, uniform: bool) -> NonlinearRocket:
    """Memory cache in front of the disk cache in front of the derivation."""
    names = parameter_names(n, uniform)
    found = cache.load_payload(n, uniform, CACHE_METHOD,
                               lambda payload: nonlinear_from_payload(payload, n, names))
    if found is not None:
        polynomials, linear_trees = found
        return NonlinearRocket(n, uniform, polynomials, linear_trees,
                               loaded_from=cache.cache_path(n, uniform, CACHE_METHOD))
    rocket = _derive_uncached(n, uniform)
    cache.store_payload(n, uniform, CACHE_METHOD,
                        nonlinear_payload(rocket.polynomials, rocket.linear_trees))
    return rocket


def derive_nonlinear(n_segments: int, *, uniform: bool = True,
                     cache: bool = True) -> NonlinearRocket:
    """Derive the nonlinear planar N-segment rocket with Kane's method.

    Parameters
    ----------
    n_segments : int
        Number of rigid segments N >= 1 (N = 1: a single rigid body).
    uniform : bool, default True
        As for :func:`segrocket.derive`.
    cache : bool, default True
        Reuse a model derived earlier: from memory in this process, else from the
        per-user disk cache (as :func:`segrocket.derive`: keyed by N, uniform, the
        versions and the derivation sources; a corrupt file gives a one-line
        :class:`CacheWarning` and is derived again). ``False`` derives afresh and
        touches neither.

    Returns
    -------
    NonlinearRocket
        ``M(q) u' = F(q, u, r)`` with ``u = q'``; ``.numeric(params)`` compiles it.

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1, or is larger than the symbolic
        nonlinear derivation supports (checked before any work, in microseconds):
        N <= 20, and N <= 6 for ``uniform=False`` (one derivation takes minutes
        there; the time grows as about N^4.4 uniform and x4-6 per segment
        non-uniform). For larger models use
        ``segrocket.segmented_rocket(N, params).nonlinear()`` (numeric, no SymPy).
    ArgumentTypeError
        If ``uniform`` or ``cache`` is not a bool.

    See Also
    --------
    segrocket.derive : the linearised model (identical to ``.linearized()``).
    segrocket.Multibody.nonlinear : the SymPy-free nonlinear model of any description.
    NonlinearNumericRocket

    References
    ----------
    T. R. Kane and D. A. Levinson, *Dynamics: Theory and Applications*, McGraw-Hill (1985);
    W. J. O'Connor and A. Fumagalli, "Refined wave-based control applied to nonlinear,
    bending, and slewing flexible systems", J. Appl. Mech. 76 (2009) 041005 (the paper's
    ref. [8]).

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
    check_model_size(n, uniform, nonlinear=True)
    if not use_cache:
        return _derive_uncached(n, uniform)
    return _derive_cached(n, uniform)
