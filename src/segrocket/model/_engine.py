"""The numeric engine of a :class:`~segrocket.Multibody`: linear and nonlinear, no SymPy.

Translation is eliminated at the system mass centre: with ``rho_e = r_e -
r_cm`` the positions of the mass elements (bodies and slosh masses) from the
mass centre, the kinetic energy is ``1/2 sum m_e |rho_e'|^2 + 1/2 sum I_b
omega_b^2`` and a force ``F`` at a point ``P`` does the virtual work ``F .
d rho_P``; the translation equation ``M_t r_cm'' = sum F`` separates
(``derivation/MODEL.md``, "Translation is eliminated at the system mass
centre"). The coordinates are revolute (the root's attitude, the joint angles,
the pendulum angles) or prismatic (the spring-mass displacements, leaves of
the tree).

For a revolute coordinate ``j`` with pivot ``c_j`` and subtree ``S_j`` (the
elements it turns), ``d r_e / d q_j = Jr (r_e - c_j)`` for ``e`` in ``S_j``
(``Jr`` the rotation by +90 degrees), so with the subtree's mass ``m_j``,
first moment ``S1_j = sum_(S_j) m_e (r_e - c_j)``, mass centre ``g_j``,
second moment ``P_j = sum_(S_j) m_e |r_e - g_j|^2`` about it and rotational
inertia ``I_j = sum_(S_j) I_b``, the motion of a point ``x`` of ``S_j`` with the
mass centre held is ``Jr J_j(x)``, ``J_j(x) = x - c_j - S1_j / M_t``:

* ``M[k, l] = I_l + P_l + S1_l . J_k(g_l)`` when ``k`` is ``l`` or carries it, with
  ``M_t J_k(g_l) = (M_t - m_l) (g_l - c_l) + sum`` of one step per link on the path
  from ``k`` out to ``l`` (``_Moments``); ``-S1_k . S1_l / M_t`` when neither
  carries the other;
* the thrust ``F`` at ``P`` (unit force along the axis of its body at rest) has
  the generalised force ``Q_j = [j turns P] (P - c_j) x F - S1_j x F / M_t``; its
  derivative in the coordinates, with the follower direction turning with its
  body, gives ``K_thrust = -dQ/dq`` in closed form (``_thrust_terms``), the gimbal and the
  thrusters the columns of ``B`` and the torques their 0/1 rows.

Every entry is summed from terms whose sizes add up to a small multiple of its own
for a chain along its axis (the segmented rocket: all of one sign), so it is
within a few eps of the exact one whatever the spread of the masses and lengths:
the geometry is held as vectors between neighbouring points (``_Rest``), never
as differences of absolute positions; the moments merge by the parallel-axis
rule; the mass outside a subtree is summed, not subtracted from ``M_t``.

The nonlinear model works in frame space (:class:`NonlinearMultibody`): the
positions from the mass centre are constant complex levers times the unit
vectors ``exp(i alpha_j)`` of the frames (and the spring-mass displacements),
so ``M(q)``, the velocity terms and the forces of a call are a few dense
products with matrices formed once. Its linearisation is the linear model
(tested).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from .._display import html_table, name_list
from .._errors import DescriptionError, SegrocketError, ShapeError
from .._validation import FloatArray, check_work
from ._multibody import Multibody
from ._parameters import check_matrices

__all__ = ["Structure", "structure", "LinearMultibody", "linear_parts_of", "linear_model",
           "NonlinearMultibody", "linear_model_bytes", "nonlinear_model_bytes",
           "check_model_work"]


def _unit(angle: float) -> complex:
    """``exp(i angle)``: the unit vector at ``angle`` (vectors are complex numbers ``x + i y``)."""
    return complex(math.cos(angle), math.sin(angle))


def _dot(a: Any, b: Any) -> Any:
    """``a . b`` of vectors as complex numbers (elementwise)."""
    return (np.conj(a) * b).real


def _cross(a: Any, b: Any) -> Any:
    """``a x b`` (z component) of vectors as complex numbers (elementwise)."""
    return (np.conj(a) * b).imag


@dataclass(frozen=True, eq=False)
class Structure:
    """The kinematic tree of a description as index arrays (no numbers but the geometry).

    Coordinates: 0 the root, then one per non-root body (its joint), then one
    per slosh mass. Elements (masses): the bodies in order, then the slosh
    masses. ``parent[j]`` is the revolute coordinate that carries coordinate
    ``j`` (-1 for the root); ``frame[e]`` the innermost revolute coordinate
    that turns element ``e``; ``turns[j, e]`` whether revolute coordinate ``j``
    turns element ``e``; ``revolute[j]`` whether coordinate ``j`` is an angle.
    """

    model: Multibody
    coordinates: tuple[str, ...]
    revolute: npt.NDArray[np.bool_]
    parent: npt.NDArray[np.intp]
    frame: npt.NDArray[np.intp]
    mass: FloatArray
    inertia: FloatArray
    turns: npt.NDArray[np.bool_]
    carries: npt.NDArray[np.bool_]

    @property
    def size(self) -> int:
        return len(self.coordinates)

    @cached_property
    def body_index(self) -> dict[str, int]:
        """Body name -> element (and coordinate) index."""
        return {b.name: i for i, b in enumerate(self.model.bodies)}

    @cached_property
    def ancestor(self) -> npt.NDArray[np.bool_]:
        """``ancestor[k, l]``: revolute coordinate ``k`` is ``l`` or carries it."""
        out = self.carries & self.revolute[:, None]
        return np.asarray(out)


def structure(model: Multibody) -> Structure:
    """The index arrays of :class:`Structure` for ``model``."""
    bodies = {b.name: i for i, b in enumerate(model.bodies)}
    nb, ns = len(model.bodies), len(model.slosh)
    n = nb + ns
    coords = [model.root_coordinate]
    parent = np.full(n, -1, dtype=np.intp)
    for i, b in enumerate(model.bodies[1:], start=1):
        assert b.joint is not None and b.parent is not None
        coords.append(b.joint.name)
        parent[i] = bodies[b.parent]
    revolute = np.ones(n, dtype=bool)
    frame = np.arange(n, dtype=np.intp)
    for s, slosh in enumerate(model.slosh):
        j = nb + s
        coords.append(slosh.name)
        parent[j] = bodies[slosh.body]
        if slosh.kind == "spring":
            revolute[j] = False
            frame[j] = bodies[slosh.body]
    carries = np.zeros((n, n), dtype=bool)        # carries[j, k]: j is k or carries k
    for k in range(n):                             # parents come first
        if parent[k] >= 0:
            carries[:, k] = carries[:, parent[k]]
        carries[k, k] = True
    turns = carries[:, frame] & revolute[:, None]
    mass = np.array([b.mass for b in model.bodies] + [s.mass for s in model.slosh])
    inertia = np.array([b.inertia for b in model.bodies] + [0.0] * ns)
    return Structure(model, tuple(coords), revolute, parent, frame,
                     mass, inertia, turns, carries)


@dataclass(frozen=True, eq=False)
class _Rest:
    """The rest configuration as relative vectors (complex numbers ``x + i y``), each a sum
    of the description's own lengths along the tree, never a difference of absolute
    positions (which would round a short link on a long vehicle to nothing).

    ``link[j] = c_j - c_parent(j)``: the pivot of coordinate ``j`` (for a prismatic one its
    attachment point) from its parent's; ``arm[e] = r_e - c_frame(e)``: each element from
    the pivot of its frame (the root's pivot is its mass centre); ``unit[j]`` the unit
    vector of coordinate ``j``'s frame; ``d[j]`` a prismatic coordinate's direction (0 for
    a revolute one); ``rel[l, k] = c_l - c_k`` wherever ``k`` is ``l`` or carries it (the
    links along the path summed from ``k`` outwards; other entries are not used).
    """

    unit: npt.NDArray[np.complex128]
    link: npt.NDArray[np.complex128]
    arm: npt.NDArray[np.complex128]
    d: npt.NDArray[np.complex128]
    rel: npt.NDArray[np.complex128]


def _rest(st: Structure) -> _Rest:
    """The relative vectors of :class:`_Rest` for ``st`` (O(n^2), one row per coordinate)."""
    model = st.model
    n, nb = st.size, len(model.bodies)
    parent = st.parent.tolist()
    angle = [0.0] * n
    unit, link, arm, d = [1 + 0j] * n, [0j] * n, [0j] * n, [0j] * n
    for i, b in enumerate(model.bodies[1:], start=1):
        assert b.joint is not None
        p = parent[i]
        angle[i] = angle[p] + b.joint.angle
        unit[i] = _unit(angle[i])
        link[i] = arm[p] + unit[p] * complex(*b.joint.at_parent)
        arm[i] = -(unit[i] * complex(*b.joint.at_child))
    for s, slosh in enumerate(model.slosh):
        j, b = nb + s, parent[nb + s]
        unit[j] = unit[b]
        link[j] = arm[b] + unit[b] * complex(*slosh.at)
        if slosh.kind == "spring":
            d[j] = 1j * unit[b]
            arm[j] = link[j]
        else:
            assert slosh.length is not None
            arm[j] = -slosh.length * unit[j]
    links = np.array(link, dtype=complex)
    rel = np.empty((n, n), dtype=complex)
    rel[0] = 0.0
    for j in range(1, n):                # parents come first
        np.add(rel[parent[j]], links[j], out=rel[j])
        rel[j, j] = 0.0
    return _Rest(np.array(unit, dtype=complex), links, np.array(arm, dtype=complex),
                 np.array(d, dtype=complex), rel)


@dataclass(frozen=True, eq=False)
class LinearMultibody:
    """The linear model of a description split by the thrust force (plain arrays).

    ``K = springs + T * K_thrust`` and ``B = [T * b_thrust (if gimballed),
    B_rest]``; ``D`` the dashpots; ``C`` the sensors.
    """

    M: FloatArray
    D: FloatArray
    springs: FloatArray
    K_thrust: FloatArray
    b_thrust: FloatArray | None
    B_rest: FloatArray
    C: FloatArray
    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    thrust: float

    def matrices(self, thrust: float | None = None
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(M, K, B, C)`` at ``thrust`` (default the description's)."""
        t = self.thrust if thrust is None else thrust
        K = self.springs + t * self.K_thrust
        B = self.B_rest if self.b_thrust is None else np.column_stack(
            [t * self.b_thrust, self.B_rest])
        return self.M, K, B, self.C


@dataclass(frozen=True, eq=False)
class _Moments:
    """Per revolute coordinate ``j`` (zero for a prismatic one), of its subtree ``S_j`` (the
    elements it turns): ``mass`` ``m_j``, ``first`` ``S1_j = sum m_e (r_e - c_j)`` (complex),
    ``central`` ``P_j = sum m_e |r_e - g_j|^2`` about the subtree's mass centre ``g_j``,
    ``rotation`` ``I_j`` (the bodies' own inertia); of the rest: ``outside = M_t - m_j``
    and ``step`` ``t_j / M_t`` with ``t_j = (M_t - m_p) (c_j - c_p) + sum_(S_p - S_j) m_e
    (c_j - r_e)`` (``p`` the parent), so that ``sum_(c in (k, l]) t_c = M_t (g_l - c_k) -
    S1_k - (M_t - m_l) (g_l - c_l)`` along the path from ``k`` out to ``l``. ``total`` is
    ``M_t``.

    Each is accumulated from parts that are all of one sign for a chain along its axis
    (the segmented rocket): the subtrees merge by the parallel-axis rule ``P = P_a + P_b
    + m_a m_b / (m_a + m_b) |g_a - g_b|^2``, and the masses outside a subtree are summed
    from the parts of its parent that it leaves out (prefix and suffix sums), not
    subtracted from ``M_t``.
    """

    mass: FloatArray
    first: npt.NDArray[np.complex128]
    central: FloatArray
    rotation: FloatArray
    outside: FloatArray
    step: npt.NDArray[np.complex128]
    total: float


def _moments(st: Structure, rest: _Rest) -> _Moments:
    """The subtree moments of :class:`_Moments` (one pass from the leaves, one back)."""
    n = st.size
    rev = st.revolute.tolist()
    parent = st.parent.tolist()
    element_mass, element_inertia = st.mass.tolist(), st.inertia.tolist()
    arm, link = rest.arm.tolist(), rest.link.tolist()
    # the parts of each revolute coordinate's subtree: its own elements, then its children
    own: list[list[int]] = [[] for _ in range(n)]
    children: list[list[int]] = [[] for _ in range(n)]
    for e, j in enumerate(st.frame.tolist()):
        own[j].append(e)
    for j in range(1, n):
        if rev[j]:
            children[parent[j]].append(j)
    mass, central, rotation = [0.0] * n, [0.0] * n, [0.0] * n
    first = [0j] * n
    parts: list[list[tuple[float, complex]]] = [[] for _ in range(n)]   # (mass, moment at c_j)
    for j in range(n - 1, -1, -1):       # children are listed after their parents
        if not rev[j]:
            continue
        m, s1, p2, inertia = 0.0, 0j, 0.0, 0.0
        items: list[tuple[float, complex, complex, float, float]] = [
            (element_mass[e], element_mass[e] * arm[e], arm[e], 0.0, element_inertia[e])
            for e in own[j]]
        for c in children[j]:
            mc = mass[c]
            centre = link[c] + (first[c] / mc if mc > 0 else 0j)
            items.append((mc, mc * link[c] + first[c], centre, central[c], rotation[c]))
        for mb, moment, centre, pb, ib in items:
            if m > 0 and mb > 0:
                gap = centre - s1 / m
                p2 += pb + m * (mb / (m + mb)) * (gap.real * gap.real + gap.imag * gap.imag)
            else:
                p2 += pb
            m += mb
            s1 += moment
            inertia += ib
        mass[j], first[j], central[j], rotation[j] = m, s1, p2, inertia
        parts[j] = [(mb, moment) for mb, moment, _, _, _ in items]
    total = float(st.mass.sum())
    outside = [0.0] * n
    step = [0j] * n                      # t_j / M_t (a length: no overflow in S1 . t / M_t)
    for j in range(n):                   # parents first
        if not rev[j] or not children[j]:
            continue
        items2 = parts[j]
        k = len(items2)
        pre_m, pre_f = [0.0] * (k + 1), [0j] * (k + 1)
        for i, (mb, moment) in enumerate(items2):
            pre_m[i + 1], pre_f[i + 1] = pre_m[i] + mb, pre_f[i] + moment
        suf_m, suf_f = [0.0] * (k + 1), [0j] * (k + 1)
        for i in range(k - 1, -1, -1):
            suf_m[i], suf_f[i] = suf_m[i + 1] + items2[i][0], suf_f[i + 1] + items2[i][1]
        first_child = len(own[j])
        for i, c in enumerate(children[j], start=first_child):
            rest_mass = pre_m[i] + suf_m[i + 1]        # m_j - m_c, the parts c leaves out
            rest_first = pre_f[i] + suf_f[i + 1]
            outside[c] = outside[j] + rest_mass
            step[c] = (outside[j] / total) * link[c] + ((rest_mass / total) * link[c]
                                                         - rest_first / total)
    return _Moments(np.array(mass), np.array(first, dtype=complex), np.array(central),
                    np.array(rotation), np.array(outside), np.array(step, dtype=complex),
                    total)


def linear_model_bytes(n_coordinates: int) -> float:
    """The memory the linear model of ``n_coordinates`` coordinates is assembled in [bytes]
    (measured: a peak of 12.4 ``n^2`` doubles at n = 1500; 16 ``n^2`` planned)."""
    return 16.0 * 8.0 * float(n_coordinates) ** 2


def nonlinear_model_bytes(n_coordinates: int) -> float:
    """The memory the nonlinear model's constants take to build [bytes] (measured: a peak of
    26 ``n^2`` doubles at n = 1500; 32 ``n^2`` planned)."""
    return 32.0 * 8.0 * float(n_coordinates) ** 2


def check_model_work(what: str, n_bytes: float,
                     error: type[SegrocketError] = DescriptionError) -> None:
    """:func:`~segrocket._validation.check_work` for a model of the engine."""
    check_work(what, n_bytes, error=error,
               hint="a model this size is beyond what the dense engine can assemble here")


def linear_parts_of(model: Multibody) -> LinearMultibody:
    """The linear model of ``model`` about its rest configuration, split by the thrust.

    Raises
    ------
    DescriptionError
        If the thrust has a generalised force at rest (the rest configuration is
        not an equilibrium), the mass matrix is not positive definite to within
        the rounding of its entries (:func:`_definite`), or the model is too large
        to assemble (:func:`linear_model_bytes`).
    ParameterError
        If the description's values overflow or underflow the double range in the
        matrices (an entry inf, or a diagonal mass entry 0).
    """
    n = len(model.bodies) + len(model.slosh)
    check_model_work(f"the linear model of {n} coordinates", linear_model_bytes(n))
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        parts = _assemble(model)
    _check_range(parts, model)
    _definite(parts.M)
    return parts


#: the assembly's rounding of an entry of ``M``, in eps times the sum of its terms' sizes
#: (at most 3.2 measured on wide-range rockets, tests/test_multibody.py)
_ROUNDING = 4.0


def _definite(M: FloatArray) -> None:
    """A :class:`DescriptionError` unless ``M`` is positive definite to within the rounding
    of its entries.

    The entries are within ``c eps`` of the sum of their terms' sizes, which is at most
    ``sqrt(M_kk M_ll)`` (Cauchy-Schwarz on the kinetic energy's terms), so ``D^-1/2 M
    D^-1/2`` (``D`` the diagonal) is known to ``c n eps`` in norm. A Cholesky pivot of
    that matrix at or below ``c n eps`` bounds its smallest eigenvalue by as much
    (a pivot is the inverse of a diagonal entry of an inverse), so the rounding may hide
    the sign of the smallest inertia.
    """
    n = M.shape[0]
    try:
        factor = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        pivot = -np.inf
    else:
        pivot = float(np.min(np.diag(factor) ** 2 / np.diag(M), initial=np.inf))
    bound = _ROUNDING * n * float(np.finfo(float).eps)
    if not pivot > bound:
        found = "a negative pivot" if pivot == -np.inf else f"a pivot {pivot:.3g}"
        raise DescriptionError(
            f"the mass matrix of the description is not positive definite to within the "
            f"rounding of its entries ({found} of its diagonally scaled Cholesky factor, "
            f"which must exceed {bound:.3g}): a body or pendulum without mass or inertia "
            f"about its hinge, or an inertia below the rounding of the others (masses "
            f"and lengths too far apart)?")


def _check_range(parts: LinearMultibody, model: Multibody) -> None:
    """A :class:`ParameterError` if the matrices left the double range (the one check of
    :func:`~segrocket.model._parameters.check_matrices`, named by the description's most
    extreme values)."""
    B = parts.B_rest if parts.b_thrust is None else np.column_stack(
        [parts.b_thrust, parts.B_rest])
    with np.errstate(over="ignore", invalid="ignore"):
        matrices = {"M": parts.M, "K": parts.springs + parts.thrust * parts.K_thrust,
                    "K_thrust": parts.K_thrust, "D": parts.D, "B": B, "C": parts.C}
        fine = all(np.isfinite(np.sum(a)) for a in matrices.values())
    if not fine or not np.min(np.diag(parts.M), initial=np.inf) > 0:
        check_matrices(matrices, _extreme_fields(model))


def _extreme_fields(model: Multibody) -> dict[str, float]:
    """The description's largest and smallest non-zero values, by their place in
    :meth:`Multibody.to_dict` (``{"bodies[0].mass": 1e308, ...}``), for messages."""
    fields: dict[str, float] = {}

    def walk(place: str, node: Any) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(f"{place}.{key}" if place else str(key), value)
        elif isinstance(node, list):
            for i, value in enumerate(node):
                walk(f"{place}[{i}]", value)
        elif isinstance(node, (int, float)) and not isinstance(node, bool) and node != 0:
            fields[place] = float(node)

    walk("", model.to_dict())
    if not fields:
        return {}
    big = max(fields, key=lambda k: abs(fields[k]))
    small = min(fields, key=lambda k: abs(fields[k]))
    return {big: fields[big], small: fields[small]}


def _assemble(model: Multibody) -> LinearMultibody:
    """The arrays of :func:`linear_parts_of` (no range or definiteness checks)."""
    st = structure(model)
    n = st.size
    rest = _rest(st)
    mom = _moments(st, rest)
    M = _mass_matrix(st, rest, mom)
    total = mom.total
    # forces
    K_thrust = np.zeros((n, n))
    b_thrust = None
    inputs: list[str] = []
    columns: list[FloatArray] = []
    if model.thrust is not None:
        K_thrust, b_gimbal, q0 = _thrust_terms(st, rest, mom)
        scale = max(float(np.abs(mom.first.real).sum() + np.abs(mom.first.imag).sum())
                    / total, 1.0)
        if model.thrust.force > 0 and np.abs(q0).max() > 1e-9 * scale:
            j = int(np.argmax(np.abs(q0)))
            raise DescriptionError(
                f"the rest configuration is not an equilibrium under the thrust: it has a "
                f"generalised force of {q0[j] * model.thrust.force:.6g} on the coordinate "
                f"{st.coordinates[j]!r} (the thrust line must pass through the mass centre "
                f"and load no joint: a thrusting vehicle with hinged parts across its axis "
                f"has no rest here)")
        if model.thrust.gimbal:
            b_thrust = b_gimbal
            inputs.append(model.thrust.name)
    index = st.body_index
    if model.thrusters:
        bodies = np.array([index[t.body] for t in model.thrusters], dtype=np.intp)
        turn = rest.unit[bodies]
        points = turn * np.array([complex(*t.at) for t in model.thrusters])
        directions = turn * np.array([complex(*t.direction) for t in model.thrusters])
        columns.append(_force_columns(st, rest, mom, bodies, points, directions))
        inputs += [t.name for t in model.thrusters]
    for q in model.torques:
        b = index[q.body]
        col = st.turns[:, b].astype(float)
        if q.reaction:
            col = col - st.turns[:, index[model.bodies[b].parent or ""]]
        columns.append(col[:, None])
        inputs.append(q.name)
    B_rest = np.hstack(columns) if columns else np.zeros((n, 0))
    springs = np.zeros((n, n))
    D = np.zeros((n, n))
    for i, body in enumerate(model.bodies[1:], start=1):
        assert body.joint is not None
        springs[i, i] = body.joint.stiffness
        D[i, i] = body.joint.damping
    nb = len(model.bodies)
    for i, slosh in enumerate(model.slosh, start=nb):
        springs[i, i] = slosh.stiffness or 0.0
        D[i, i] = slosh.damping
    slosh_index = {x.name: nb + i for i, x in enumerate(model.slosh)}
    C = np.zeros((len(model.sensors), n))
    for row, sensor in enumerate(model.sensors):
        if sensor.body is not None:
            C[row] = st.turns[:, index[sensor.body]]
        else:
            C[row, slosh_index[str(sensor.slosh)]] = 1.0
    thrust = 0.0 if model.thrust is None else model.thrust.force
    return LinearMultibody(M, D, springs, K_thrust, b_thrust, B_rest, C, st.coordinates,
                           tuple(inputs), tuple(s.name for s in model.sensors), thrust)


def _mass_matrix(st: Structure, rest: _Rest, mom: _Moments) -> FloatArray:
    """``M`` at rest (see the module notes), entry by entry from terms of one sign where the
    geometry has them (a chain along its axis).

    Revolute ``k`` carrying ``l`` (or ``k = l``): ``M[k, l] = M[l, l] + S1_l . R[l, k] /
    M_t`` with ``M[l, l] = I_l + P_l + (M_t - m_l) |S1_l|^2 / (m_l M_t)`` and ``R[l, k] =
    sum_(c in (k, l]) t_c`` (:class:`_Moments`), which is ``M_t S1_l . J_k(g_l)`` (``J_k(x)
    = x - c_k - S1_k / M_t`` the motion of a point of ``S_k`` when ``q_k`` turns, the
    mass centre held) written without the cancelling ``S1_k . S1_l / M_t``; neither
    carrying the other: ``-S1_k . S1_l / M_t``. A spring-mass ``s`` (mass ``m_s``,
    direction ``d_s``) couples by ``m_s J_k(r_s) . Jr^T d_s`` and ``m_s (d_s . d_t [s = t]
    - m_t d_s . d_t / M_t)``.
    """
    n, total = st.size, mom.total
    S1 = mom.first
    rev = st.revolute
    with np.errstate(divide="ignore", invalid="ignore"):
        centre = np.where(mom.mass > 0, S1 / mom.mass, 0.0)     # g_j - c_j
    diagonal = mom.rotation + mom.central + (mom.outside / total) * _dot(S1, centre)
    parent = st.parent.tolist()
    R = np.empty((n, n), dtype=complex)       # R[l, k] / M_t, k carrying l
    R[0] = 0.0
    for j in range(1, n):
        np.add(R[parent[j]], mom.step[j], out=R[j])
        R[j, j] = 0.0
    np.multiply(R, S1.conj()[:, None], out=R)
    below = R.real.copy()                      # below[l, k] = S1_l . R[l, k] / M_t
    del R
    below += diagonal[:, None]
    anc = st.ancestor
    S1v = np.column_stack((S1.real, S1.imag))
    M = np.where(anc.T, below, np.where(anc, below.T, S1v @ (S1v.T / -total)))
    pris = np.flatnonzero(~rev)
    if pris.size:
        mp, dp = st.mass[pris], rest.d[pris]
        for s, me, d in zip(pris, mp, dp, strict=True):   # element s on coordinate s
            row = me * st.turns[:, s] * _cross(rest.rel[s], d) - me * _cross(S1, d) / total
            M[s, :] = row
            M[:, s] = row
        M[np.ix_(pris, pris)] = -np.outer(mp, mp / total) * _dot(dp[:, None], dp[None, :]) \
            + np.diag(mp)
    return np.asarray(M)


def _force_columns(st: Structure, rest: _Rest, mom: _Moments, bodies: npt.NDArray[np.intp],
                   points: Any, F: Any) -> FloatArray:
    """The generalised forces (n, k) of k forces ``F`` (k,) at ``points`` (k,) from the
    mass centres of ``bodies`` (vectors as complex numbers, at rest): ``(P - c_j) x F [j
    turns P] - S1_j x F / M_t``, and ``-m_e d_j . F / M_t`` for a prismatic coordinate j.
    ``P - c_j`` is the point from its body's pivot plus the path ``c_b - c_j``."""
    local = np.asarray(points) + rest.arm[bodies]                  # P - c_b
    arms = rest.rel[bodies].T + local[None, :]                      # (n, k): P - c_j
    cols = np.where(st.turns[:, bodies], _cross(arms, F[None, :]), 0.0)
    cols -= _cross(mom.first[:, None], F[None, :]) / mom.total
    pris = ~st.revolute
    cols[pris] = -st.mass[pris, None] * _dot(rest.d[pris, None], F[None, :]) / mom.total
    return np.asarray(cols, dtype=float)


def _thrust_terms(st: Structure, rest: _Rest, mom: _Moments
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(K_thrust, b_gimbal, Q0)`` of a unit follower thrust ``F`` at ``P`` (at rest).

    Differentiating ``Q_j = [j turns P] (P - c_j) x F - S1_j x F / M_t`` with
    ``dF/dq_k = [k turns P] Jr F`` (the follower direction) and, for revolute
    ``j, k``: ``d(P - c_j)/dq_k = Jr (P - c_j)`` if ``k`` carries ``j``
    strictly, ``Jr (P - c_k)`` if ``k`` turns ``P`` at or below ``j``;
    ``dS1_j/dq_k = Jr S1_j`` if ``k`` carries ``j`` strictly, ``Jr S1_k`` if
    ``j`` carries ``k``, 0 otherwise; with ``Jr a x F = -a . F`` and ``a x Jr F
    = a . F``:

        dQ_j/dq_k = [j, k turn P, j carries k] (c_k - c_j) . F
                    - ([k turns P] S1_j . F - [k carries j strictly] S1_j . F
                       - [j carries k] S1_k . F) / M_t;

    a spring-mass ``k`` in ``S_j`` moves ``S1_j`` by ``m_k d_k``; a spring-mass
    coordinate ``j`` has ``Q_j = -m_j d_j . F / M_t`` with ``d_j`` turning with its
    body. ``Q0`` is the generalised force at rest (zero at an equilibrium) and the
    gimbal's column that of ``dF/d(delta) = -Jr F``. ``c_k - c_j`` is the path between
    the pivots (:class:`_Rest`).
    """
    model = st.model
    assert model.thrust is not None
    n, total = st.size, mom.total
    b = st.body_index[model.thrust.body]
    at = np.array([rest.unit[b] * complex(*model.thrust.at)])
    Fs = rest.unit[b:b + 1]
    F = complex(Fs[0])
    rev = st.revolute
    inP = st.turns[:, b] & rev                     # revolute coordinates that turn P
    anc = st.ancestor                              # anc[j, k]: j is k or carries k
    q0 = _force_columns(st, rest, mom, np.array([b]), at, Fs)[:, 0]
    S1F = _dot(mom.first, F)                       # S1_j . F
    # dQ_j/dq_k, revolute j and k
    strict = anc.T & ~np.eye(n, dtype=bool)        # strict[j, k]: k carries j
    dQ = -(inP[None, :] * S1F[:, None] - strict * S1F[:, None] - anc * S1F[None, :]) / total
    turning = np.flatnonzero(inP)
    block = np.ix_(turning, turning)
    dQ[block] += anc[block] * _dot(rest.rel[block].T, F)   # (c_k - c_j) . F
    dQ[~rev] = 0.0
    dQ[:, ~rev] = 0.0
    # revolute j, prismatic k: the slosh mass moves the subtree's first moment
    for k in np.flatnonzero(~rev):
        moved = st.turns[:, k].astype(float) * st.mass[k] * _cross(rest.d[k], F) / total
        dQ[:, k] = np.where(rev, -moved, 0.0)
    # prismatic j: Q_j = -m_e d_j . F / M_t, d_j turning with its body, F with the engine's
    for j in np.flatnonzero(~rev):
        body_j = int(st.frame[j])
        turn_j = st.turns[:, body_j] & rev
        dQ[j, :] = -(st.mass[j] / total) * _cross(rest.d[j], F) * (turn_j.astype(float)
                                                                   - inP.astype(float))
        dQ[j, ~rev] = 0.0
    gimbal = -_force_columns(st, rest, mom, np.array([b]), at, 1j * Fs)[:, 0]  # -Jr F
    return -dQ, gimbal, q0


def linear_model(model: Multibody) -> Any:
    """The :class:`~segrocket.NumericRocket` of a description (see :meth:`Multibody.numeric`)."""
    from ._numeric import NumericRocket
    parts = linear_parts_of(model)
    M, K, B, C = parts.matrices()
    return NumericRocket(M, K, B, C, parts.coordinates, parts.inputs, parts.outputs,
                         {"T": parts.thrust}, D=parts.D, description=model)


@dataclass(frozen=True, eq=False)
class _FrameSpace:
    """The constants of the nonlinear model in frame space (see :class:`NonlinearMultibody`).

    One term per coordinate ``j``: its frame's unit vector ``E_j = exp(i alpha_j)``
    (the frame of a revolute coordinate; for a spring-mass, its body's frame turned
    by +90 degrees, the direction of the displacement) times an amplitude
    ``lambda_j`` (1, or the displacement ``q_j`` of a spring-mass). Positions from
    the mass centre are ``rho_e = sum_j lever[e, j] lambda_j E_j`` (complex
    numbers ``x + i y``), with ``alpha = A q + alpha0``.
    """

    A: FloatArray               # (n, n): alpha = A q + alpha0 (revolute columns only)
    alpha0: FloatArray          # (n,)
    lever: npt.NDArray[np.complex128]   # (n_elements, n): lever arms from the mass centre
    G: npt.NDArray[np.complex128]       # (n, n): lever^H diag(m) lever (Hermitian)
    rotation: FloatArray        # (n, n): A^T diag(I) A, the bodies' own inertia
    springs: npt.NDArray[np.intp]       # the spring-mass coordinates
    force_frames: npt.NDArray[np.intp]  # (n_f,): the body frame of each point force
    force_levers: npt.NDArray[np.complex128]   # (n, n_f): conj(lever of the point)^T
    force_directions: npt.NDArray[np.complex128]   # (n_f,): the force's direction (body)


def _frame_space(st: Structure) -> _FrameSpace:
    """The frame-space constants of ``st`` (once per model: loops over the bodies here)."""
    model = st.model
    n, nb = st.size, len(model.bodies)
    rev = st.revolute
    A = (st.turns & rev[:, None]).T.astype(float)
    alpha0 = np.zeros(n)
    lever = np.zeros((n, n), dtype=complex)    # from the root's mass centre first
    for i, b in enumerate(model.bodies[1:], start=1):
        assert b.joint is not None
        p = int(st.parent[i])
        alpha0[i] = alpha0[p] + b.joint.angle
        lever[i] = lever[p]
        lever[i, p] += complex(*b.joint.at_parent)
        lever[i, i] -= complex(*b.joint.at_child)
    for s, slosh in enumerate(model.slosh):
        j, carrier = nb + s, int(st.parent[nb + s])
        lever[j] = lever[carrier]
        lever[j, carrier] += complex(*slosh.at)
        if slosh.kind == "spring":
            alpha0[j] = alpha0[carrier] + np.pi / 2
            lever[j, j] = 1.0
        else:
            assert slosh.length is not None
            alpha0[j] = alpha0[carrier]
            lever[j, j] = -slosh.length
    bodies, at, directions = [], [], []
    index = st.body_index
    if model.thrust is not None:
        bodies.append(index[model.thrust.body])
        at.append(complex(*model.thrust.at))
        directions.append(1.0 + 0j)
    for t in model.thrusters:
        bodies.append(index[t.body])
        at.append(complex(*t.at))
        directions.append(complex(*t.direction))
    frames = np.array(bodies, dtype=np.intp)
    points = lever[frames] + np.eye(n)[frames] * np.array(at, dtype=complex)[:, None]
    centre = st.mass @ lever / st.mass.sum()
    lever = lever - centre
    points = points - centre
    G = (lever.conj().T * st.mass) @ lever
    G = (G + G.conj().T) / 2
    return _FrameSpace(A, alpha0, lever, G, A.T @ (st.inertia[:, None] * A),
                       np.flatnonzero(~rev), frames,
                       np.ascontiguousarray(points.conj().T).reshape(n, len(bodies)),
                       np.array(directions, dtype=complex))


class NonlinearMultibody:
    """The nonlinear equations of a description, ``M(q) q'' = F(q, q', u)``, with numpy.

    Made by :meth:`segrocket.Multibody.nonlinear`. The inputs ``u`` are those
    of the linear model (gimbal angle [rad], thruster forces [N], torques
    [N m]); the thrust is the description's force, the springs and dashpots
    act on the joint and slosh coordinates, positions are exact (no small
    angles).

    The equations are Lagrange's in frame space. Every coordinate ``j`` has a
    unit vector ``E_j = exp(i alpha_j)`` (positions as complex numbers ``x + i
    y``; ``alpha = A q + alpha0`` the absolute angle of its frame, for a
    spring-mass its body's turned by +90 degrees) and an amplitude ``lambda_j``
    (1, or the spring-mass displacement ``q_j``); an element (a body's mass
    centre, a slosh mass) is at ``rho_e = sum_j l_ej lambda_j E_j`` from the
    system mass centre with constant complex levers ``l``. With ``G = l^H
    diag(m) l`` (once) and ``H = G o (conj(E) E^T)`` (each call):

    * ``M(q) = Re(U^H H U) + A^T diag(I) A``, ``U = S + i diag(lambda) A`` (``S``
      selects the spring-mass coordinates);
    * ``F = Re(U^H f) - k q - c q' + B_torque u``, with the frame forces ``f =
      conj(E) o (l_P^H F_P) - H beta``: the point forces ``F_P`` (thrust and
      thrusters, turning with their bodies) by virtual work, and the velocity
      terms through ``beta = -omega^2 lambda + 2 i omega lambda'``, ``omega = A
      q'``.

    For the segmented rocket this is the absolute-angle model ``M_alpha =
    diag(I) + G o cos(alpha_j - alpha_k)`` of ``derivation/MODEL.md`` turned to
    the relative coordinates. Without spring-masses ``U = i A`` is square and
    invertible, and ``q'' = A^-1 y`` with ``M_alpha y = Im(f) + A^-T (B_torque u
    - k q - c q')``, ``M_alpha = Re(H) + diag(I)``; otherwise ``M(q)`` is formed
    and solved. Both are solved by Cholesky (LAPACK ``dposv``, ``dpotrf``); a
    call costs a few dense (n, n) operations and no Python loop over the bodies.

    Parameters
    ----------
    model : Multibody
        The description (checked as for :meth:`segrocket.Multibody.numeric`).

    Attributes
    ----------
    model : Multibody
        The description.
    coordinates, inputs, outputs : tuple of str
        As for the linear model (:meth:`segrocket.Multibody.numeric`).
    size : int
        The number of coordinates n (the state ``x = [q, q']`` has 2 n entries).
    structure : Structure
        The kinematic tree as index arrays.

    Raises
    ------
    DescriptionError
        If the rest configuration is not an equilibrium under the thrust, or the
        mass matrix at rest is not positive definite.

    See Also
    --------
    segrocket.Multibody.numeric, segrocket.simulate

    References
    ----------
    ``derivation/MODEL.md``, "Translation is eliminated at the system mass centre" and
    "Nonlinear model" (the absolute-angle Lagrange model); Lagrange's equations with the
    generalised forces from virtual work, e.g. D. T. Greenwood, *Advanced Dynamics*,
    Cambridge University Press (2003).

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import segmented_rocket
    >>> plant = segmented_rocket(3).nonlinear()
    >>> q, qd = np.zeros(3), np.zeros(3)
    >>> plant.accelerations(q, qd, np.zeros(4)).tolist()   # at rest: equilibrium
    [0.0, 0.0, 0.0]
    """

    def __init__(self, model: Multibody) -> None:
        from scipy.linalg import lapack  # (loaded only here: scipy.linalg is slow to import)

        self._model = model
        n = len(model.bodies) + len(model.slosh)
        check_model_work(f"the nonlinear model of {n} coordinates", nonlinear_model_bytes(n))
        self._structure = structure(model)
        linear = linear_parts_of(model)   # checks the description (equilibrium, M > 0)
        self._linear = linear
        self._space = _frame_space(self._structure)
        self._thrust = 0.0 if model.thrust is None else model.thrust.force
        self._gimbal = bool(model.thrust is not None and model.thrust.gimbal)
        self._n_thrusters = len(model.thrusters)
        first = int(self._gimbal) + self._n_thrusters    # the torques' inputs start here
        self._torques = np.ascontiguousarray(linear.B_rest[:, len(model.thrusters):])
        self._first_torque = first
        self._k = np.diag(linear.springs).copy()
        self._c = np.diag(linear.D).copy()
        self._C = linear.C
        self._potrf, self._potrs = lapack.dpotrf, lapack.dpotrs
        sp = self._space
        n = self.size
        self._directions = sp.force_directions[int(model.thrust is not None):]
        self._shapes = ((2 * n,), (len(linear.inputs),))
        #: ``q''(x, u)`` without checks (the WBC loop calls it directly)
        self._rates: Callable[[FloatArray, FloatArray], FloatArray] = self._general
        if sp.springs.size == 0:   # every coordinate an angle: solve in frame space
            self._rates = self._revolute_rates()

    @property
    def model(self) -> Multibody:
        return self._model

    @property
    def coordinates(self) -> tuple[str, ...]:
        return self._linear.coordinates

    @property
    def inputs(self) -> tuple[str, ...]:
        return self._linear.inputs

    @property
    def outputs(self) -> tuple[str, ...]:
        return self._linear.outputs

    @property
    def structure(self) -> Structure:
        return self._structure

    @property
    def size(self) -> int:
        return self._structure.size

    def __repr__(self) -> str:
        return (f"NonlinearMultibody({self.model.name or 'unnamed'}: M(q) q'' = F(q, q', u), "
                f"q = {name_list(self.coordinates)}, u = {name_list(self.inputs)})")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["quantity", "value"],
                                    ["coordinates", name_list(self.coordinates, quoted=False)],
                                    ["inputs", name_list(self.inputs, quoted=False)],
                                    ["outputs", name_list(self.outputs, quoted=False)],
                                    ["thrust [N]", f"{self._linear.thrust:.6g}"]]
        return html_table(rows, f"NonlinearMultibody: {self.model.name or 'unnamed'}, "
                                f"M(q) q'' = F(q, q', u)")

    def _check(self, q: Any, qd: Any, u: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        n, nu = self.size, len(self.inputs)
        arrays = [np.asarray(x, dtype=float) for x in (q, qd, u)]
        for name, x, size in zip(("q", "qd", "u"), arrays, (n, n, nu), strict=True):
            if x.shape != (size,):
                raise ShapeError(f"{name} must have shape ({size},), got {x.shape}")
        return arrays[0], arrays[1], arrays[2]

    def _frames(self, q: FloatArray) -> tuple[Any, FloatArray]:
        """``E`` and ``lambda`` at ``q``."""
        sp = self._space
        E = np.exp(1j * (sp.A @ q + sp.alpha0))
        lam = np.ones(q.shape[0])
        lam[sp.springs] = q[sp.springs]
        return E, lam

    def _point_forces(self, E: Any, u: FloatArray) -> Any:
        """``l_P^H F_P`` of the thrust and the thrusters (complex, per coordinate; the
        same as in :meth:`_revolute`)."""
        sp = self._space
        amplitude = np.empty(sp.force_frames.size, dtype=complex)
        nt, first = self._n_thrusters, int(self._gimbal)
        if self._model.thrust is None:
            np.multiply(u[:nt], self._directions, out=amplitude)
        else:
            amplitude[0] = self._thrust * cmath.exp(-1j * u[0]) if self._gimbal else self._thrust
            np.multiply(u[first:first + nt], self._directions, out=amplitude[1:])
        return sp.force_levers @ (amplitude * E[sp.force_frames])

    def _inertia(self, E: Any, lam: FloatArray) -> tuple[FloatArray, Any]:
        """``M(q)`` and ``H`` (see the class notes)."""
        sp = self._space
        H = sp.G * (E.conj()[:, None] * E)
        R = H.real
        if sp.springs.size == 0:
            return np.asarray(sp.A.T @ R @ sp.A + sp.rotation), H
        s = sp.springs
        L = lam[:, None] * sp.A
        M = L.T @ R @ L + sp.rotation
        cross = H.imag[s] @ L
        M[s] -= cross
        M[:, s] -= cross.T
        M[np.ix_(s, s)] += R[np.ix_(s, s)]
        return np.asarray(M), H

    def _generalised(self, E: Any, lam: FloatArray, H: Any, q: FloatArray, qd: FloatArray,
                     u: FloatArray) -> FloatArray:
        """``F(q, q', u)`` (see the class notes)."""
        sp = self._space
        s = sp.springs
        omega = sp.A @ qd
        beta = (-omega * omega * lam).astype(complex)
        beta[s] += 2j * omega[s] * qd[s]
        f = -(H @ beta)
        if sp.force_frames.size:
            f += E.conj() * self._point_forces(E, u)
        Q = (lam * f.imag) @ sp.A
        Q[s] += f.real[s]
        Q -= self._k * q + self._c * qd
        if self._torques.shape[1]:
            Q += self._torques @ u[self._first_torque:]
        return np.asarray(Q)

    def _solve(self, M: FloatArray, Q: FloatArray, q: FloatArray) -> FloatArray:
        """``M^-1 Q`` by the Cholesky factor of ``M`` (overwritten)."""
        factor, info = self._potrf(M.T, lower=1, clean=0, overwrite_a=1)
        if info != 0:
            raise DescriptionError(f"the mass matrix is not positive definite at q = "
                                   f"{q.tolist()} (LAPACK dpotrf info {info})")
        x, _ = self._potrs(factor, Q, lower=1)
        return np.asarray(x)

    def _general(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """``q''`` at the state ``x = [q, q']`` with ``M(q)`` in the coordinates (any
        description; no checks)."""
        n = x.shape[0] // 2
        q, qd = x[:n], x[n:]
        E, lam = self._frames(q)
        M, H = self._inertia(E, lam)
        return self._solve(M, self._generalised(E, lam, H, q, qd, u), q)

    def _revolute_rates(self) -> Callable[[FloatArray, FloatArray], FloatArray]:
        """``q''(x, u)`` at the state ``x = [q, q']`` of a description without
        spring-masses (no checks), as a closure over its constants.

        ``U = i A`` is square and invertible (``A`` unit lower triangular), so ``M = A^T
        M_alpha A`` with ``M_alpha = Re(H) + diag(I)`` and ``q'' = A^-1 M_alpha^-1 (Im(f)
        + A^-T (B_torque u - k q - c q'))``; ``H_jj = G_jj |E_j|^2`` is real, so the
        bodies' own inertia rides on ``G``'s diagonal, and ``f = conj(E) o ([G, l_P^H]
        [E o omega^2; F_P])`` is one product.
        """
        from scipy.linalg import lapack

        sp, n = self._space, self.size
        A = sp.A
        A_inv = np.ascontiguousarray(np.rint(np.linalg.inv(A)))   # entries 0, +-1
        back = A_inv.T
        G_inertia = sp.G + np.diag(self._structure.inertia)
        frames = sp.force_frames
        has_thrust, gimbal = self._model.thrust is not None, self._gimbal
        # f = conj(E) o ([G, l_P^H diag(d)] [E o omega^2; a o E_P]), a the force amplitudes
        forces = np.hstack((sp.G, sp.force_levers * sp.force_directions))
        thrust_frame = int(frames[0]) if has_thrust else 0
        thruster_frames = frames[int(has_thrust):]
        # one product gives [alpha - alpha0, omega] and [-A^-T k q, -A^-T c q']
        damped = bool(self._c.any())
        rows = np.vstack((A, -(back * self._k)) + ((-(back * self._c),) if damped else ()))
        torques = back @ self._torques if self._torques.shape[1] else None
        offsets = sp.alpha0 if sp.alpha0.any() else None
        thrust = self._thrust
        first, last, first_torque = int(gimbal), int(gimbal) + self._n_thrusters, \
            self._first_torque
        size = n + frames.size
        posv, exp, multiply, empty, zeros = lapack.dposv, np.exp, np.multiply, np.empty, \
            np.zeros

        def rates(x: FloatArray, u: FloatArray) -> FloatArray:
            r = rows @ x.reshape(2, n).T
            phase = zeros(n, dtype=complex)
            phase.imag = r[:n, 0] if offsets is None else r[:n, 0] + offsets
            E = exp(phase)
            Ec = E.conj()
            work = empty(size, dtype=complex)              # [E o omega^2, a o E_P]
            omega = r[:n, 1]
            multiply(E, omega * omega, out=work[:n])
            if has_thrust:
                work[n] = (thrust * cmath.exp(-1j * u[0]) if gimbal else thrust) \
                    * E[thrust_frame]
                multiply(u[first:last], E[thruster_frames], out=work[n + 1:])
            elif size > n:
                multiply(u[:last], E[thruster_frames], out=work[n:])
            g = (Ec * (forces @ work)).imag + r[n:2 * n, 0]
            if damped:
                g += r[2 * n:, 1]
            if torques is not None:
                g += torques @ u[first_torque:]
            _, y, info = posv((G_inertia * (Ec[:, None] * E)).real.T, g, lower=1,
                              overwrite_b=1)
            if info != 0:
                raise DescriptionError(f"the mass matrix is not positive definite at q = "
                                       f"{x[:n].tolist()} (LAPACK dposv info {info})")
            return np.asarray(A_inv @ y)

        return rates

    def mass_matrix(self, q: Any) -> FloatArray:
        """``M(q)``, shape (n, n).

        Parameters
        ----------
        q : array_like, shape (n,)
            The coordinates (from the rest configuration).

        Returns
        -------
        ndarray, shape (n, n)
            Symmetric positive definite [kg m^2, kg m, kg].

        Raises
        ------
        ShapeError
            ``q`` of the wrong shape.
        """
        q, _, _ = self._check(q, np.zeros(self.size), np.zeros(len(self.inputs)))
        M, _ = self._inertia(*self._frames(q))
        return np.asarray((M + M.T) / 2)

    def accelerations(self, q: Any, qd: Any, u: Any) -> FloatArray:
        """``q''`` from ``M(q) q'' = F(q, q', u)``.

        Parameters
        ----------
        q, qd : array_like, shape (n,)
            Coordinates and their rates (from the rest configuration).
        u : array_like, shape (len(inputs),)
            The inputs.

        Returns
        -------
        ndarray, shape (n,)

        Raises
        ------
        ShapeError
            Arrays of the wrong shape.
        DescriptionError
            If ``M(q)`` is not positive definite.
        """
        q, qd, u = self._check(q, qd, u)
        return self._rates(np.concatenate((q, qd)), u)

    def forcing(self, q: Any, qd: Any, u: Any) -> FloatArray:
        """``F(q, q', u)``, the right-hand side of ``M(q) q'' = F``.

        Parameters
        ----------
        q, qd : array_like, shape (n,)
            Coordinates and their rates (from the rest configuration).
        u : array_like, shape (len(inputs),)
            The inputs.

        Returns
        -------
        ndarray, shape (n,)
            The generalised forces with the velocity terms [N m, N].

        Raises
        ------
        ShapeError
            Arrays of the wrong shape.
        """
        q, qd, u = self._check(q, qd, u)
        E, lam = self._frames(q)
        _, H = self._inertia(E, lam)
        return self._generalised(E, lam, H, q, qd, u)

    def rhs(self, t: float, x: Any, u: Any) -> FloatArray:
        """``x' = [q', q'']`` for the state ``x = [q, q']`` (for ``solve_ivp``).

        Parameters
        ----------
        t : float
            Time [s] (the equations do not depend on it).
        x : array_like, shape (2 n,)
        u : array_like, shape (len(inputs),)
            The inputs, held over the call.

        Returns
        -------
        ndarray, shape (2 n,)

        Raises
        ------
        ShapeError
            Arrays of the wrong shape.
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.shape != self._shapes[0] or u.shape != self._shapes[1]:
            raise ShapeError(f"x must have shape {self._shapes[0]} and u {self._shapes[1]}, "
                             f"got {x.shape} and {u.shape}")
        return np.concatenate((x[self._shapes[0][0] // 2:], self._rates(x, u)))

    def outputs_at(self, q: Any) -> FloatArray:
        """The sensor readings ``C q`` (attitudes relative to rest, slosh coordinates).

        Parameters
        ----------
        q : array_like, shape (n,)

        Returns
        -------
        ndarray, shape (len(outputs),)
        """
        return np.asarray(self._C @ np.asarray(q, dtype=float))

    def energy(self, q: Any, qd: Any) -> float:
        """Kinetic energy about the mass centre plus the springs' energy [J].

        Parameters
        ----------
        q, qd : array_like, shape (n,)

        Returns
        -------
        float
        """
        q, qd, _ = self._check(q, qd, np.zeros(len(self.inputs)))
        M, _ = self._inertia(*self._frames(q))
        return float(0.5 * qd @ M @ qd + 0.5 * self._k @ q ** 2)

    def angular_momentum(self, q: Any, qd: Any) -> float:
        """The angular momentum about the mass centre [kg m^2/s] (z component).

        Parameters
        ----------
        q, qd : array_like, shape (n,)

        Returns
        -------
        float
        """
        q, qd, _ = self._check(q, qd, np.zeros(len(self.inputs)))
        sp, st = self._space, self.structure
        E, lam = self._frames(q)
        omega = sp.A @ qd
        rate = np.zeros(self.size)
        rate[sp.springs] = qd[sp.springs]
        rho = sp.lever @ (lam * E)
        velocity = sp.lever @ ((1j * omega * lam + rate) * E)
        return float(st.mass @ (rho.conj() * velocity).imag + st.inertia @ omega)
