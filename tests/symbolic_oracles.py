"""Two independent symbolic derivations of the segmented rocket: test oracles for ``derive``.

``segrocket.derive(N)`` forms Kane's equations from kinematics linearised to the order the
linear model needs (``segrocket.symbolic._kane``). These two routes reach the same linear
matrices another way; ``derivation/MODEL.md`` gives the mathematics of both.

* ``"straightforward"``: the full nonlinear model (frames chained from the bottom segment
  up, B_1 turned by theta from N and B_{i+1} by phi_i from B_i; exact positions relative
  to the system mass centre; one ``RigidBody`` per segment) and
  ``KanesMethod.linearize``. Exact, but its cost grows about x2.5-3 per segment, almost
  all of it in ``linearize``.
* ``"closed-form"``: Lagrange's equations with virtual work, derived by hand, without
  ``sympy.physics.mechanics``. In absolute angles ``alpha = C q``, with ``g_i`` the lever
  row of the mass centre of segment i (``g_i[j] = h_j`` for ``j < i``, ``h_i / 2`` for
  ``j = i``) and ``w = sum_i m_i g_i / sum_i m_i`` that of the system mass centre:

  - kinetic energy about the mass centre: ``M_alpha = diag(I) + sum_i m_i (g_i - w)(g_i - w)^T``;
  - virtual work of the follower thrust at the base, ``Q_j = T w_j sin(delta - alpha_1 +
    alpha_j)``: ``K_alpha = T (w e_1^T - diag(w))``, gimbal column ``T w``;
  - thruster i at the top of segment i, perpendicular to it: ``Q_j = f_i (w_j - h_j [j <=
    i])`` (at ``s_i h_i`` above its base the ``j = i`` term is ``s_i h_i``);
  - springs ``1/2 sum_j k_j phi_j^2``;

  then ``M = C^T M_alpha C``, ``K = C^T K_alpha C + diag(0, k)``, ``B = C^T B_alpha``.

Neither shares geometry with the fast path (``segrocket.symbolic._geometry``): the
straightforward route walks up chained frames, the closed form builds matrices of its own,
so an error in the lever rows cannot pass both. Both share with ``derive`` only the model's
symbols (``segrocket.symbolic._symbols``), the spring loads and the ``KanesMethod`` set-up
of the nonlinear derivation (``_spring_torques``, ``_kanes_method``), the canonical form
(``segrocket.symbolic._canonical``) and the result type ``SymbolicRocket``, so the
comparisons are entry by entry (``==``).

References: T. R. Kane and D. A. Levinson, *Dynamics: Theory and Applications*,
McGraw-Hill (1985); the paper's Eq. 32 and 33 (N = 3, uniform).
"""

import functools

import sympy as sp
from sympy.physics.mechanics import Point, ReferenceFrame, RigidBody, inertia

from segrocket.symbolic._canonical import canonical_matrix
from segrocket.symbolic._derive import SymbolicRocket
from segrocket.symbolic._kane import _kanes_method, _spring_torques
from segrocket.symbolic._symbols import model_symbols

__all__ = ["ROUTES", "oracle_rocket", "closed_form_matrices", "straightforward_matrices"]

#: The oracle routes of :func:`oracle_rocket`.
ROUTES = ("closed-form", "straightforward")


def closed_form_matrices(sym):
    """``(M, K, B, C)`` of the model with symbols ``sym`` from the closed-form formulas.

    The geometry is built from matrices of its own: with ``L`` the strictly lower-triangular
    matrix of ones, the lever rows of the segment mass centres are the rows of ``G = L diag(h)
    + diag(h) / 2`` and those of the thrusters the rows of ``(L + diag(s)) diag(h)`` (``s =
    1``: the segment tops). Not yet in canonical form.
    """
    n = sym.n
    h = sp.diag(*sym.h)
    strict = sp.Matrix(n, n, lambda i, j: 1 if j < i else 0)
    G = strict * h + h / 2                       # rows: g_i
    tops = (strict + sp.diag(*sym.s)) * h        # rows: lever rows of the thrusters
    m = sp.Matrix(sym.m)
    w = (m.T * G) / sum(sym.m)                   # 1 x n: the system mass centre
    ones = sp.ones(n, 1)
    D = G - ones * w                             # rows: g_i - w
    M_alpha = sp.diag(*sym.I) + D.T * sp.diag(*sym.m) * D
    e1 = sp.eye(n)[:, 0]
    K_alpha = sym.T * (w.T * e1.T - sp.diag(*w))
    B_alpha = sp.Matrix.hstack(sym.T * w.T, (ones * w - tops).T)
    C = sp.Matrix(n, n, lambda i, j: 1 if j <= i else 0)
    springs = sp.diag(0, *sym.k) if n > 1 else sp.zeros(1, 1)
    return C.T * M_alpha * C, C.T * K_alpha * C + springs, C.T * B_alpha, C


