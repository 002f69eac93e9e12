"""The numeric rocket model: plain numpy matrices (no SymPy)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import NameLookupError

__all__ = ["NumericRocket", "parse_signed_name"]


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
class NumericRocket:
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

    M: np.ndarray
    K: np.ndarray
    B: np.ndarray
    C: np.ndarray
    coordinates: tuple
    inputs: tuple
    outputs: tuple
    params: dict = field(default_factory=dict)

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


def _indent(text: str, pad: str = "    ") -> str:
    return "\n".join(pad + line for line in text.splitlines())


def _lookup(name, names, kind) -> int:
    if name in names:
        return names.index(name)
    raise NameLookupError(f"unknown {kind} {name!r}; the {kind}s are {', '.join(names)}")
