"""The numeric rocket model: plain numpy matrices (no SymPy)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import NameLookupError

__all__ = ["NumericRocket", "NumericRocketBatch", "parse_signed_name"]


def parse_signed_name(name: str) -> tuple[int, str]:
    """Split ``"-f2"`` into ``(-1, "f2")`` and ``"delta"`` into ``(1, "delta")``."""
    if not isinstance(name, str):
        raise NameLookupError(f"a name must be a string, got {name!r}")
    text = name.strip()
    if text.startswith("-"):
        return -1, text[1:].strip()
    if text.startswith("+"):
        return 1, text[1:].strip()
    return 1, text


@dataclass(frozen=True, eq=False)
class _LinearModel:
    """The fields shared by one model and a batch of models."""

    M: np.ndarray
    K: np.ndarray
    B: np.ndarray
    C: np.ndarray
    coordinates: tuple
    inputs: tuple
    outputs: tuple
    params: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class NumericRocket(_LinearModel):
    """Linear rocket model ``M q'' + K q = B u``, ``alpha = C q`` with numbers.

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
    params : dict
        The parameter values the matrices were evaluated at.
    """

    @property
    def n_segments(self) -> int:
        return self.M.shape[0]

    def input_index(self, name: str) -> int:
        """Column of ``B`` for an input name such as ``"delta"`` or ``"f3"``."""
        return _lookup(name, self.inputs, "input")

    def output_index(self, name: str) -> int:
        """Row of ``C`` for an output name such as ``"alpha1"``."""
        return _lookup(name, self.outputs, "output")

    def to_dict(self) -> dict:
        """JSON-ready dictionary of the matrices and names."""
        return {
            "M": self.M.tolist(), "K": self.K.tolist(), "B": self.B.tolist(), "C": self.C.tolist(),
            "coordinates": list(self.coordinates), "inputs": list(self.inputs),
            "outputs": list(self.outputs),
        }

    def __repr__(self) -> str:
        with np.printoptions(precision=5, suppress=False, linewidth=100):
            body = "\n".join(f"  {k} =\n{_indent(np.array2string(getattr(self, k)))}"
                             for k in ("M", "K", "B", "C"))
        return (f"NumericRocket(N={self.n_segments}, q={list(self.coordinates)}, "
                f"u={list(self.inputs)}, alpha={list(self.outputs)})\n{body}")


@dataclass(frozen=True, eq=False)
class NumericRocketBatch(_LinearModel):
    """Many linear rocket models at once: one per parameter set, stacked.

    Made by :meth:`segrocket.SymbolicRocket.numeric` when the parameters are
    arrays (or a sequence of parameter mappings). Indexing works like numpy
    over the batch axes: an integer index per batch axis gives one
    :class:`NumericRocket`, anything else a smaller batch.

    Attributes
    ----------
    M, K : ndarray, shape S + (N, N)
    B : ndarray, shape S + (N, N + 1)
    C : ndarray, shape S + (N, N)
    coordinates, inputs, outputs : tuple of str
    params : dict of ndarray
        The parameter values, broadcast to the batch shape ``S`` (with a
        trailing segment/spring axis for per-segment values).

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive
    >>> batch = derive(3).numeric({"k": np.linspace(4e7, 8e7, 5)})
    >>> batch.shape, batch.M.shape
    ((5,), (5, 3, 3))
    >>> bool(np.allclose(batch[2].K, derive(3).numeric({"k": 6e7}).K))
    True
    """

    @property
    def shape(self) -> tuple:
        """The batch shape ``S``."""
        return self.M.shape[:-2]

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def n_segments(self) -> int:
        return self.M.shape[-1]

    def __len__(self) -> int:
        return self.shape[0]

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index):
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
                f"q={list(self.coordinates)}, u={list(self.inputs)}, alpha={list(self.outputs)})")


def _scalar_or_tuple(value):
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else tuple(float(x) for x in arr)


def _indent(text: str, pad: str = "    ") -> str:
    return "\n".join(pad + line for line in text.splitlines())


def _lookup(name, names, kind) -> int:
    if name in names:
        return names.index(name)
    raise NameLookupError(f"unknown {kind} {name!r}; the {kind}s are {', '.join(names)}")
