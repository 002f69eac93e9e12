"""Helpers of the figures (private): axes, math labels, units, number formats."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._display import sci_math
from .._errors import ArgumentTypeError, ShapeError

__all__ = ["_pyplot", "_axes", "_as_mapping", "_math", "_unit", "_value", "_blend_text"]


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("figures need matplotlib: pip install 'segrocket[plot]'") from exc
    return plt


def _axes(ax: Any, count: int, figsize: tuple[float, float],
          **kwargs: Any) -> tuple[Any, list[Any]]:
    """``(figure, list of count axes)``: the given ones, or new ones in one figure."""
    if ax is None:
        fig, grid = _pyplot().subplots(squeeze=False, figsize=figsize, **kwargs)
        return fig, list(grid.ravel())
    axes = list(ax) if isinstance(ax, (Sequence, np.ndarray)) else [ax]
    if len(axes) != count:
        raise ShapeError(f"ax must hold {count} axes (one per panel), got {len(axes)}")
    return axes[0].figure, axes


def _as_mapping(items: Any, kind: type, label: str) -> dict[str, Any]:
    if isinstance(items, kind):
        return {label: items}
    if not isinstance(items, Mapping) or not all(isinstance(v, kind) for v in items.values()):
        raise ArgumentTypeError(f"expected a {kind.__name__} or a mapping of labels to "
                                f"{kind.__name__} objects, got {type(items).__name__}")
    return dict(items)


#: Rocket and chain signal names and their mathtext (``alpha12`` -> ``\alpha_{12}``).
_SYMBOL = re.compile(
    r"(?<![A-Za-z_\\])(-?)(delta|theta|alpha|phi|lambda|omega|f|x|k|m)(\d*)(?![A-Za-z])")
_GREEK = {"delta": r"\delta", "theta": r"\theta", "alpha": r"\alpha", "phi": r"\varphi",
          "lambda": r"\lambda", "omega": r"\omega"}


def _math(label: object) -> str:
    r"""Signal names in a label as mathtext: ``"(-f2, alpha2)"`` -> ``"($-f_2$, $\alpha_2$)"``.

    Only whole words that are rocket names (``delta, theta, alpha<i>, phi<i>, f<i>, x<i>``,
    ``k<i>, m<i>, lambda<i>, omega<i>``; ``f``, ``x``, ``k``, ``m`` only with an index) are
    converted; other text is kept.
    """
    if isinstance(label, tuple):  # e.g. a pair ("delta", "alpha1") used as a key
        label = f"({', '.join(map(str, label))})"
    label = str(label)

    def one(match: re.Match[str]) -> str:
        sign, name, index = match.groups()
        if name not in _GREEK and not index:
            return match.group(0)
        sub = f"_{{{index}}}" if len(index) > 1 else (f"_{index}" if index else "")
        return f"${sign}{_GREEK.get(name, name)}{sub}$"
    return _SYMBOL.sub(one, label)


def _unit(unit: str) -> str:
    r"""A unit as mathtext: ``"N s^2/rad"`` -> ``"$\mathrm{N\,s^{2}/rad}$"``; "" stays ""."""
    if not unit:
        return ""
    body = re.sub(r"\^(\d+)", r"^{\1}", unit).replace(" ", r"\,")
    return rf"$\mathrm{{{body}}}$"


def _value(value: float, unit: str = "") -> str:
    r"""``5.607e-2, "s^2"`` -> ``"$5.607\times10^{-2}$ $\mathrm{s^{2}}$"`` (4 digits)."""
    return f"${sci_math(value)}$" + (f" {_unit(unit)}" if unit else "")


def _weight(value: float) -> str:
    r"""A blend weight's magnitude, 2 digits: ``0.3``, ``12``, or as mathtext
    ``$2\times10^{-8}$`` outside [0.01, 1000); "" for 1."""
    v = abs(value)
    if v == 1:
        return ""
    if 0.01 <= v < 1000:
        return f"{v:.2g} "
    return f"${sci_math(v, 2)}$ "


def _blend_text(weights: Mapping[str, float], sign: int = 1) -> str:
    """``-f2`` for a single signal, ``0.3 delta + f3`` (2 digits, as math) for a blend."""
    if len(weights) == 1 and next(iter(weights.values())) == 1.0:
        return _math(f"{'-' if sign < 0 else ''}{next(iter(weights))}")
    text = ""
    for name, value in weights.items():
        v = sign * value
        joint = ("-" if v < 0 else "") if not text else (" - " if v < 0 else " + ")
        text += f"{joint}{_weight(v)}{_math(name)}"
    return text
