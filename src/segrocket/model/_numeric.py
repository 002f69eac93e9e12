"""The numeric rocket model: plain, read-only numpy matrices (no SymPy)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._display import (
    SHORT_SIZE,
    array_text,
    html_matrix,
    html_table,
    indent,
    name_list,
    quantity,
)
from .._errors import DataError, ShapeError
from .._validation import FloatArray, FrozenDict, freeze, lookup_name, readonly
from ._parameters import UNITS

__all__ = ["NumericRocket", "NumericRocketBatch", "rocket_names"]


def rocket_names(n_segments: int) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
    """``(coordinates, inputs, outputs)`` of an N-segment rocket.

    ``("theta", "phi1", ...)``, ``("delta", "f1", ..., "fN")``,
    ``("alpha1", ..., "alphaN")``.
    """
    n = n_segments
    return (("theta", *(f"phi{j}" for j in range(1, n))),
            ("delta", *(f"f{i}" for i in range(1, n + 1))),
            tuple(f"alpha{i}" for i in range(1, n + 1)))


@dataclass(frozen=True, eq=False)
class _LinearModel:
    """The fields shared by one model and a batch of models (arrays made read-only)."""

    M: FloatArray
    K: FloatArray
    B: FloatArray
    C: FloatArray
    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    params: Mapping[str, Any] = field(default_factory=FrozenDict)

    def __post_init__(self) -> None:
        freeze(self, arrays=("M", "K", "B", "C"), names=("coordinates", "inputs", "outputs"))
        object.__setattr__(self, "params", FrozenDict(
            {k: readonly(v) if isinstance(v, np.ndarray) else v for k, v in self.params.items()}))

    def input_index(self, name: str) -> int:
        """Column of ``B`` for an input name such as ``"delta"`` or ``"f3"``.

        Raises
        ------
        NameLookupError
            If the model has no such input (the message lists the inputs).
        """
        return lookup_name(name, self.inputs, "input")

    def _parameter_text(self) -> str:
        """``m = 5e+04 kg, I = 5e+05 kg m^2, ...`` (per-segment values as tuples)."""
        return ", ".join(f"{k} = {quantity(v, UNITS.get(k, ''))}"
                         for k, v in self.params.items()) or "parameters not recorded"

    def output_index(self, name: str) -> int:
        """Row of ``C`` for an output name such as ``"alpha1"``.

        Raises
        ------
        NameLookupError
            If the model has no such output (the message lists the outputs).
        """
        return lookup_name(name, self.outputs, "output")


@dataclass(frozen=True, eq=False)
class NumericRocket(_LinearModel):
    """Linear rocket model ``M q'' + D q' + K q = B u``, ``alpha = C q`` with numbers.

    Made by :meth:`segrocket.SymbolicRocket.numeric`. The arrays are
    read-only.

    Attributes
    ----------
    M, K : ndarray, shape (N, N)
        Mass matrix (symmetric positive definite) and stiffness matrix (not
        symmetric: follower thrust).
    B : ndarray, shape (N, N + 1)
        Input matrix for ``u = [delta, f1, ..., fN]``.
    C : ndarray, shape (N, N)
        Output matrix for ``alpha = [alpha1, ..., alphaN]``.
    coordinates, inputs, outputs : tuple of str
        Names of q, u and alpha in order.
    params : mapping
        The parameter values the matrices were evaluated at (floats, or
        tuples of floats per segment for a non-uniform model).
    D : ndarray, shape (N, N)
        Damping matrix of ``M q'' + D q' + K q = B u``: the dashpots of a
        :class:`segrocket.Multibody`, or the modal damping ``zeta`` and joint
        dashpots ``c`` of :func:`segrocket.rocket_matrices` and
        :meth:`segrocket.SymbolicRocket.numeric`; zero for the paper's
        rocket. The modal form and the equivalent chains use the undamped
        modes; closed loops, margins and step responses include ``D``.
    description : Multibody or None
        The description the model was built from (:meth:`segrocket.Multibody.numeric`,
        :func:`segrocket.rocket_matrices`), to rebuild it at other values. It
        carries the joint dashpots, not the modal damping ``zeta``.

    See Also
    --------
    segrocket.derive, segrocket.modal_form, segrocket.Multibody

    Examples
    --------
    >>> from segrocket import derive
    >>> vega = derive(3).numeric()
    >>> vega.M.shape, vega.B.shape, vega.input_index("f2")
    ((3, 3), (3, 4), 2)
    >>> vega.params["k"]
    60000000.0
    """

    D: FloatArray | None = None
    description: Any = None

    def __post_init__(self) -> None:
        super().__post_init__()
        n = self.M.shape[0]
        D = np.zeros((n, n)) if self.D is None else np.asarray(self.D, dtype=float)
        if D.shape != (n, n):
            raise ShapeError(f"D must have shape ({n}, {n}) like M, got {D.shape}")
        object.__setattr__(self, "D", readonly(D))

    @property
    def n_segments(self) -> int:
        """Number of segments N (of coordinates, for a multibody description)."""
        return int(self.M.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dictionary of the model: matrices, names, parameters, description.

        ``M, K, B, C`` (and ``D`` when it is not zero) as nested lists,
        ``coordinates, inputs, outputs``, ``params`` (per-segment values as
        lists) and the :class:`~segrocket.Multibody` ``description`` it was
        built from (its own ``to_dict()``, when there is one); ``kind``
        ``"NumericRocket"``. :meth:`from_dict` rebuilds the model bit for bit
        (floats keep their shortest round-trip repr through :mod:`json`).

        Returns
        -------
        dict

        See Also
        --------
        from_dict, save_npz

        Examples
        --------
        >>> import json
        >>> from segrocket import NumericRocket, derive
        >>> vega = derive(3).numeric()
        >>> back = NumericRocket.from_dict(json.loads(json.dumps(vega.to_dict())))
        >>> bool((back.K == vega.K).all()), back.params["k"]
        (True, 60000000.0)
        """
        from .._io import encode
        assert self.D is not None
        damping = {"D": encode(self.D)} if self.D.any() else {}
        description = ({"description": self.description.to_dict()}
                       if hasattr(self.description, "to_dict") else {})
        return {
            "kind": "NumericRocket",
            "M": encode(self.M), "K": encode(self.K), "B": encode(self.B), "C": encode(self.C),
            **damping, "coordinates": list(self.coordinates), "inputs": list(self.inputs),
            "outputs": list(self.outputs), "params": encode(dict(self.params)), **description,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> NumericRocket:
        """The model written by :meth:`to_dict` (parsed JSON or the dictionary itself).

        Parameters
        ----------
        data : mapping
            ``M, K, B, C, coordinates, inputs, outputs`` required; ``D``,
            ``params``, ``description`` optional (a dictionary without ``kind``
            is read as a model too, as :meth:`to_dict` wrote it before
            ``kind`` existed).

        Returns
        -------
        NumericRocket

        Raises
        ------
        ArgumentTypeError
            ``data`` not a mapping.
        DataError
            A missing key, a matrix that is not a rectangular list of numbers,
            or another ``kind``.
        ShapeError
            Matrices of inconsistent shapes.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> from segrocket import NumericRocket, rocket_matrices
        >>> model = rocket_matrices(3, {"zeta": 0.02})
        >>> back = NumericRocket.from_dict(model.to_dict())
        >>> bool((back.D == model.D).all()), back.params["zeta"]
        (True, 0.02)
        """
        from .._io import check_kind, decode_array, decode_float, field, names
        kind = "NumericRocket"
        if isinstance(data, Mapping) and "kind" not in data:
            data = {**data, "kind": kind}
        data = check_kind(data, kind)
        M, K, B, C = (decode_array(key, field(data, key, kind), 2) for key in "MKBC")
        D = decode_array("D", data["D"], 2) if "D" in data else None
        params: dict[str, Any] = {}
        raw = data.get("params", {})
        if not isinstance(raw, Mapping):
            raise DataError(f"{kind} params must be a mapping, got {type(raw).__name__}")
        for key, value in raw.items():
            params[str(key)] = (tuple(decode_float(f"params[{key!r}]", v) for v in value)
                                if isinstance(value, list) else decode_float(f"params[{key!r}]",
                                                                              value))
        description = None
        if "description" in data:
            from ._multibody import Multibody
            description = Multibody.from_dict(data["description"])
        return cls(M, K, B, C, names(data, "coordinates", kind), names(data, "inputs", kind),
                   names(data, "outputs", kind), params, D=D, description=description)

    def save_npz(self, path: str | Path) -> Path:
        """Write ``M, K, B, C, D`` to an ``.npz`` file (:func:`numpy.savez`).

        Parameters
        ----------
        path : str or Path
            ``.npz`` is appended when missing.

        Returns
        -------
        Path
            The file written.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> import numpy as np, tempfile, pathlib
        >>> from segrocket import derive
        >>> vega = derive(3).numeric()
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     f = vega.save_npz(pathlib.Path(tmp) / "vega")
        ...     with np.load(f) as data:
        ...         print(f.name, sorted(data), bool((data["K"] == vega.K).all()))
        vega.npz ['B', 'C', 'D', 'K', 'M'] True
        """
        from .._io import save_npz
        return save_npz(path, {"M": self.M, "K": self.K, "B": self.B, "C": self.C,
                               "D": self.D})

    def to_control(self) -> Any:
        """The model as a named ``control.StateSpace`` (python-control).

        States ``[q, q']`` (``theta, phi1, ..., theta_dot, phi1_dot, ...``),
        ``A = [[0, I], [-M^-1 K, -M^-1 D]]``, ``B = [0; M^-1 B]``, ``C = [C, 0]``.
        Inputs ``delta, f1..fN`` [rad, N], outputs ``alpha1..alphaN`` [rad];
        system name ``"rocket"``.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.ModalSystem.to_control, segrocket.ClosedLoop.to_control

        Examples
        --------
        >>> from segrocket import derive
        >>> sys = derive(3).numeric().to_control()
        >>> sys.input_labels, sys.output_labels
        (['delta', 'f1', 'f2', 'f3'], ['alpha1', 'alpha2', 'alpha3'])
        """
        from .._control import second_order, statespace, velocity_names
        assert self.D is not None
        MK = np.linalg.solve(self.M, np.hstack([self.K, self.B, self.D]))
        n, p = self.n_segments, self.B.shape[1]
        A, B, C, D = second_order(MK[:, :n], MK[:, n:n + p], self.C, MK[:, n + p:])
        return statespace(A, B, C, D, inputs=self.inputs, outputs=self.outputs,
                          states=velocity_names(self.coordinates), name="rocket")

    def __repr__(self) -> str:
        head = (f"NumericRocket(N={self.n_segments}, q={name_list(self.coordinates)}, "
                f"u={name_list(self.inputs)}, alpha={name_list(self.outputs)})\n"
                f"  {self._parameter_text()}")
        assert self.D is not None
        damped = ("D",) if self.D.any() else ()
        if self.M.size > SHORT_SIZE:
            square = ", ".join(("M", "K", *damped))
            return head + f"\n  {square}: ({self.n_segments}, {self.n_segments}); B: {self.B.shape}"
        body = "\n".join(f"  {k} =\n{indent(array_text(getattr(self, k)))}"
                         for k in ("M", *damped, "K", "B", "C"))
        return f"{head}\n{body}"

    def _repr_html_(self) -> str:
        assert self.D is not None
        damped = ("D",) if self.D.any() else ()
        eom = "M q'' + D q' + K q = B u" if damped else "M q'' + K q = B u"
        caption = (f"NumericRocket: {self.n_segments} segments, {eom}, "
                   f"alpha = C q (q: {', '.join(self.coordinates[:4])}"
                   f"{', ...' if self.n_segments > 4 else ''} [rad]; u: delta [rad], "
                   f"f_i [N]; alpha [rad])")
        rows: list[list[object]] = [["parameter", "value"]]
        rows += [[k, quantity(v, UNITS.get(k, ""))] for k, v in self.params.items()]
        text = html_table(rows, caption)
        if self.M.size <= SHORT_SIZE:
            for key, cols in (("M", self.coordinates),
                              *((key, self.coordinates) for key in damped),
                              ("K", self.coordinates), ("B", self.inputs)):
                text += f"<p>{key}</p>" + html_matrix(getattr(self, key), self.coordinates, cols)
        return text


@dataclass(frozen=True, eq=False)
class NumericRocketBatch(_LinearModel):
    """Many linear rocket models at once: one per parameter set, stacked.

    Made by :meth:`segrocket.SymbolicRocket.numeric_batch`. Indexing works
    like numpy over the batch axes: an integer index per batch axis gives
    one :class:`NumericRocket`, anything else a smaller batch.

    Attributes
    ----------
    M, K : ndarray, shape S + (N, N)
    B : ndarray, shape S + (N, N + 1)
    C : ndarray, shape S + (N, N)
    coordinates, inputs, outputs : tuple of str
    params : mapping of str to ndarray
        The parameter values, broadcast to the batch shape ``S`` (with a
        trailing segment/spring axis for per-segment values).

    See Also
    --------
    NumericRocket

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive
    >>> batch = derive(3).numeric_batch({"k": np.linspace(4e7, 8e7, 5)})
    >>> batch.shape, batch.M.shape
    ((5,), (5, 3, 3))
    >>> bool(np.allclose(batch[2].K, derive(3).numeric({"k": 6e7}).K))
    True
    """

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape ``S``."""
        return tuple(self.M.shape[:-2])

    @property
    def size(self) -> int:
        """Number of parameter sets, ``prod(S)``."""
        return int(np.prod(self.shape))

    @property
    def n_segments(self) -> int:
        """Number of segments N."""
        return int(self.M.shape[-1])

    def __len__(self) -> int:
        if not self.shape:
            raise TypeError("len() of a 0-d batch")
        return self.shape[0]

    def __iter__(self) -> Iterator[NumericRocket | NumericRocketBatch]:
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index: Any) -> NumericRocket | NumericRocketBatch:
        index = index if isinstance(index, tuple) else (index,)
        if any(i is Ellipsis or i is None for i in index) or len(index) > len(self.shape):
            raise IndexError(f"a batch of shape {self.shape} takes at most {len(self.shape)} "
                             f"integer/slice/array indices (no ... or None), got {index!r}")
        M = self.M[index]
        params = {k: v[index] for k, v in self.params.items()}  # all broadcast to S (+ tail)
        args = (M, self.K[index], self.B[index], self.C[index],
                self.coordinates, self.inputs, self.outputs)
        if M.ndim == 2:
            return NumericRocket(*args, {k: _scalar_or_tuple(v) for k, v in params.items()})
        return NumericRocketBatch(*args, params)

    def __repr__(self) -> str:
        return (f"NumericRocketBatch(shape={self.shape}, N={self.n_segments}, "
                f"q={name_list(self.coordinates)}, u={name_list(self.inputs)}, "
                f"alpha={name_list(self.outputs)})")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["parameter", "unit", "min", "max"]]
        for k, v in self.params.items():
            arr = np.asarray(v, dtype=float)
            rows.append([k, UNITS.get(k, ""), f"{arr.min():.4g}", f"{arr.max():.4g}"])
        return html_table(rows, f"NumericRocketBatch: {self.size} models of "
                                f"{self.n_segments} segments, batch shape {self.shape}")


def _scalar_or_tuple(value: Any) -> float | tuple[float, ...]:
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else tuple(float(x) for x in arr)
