"""Parameter sets to numeric models: one set or a vectorised batch (no SymPy).

:class:`RocketEvaluator` is what :meth:`segrocket.SymbolicRocket.numeric`
and :meth:`~segrocket.SymbolicRocket.numeric_batch` delegate to. It holds
the compiled matrices of one model and turns validated parameter mappings
into :class:`~segrocket.NumericRocket` and
:class:`~segrocket.NumericRocketBatch` objects.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._errors import ParameterError
from ._compiled import CompiledMatrices
from ._damping import damping_matrix
from ._numeric import NumericRocket, NumericRocketBatch, rocket_names
from ._parameters import (
    DAMPING_NAMES,
    DAMPING_RATIO,
    PARAMETER_NAMES,
    POSITION,
    Resolved,
    check_matrices,
    parameter_names,
    resolve_parameter_batch,
    resolve_parameters,
)
from ._presets import rocket_description

__all__ = ["RocketEvaluator"]


class RocketEvaluator:
    """Numeric evaluation of one (symbolic) rocket model at parameter sets.

    Parameters
    ----------
    n_segments : int
    uniform : bool
    compiled : CompiledMatrices
        ``M, K, B, C`` compiled from the model's expression trees, with the
        call signature of :func:`segrocket.model.parameter_names`.
    positions : bool, default False
        Whether the model has thruster positions (parameters ``s`` or
        ``s_1..s_N`` after ``T``).
    """

    def __init__(self, n_segments: int, uniform: bool, compiled: CompiledMatrices, *,
                 positions: bool = False) -> None:
        self.n_segments, self.uniform, self.compiled = n_segments, uniform, compiled
        self.positions = positions
        self.parameter_names = parameter_names(n_segments, uniform, positions)
        self.coordinates, self.inputs, self.outputs = rocket_names(n_segments)

    def values(self, params: Mapping[str, Any] | None = None) -> tuple[Any, ...]:
        """Validated parameter values in the order of :attr:`parameter_names`."""
        return self._ordered(resolve_parameters(params, self.n_segments, uniform=self.uniform,
                                      positions=self.positions))

    def numeric(self, params: Mapping[str, Any] | None = None) -> NumericRocket:
        """One parameter set -> :class:`NumericRocket` (see ``SymbolicRocket.numeric``)."""
        if self._is_batch(params):
            raise ParameterError(
                "numeric() takes one parameter set (scalars, and per-segment sequences for a "
                "non-uniform model); for arrays of parameter sets use numeric_batch()")
        resolved = resolve_parameters(params, self.n_segments, uniform=self.uniform,
                                      positions=self.positions)
        M, K, B, C = self._evaluate(resolved)
        D = None
        if any(name in resolved for name in DAMPING_NAMES):
            # the structure's stiffness, K at zero thrust, carries the modes of the damping
            K0 = self._evaluate({**resolved, "T": 0.0})[1] if DAMPING_RATIO in resolved else K
            D = damping_matrix(M, K0, resolved)
        return NumericRocket(M, K, B, C, self.coordinates, self.inputs, self.outputs, resolved,
                             D=D, description=rocket_description(self.n_segments, resolved))

    def numeric_batch(self, params: Any) -> NumericRocketBatch:
        """Many parameter sets -> :class:`NumericRocketBatch` (``SymbolicRocket.numeric_batch``)."""
        resolved, _ = resolve_parameter_batch(self._batch_mapping(params), self.n_segments,
                                              uniform=self.uniform, positions=self.positions)
        M, K, B, C = self._evaluate(resolved)
        return NumericRocketBatch(M, K, B, C, self.coordinates, self.inputs, self.outputs,
                                  resolved)

    def _evaluate(self, resolved: Resolved | dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        """``M, K, B, C`` at validated values; an overflow is a ParameterError naming the entry.

        The floating-point flags detect it at no cost (numpy's ufuncs, ``dot`` and ``matmul``
        raise under ``errstate``; the tests of overflowing parameters keep it so); only then
        are the matrices evaluated again and searched for the offending entry.
        """
        values = self._ordered(resolved)
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                return self.compiled(*values)
        except FloatingPointError:
            pass
        with np.errstate(all="ignore"):
            matrices = self.compiled.entrywise(*values)
        check_matrices(dict(zip("MKBC", matrices, strict=True)), resolved)
        return matrices

    def _ordered(self, resolved: Resolved | dict[str, np.ndarray]) -> tuple[Any, ...]:
        """The values of a resolved mapping in the order of :attr:`parameter_names`: one set
        (per-segment values as tuples) or a batch (per-segment values on the last axis)."""
        n = self.n_segments
        positions = (POSITION,) if self.positions else ()
        if self.uniform:
            return tuple(resolved[name] for name in (*PARAMETER_NAMES, *positions)
                         if n > 1 or name != "k")

        def each(name: str, count: int) -> list[Any]:
            value = resolved[name]
            return [value[..., i] if isinstance(value, np.ndarray) else value[i]
                    for i in range(count)]
        return (*each("m", n), *each("I", n), *each("h", n), *each("k", n - 1), resolved["T"],
                *(each(POSITION, n) if self.positions else ()))

    def _is_batch(self, params: object) -> bool:
        """Whether ``params`` is meant as many sets (arrays with batch axes, a list of sets)."""
        if isinstance(params, np.ndarray):
            return True
        if isinstance(params, Mapping):
            for name, value in params.items():
                per_segment = (not self.uniform and name != "T") or name in DAMPING_NAMES
                if isinstance(value, np.ndarray) and value.ndim > (1 if per_segment else 0):
                    return True
            return False
        return (isinstance(params, Sequence) and not isinstance(params, (str, bytes))
                and len(params) > 0 and all(isinstance(p, Mapping) for p in params))

    def _batch_mapping(self, params: Any) -> Mapping[str, Any]:
        if isinstance(params, Mapping):
            return params
        if isinstance(params, np.ndarray):
            return self._split_array(params)
        if isinstance(params, Sequence) and not isinstance(params, (str, bytes)) \
                and all(isinstance(p, Mapping) for p in params):
            if not params:
                raise ParameterError("an empty sequence of parameter sets")
            rows = []
            for i, one in enumerate(params):
                try:
                    rows.append(resolve_parameters(one, self.n_segments, uniform=self.uniform,
                                                   positions=self.positions))
                except ParameterError as exc:
                    raise ParameterError(f"parameter set {i}: {exc}") from None
            return {name: np.array([r[name] for r in rows], dtype=float)
                    for name in rows[0] if (name != "k" or self.n_segments > 1 or self.uniform)
                    and (name != POSITION or self.positions)}
        raise ParameterError(
            f"numeric_batch() takes a mapping of parameter arrays, a sequence of parameter "
            f"mappings or an ndarray (..., {len(self.parameter_names)}); got "
            f"{type(params).__name__}")

    def _split_array(self, params: np.ndarray) -> dict[str, np.ndarray]:
        names = self.parameter_names
        if params.dtype.kind not in "iuf":
            raise ParameterError(f"a parameter array must hold real numbers, got dtype "
                                 f"{params.dtype}")
        arr = params.astype(float)
        if arr.ndim < 1 or arr.shape[-1] != len(names):
            raise ParameterError(f"a parameter array must have shape (..., {len(names)}) with the "
                                 f"values in the order {', '.join(names)}; got shape {arr.shape}")
        if self.uniform:
            return {name: arr[..., j] for j, name in enumerate(names)}
        n, out, start = self.n_segments, {}, 0
        for name, count in (("m", n), ("I", n), ("h", n), ("k", n - 1), ("T", 1)):
            out[name] = arr[..., start:start + count]
            start += count
        out["T"] = out["T"][..., 0]
        if self.positions:
            out[POSITION] = arr[..., start:start + n]
        return out