def _build_exact(sym):
    """Frame N, the segment frames, bodies and loads of the full nonlinear model."""
    n = sym.n
    N = ReferenceFrame("N")
    O = Point("O")  # the system mass centre
    O.set_vel(N, 0)

    frames = []
    parent = N
    for i in range(n):
        Bi = parent.orientnew(f"B{i + 1}", "Axis", (sym.q[i], parent.z))
        Bi.set_ang_vel(parent, sym.u[i] * parent.z)
        frames.append(Bi)
        parent = Bi

    # Positions relative to the base of the bottom segment.
    base = [sp.S.Zero * N.x]
    for i in range(n):
        base.append(base[-1] + sym.h[i] * frames[i].y)
    centres = [base[i] + sym.h[i] / 2 * frames[i].y for i in range(n)]
    mass_centre = sum((sym.m[i] * centres[i] for i in range(n)), sp.S.Zero * N.x) / sum(sym.m)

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
        at = base[i] + sym.s[i] * sym.h[i] * frames[i].y if sym.positions else base[i + 1]
        loads.append((point(f"P{i + 1}", at), forces[i] * frames[i].x))
    loads.extend(_spring_torques(sym, frames, frames[0].z))
    return N, frames, bodies, loads


def _overall_sign(entry, parameters):
    """Sign of a diagonal mass-matrix entry, known to be +-(a positive definite quantity):
    the same for all positive parameters, so evaluated exactly at all parameters equal to 1."""
    value = entry.xreplace(dict.fromkeys(parameters, 1))
    if value.is_positive:
        return 1
    if value.is_negative:
        return -1
    raise RuntimeError(f"cannot decide the sign of the linearised mass matrix entry {entry}")


def _output_matrix(sym, N, frames):
    """C from the exact outputs sin(alpha_i) = B_i.x . N.y, linearised at rest."""
    sines = sp.Matrix([Bi.x.dot(N.y) for Bi in frames])
    return sines.jacobian(sym.q).xreplace(dict.fromkeys(sym.q, 0))


def straightforward_matrices(sym):
    """``(M, K, B, C)`` of the model with symbols ``sym`` from ``KanesMethod.linearize`` of
    the full nonlinear model. Not yet in canonical form.

    The linearizer's form is ``Ml [q', u']^T = A [q, u]^T + Bl r`` with ``r`` in its own
    (name-sorted: f10 before f2) order, and its dynamic rows may come with either overall
    sign; both are normalised (the mass matrix is the positive definite one)."""
    N, frames, bodies, loads = _build_exact(sym)
    kane = _kanes_method(sym, N, bodies, loads)
    q, u, r = list(sym.q), list(sym.u), list(sym.inputs)
    op = {**dict.fromkeys(q, 0), **dict.fromkeys(r, 0), **dict.fromkeys(u, 0)}
    Ml, A, Bl, r_order = kane.linearize(op_point=op, A_and_B=False, simplify=False)
    n = sym.n
    sign = _overall_sign(Ml[n, n], sym.parameters)
    cols = [list(r_order).index(ri) for ri in r]
    return (sign * Ml[n:, n:], -sign * A[n:, :n],
            sign * Bl[n:, :].extract(list(range(n)), cols), _output_matrix(sym, N, frames))


_BUILDERS = {"closed-form": closed_form_matrices, "straightforward": straightforward_matrices}


@functools.lru_cache(maxsize=32)
def oracle_rocket(n, uniform=True, route="closed-form", positions=False):
    """The N-segment rocket of ``route`` (one of :data:`ROUTES`) as a ``SymbolicRocket``.

    Built through the constructor ``derive`` uses, every entry in the canonical form, so
    ``oracle_rocket(n, ...).M == derive(n, ...).M`` holds entry by entry when the routes
    agree. ``positions``: thruster positions as symbols (``derive(...,
    thruster_positions=True)``). Kept in memory for the test session (the result is
    immutable); the straightforward route takes seconds from N = 3.
    """
    if route not in _BUILDERS:
        raise ValueError(f"route must be one of {ROUTES}, got {route!r}")
    sym = model_symbols(n, uniform, positions)
    matrices = tuple(canonical_matrix(A, sym.parameters) for A in _BUILDERS[route](sym))
    return SymbolicRocket(n, uniform, matrices=matrices, symbols=sym, positions=positions)
