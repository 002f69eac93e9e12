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
  it (or, for a model with thruster positions, at ``s_i h_i`` above its
  base).

Translation is eliminated exactly by placing the origin at the system mass
centre: every position is measured from it. Relative to the (accelerating)
mass centre the d'Alembert force ``-m_i a_cm`` of every body contributes
nothing to the rotational equations because ``sum m_i dr_i/dq = 0``, so the
rotational equations in that frame are exact, not an approximation.

The linear matrices are Kane's equations ``Fr + Fr* = 0`` formed by
:class:`sympy.physics.mechanics.KanesMethod` in the absolute angles
``alpha_i = theta + phi_1 + ... + phi_{i-1}`` (generalized coordinates)
and absolute rates ``w_i = alpha_i'`` (generalized speeds), from
kinematics linearised *to the order the linear model needs*, then read
off exactly at the operating point and turned into the paper's
coordinates. Frames are oriented by the ``alpha_i`` straight from N (no
chained direction cosines); positions relative to the mass centre are
``sum_j l_j a_j`` with the lever rows ``l`` of
:mod:`segrocket.symbolic._geometry`, which enter the vectors as
placeholder symbols (their values are exact polynomials, substituted
only when the Jacobian is read off). The orders, with ``a_j`` the axis
and ``n_j`` the lateral unit vector of segment j:

* mass centres: velocities at zeroth order in the angles,
  ``v = -sum_j l_j w_j N.x``. Exact for the linear model because
  ``Fr* = -M(q) w' + O(w^2)`` and ``M(q) w' = M(0) w' + O(2)``. The
  inertia forces ``-m_i a_i`` (``a_i = -sum_j l_j w_j' N.x``, constant
  coefficients) and torques ``-I_i w_i' N.z`` are handed to
  KanesMethod *as loads* (no bodies), so it forms Fr* with the same
  partial velocities as Fr, in O(N^2) dot products; given bodies it
  would form the mass matrix from O(N^3) of them;
* the engine's base point: velocity at first order,
  ``v = -sum_j l_j w_j (N.x + alpha_j N.y)``, and the thrust direction
  at first order (``n_1 = N.x + alpha_1 N.y``, ``a_1 = -alpha_1 N.x +
  N.y``, ``sin(delta) = delta``, ``cos(delta) = 1``): the thrust has a
  zeroth-order part ``T N.y``, so ``Fr = F . v_r`` needs ``v_r`` to first
  order;
* the thrusters vanish at the operating point: their points' velocities
  and their directions at zeroth order;
* angular velocities and spring torques are exact (already linear).

