"""Where the points of the segmented rocket are: lever rows along the segment axes.

With absolute segment angles ``alpha_j`` and unit axis vectors ``a_j`` (the
body-fixed ``y`` of segment j), any point P fixed in the stack is reached from
the base of the bottom segment by walking along the axes,

    r_P = sum_j g_P[j] a_j,

where the *lever row* ``g_P`` is ``[h_1, ..., h_{i-1}, x, 0, ..., 0]`` for a
point at height ``x`` on segment i (a thruster: ``x = s_i h_i``, ``s_i`` its
position as a fraction of the segment height, 1 at the top). The system mass
centre has the lever row ``w = sum_i m_i g_{G_i} / sum_i m_i``, so the
position of P relative to the mass centre is ``sum_j (g_P - w)[j] a_j``,
exactly, for any angles.

The rows are exact elements of a sparse polynomial ring over the rationals
(:class:`segrocket.symbolic._canonical.FastRing`): for per-segment masses
the factor ``1 / sum_i m_i`` is the ring's extra generator ``sigma``, so
no fraction is ever formed; for a uniform model ``w = sum_i g_{G_i} / N``.

The Kane's-method derivation (:mod:`segrocket.symbolic._kane`) and the
nonlinear one (:mod:`segrocket.symbolic._nonlinear`) start from these rows.
The two test oracles (``tests/symbolic_oracles.py``) build their geometry
independently: the straightforward Kane route from chained frames, the closed
form from matrices of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ._canonical import FastRing
from ._symbols import ModelSymbols

__all__ = ["Levers", "lever_rows"]


@dataclass(frozen=True)
class Levers:
    """Lever rows relative to the system mass centre (length-N lists of ring elements).

    Attributes
    ----------
    centres : list of list
        ``centres[i]``: mass centre of segment i.
    thrusters : list of list
        ``thrusters[i]``: thruster ``f_{i+1}`` on segment i, at ``s_i h_i`` above its base
        (the top of the segment for ``s_i = 1``).
    base : list
        The base of the bottom segment (where the engine acts).
    """

    centres: list[list[Any]]
    thrusters: list[list[Any]]
    base: list[Any]


def lever_rows(sym: ModelSymbols, ring: FastRing) -> Levers:
    """Lever rows of the segment mass centres, the thrusters and the base, each relative
    to the system mass centre (``g_P - w``), as elements of ``ring``."""
    n = sym.n
    h = [ring.value(x) for x in sym.h]
    m = [ring.value(x) for x in sym.m]
    zero = ring.ring.zero
    centres = [[h[j] if j < i else (h[i] / 2 if j == i else zero) for j in range(n)]
               for i in range(n)]
    # thruster i at s_i h_i on segment i (s_i = 1, the top, unless the model has positions)
    at = [h[i] * ring.value(sym.s[i]) if sym.positions else h[i] for i in range(n)]
    thrusters = [[h[j] if j < i else (at[i] if j == i else zero) for j in range(n)]
                 for i in range(n)]
    if sym.uniform:  # equal masses: w = sum_i g_i / N
        w = [sum((centres[i][j] for i in range(n)), zero) / n for j in range(n)]
    else:            # w = sigma * sum_i m_i g_i, sigma = 1 / sum_i m_i
        w = [ring.sigma * sum((m[i] * centres[i][j] for i in range(n)), zero)
             for j in range(n)]

    def relative(row: list[Any]) -> list[Any]:
        return [a - b for a, b in zip(row, w, strict=True)]
    return Levers([relative(r) for r in centres], [relative(r) for r in thrusters],
                  relative([zero] * n))
