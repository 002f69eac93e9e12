"""The symbolic rocket: :func:`derive` and :class:`SymbolicRocket`.

This module imports SymPy only when a model is derived or its symbolic
matrices are asked for: a model read from the disk cache is printed and
evaluated without it.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, overload

from .._display import name_list
from .._errors import OptionError
from .._progress import ProgressArg, stage, track
from .._validation import check_bool
from ..model import _cache as cache
from ..model._cache import Entries
from ..model._compiled import CompiledMatrices
from ..model._evaluator import RocketEvaluator
from ..model._multibody import Multibody
from ..model._numeric import NumericRocket, NumericRocketBatch, rocket_names
from ..model._parameters import check_segments, parameter_names
from ._limits import check_model_size

if TYPE_CHECKING:
    from ._multibody import SymbolicMultibody

__all__ = ["SymbolicRocket", "derive", "CACHE_METHOD", "latex_without_time"]

#: The method name of the linear model in the disk cache's key.
CACHE_METHOD = "kane"

_MATRICES = ("M", "K", "B", "C")

def latex_without_time(expr: Any) -> str:
    """LaTeX of ``expr`` with dynamic symbols printed as ``\\theta`` instead of ``\\theta(t)``."""
    import sympy as sp
    return str(sp.latex(expr)).replace(r"{\left(t \right)}", "")


class SymbolicRocket:
    """Linearised equations of motion ``M q'' + K q = B u``, ``alpha = C q`` (Eq. 32, 33).

    Made by :func:`derive`; immutable (the same object is shared by every
    ``derive`` call with the same arguments).

    Attributes
    ----------
    M, K, B, C : sympy.Matrix
        Shapes (N, N), (N, N), (N, N + 1), (N, N). For a model read from
        the disk cache they are built (and SymPy imported) on first access.
    n_segments : int
    uniform : bool
    thruster_positions : bool
        Whether ``B`` holds the thruster positions ``s`` (or ``s_1..s_N``) as
        symbols (see :func:`derive`).
    coordinates : tuple of str
        ``("theta", "phi1", ..., "phi{N-1}")``: attitude of the bottom segment,
        then each joint angle (segment j+1 relative to segment j).
    inputs : tuple of str
        ``("delta", "f1", ..., "fN")``: gimbal angle, lateral thruster forces.
    outputs : tuple of str
        ``("alpha1", ..., "alphaN")``: absolute attitude of each segment.
    coordinate_symbols, input_symbols, output_symbols : tuple of sympy objects
        The dynamic symbols behind those names.
    parameters : tuple of sympy.Symbol
        The model's parameter symbols, in the order of the numeric call
        signature (see :attr:`lambdified`).
    parameter_names : tuple of str
        Their names (available without SymPy).
    trees : mapping
        ``{name: ((rows, cols), trees, texts)}``: the entries as expression
        trees (:mod:`segrocket.model._compiled`) and as printed text.
    loaded_from : pathlib.Path or None
        The disk-cache file the matrices were read from, ``None`` if they
        were derived in this process.

    See Also
    --------
    derive, NumericRocket

    Examples
    --------
    >>> from segrocket import derive
    >>> rocket = derive(2)
    >>> rocket.coordinates, rocket.parameter_names
    (('theta', 'phi1'), ('m', 'I', 'h', 'k', 'T'))
    >>> rocket.inputs = ("x",)
    Traceback (most recent call last):
    ...
    AttributeError: SymbolicRocket is immutable
    """

    __slots__ = (
        "__weakref__",
        "_cached",
        "_loaded_from",
        "_matrices",
        "_n",
        "_positions",
        "_trees",
        "_uniform",
    )
    _n: int
    _uniform: bool
    _positions: bool
    _matrices: dict[str, Any] | None
    _trees: Entries | None
    _loaded_from: Path | None
    _cached: dict[str, Any]

    def __init__(self, n: int, uniform: bool, *, matrices: Any = None,
                 trees: Entries | None = None, loaded_from: Path | None = None,
                 symbols: Any = None, positions: bool = False) -> None:
        # Exactly one of ``matrices`` (sympy, freshly derived) and ``trees`` (a cache hit)
        # is given; the other side is built on demand, so a cache hit never imports SymPy
        # unless asked to.
        if (matrices is None) == (trees is None):
            raise ValueError("give exactly one of matrices and trees")
        init = object.__setattr__
        init(self, "_n", n)
        init(self, "_uniform", uniform)
        init(self, "_positions", positions)
        init(self, "_matrices", None if matrices is None else dict(zip(_MATRICES, matrices,
                                                                        strict=True)))
        init(self, "_trees", trees)
        init(self, "_loaded_from", loaded_from)
        init(self, "_cached", {} if symbols is None else {"symbols": symbols})

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("SymbolicRocket is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("SymbolicRocket is immutable")

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled as its expression trees (plain data); compiled code is rebuilt on load.
        return (_rebuild, (self._n, self._uniform, self.trees, self._loaded_from,
                           self._positions))

    def _memo(self, key: str, build: Any) -> Any:
        if key not in self._cached:
            self._cached[key] = build()
        return self._cached[key]

    # --- identity -----------------------------------------------------------------------
    @property
    def n_segments(self) -> int:
        """Number of segments N."""
        return self._n

    @property
    def uniform(self) -> bool:
        """Whether every segment shares ``m, I, h`` and every spring ``k``."""
        return self._uniform

    @property
    def thruster_positions(self) -> bool:
        """Whether the thruster positions are symbols of ``B`` (``derive(...,
        thruster_positions=True)``); otherwise every thruster is at its segment's top."""
        return self._positions

    @property
    def loaded_from(self) -> Path | None:
        """The cache file this model was read from, or ``None`` if derived in this process."""
        return self._loaded_from

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the generalised coordinates q."""
        return rocket_names(self._n)[0]

    @property
    def inputs(self) -> tuple[str, ...]:
        """Names of the inputs u."""
        return rocket_names(self._n)[1]

    @property
    def outputs(self) -> tuple[str, ...]:
        """Names of the outputs alpha."""
        return rocket_names(self._n)[2]

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the parameters in the order of the numeric call signature."""
        return parameter_names(self._n, self._uniform, self._positions)

    # --- symbolic side ------------------------------------------------------------------
    def _symbols(self) -> Any:
        def build() -> Any:
            from ._symbols import model_symbols
            return model_symbols(self._n, self._uniform, self._positions)
        return self._memo("symbols", build)

    def _matrix(self, name: str) -> Any:
        if self._matrices is None:
            import sympy as sp

            from ._trees import to_sympy
            symbols = {p.name: p for p in self.parameters}
            assert self._trees is not None
            built = {key: sp.Matrix(*shape, [to_sympy(t, symbols) for t in trees])
                     for key, (shape, trees, _) in self._trees.items()}
            object.__setattr__(self, "_matrices", built)
        assert self._matrices is not None
        return self._matrices[name]

    M = property(lambda self: self._matrix("M"), doc="Mass matrix, sympy.Matrix (N, N).")
    K = property(lambda self: self._matrix("K"), doc="Stiffness matrix, sympy.Matrix (N, N).")
    B = property(lambda self: self._matrix("B"), doc="Input matrix, sympy.Matrix (N, N + 1).")
    C = property(lambda self: self._matrix("C"), doc="Output matrix, sympy.Matrix (N, N).")

    @property
    def parameters(self) -> tuple[Any, ...]:
        """The parameter symbols (``sympy.Symbol``, positive), in call-signature order."""
        return self._symbols().parameters  # type: ignore[no-any-return]

    @property
    def coordinate_symbols(self) -> tuple[Any, ...]:
        """``theta(t), phi_1(t), ...`` as SymPy dynamic symbols."""
        return self._symbols().q  # type: ignore[no-any-return]

    @property
    def input_symbols(self) -> tuple[Any, ...]:
        """``delta(t), f_1(t), ...`` as SymPy dynamic symbols."""
        return self._symbols().inputs  # type: ignore[no-any-return]

    @property
    def output_symbols(self) -> tuple[Any, ...]:
        """``alpha_1, ..., alpha_N`` as SymPy symbols."""
        import sympy as sp
        return tuple(sp.Symbol(f"alpha_{i}") for i in range(1, self._n + 1))

    @property
    def trees(self) -> Entries:
        """``{name: ((rows, cols), trees, texts)}``: entries as expression trees and as
        printed text, row-major (what the disk cache stores)."""
        if self._trees is None:
            from ._trees import to_tree
            assert self._matrices is not None
            built: Entries = {key: (A.shape, [to_tree(e) for e in A], [str(e) for e in A])
                              for key, A in self._matrices.items()}
            object.__setattr__(self, "_trees", built)
        assert self._trees is not None
        return self._trees

    # --- numeric side -------------------------------------------------------------------
    def _evaluator(self) -> RocketEvaluator:
        return self._memo("evaluator", lambda: RocketEvaluator(  # type: ignore[no-any-return]
            self._n, self._uniform, self.lambdified, positions=self._positions))

    @property
    def lambdified(self) -> CompiledMatrices:
        """The numeric form of ``M, K, B, C``: the one symbolic-to-numeric call signature.

        ``f = rocket.lambdified`` is built once per model and reused::

            M, K, B, C = f(*values)

        ``values`` are the parameter values in the order of
        :attr:`parameter_names` (uniform: ``m, I, h, k, T``, without ``k``
        for N = 1; non-uniform: ``m_1..m_N, I_1..I_N, h_1..h_N,
        k_1..k_{N-1}, T``; then ``s`` or ``s_1..s_N`` for a model with
        thruster positions). Each value is a float or an array; arrays
        broadcast together to a batch shape ``S`` and the matrices come back
        with shape ``S + (rows, cols)``. No validation is done here: use
        :meth:`numeric` or :meth:`numeric_batch` for checked input.

        The function is compiled from the canonical expression trees by
        :class:`segrocket.model._compiled.CompiledMatrices` (plain numpy
        arithmetic, no SymPy at call or build time; the tests check it
        against ``sympy.lambdify``).
        """
        def build() -> CompiledMatrices:
            return CompiledMatrices(self.parameter_names,
                                    [(shape, trees) for shape, trees, _ in
                                     (self.trees[k] for k in _MATRICES)])
        return self._memo("lambdified", build)  # type: ignore[no-any-return]

    def parameter_values(self, params: Any = None) -> tuple[Any, ...]:
        """Validated parameter values of one set, in the order of :attr:`parameter_names`.

        Parameters
        ----------
        params : mapping, optional
            As for :meth:`numeric`.

        Returns
        -------
        tuple of float
            Ready for ``rocket.lambdified(*values)``.

        Raises
        ------
        ParameterError
            As for :meth:`numeric`.

        Examples
        --------
        >>> from segrocket import derive
        >>> derive(2).parameter_values({"T": 2.0e6})
        (50000.0, 500000.0, 10.0, 60000000.0, 2000000.0)
        """
        return self._evaluator().values(params)

    def numeric(self, params: Any = None) -> NumericRocket:
        """Evaluate the matrices at one parameter set.

        Parameters
        ----------
        params : mapping, optional
            Default :data:`segrocket.VEGA` (Table 1). Keys among ``m, I, h,
            k, T``; missing keys take the Table 1 value. For a non-uniform
            model ``m, I, h`` may be sequences of length N and ``k`` of
            length N - 1 (bottom first); scalars are broadcast. ``s``, the
            thruster position (a fraction in [0, 1] of the segment height
            from its base, default 1: the top), for a model derived with
            ``thruster_positions=True`` (a sequence of length N if it is
            also non-uniform); other models accept only ``s = 1``. Damping
            (none by default): ``zeta``, the modal damping ratios of the
            N - 1 elastic modes, and ``c``, the joint dashpots [N m s/rad],
            each a scalar or a sequence of length N - 1 (lowest mode, bottom
            joint first), >= 0; ``D`` is built as by
            :func:`segrocket.rocket_matrices` (on the modes of this model at
            zero thrust).

        Returns
        -------
        NumericRocket
            Read-only matrices of shapes (N, N), (N, N), (N, N + 1), (N, N),
            and ``D`` (N, N) of ``M q'' + D q' + K q = B u`` (zero without
            damping).

        Raises
        ------
        ParameterError
            Unknown keys, values that are not positive finite real numbers
            (``T`` may be 0: a coasting rocket; ``s`` in [0, 1]), wrong
            lengths, damping below 0, arrays of parameter sets (use
            :meth:`numeric_batch`),
            ``s != 1`` for a model without thruster positions, or values
            whose matrices overflow the double range (the message names the
            entry).

        See Also
        --------
        numeric_batch : many parameter sets in one vectorised call.

        Examples
        --------
        >>> from segrocket import derive
        >>> vega = derive(3).numeric()
        >>> vega.M.shape, float(vega.M[0, 0])  # 3 I + 2 h^2 m (Eq. 32)
        ((3, 3), 11500000.0)
        >>> float(derive(3, thruster_positions=True).numeric({"s": 0.5}).B[0, 3])
        -10.0
        >>> derive(3).numeric({"c": 2e5}).D.diagonal().tolist()  # joint dashpots
        [0.0, 200000.0, 200000.0]
        """
        return self._evaluator().numeric(params)

    def numeric_batch(self, params: Any) -> NumericRocketBatch:
        """Evaluate the matrices at many parameter sets in one vectorised call.

        Parameters
        ----------
        params : mapping of arrays, sequence of mappings, or ndarray
            * a mapping whose values are numpy arrays (or scalars) that
              broadcast to a batch shape ``S`` (non-uniform: ``m, I, h`` of
              shape ``S' + (N,)``, ``k`` of shape ``S' + (N - 1,)``, ``T`` of
              shape ``S'``); missing keys take the Table 1 value;
            * a sequence of mappings (batch shape ``(len(params),)``);
            * an ndarray of shape ``S + (P,)`` holding the values in the
              order of :attr:`parameter_names`.

        Returns
        -------
        NumericRocketBatch
            Matrices of shape ``S + (rows, cols)``.

        Raises
        ------
        ParameterError
            Unknown keys, non-finite or non-positive values (``T`` may be 0),
            shapes that do not broadcast, or sets whose matrices overflow the
            double range; the message names the first offending set. Damping
            (``zeta``, ``c``): a batch holds no ``D``; build damped models
            one set at a time with :meth:`numeric`.

        See Also
        --------
        numeric : one parameter set.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import derive
        >>> rng = np.random.default_rng(0)
        >>> batch = derive(3).numeric_batch({"k": rng.uniform(5e7, 7e7, 1000), "T": 2.3e6})
        >>> batch.K.shape
        (1000, 3, 3)
        """
        return self._evaluator().numeric_batch(params)

    # --- display ------------------------------------------------------------------------
    def _latex_parts(self) -> tuple[str, str]:
        import sympy as sp
        lat = sp.latex
        q = latex_without_time(sp.Matrix(self.coordinate_symbols))
        u = latex_without_time(sp.Matrix(self.input_symbols))
        qdd = r"\begin{bmatrix}" + r"\\".join(r"\ddot{" + latex_without_time(s) + "}"
                                               for s in self.coordinate_symbols) + r"\end{bmatrix}"
        eom = f"{lat(self.M)} {qdd} + {lat(self.K)} {q} = {lat(self.B)} {u}"
        out = f"{lat(sp.Matrix(self.output_symbols))} = {lat(self.C)} {q}"
        return eom, out

    def latex(self) -> str:
        """LaTeX of the model: the equations of motion, a newline, the output equation.

        Examples
        --------
        >>> from segrocket import derive
        >>> eom, out = derive(2).latex().splitlines()
        >>> "ddot{" in eom, "alpha_{1}" in out
        (True, True)
        """
        return "\n".join(self._latex_parts())

    def _repr_latex_(self) -> str:
        # One math expression (Jupyter and the documentation's notebook renderer agree on it).
        eom, out = self._latex_parts()
        return f"$\\displaystyle \\begin{{gathered}} {eom} \\\\ {out} \\end{{gathered}}$"

    def __repr__(self) -> str:
        kind = "uniform" if self.uniform else "non-uniform"
        kind += ", thruster positions" if self._positions else ""
        lines = [f"SymbolicRocket(N={self.n_segments}, {kind})",
                 f"  q     = {name_list(self.coordinates)}",
                 f"  u     = {name_list(self.inputs)}",
                 f"  alpha = {name_list(self.outputs)}",
                 f"  parameters = {name_list(self.parameter_names, 8)}"]
        if self.n_segments > 3:  # the entries only for small models (see .M, .latex())
            shapes = ", ".join(f"{name} {self.trees[name][0]}" for name in _MATRICES)
            return "\n".join([*lines, f"  matrices: {shapes}"])
        for name in _MATRICES:
            (rows, cols), _, texts = self.trees[name]
            body = ", ".join("[" + ", ".join(texts[r * cols:(r + 1) * cols]) + "]"
                             for r in range(rows))
            lines.append(f"  {name} = [{body}]")
        return "\n".join(lines)


