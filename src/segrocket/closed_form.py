"""Closed-form linear model of the N-segment rocket: the independent second route.

This route does not use :mod:`sympy.physics.mechanics`. It is derived by
hand from Lagrange's equations with virtual work (``derivation/MODEL.md``,
section "Second route") and is used by the test suite as an oracle for the
Kane's-method derivation in :mod:`segrocket.kane`.

Work in absolute segment angles ``alpha = C q``. For small angles the
lateral position of a point at height ``s`` above the base of segment i is
``-(sum_{j<i} h_j alpha_j + s alpha_i)``; call ``g_i`` the lever row of the
mass centre of segment i (``g_i[j] = h_j`` for ``j < i``, ``h_i / 2`` for
``j = i``) and ``w = sum_i m_i g_i / sum_i m_i``, the lever row of the
system mass centre (``sum_j w_j`` is its height). Then, exactly to first
order,

* kinetic energy about the mass centre:
  ``M_alpha = diag(I) + sum_i m_i (g_i - w)(g_i - w)^T``;
* virtual work of the follower thrust at the base:
  ``Q_j = T w_j sin(delta - alpha_1 + alpha_j)``, so with ``Q = -K alpha + B u``
  ``K_alpha = T (w e_1^T - diag(w))`` and the gimbal column is ``T w``;
* virtual work of the thruster at the top of segment i, perpendicular to it:
  ``Q_j = f_i (w_j - h_j [j <= i])``;
* springs: ``1/2 sum_j k_j phi_j^2``.

In the coordinates q: ``M = C^T M_alpha C``, ``K = C^T K_alpha C + diag(0, k)``,
``B = C^T B_alpha``.
"""

from __future__ import annotations

import sympy as sp

from .canonical import canonical_matrix
from .geometry import lever_rows
from .symbols import ModelSymbols

__all__ = ["closed_form_matrices"]


def closed_form_matrices(sym: ModelSymbols):
    """Return ``(M, K, B, C)`` from the closed-form formulas (same shapes as Kane's)."""
    n = sym.n
    levers = lever_rows(sym)
    g = [sp.Matrix(row) for row in levers.centres]
    w = sp.Matrix(levers.mass_centre)
    M_alpha = sp.diag(*sym.I)
    for i in range(n):
        d = g[i] - w
        M_alpha += sym.m[i] * d * d.T
    e1 = sp.zeros(n, 1)
    e1[0] = 1
    K_alpha = sym.T * (w * e1.T - sp.diag(*w))
    columns = [sym.T * w] + [w - sp.Matrix(top) for top in levers.tops]
    B_alpha = sp.Matrix.hstack(*columns)
    C = sp.Matrix(n, n, lambda i, j: 1 if j <= i else 0)
    springs = sp.diag(0, *sym.k) if n > 1 else sp.zeros(1, 1)
    M = C.T * M_alpha * C
    K = C.T * K_alpha * C + springs
    B = C.T * B_alpha
    return tuple(canonical_matrix(A, sym.parameters) for A in (M, K, B, C))
