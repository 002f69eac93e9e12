"""The symbolic rocket: :func:`derive` and :class:`SymbolicRocket`."""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np

from .errors import ParameterError
from .numeric_rocket import NumericRocket, NumericRocketBatch
from .parameters import (
    PARAMETER_NAMES,
    check_segments,
    resolve_parameter_batch,
    resolve_parameters,
)
from .trees import CompiledMatrices, to_sympy, to_tree

__all__ = ["SymbolicRocket", "derive", "DERIVATION_METHODS"]

#: ``"kane"`` (default) and ``"straightforward"`` use Kane's method;
#: ``"closed-form"`` is the independent hand-derived route (test oracle).
#: (Spelled out here so that a cache hit never imports sympy.physics.mechanics.)
DERIVATION_METHODS = ("kane", "straightforward", "closed-form")


_MATRICES = ("M", "K", "B", "C")


def latex_without_time(expr) -> str:
    """LaTeX of ``expr`` with dynamic symbols printed as ``\\theta`` instead of ``\\theta(t)``."""
    import sympy as sp
    return sp.latex(expr).replace(r"{\left(t \right)}", "")


def parameter_names(n: int, uniform: bool) -> tuple:
    """Names of the parameter symbols, in their canonical order (no SymPy needed)."""
    if uniform:
        return ("m", "I", "h", "k", "T") if n > 1 else ("m", "I", "h", "T")
    return (*(f"{p}_{i}" for p in "mIh" for i in range(1, n + 1)),
            *(f"k_{j}" for j in range(1, n)), "T")


