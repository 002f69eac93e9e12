"""Kane's-method derivation of the planar segmented rocket (paper Section 3, Eq. 32, 33).

The model (see ``derivation/MODEL.md`` for the diagram and the conventions):

* N rigid segments stacked along the body axis, segment i of height
  ``h_i``, mass ``m_i`` and inertia ``I_i`` about its own mass centre, which
  lies half-way up the segment;
* ``theta`` is the absolute attitude of the bottom segment, ``phi_j`` the
  angle of segment j+1 relative to segment j, with a torsional spring
  ``k_j`` at that joint;
* the engine thrust ``T`` acts at the base of the bottom segment along its
  axis, gimballed by ``delta`` (a follower force);
* lateral thrusters ``f_i`` act at the top of segment i, perpendicular to
  it.

Translation is eliminated exactly by placing the origin at the system mass
centre: every position is measured from it. Relative to the (accelerating)
mass centre the d'Alembert force ``-m_i a_cm`` of every body contributes
nothing to the rotational equations because ``sum m_i dr_i/dq = 0``, so the
rotational equations in that frame are exact, not an approximation.

Two paths give the same linear matrices:

``"kane"`` (default)
    Kane's equations ``Fr + Fr* = 0`` in the mass-matrix form
    ``M(q) u' = F(q, u, r)``; the linear model is ``M(0)`` and the
    Jacobians of ``F`` at ``u = 0`` then ``q = 0, r = 0``. Setting the
    speeds to zero before differentiating is exact because ``F`` is
    quadratic in ``u``.
``"straightforward"``
    :meth:`sympy.physics.mechanics.KanesMethod.linearize` on the same
    equations (slow for large N; kept as an oracle).
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import (
    KanesMethod,
    Point,
    ReferenceFrame,
    RigidBody,
    inertia,
)

from .symbols import ModelSymbols

__all__ = ["kane_linear_matrices", "KANE_METHODS"]

KANE_METHODS = ("kane", "straightforward")


def _build(sym: ModelSymbols):
    """Frames, points, bodies and loads of the N-segment rocket."""
    n = sym.n
    N = ReferenceFrame("N")
    O = Point("O")  # the system mass centre
    O.set_vel(N, 0)

    frames = []
    parent = N
    for i in range(n):
        angle = sym.q[i]
        Bi = parent.orientnew(f"B{i + 1}", "Axis", (angle, parent.z))
        Bi.set_ang_vel(parent, sym.u[i] * parent.z)
        frames.append(Bi)
        parent = Bi

    # Positions relative to the base of the bottom segment.
    base = [sp.S.Zero * N.x]
    for i in range(n):
        base.append(base[-1] + sym.h[i] * frames[i].y)
    centres = [base[i] + sym.h[i] / 2 * frames[i].y for i in range(n)]
    total_mass = sum(sym.m)
    mass_centre = sum((sym.m[i] * centres[i] for i in range(n)), sp.S.Zero * N.x) / total_mass

    def point(name, rel):
        P = O.locatenew(name, rel - mass_centre)
        P.set_vel(N, P.pos_from(O).dt(N))
        return P

    bodies = []
    for i in range(n):
        G = point(f"G{i + 1}", centres[i])
        Ii = inertia(frames[i], 0, 0, sym.I[i])
        bodies.append(RigidBody(f"S{i + 1}", G, frames[i], sym.m[i], (Ii, G)))

    delta, forces = sym.inputs[0], sym.inputs[1:]
    B1 = frames[0]
    loads = [(point("E", base[0]), sym.T * (sp.cos(delta) * B1.y + sp.sin(delta) * B1.x))]
    for i in range(n):
        loads.append((point(f"P{i + 1}", base[i + 1]), forces[i] * frames[i].x))
    for j in range(n - 1):  # torsional spring k_j between segments j and j+1 (0-based j, j+1)
        torque = -sym.k[j] * sym.q[j + 1] * frames[j].z
        loads.append((frames[j + 1], torque))
        loads.append((frames[j], -torque))
    return N, frames, bodies, loads


def kane_linear_matrices(sym: ModelSymbols, method: str = "kane"):
    """Derive ``M, K, B, C`` with Kane's method and linearise at rest.

    Returns
    -------
    (M, K, B, C) : tuple of sympy.Matrix
        Shapes (N, N), (N, N), (N, N + 1), (N, N), such that
        ``M q'' + K q = B u`` and ``alpha = C q``.
    """
    if method not in KANE_METHODS:
        raise ValueError(f"method must be one of {KANE_METHODS}, got {method!r}")
    N, frames, bodies, loads = _build(sym)
    q, u, r = list(sym.q), list(sym.u), list(sym.inputs)
    kd = [qi.diff() - ui for qi, ui in zip(q, u)]
    kane = KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    kane.kanes_equations(bodies, loads)

    at_rest = {ui: 0 for ui in u}
    origin = {**{qi: 0 for qi in q}, **{ri: 0 for ri in r}}
    if method == "kane":
        forcing = kane.forcing.xreplace(at_rest)
        M = kane.mass_matrix.xreplace(origin)
        K = -forcing.jacobian(q).xreplace(origin)
        B = forcing.jacobian(r).xreplace(origin)
    else:
        op = {**origin, **at_rest}
        Ml, A, Bl, r_order = kane.linearize(op_point=op, A_and_B=False, simplify=False)
        n = sym.n
        # Linearizer form: Ml [q', u']^T = A [q, u]^T + Bl r, with r in its own (sorted)
        # order. Its dynamic rows may come with either overall sign: normalise so that
        # the mass matrix is the positive-definite one.
        sign = _overall_sign(Ml[n, n])
        M = sign * Ml[n:, n:]
        K = -sign * A[n:, :n]
        cols = [list(r_order).index(ri) for ri in r]
        B = sign * Bl[n:, :].extract(list(range(n)), cols)
    # Outputs: absolute attitude of each segment, linearised from sin(alpha_i) = B_i.x . N.y
    sines = sp.Matrix([Bi.x.dot(N.y) for Bi in frames])
    C = sines.jacobian(q).xreplace({qi: 0 for qi in q})
    return tuple(_tidy(A_) for A_ in (M, K, B, C))


def _overall_sign(entry) -> int:
    if entry.is_positive:
        return 1
    if entry.is_negative:
        return -1
    raise RuntimeError(f"cannot decide the sign of the linearised mass matrix entry {entry}")


def _tidy(matrix: sp.Matrix) -> sp.Matrix:
    """Canonical form of each entry: one cancelled fraction, numerator expanded."""
    return matrix.applyfunc(lambda e: sp.factor_terms(sp.cancel(sp.expand(e))))