def _rebuild(n: int, uniform: bool, trees: Entries, loaded_from: Path | None,
             positions: bool = False) -> SymbolicRocket:
    """Unpickle a :class:`SymbolicRocket` from its trees."""
    return SymbolicRocket(n, uniform, trees=trees, loaded_from=loaded_from, positions=positions)


#: Stages a derivation reports (progress bars): the symbols, then Kane's method's four.
_STAGES = 5


def _derive_uncached(n: int, uniform: bool, positions: bool = False) -> SymbolicRocket:
    from ._kane import kane_linear_matrices
    from ._symbols import model_symbols
    stage(f"symbols of the N = {n} {'uniform' if uniform else 'non-uniform'} model"
          + (" with thruster positions" if positions else ""))
    symbols = model_symbols(n, uniform, positions)
    return SymbolicRocket(n, uniform, matrices=kane_linear_matrices(symbols), symbols=symbols,
                          positions=positions)


@functools.lru_cache(maxsize=64)
def _derive_cached(n: int, uniform: bool, positions: bool = False) -> SymbolicRocket:
    """Memory cache in front of the disk cache in front of the derivation."""
    trees = cache.load(n, uniform, CACHE_METHOD, parameter_names(n, uniform, positions),
                       positions=positions)
    if trees is not None:
        return SymbolicRocket(n, uniform, trees=trees, positions=positions,
                              loaded_from=cache.cache_path(n, uniform, CACHE_METHOD, positions))
    rocket = _derive_uncached(n, uniform, positions)
    stage("storing the model in the disk cache")
    cache.store(n, uniform, CACHE_METHOD, rocket.trees, positions=positions)
    return rocket