class SymbolicRocket:
    """Linearised equations of motion ``M q'' + K q = B u``, ``alpha = C q`` (Eq. 32, 33).

    Do not construct directly: use :func:`derive`.

    Attributes
    ----------
    M, K, B, C : sympy.Matrix
        Shapes (N, N), (N, N), (N, N + 1), (N, N). For a model read from
        the disk cache they are built (and SymPy imported) on first access.
    trees : dict
        The same entries as expression trees and printed text
        (:mod:`segrocket.trees`), from which :attr:`lambdified` is compiled.
    coordinates : tuple of str
        ``("theta", "phi1", ..., "phi{N-1}")``: attitude of the bottom segment,
        then each joint angle (segment j+1 relative to segment j).
    inputs : tuple of str
        ``("delta", "f1", ..., "fN")``: gimbal angle, lateral thruster forces.
    outputs : tuple of str
        ``("alpha1", ..., "alphaN")``: absolute attitude of each segment.
    coordinate_symbols, input_symbols : tuple of sympy.Function
        The dynamic symbols behind those names.
    parameters : tuple of sympy.Symbol
        The model's parameter symbols, in the order of the numeric call
        signature (see :attr:`lambdified`).
    parameter_names : tuple of str
        Their names (available without SymPy).
    loaded_from : pathlib.Path or None
        The disk-cache file the matrices were read from, ``None`` if they
        were derived in this process.
    """

    def __init__(self, n: int, uniform: bool, method: str, *, matrices=None, trees=None,
                 loaded_from=None):
        # Exactly one of ``matrices`` (sympy, freshly derived) and ``trees`` (a cache hit:
        # {name: (shape, trees, texts)}, see segrocket.cache) is given; the other side is
        # built on demand, so a cache hit never imports SymPy unless asked to.
        self._n, self._uniform = n, uniform
        self._matrices = None if matrices is None else dict(zip(_MATRICES, matrices))
        self._trees = trees
        self.method = method
        self.loaded_from = loaded_from
        self.coordinates = ("theta", *(f"phi{j}" for j in range(1, n)))
        self.inputs = ("delta", *(f"f{i}" for i in range(1, n + 1)))
        self.outputs = tuple(f"alpha{i}" for i in range(1, n + 1))
        self.parameter_names = parameter_names(n, uniform)

    @functools.cached_property
    def _symbols(self):
        from .symbols import model_symbols
        return model_symbols(self._n, self._uniform)

    def _matrix(self, name):
        if self._matrices is None:
            import sympy as sp
            symbols = {p.name: p for p in self.parameters}
            self._matrices = {
                key: sp.Matrix(*shape, [to_sympy(t, symbols) for t in trees])
                for key, (shape, trees, _) in self._trees.items()}
        return self._matrices[name]

    M = property(lambda self: self._matrix("M"), doc="Mass matrix, sympy.Matrix (N, N).")
    K = property(lambda self: self._matrix("K"), doc="Stiffness matrix, sympy.Matrix (N, N).")
    B = property(lambda self: self._matrix("B"), doc="Input matrix, sympy.Matrix (N, N + 1).")
    C = property(lambda self: self._matrix("C"), doc="Output matrix, sympy.Matrix (N, N).")

    @property
    def trees(self) -> dict:
        """``{name: (shape, trees, texts)}``: entries as expression trees
        (:mod:`segrocket.trees`) and as printed text, row-major."""
        if self._trees is None:
            self._trees = {key: (A.shape, [to_tree(e) for e in A], [str(e) for e in A])
                           for key, A in self._matrices.items()}
        return self._trees

    @property
    def parameters(self) -> tuple:
        return self._symbols.parameters

    @property
    def coordinate_symbols(self) -> tuple:
        return self._symbols.q

    @property
    def input_symbols(self) -> tuple:
        return self._symbols.inputs

    @property
    def output_symbols(self) -> tuple:
        import sympy as sp
        return tuple(sp.Symbol(f"alpha_{i}") for i in range(1, self._n + 1))

    @property
    def n_segments(self) -> int:
        return self._n

    @property
    def uniform(self) -> bool:
        return self._uniform

    @functools.cached_property
    def lambdified(self):
        """The numeric form of ``M, K, B, C``: the one symbolic-to-numeric call signature.

        ``f = rocket.lambdified`` is built once per model and reused::

            M, K, B, C = f(*values)

        ``values`` are the parameter values in the order of
        :attr:`parameters` (uniform: ``m, I, h, k, T``, without ``k`` for
        N = 1; non-uniform: ``m_1..m_N, I_1..I_N, h_1..h_N, k_1..k_{N-1},
        T``; the names are :attr:`parameter_names`). Each value is a float
        or an array; arrays broadcast together to a batch shape ``S`` and
        the matrices come back with shape ``S + (rows, cols)``. No
        validation is done here: use :meth:`numeric` for checked input.

        The function is compiled from the canonical expression trees by
        :class:`segrocket.trees.CompiledMatrices` (plain numpy arithmetic,
        no SymPy at call or build time; the tests check it against
        ``sympy.lambdify``).
        """
        return CompiledMatrices(self.parameter_names,
                                [(shape, trees) for shape, trees, _ in
                                 (self.trees[k] for k in _MATRICES)])

    def parameter_values(self, params=None) -> tuple:
        """Validated parameter values in the order of :attr:`parameters`."""
        return self._resolve(params)[1]

    def _resolve(self, params):
        """``(resolved mapping, values in the order of parameters)``, validated once."""
        resolved = resolve_parameters(params, self.n_segments, uniform=self.uniform)
        return resolved, self._ordered_values(resolved)

    def _ordered_values(self, resolved) -> tuple:
        """The values of a resolved mapping in the order of :attr:`parameter_names`: one set
        (per-segment values as tuples) or a batch (per-segment values on the last axis)."""
        n = self.n_segments
        if self.uniform:
            return tuple(resolved[name] for name in PARAMETER_NAMES if n > 1 or name != "k")

        def each(name, count):
            value = resolved[name]
            return (value[..., i] if isinstance(value, np.ndarray) else value[i]
                    for i in range(count))
        return (*each("m", n), *each("I", n), *each("h", n), *each("k", n - 1), resolved["T"])

    def numeric(self, params=None):
        """Evaluate the matrices at one parameter set or at many (vectorised).

        Parameters
        ----------
        params : mapping, sequence of mappings, or ndarray, optional
            One set (default :data:`segrocket.VEGA`): a mapping with keys
            among ``m, I, h, k, T``; missing keys take the Table 1 value. For
            a non-uniform model ``m, I, h`` may be sequences of length N,
            ``k`` of length N - 1; scalars are broadcast.

            Many sets, evaluated in one vectorised call:

            * a mapping whose values are numpy arrays that broadcast to a
              batch shape ``S`` (non-uniform: ``m, I, h`` of shape
              ``S' + (N,)``, ``k`` of shape ``S' + (N - 1,)``, ``T`` of shape
              ``S'``). Only ``ndarray`` values carry batch axes: a list given
              to a uniform model is an error, as for one set;
            * a sequence of mappings (batch shape ``(len(params),)``);
            * an ndarray of shape ``S + (P,)`` holding the values in the
              order of :attr:`parameters`.

        Returns
        -------
        NumericRocket or NumericRocketBatch
            A :class:`NumericRocket` for one set; a
            :class:`NumericRocketBatch` (matrices of shape ``S + (rows,
            cols)``) for many.

        Raises
        ------
        ParameterError
            Unknown keys, non-finite or non-positive values, wrong lengths,
            or arrays that do not broadcast; for many sets the message names
            the first offending set.

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import derive
        >>> rocket = derive(3)
        >>> rocket.numeric().M.shape
        (3, 3)
        >>> rng = np.random.default_rng(0)
        >>> batch = rocket.numeric({"k": rng.uniform(5e7, 7e7, 1000), "T": 2.3e6})
        >>> batch.K.shape
        (1000, 3, 3)
        """
        kind = self._batch_kind(params)
        if kind is None:
            resolved, values = self._resolve(params)
            M, K, B, C = self.lambdified(*values)
            return NumericRocket(M, K, B, C, self.coordinates, self.inputs, self.outputs,
                                 resolved)
        resolved, batch = resolve_parameter_batch(self._batch_mapping(params, kind),
                                                  self.n_segments, uniform=self.uniform)
        M, K, B, C = self.lambdified(*self._ordered_values(resolved))
        return NumericRocketBatch(M, K, B, C, self.coordinates, self.inputs, self.outputs,
                                  resolved)

    def _batch_kind(self, params):
        """``None`` (one set), ``"mapping"``, ``"sets"`` or ``"array"``."""
        if params is None:
            return None
        if isinstance(params, np.ndarray):
            return "array"
        if isinstance(params, Mapping):
            # Only numpy arrays carry batch axes: a list given to a uniform model
            # stays an error (it usually means per-segment values), see resolve_parameters.
            for name, value in params.items():
                per_segment = not self.uniform and name != "T"
                if isinstance(value, np.ndarray) and value.ndim > (1 if per_segment else 0):
                    return "mapping"
            return None
        if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) \
                and all(isinstance(p, Mapping) for p in params):
            return "sets"
        return None  # resolve_parameters explains what is wrong

    def _batch_mapping(self, params, kind):
        if kind == "mapping":
            return params
        if kind == "sets":
            if not params:
                raise ParameterError("an empty sequence of parameter sets")
            rows = []
            for i, one in enumerate(params):
                try:
                    rows.append(self._resolve(one)[0])
                except ParameterError as exc:
                    raise ParameterError(f"parameter set {i}: {exc}") from None
            return {name: np.array([r[name] for r in rows], dtype=float)
                    for name in rows[0] if name != "k" or self.n_segments > 1 or self.uniform}
        arr = np.asarray(params, dtype=float)
        names = self.parameter_names  # (not self.parameters: no SymPy on this path)
        if arr.ndim < 1 or arr.shape[-1] != len(names):
            raise ParameterError(f"a parameter array must have shape (..., {len(names)}) with the "
                                 f"values in the order {', '.join(names)}; got shape {arr.shape}")
        if self.uniform:
            return {name: arr[..., j] for j, name in enumerate(names)}
        n, out, start = self.n_segments, {}, 0
        for name, count in (("m", n), ("I", n), ("h", n), ("k", n - 1)):
            out[name] = arr[..., start:start + count]
            start += count
        out["T"] = arr[..., -1]
        return out

    def _matrices_latex(self) -> str:
        import sympy as sp
        lat = sp.latex
        q = latex_without_time(sp.Matrix(self.coordinate_symbols))
        u = latex_without_time(sp.Matrix(self.input_symbols))
        qdd = r"\begin{bmatrix}" + r"\\".join(r"\ddot{" + latex_without_time(s) + "}"
                                               for s in self.coordinate_symbols) + r"\end{bmatrix}"
        eom = f"{lat(self.M)} {qdd} + {lat(self.K)} {q} = {lat(self.B)} {u}"
        out = f"{lat(sp.Matrix(self.output_symbols))} = {lat(self.C)} {q}"
        return eom, out

    def _repr_latex_(self) -> str:
        eom, out = self._matrices_latex()
        return f"$\\displaystyle {eom}$\n\n$\\displaystyle {out}$"

    def __repr__(self) -> str:
        kind = "uniform" if self.uniform else "non-uniform"
        lines = [f"SymbolicRocket(N={self.n_segments}, {kind}, method={self.method!r})",
                 f"  q     = {list(self.coordinates)}",
                 f"  u     = {list(self.inputs)}",
                 f"  alpha = {list(self.outputs)}",
                 f"  parameters = {list(self.parameter_names)}"]
        for name in _MATRICES:
            (rows, cols), _, texts = self.trees[name]
            body = ", ".join("[" + ", ".join(texts[r * cols:(r + 1) * cols]) + "]"
                             for r in range(rows))
            lines.append(f"  {name} = [{body}]")
        return "\n".join(lines)