Then ``w = 0`` (the forcing is quadratic in w) and the forcing is
evaluated as first-order jets in ``(alpha, r, w')`` over a sparse
polynomial ring (:func:`segrocket.symbolic._canonical.first_order_jets`):
products are truncated at first order while they are formed, so no
higher-order term is built and nothing is differentiated. The
coefficients are ``-M_a``, ``-K_a`` and ``B_a`` of ``M_a alpha'' + K_a
alpha = B_a r``; with ``alpha = C q`` the generalized forces of the
relative coordinates are ``C^T`` times those of the absolute ones, so
``M = C^T M_a C``, ``K = C^T K_a C``, ``B = C^T B_a`` and the outputs
``sin(alpha_i) = n_i . N.y`` give ``C``.

The result is in the canonical form of :mod:`segrocket.symbolic._canonical`. Two
independent derivations, the full nonlinear model with ``KanesMethod.linearize`` and a
closed form from Lagrange's equations, are test oracles (``tests/symbolic_oracles.py``):
the tests compare them with this one entry by entry (``==``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp
from sympy.physics.mechanics import KanesMethod, Point, ReferenceFrame, dynamicsymbols

from .._progress import stage
from ._canonical import FastRing, Jet, first_order_jets
from ._geometry import Levers, lever_rows
from ._symbols import TIME, ModelSymbols

__all__ = ["kane_linear_matrices"]


@dataclass(frozen=True)
class _Linearised:
    """The fast path's model: frame, coordinates, loads, outputs, lever placeholders."""

    frame: Any
    alphas: list[Any]
    rates: list[Any]
    rate_dots: list[Any]
    loads: list[Any]
    outputs: list[Any]
    placeholders: dict[Any, Any]


def kane_linear_matrices(sym: ModelSymbols) -> tuple[Any, ...]:
    """Derive ``M, K, B, C`` with Kane's method, linearised at rest (module docstring).

    Parameters
    ----------
    sym : ModelSymbols
        The model's symbols (:func:`segrocket.symbolic._symbols.model_symbols`).

    Returns
    -------
    (M, K, B, C) : tuple of sympy.Matrix
        Shapes (N, N), (N, N), (N, N + 1), (N, N), such that
        ``M q'' + K q = B u`` and ``alpha = C q``, in canonical form.

    References
    ----------
    T. R. Kane and D. A. Levinson, "Formulation of equations of motion for complex
    spacecraft", J. Guidance and Control 3 (1980) 99-112.
    """
    return _fast(sym)


def _build_linearised(sym: ModelSymbols, levers: Levers) -> _Linearised:
    """Frame N, loads (applied and inertial) and outputs of the fast path, in absolute angles,
    kinematics linearised as the module docstring says; lever arms as placeholder symbols."""
    n = sym.n
    alphas = dynamicsymbols(f"_alpha0:{n}")
    rates = dynamicsymbols(f"_omega0:{n}")
    rate_dots = [w.diff(TIME) for w in rates]
    N = ReferenceFrame("N")
    frames = []
    for i in range(n):
        Bi = N.orientnew(f"B{i + 1}", "Axis", (alphas[i], N.z))
        Bi.set_ang_vel(N, rates[i] * N.z)
        frames.append(Bi)
    lateral = [N.x + a * N.y for a in alphas]  # n_j to first order
    axis = [-a * N.x + N.y for a in alphas]    # a_j to first order
    placeholders: dict[Any, Any] = {}
    origin = Point("O")  # the system mass centre
    origin.set_vel(N, 0)

    def lever_symbols(name: str, row: list[Any]) -> list[Any]:
        out = []
        for j, value in enumerate(row):
            if not value:
                out.append(sp.S.Zero)
                continue
            symbol = sp.Symbol(f"_l_{name}_{j}")
            placeholders[symbol] = value
            out.append(symbol)
        return out

    def point(name: str, row: list[Any], order: int) -> tuple[Any, list[Any]]:
        """Point with lever row ``row`` (relative to the mass centre) and its velocity
        -sum_j l_j w_j n_j, with n_j to ``order`` (0: N.x, 1: N.x + alpha_j N.y)."""
        ell = lever_symbols(name, row)
        P = origin.locatenew(name, 0 * N.x)  # positions are not needed by Kane's method
        terms = [l * w for l, w in zip(ell, rates, strict=True)]
        velocity = -sp.Add(*terms) * N.x
        if order:
            velocity -= sp.Add(*(t * a for t, a in zip(terms, alphas, strict=True))) * N.y
        P.set_vel(N, velocity)
        return P, ell

    loads = []
    for i in range(n):
        # d'Alembert loads of segment i: -m_i a_G (a_G = -sum_j l_j w_j' N.x, constant
        # coefficients at zeroth order) at its mass centre, -I_i w_i' N.z on its frame.
        G, ell = point(f"G{i + 1}", levers.centres[i], 0)
        accel = -sp.Add(*(l * wd for l, wd in zip(ell, rate_dots, strict=True)))
        loads.append((G, -sym.m[i] * accel * N.x))
        loads.append((frames[i], -sym.I[i] * rate_dots[i] * N.z))
    delta, forces = sym.inputs[0], sym.inputs[1:]
    # The thrust has a zeroth-order part T N.y: its point velocity and direction at first
    # order. The thrusters vanish at the operating point: zeroth order is enough.
    E, _ = point("E", levers.base, 1)
    loads.append((E, sym.T * (axis[0] + delta * lateral[0])))
    for i in range(n):
        P, _ = point(f"P{i + 1}", levers.thrusters[i], 0)
        loads.append((P, forces[i] * N.x))
    for j in range(n - 1):  # spring k_j between segments j and j+1 (0-based): exact
        torque = -sym.k[j] * (alphas[j + 1] - alphas[j]) * N.z
        loads.append((frames[j + 1], torque))
        loads.append((frames[j], -torque))
    # Outputs sin(alpha_i) = n_i . N.y, at first order like the rest of the kinematics.
    outputs = [lat.dot(N.y) for lat in lateral]
    return _Linearised(N, list(alphas), list(rates), rate_dots, loads, outputs, placeholders)


def _spring_torques(sym: ModelSymbols, frames: list[Any], z: Any) -> list[Any]:
    """Torsional spring k_j between segments j and j+1 (0-based j, j+1) in the paper's
    coordinates (``phi_j = q[j + 1]``): exact, for the nonlinear derivation.

    ``z`` is the common rotation axis (any frame's z: the motion is planar)."""
    loads = []
    for j in range(sym.n - 1):
        torque = -sym.k[j] * sym.q[j + 1] * z
        loads.append((frames[j + 1], torque))
        loads.append((frames[j], -torque))
    return loads


def _kanes_method(sym: ModelSymbols, N: Any, bodies: list[Any], loads: list[Any]) -> Any:
    """Kane's equations in the paper's coordinates q and speeds ``u = q'`` (the nonlinear
    derivation's set-up)."""
    q, u = list(sym.q), list(sym.u)
    kd = [qi.diff() - ui for qi, ui in zip(q, u, strict=True)]
    kane = KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    kane.kanes_equations(bodies, loads)
    return kane


def _fast(sym: ModelSymbols) -> tuple[Any, Any, Any, Any]:
    n = sym.n
    stage("linearised kinematics and loads")
    fast = FastRing(sym.parameters, sym.m, sym.uniform)
    R = fast.ring
    model = _build_linearised(sym, lever_rows(sym, fast))
    stage("Kane's equations (KanesMethod)")
    kane = KanesMethod(model.frame, q_ind=model.alphas, u_ind=model.rates,
                       kd_eqs=[a.diff(TIME) - w for a, w in zip(model.alphas, model.rates,
                                                               strict=True)],
                       kd_eqs_solver=_solve_kinematics)
    # No bodies: their inertia forces are among the loads, so Fr + Fr* is KanesMethod's Fr.
    kane.kanes_equations([], model.loads)
    # The operating point: alpha, r and w' are the variables (x_0 .. x_{3N}), w = 0.
    variables = (*model.alphas, *sym.inputs, *model.rate_dots)
    values: dict[Any, Jet] = {p: (fast.value(p), {}) for p in sym.parameters}
    values.update({p: (v, {}) for p, v in model.placeholders.items()})
    values.update({w: (R.zero, {}) for w in model.rates})
    values.update({x: (R.zero, {j: R.one}) for j, x in enumerate(variables)})
    stage("first-order jets of the forcing")
    forcing = first_order_jets(kane.forcing, values, R.zero)
    outputs = first_order_jets(model.outputs, values, R.zero)

    def block(jets: list[Jet], start: int, width: int, sign: int) -> list[list[Any]]:
        return [[sign * j1.get(start + c, R.zero) for c in range(width)] for _, j1 in jets]

    # Kane's equations in the absolute angles: -M_a alpha'' - K_a alpha + B_a r = 0, then the
    # paper's coordinates, alpha = C q: M = C^T M_a C, K = C^T K_a C, B = C^T B_a, C = C_a C.
    M_a, K_a = block(forcing, 2 * n + 1, n, -1), block(forcing, 0, n, -1)
    B_a, C_a = block(forcing, n, n + 1, 1), block(outputs, 0, n, 1)
    M = _suffix_sums(_transpose(_suffix_sums(_transpose(M_a), R.zero)), R.zero)
    K = _suffix_sums(_transpose(_suffix_sums(_transpose(K_a), R.zero)), R.zero)
    B = _suffix_sums(B_a, R.zero)
    C = _transpose(_suffix_sums(_transpose(C_a), R.zero))
    stage("canonical form")
    return tuple(sp.Matrix(len(A), len(A[0]), [fast.canonical(e) for row in A for e in row])
                 for A in (M, K, B, C))


def _solve_kinematics(A: Any, b: Any) -> Any:
    """KanesMethod's solver for the kinematic equations ``A q' = b``: here ``A`` is the
    identity (``alpha_i' = w_i``), which symbolic LU would take O(N^3) to find out."""
    if A.is_Identity:
        return sp.Matrix(b)
    return A.LUsolve(b)


def _transpose(rows: list[list[Any]]) -> list[list[Any]]:
    return [list(col) for col in zip(*rows, strict=True)]


def _suffix_sums(rows: list[list[Any]], zero: Any) -> list[list[Any]]:
    """``C^T A`` for C the lower-triangular matrix of ones: row a is the sum of rows >= a."""
    out, running = [], [zero] * len(rows[0])
    for row in reversed(rows):
        running = [x + y for x, y in zip(running, row, strict=True)]
        out.append(running)
    return out[::-1]