@overload
def derive(n_segments: int, *, uniform: bool = ..., cache: bool = ...,
           progress: ProgressArg = ..., thruster_positions: bool = ...,
           symbols: None = ..., exact: bool = ...) -> SymbolicRocket: ...


@overload
def derive(n_segments: Multibody, *, uniform: bool = ..., cache: bool = ...,
           progress: ProgressArg = ..., thruster_positions: bool = ...,
           symbols: Mapping[str, Any] | None = ..., exact: bool = ...) -> SymbolicMultibody: ...


def derive(n_segments: int | Multibody, *, uniform: bool = True, cache: bool = True,
           progress: ProgressArg = None, thruster_positions: bool = False,
           symbols: Mapping[str, Any] | None = None,
           exact: bool = False) -> SymbolicRocket | SymbolicMultibody:
    """Derive the linearised planar N-segment rocket, or any multibody description, with
    Kane's method.

    Parameters
    ----------
    n_segments : int or Multibody
        Number of rigid segments N >= 1 (N = 1 is a single rigid body), or a
        :class:`~segrocket.Multibody` description: then the result is a
        :class:`~segrocket.SymbolicMultibody` (linear ``M, D, K, B, C`` about
        rest and the nonlinear equations, see
        :mod:`segrocket.symbolic._multibody`), derived afresh on every call
        (``cache`` is not used), and ``uniform`` and ``thruster_positions``
        must keep their defaults.
    uniform : bool, default True
        ``True``: every segment has ``m, I, h`` and every spring ``k``.
        ``False``: per-segment ``m_i, I_i, h_i`` (i = 1..N, bottom first)
        and ``k_j`` (j = 1..N-1, between segments j and j+1).
    cache : bool, default True
        Reuse a model derived earlier: from memory in this process, else
        from the per-user disk cache (keyed by N, uniform, thruster
        positions, segrocket and SymPy versions; corrupt files are detected, reported
        with a :class:`CacheWarning` and re-derived). A new derivation is
        stored in both. ``False`` derives afresh and touches neither.
    progress : bool or callable, optional
        ``True``: a progress bar of the derivation's stages on a terminal
        (needs tqdm; shown once the derivation has run for a second).
        A callable is called with a message at each stage. The stages are
        also logged (logger ``"segrocket"``, level DEBUG).
    thruster_positions : bool, default False
        ``True``: thruster ``f_i`` acts at ``s h_i`` above the base of
        segment i, with the position ``s`` (uniform) or ``s_1..s_N``
        (``uniform=False``) a symbol of ``B`` (affine in it; ``M``, ``K``
        and ``C`` do not depend on it); ``.numeric({"s": ...})`` takes
        values in [0, 1], default 1. ``False``: every thruster at its
        segment's top (s = 1, the paper's model). Cached separately.
    symbols : mapping, optional
        For a description only: field names (``m_<body>``, ``I_<body>``,
        ``h_<body>``; ``k_<joint>``, ``c_<joint>``, ``beta_<joint>``,
        ``xp_/yp_/xc_/yc_<joint>``; ``m_<slosh>``, ``k_<slosh>`` or
        ``L_<slosh>``, ``c_<slosh>``, ``x_/y_<slosh>``; ``T``, ``x_T``,
        ``y_T``; ``x_/y_/dx_/dy_<thruster>``) to a SymPy expression, a symbol
        name or a number (exact). Unmapped fields are symbols of their own
        name. Each mapped field must equal its number in the description.
    exact : bool, default False
        For a description only: every field not in ``symbols`` becomes its
        exact number (a rational; angles that are multiples of pi/12 as such):
        numeric coefficients, fast.

    Returns
    -------
    SymbolicRocket or SymbolicMultibody
        With ``M q'' + K q = B u`` and ``alpha = C q`` (for a description
        also ``D``).

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1, or the model is larger than
        symbolic derivation supports (checked before any work, in
        microseconds): N <= 200 and an estimated peak memory of at most
        4 GiB (non-uniform models: N <= 21). For larger
        models use ``segrocket.rocket_matrices`` (numeric, no SymPy).
    ArgumentTypeError
        If ``uniform``, ``cache``, ``thruster_positions`` or ``exact`` is not a
        bool, ``progress`` is neither a bool nor a callable, or a value of
        ``symbols`` is not an expression, a name or a number.
    OptionError
        If ``symbols`` or ``exact`` is given with a number of segments, or
        ``uniform`` or ``thruster_positions`` with a description.
    ParameterError
        A key of ``symbols`` that names no field, or a mapping that disagrees with
        the description's numbers.
    DescriptionError
        A description whose rest configuration is not an equilibrium under the
        thrust or whose mass matrix is singular (as ``Multibody.numeric``), or
        whose names clash (a coordinate and an input, two fields' symbols).

    See Also
    --------
    SymbolicRocket.numeric, segrocket.modal_form

    References
    ----------
    Eq. 32 and 33 of the paper (N = 3, uniform); T. R. Kane and D. A.
    Levinson, "Formulation of equations of motion for complex spacecraft",
    J. Guidance and Control 3 (1980) 99-112.

    Examples
    --------
    >>> import sympy as sp
    >>> from segrocket import derive
    >>> rocket = derive(3)
    >>> m, I, h = sp.symbols("m I h", positive=True)
    >>> sp.simplify(rocket.M[0, 0] - (3*I + 2*h**2*m))
    0
    >>> rocket.inputs
    ('delta', 'f1', 'f2', 'f3')
    >>> placed = derive(2, thruster_positions=True)
    >>> placed.parameter_names, placed.B[1, 2]
    (('m', 'I', 'h', 'k', 'T', 's'), h*(1/4 - s))

    Any description, here the 2-segment rocket with the masses mapped to one ``m``:

    >>> from segrocket import segmented_rocket
    >>> two = derive(segmented_rocket(2), exact=True,
    ...              symbols={"m_segment1": m, "m_segment2": m})
    >>> sp.simplify(two.M[0, 0] - (10**6 + 50*m))
    0
    """
    if isinstance(n_segments, Multibody):
        for name, value, default in (("uniform", uniform, True),
                                     ("thruster_positions", thruster_positions, False)):
            if value != default or type(value) is not type(default):
                raise OptionError(f"{name} applies to a number of segments, not to a "
                                  f"description (got {name}={value!r})")
        check_bool("cache", cache)
        from ._multibody import derive_multibody
        with track(progress, f"derive {n_segments.name or 'description'}", 3, unit="stage",
                   delay=1.0, level=logging.DEBUG):
            return derive_multibody(n_segments, symbols=symbols, exact=exact)
    if symbols is not None or exact is not False:
        raise OptionError("symbols and exact apply to a Multibody description, not to a "
                          f"number of segments (got symbols={symbols!r}, exact={exact!r})")
    n = check_segments(n_segments)
    uniform = check_bool("uniform", uniform)
    use_cache = check_bool("cache", cache)
    positions = check_bool("thruster_positions", thruster_positions)
    check_model_size(n, uniform)
    with track(progress, f"derive N={n}", _STAGES + use_cache, unit="stage", delay=1.0,
               level=logging.DEBUG):
        if not use_cache:
            return _derive_uncached(n, uniform, positions)
        return _derive_cached(n, uniform, positions)