def _derive_uncached(n: int, uniform: bool, method: str) -> SymbolicRocket:
    from .symbols import model_symbols
    symbols = model_symbols(n, uniform)
    if method == "closed-form":
        from .closed_form import closed_form_matrices
        matrices = closed_form_matrices(symbols)
    else:
        from .kane import kane_linear_matrices
        matrices = kane_linear_matrices(symbols, method)
    rocket = SymbolicRocket(n, uniform, method, matrices=matrices)
    rocket._symbols = symbols  # already built: reuse it
    return rocket


@functools.lru_cache(maxsize=64)
def _derive_cached(n: int, uniform: bool, method: str) -> SymbolicRocket:
    """Memory cache in front of the disk cache in front of the derivation."""
    from . import cache
    trees = cache.load(n, uniform, method, parameter_names(n, uniform))
    if trees is not None:
        return SymbolicRocket(n, uniform, method, trees=trees,
                              loaded_from=cache.cache_path(n, uniform, method))
    rocket = _derive_uncached(n, uniform, method)
    cache.store(n, uniform, method, rocket.trees)
    return rocket


def derive(n_segments: int, *, uniform: bool = True, method: str = "kane",
           cache: bool = True) -> SymbolicRocket:
    """Derive the linearised planar N-segment rocket with Kane's method.

    Parameters
    ----------
    n_segments : int
        Number of rigid segments N >= 1 (N = 1 is a single rigid body).
    uniform : bool, default True
        ``True``: every segment has ``m, I, h`` and every spring ``k``.
        ``False``: per-segment ``m_i, I_i, h_i`` (i = 1..N, bottom first)
        and ``k_j`` (j = 1..N-1, between segments j and j+1).
    method : {"kane", "straightforward", "closed-form"}
        ``"kane"``: Kane's equations from kinematics linearised to the
        order the linear model needs (fast; :mod:`segrocket.kane`).
        ``"straightforward"``: the full nonlinear Kane's equations and
        ``KanesMethod.linearize`` (slow oracle). ``"closed-form"``: the
        independent hand-derived formulas (oracle). All three give
        identical matrices (entry by entry, in canonical form).
    cache : bool, default True
        Reuse a model derived earlier: from memory in this process, else
        from the per-user disk cache (:mod:`segrocket.cache`, keyed by N,
        uniform, method, segrocket and SymPy versions; corrupt files are
        detected, reported with a ``CacheWarning`` and re-derived). A new
        derivation is stored in both. ``False`` derives afresh and touches
        neither.

    Returns
    -------
    SymbolicRocket
        With ``M q'' + K q = B u`` and ``alpha = C q``.

    Raises
    ------
    SegmentCountError
        If ``n_segments`` is not an integer >= 1.
    ValueError
        If ``method`` is unknown.

    References
    ----------
    Eq. 32 and 33 of the paper (N = 3, uniform); Kane & Levinson (1980).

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
    """
    n = check_segments(n_segments)
    if method not in DERIVATION_METHODS:
        raise ValueError(f"method must be one of {DERIVATION_METHODS}, got {method!r}")
    if not isinstance(cache, bool):
        raise TypeError(f"cache must be True or False, got {cache!r}")
    if not cache:
        return _derive_uncached(n, bool(uniform), method)
    return _derive_cached(n, bool(uniform), method)
