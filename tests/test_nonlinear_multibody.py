"""The nonlinear multibody model (NonlinearMultibody) against an independent Lagrange model,
against the Kane rocket, and flown by the WBC loop (segrocket.simulate(plant=...))."""

import mpmath
import numpy as np
import pytest

import segrocket
from segrocket import (
    Multibody,
    derive_nonlinear,
    hub_with_appendages,
    rocket_chain,
    rocket_with_slosh,
    segmented_rocket,
    simulate,
    step_response,
)

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def kane3():
    """The SymPy/Kane rocket of N = 3 at Table 1 (derive_nonlinear)."""
    return derive_nonlinear(3).numeric()


def _tree(springs=True):
    """Four bodies (an arm across the root's axis, a second branch, a grandchild; joints at
    an angle), a pendulum, a spring-mass (``springs``), a thruster, a wheel and a hinge
    motor, dashpots on two joints; no thrust."""
    slosh = [{"name": "p1", "body": "a", "at": [0.3, 0.2], "mass": 4.0, "length": 0.5,
              "damping": 0.3}]
    if springs:
        slosh.append({"name": "s1", "body": "b", "at": [0.1, 0.05], "mass": 3.0,
                      "stiffness": 40.0, "damping": 0.2})
    return Multibody.from_dict({
        "bodies": [
            {"name": "a", "mass": 100.0, "inertia": 50.0, "length": 2.0},
            {"name": "b", "mass": 20.0, "inertia": 5.0, "length": 1.0, "parent": "a",
             "joint": {"at_parent": [1.0, 0.3], "at_child": [-0.5, 0.1], "angle": 0.4,
                       "stiffness": 300.0, "damping": 2.0}},
            {"name": "c", "mass": 10.0, "inertia": 2.0, "length": 1.0, "parent": "a",
             "joint": {"at_parent": [-0.2, -1.0], "at_child": [-0.5, 0.0], "angle": -1.2,
                       "stiffness": 100.0}},
            {"name": "d", "mass": 5.0, "inertia": 1.0, "length": 1.0, "parent": "b",
             "joint": {"at_parent": [0.5, 0.0], "at_child": [-0.5, 0.0], "angle": 0.7,
                       "stiffness": 50.0, "damping": 1.0}}],
        "slosh": slosh,
        "thrusters": [{"name": "f1", "body": "d", "at": [0.3, 0.1], "direction": [0.6, 0.8]}],
        "torques": [{"name": "w", "body": "a"}, {"name": "hm", "body": "c", "reaction": True}]})


TANKS = [{"segment": 1, "mass": 5e3, "at": 2.0, "length": 1.2},
         {"segment": 3, "mass": 3e3, "at": -1.0, "stiffness": 4e5, "damping": 100.0}]

MODELS = {
    "rocket": lambda: segmented_rocket(4, {"s": 0.3}),
    "wet rocket": lambda: rocket_with_slosh(4, tanks=TANKS),
    "hub": lambda: hub_with_appendages(segments=2, damping=5.0),
    "tree": _tree,
    "dry tree": lambda: _tree(springs=False),
}


# -- an independent Lagrange model, in 40 digits ------------------------------------------

def _turn(angle, v):
    c, s = mpmath.cos(angle), mpmath.sin(angle)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _add(a, b, scale=1):
    return (a[0] + scale * b[0], a[1] + scale * b[1])


def _configuration(model, q, delta):
    """Element positions (bodies' mass centres, slosh masses), the bodies' absolute angles,
    and the points and inertial directions of the thrust and thrusters at ``q``: the
    description's geometry evaluated directly (rotation matrices along the tree)."""
    index = {b.name: i for i, b in enumerate(model.bodies)}
    angle, pos = [q[0]], [(mpmath.mpf(0), mpmath.mpf(0))]
    for i, b in enumerate(model.bodies[1:], start=1):
        p = index[b.parent]
        angle.append(angle[p] + b.joint.angle + q[i])
        hinge = _add(pos[p], _turn(angle[p], b.joint.at_parent))
        pos.append(_add(hinge, _turn(angle[i], b.joint.at_child), -1))
    nb = len(model.bodies)
    for s, slosh in enumerate(model.slosh):
        b = index[slosh.body]
        hinge = _add(pos[b], _turn(angle[b], slosh.at))
        if slosh.kind == "spring":
            pos.append(_add(hinge, _turn(angle[b], (0, 1)), q[nb + s]))
        else:
            pos.append(_add(hinge, _turn(angle[b] + q[nb + s], (1, 0)), -slosh.length))
    forces = []
    if model.thrust is not None:
        b = index[model.thrust.body]
        forces.append((_add(pos[b], _turn(angle[b], model.thrust.at)),
                       _turn(angle[b] - delta, (model.thrust.force, 0))))
    for t in model.thrusters:
        b = index[t.body]
        forces.append((_add(pos[b], _turn(angle[b], t.at)), _turn(angle[b], t.direction)))
    return pos, angle, forces


def _lagrange(model, q, qd, u):
    """``M``, ``F`` and the accelerations of Lagrange's equations with virtual work
    (Greenwood, Advanced Dynamics, 2003) with translation eliminated at the mass centre
    (derivation/MODEL.md): ``T = 1/2 sum m |rho'|^2 + 1/2 sum I alpha'^2``, ``rho = r -
    r_cm``; Jacobians by central differences and the velocity terms by the second difference
    of the positions along ``q'`` (``rho'' = d^2 rho(q + s q') / ds^2`` at ``q'' = 0``), in
    40-digit arithmetic (errors ~1e-20); springs and dashpots on their coordinates, torques
    by virtual work on the absolute angles."""
    mpmath.mp.dps = 40
    n = len(q)
    masses = [b.mass for b in model.bodies] + [s.mass for s in model.slosh]
    inertia = [b.inertia for b in model.bodies]
    total = sum(masses)
    gimbal = model.thrust is not None and model.thrust.gimbal
    delta = mpmath.mpf(u[0]) if gimbal else 0
    amplitudes = ([1] if model.thrust is not None else []) + \
        [mpmath.mpf(f) for f in u[int(gimbal):int(gimbal) + len(model.thrusters)]]

    def points(qq):
        pos, angle, forces = _configuration(model, qq, delta)
        cm = [sum(m * p[k] for m, p in zip(masses, pos, strict=True)) / total
              for k in range(2)]
        rel = [(p[0] - cm[0], p[1] - cm[1]) for p in pos]
        at = [(p[0] - cm[0], p[1] - cm[1]) for p, _ in forces]
        return rel, angle[:len(model.bodies)], at, [f for _, f in forces]

    q = [mpmath.mpf(x) for x in q]
    qd = [mpmath.mpf(x) for x in qd]
    h = mpmath.mpf("1e-12")

    def shifted(scale, direction):
        return points([a + scale * b for a, b in zip(q, direction, strict=True)])

    rel0, _, _, force0 = points(q)
    J, Ja, JP = [], [], []                 # per coordinate: d rho, d alpha, d P
    for j in range(n):
        e = [mpmath.mpf(int(k == j)) for k in range(n)]
        up, down = shifted(h, e), shifted(-h, e)
        J.append([((a[0] - b[0]) / (2 * h), (a[1] - b[1]) / (2 * h))
                  for a, b in zip(up[0], down[0], strict=True)])
        Ja.append([(a - b) / (2 * h) for a, b in zip(up[1], down[1], strict=True)])
        JP.append([((a[0] - b[0]) / (2 * h), (a[1] - b[1]) / (2 * h))
                   for a, b in zip(up[2], down[2], strict=True)])
    s = mpmath.mpf("1e-10")
    up, down = shifted(s, qd), shifted(-s, qd)
    acc = [((a[0] - 2 * c[0] + b[0]) / s ** 2, (a[1] - 2 * c[1] + b[1]) / s ** 2)
           for a, b, c in zip(up[0], down[0], rel0, strict=True)]
    M = mpmath.matrix(n, n)
    F = mpmath.matrix(n, 1)
    for k in range(n):
        for m in range(n):
            M[k, m] = sum(mass * (J[k][e][0] * J[m][e][0] + J[k][e][1] * J[m][e][1])
                          for e, mass in enumerate(masses)) + \
                sum(i * Ja[k][b] * Ja[m][b] for b, i in enumerate(inertia))
        F[k] = -sum(mass * (J[k][e][0] * acc[e][0] + J[k][e][1] * acc[e][1])
                    for e, mass in enumerate(masses))
        F[k] += sum(a * (JP[k][p][0] * f[0] + JP[k][p][1] * f[1])
                    for p, (a, f) in enumerate(zip(amplitudes, force0, strict=True)))
    index = {b.name: i for i, b in enumerate(model.bodies)}
    first = int(gimbal) + len(model.thrusters)
    for t, torque in zip(u[first:], model.torques, strict=True):
        b = index[torque.body]
        for k in range(n):
            F[k] += t * Ja[k][b]
            if torque.reaction:
                F[k] -= t * Ja[k][index[model.bodies[b].parent]]
    nb = len(model.bodies)
    springs = [(i, b.joint.stiffness, b.joint.damping) for i, b in enumerate(model.bodies)
               if b.joint is not None]
    springs += [(nb + i, s.stiffness or 0.0, s.damping) for i, s in enumerate(model.slosh)]
    for j, k, c in springs:
        F[j] -= k * q[j] + c * qd[j]
    x = mpmath.lu_solve(M, F)
    def as_float(A):
        return np.array(A.tolist(), dtype=float)
    return as_float(M), as_float(F).ravel(), as_float(x).ravel(), J, Ja


def _state(plant, rng, scale=0.6):
    n, nu = plant.size, len(plant.inputs)
    return rng.normal(0, scale, n), rng.normal(0, 1.0, n), rng.normal(0, 1.0, nu)


@pytest.mark.parametrize("name", MODELS)
def test_equations_match_an_independent_lagrange_model(name):
    """At random large-angle states (0.6 rad, 1 rad/s, unit inputs) the mass matrix equals
    the 40-digit Lagrange model of ``_lagrange`` to 1e-14 of its largest entry and the
    accelerations to 1e-12 of theirs (measured: ~1e-15; cond(M) is 2e2 .. 2e4 here, the
    wet rocket's mixing kg m^2 with kg); the energy and the angular momentum about the mass
    centre equal those of the same Jacobians."""
    model = MODELS[name]()
    plant = model.nonlinear()
    rng = np.random.default_rng(7)
    for _ in range(2):
        q, qd, u = _state(plant, rng)
        M, _, exact, J, Ja = _lagrange(model, q, qd, u)
        assert np.abs(plant.mass_matrix(q) - M).max() <= 1e-14 * np.abs(M).max()
        acc = plant.accelerations(q, qd, u)
        assert np.abs(acc - exact).max() <= 1e-12 * np.abs(exact).max(), name
        assert plant.rhs(0.0, np.concatenate([q, qd]), u).tolist() == \
            np.concatenate([qd, acc]).tolist()
        k = np.array([b.joint.stiffness for b in model.bodies[1:]]
                     + [s.stiffness or 0.0 for s in model.slosh])
        energy = 0.5 * qd @ M @ qd + 0.5 * k @ q[1:] ** 2
        assert plant.energy(q, qd) == pytest.approx(energy, rel=1e-13)
        # H = sum m rho x rho' + sum I alpha', rho' = J q'
        rho, _, _ = _configuration(model, [mpmath.mpf(x) for x in q], 0)
        masses = [b.mass for b in model.bodies] + [s.mass for s in model.slosh]
        cm = [sum(m * p[i] for m, p in zip(masses, rho, strict=True)) / sum(masses)
              for i in range(2)]
        H = 0.0
        for e, m in enumerate(masses):
            v = [float(sum(J[j][e][i] * qd[j] for j in range(len(q)))) for i in range(2)]
            r = [float(rho[e][i] - cm[i]) for i in range(2)]
            H += m * (r[0] * v[1] - r[1] * v[0])
        H += sum(b.inertia * float(sum(Ja[j][i] * qd[j] for j in range(len(q))))
                 for i, b in enumerate(model.bodies))
        assert plant.angular_momentum(q, qd) == pytest.approx(H, rel=1e-12, abs=1e-12 * energy)


def test_rocket_equals_the_kane_rocket(kane3):
    """The engine's segmented rocket and the SymPy/Kane rocket (derive_nonlinear(3)) are the
    same equations: their right-hand sides agree to 1e-12 at random large-angle states with
    gimbal and thrusters (Table 1 parameters; cond(M) ~ 1e2)."""
    mine, kane = segmented_rocket(3).nonlinear(), kane3
    assert (mine.coordinates, mine.inputs) == (kane.coordinates, kane.inputs)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, u = _state(mine, rng)
        u[1:] *= 1e5
        x = np.concatenate([q, qd])
        a, b = mine.rhs(0.0, x, u), kane.rhs(0.0, x, u)
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()


def test_frame_space_solve_equals_the_coordinate_solve():
    """Without spring-masses the accelerations are solved in frame space (M_alpha, then
    A^-1); the coordinate route (M(q) by Cholesky) gives the same to cond(M) eps (N = 20
    segments, where cond(M) ~ 1e5)."""
    plant = segmented_rocket(20).nonlinear()
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, qd, u = _state(plant, rng)
        x = np.concatenate([q, qd])
        fast, general = plant._rates(x, u), plant._general(x, u)
        bound = 10 * np.linalg.cond(plant.mass_matrix(q)) * EPS
        assert np.abs(fast - general).max() <= bound * np.abs(general).max()


def test_rhs_checks_its_arguments():
    plant = segmented_rocket(2).nonlinear()
    with pytest.raises(segrocket.ShapeError, match=r"x must have shape \(4,\) and u \(3,\), "
                                                   r"got \(3,\) and \(3,\)"):
        plant.rhs(0.0, np.zeros(3), np.zeros(3))
    with pytest.raises(segrocket.ShapeError, match=r"got \(4,\) and \(2,\)"):
        plant.rhs(0.0, np.zeros(4), np.zeros(2))


# -- the WBC loop ---------------------------------------------------------------------------

@pytest.mark.slow
def test_saturated_step_is_the_same_on_the_engine_and_the_kane_plant(kane3):
    """A 0.5 rad step of (delta, alpha1) with the gimbal saturated at 0.1 rad (N = 3, Table
    1; the design model of the description for both): the two nonlinear plants are the same
    equations, so the responses agree to the integrator's tolerance (rtol 1e-9) — settling
    times within 1e-6 s, outputs within 1e-8 of the step, the applied gimbal angle within
    1e-8 rad (measured: 1e-9 s, 2e-10, 6e-10 rad) — and the limit is reached."""
    description = segmented_rocket(3)
    design = description.numeric()
    kw = {"r": 0.5, "saturation": {"delta": 0.1}, "t_end": 10.0}
    mine = simulate(design, "delta", "alpha1", plant=description.nonlinear(), **kw)
    kane = simulate(design, "delta", "alpha1", plant=kane3, **kw)
    assert mine.plant == kane.plant == "nonlinear"
    assert mine.at_rest and kane.at_rest
    for name in design.outputs:
        assert np.isfinite(kane.settling_time[name])
        assert mine.settling_time[name] == pytest.approx(kane.settling_time[name], abs=1e-6)
        assert np.abs(mine.y[name] - kane.y[name]).max() <= 1e-8 * 0.5
    assert np.abs(mine.actuators["delta"] - kane.actuators["delta"]).max() <= 1e-8
    assert np.abs(mine.actuators["delta"]).max() == pytest.approx(0.1, rel=1e-12)


def _linear_on(design, pair, r, like):
    """The exact (matrix exponential) linear response of the loop on the grid of ``like``."""
    chain = rocket_chain(design, *pair)
    loop = segrocket.close_loop(segrocket.rocket_plant(design, chain), segrocket.wbc(chain))
    return step_response(loop, r, t_end=float(like.t[-1]), n_samples=like.t.size)


def _deviation(resp, linear, names, r):
    return max(np.abs(resp.y[a] - linear.y[a]).max() for a in names) / abs(r)


@pytest.mark.parametrize("tanks", [TANKS[:1], pytest.param(TANKS, marks=pytest.mark.slow)],
                         ids=["pendulum", "pendulum+spring"])
def test_rocket_with_slosh_flies_like_its_linear_model_for_a_small_step(tanks):
    """A 1e-4 rad step of (delta, alpha1) on the 3-segment rocket with a slosh pendulum
    (and a spring-mass; undamped, as the linear loop has no dashpots), nonlinear plant:
    normalised by the step, the attitudes follow the exact linear response to 1e-7
    (measured 2e-8: the mirror-symmetric vehicle's first nonlinear terms are cubic, O(r^2)
    relative, plus the integrator's rtol 1e-9). With both tanks, a 100 times larger step
    has a 1e4 times larger normalised deviation (within 30 %): the deviation is the
    nonlinearity, not an error of the coupling."""
    tanks = [{**t, "damping": 0.0} for t in tanks]
    description = rocket_with_slosh(3, tanks=tanks)
    design, plant = description.numeric(), description.nonlinear()
    resp = simulate(design, "delta", "alpha1", r=1e-4, plant=plant, t_end=10.0)
    small = _deviation(resp, _linear_on(design, ("delta", "alpha1"), 1e-4, resp),
                       design.outputs, 1e-4)
    assert resp.plant == "nonlinear"
    assert small <= 1e-7
    if len(tanks) == 2:
        resp = simulate(design, "delta", "alpha1", r=1e-2, plant=plant, t_end=10.0)
        large = _deviation(resp, _linear_on(design, ("delta", "alpha1"), 1e-2, resp),
                           design.outputs, 1e-2)
        assert 0.7e4 <= large / small <= 1.3e4


def test_hub_torque_loop():
    """The symmetric hub has no equivalent chain for (wheel, theta_hub) (the antisymmetric
    panel modes are unobservable from the hub), so it is not flown; a hub with one panel
    has one, and its nonlinear response to a 1e-4 rad step follows the linear one to 1e-8
    of the step (measured 4e-10; torque input, joint at 90 degrees)."""
    with pytest.raises(segrocket.SignConditionError):
        rocket_chain(hub_with_appendages().numeric(), "wheel", "theta_hub")
    spec = hub_with_appendages().to_dict()
    spec["bodies"] = spec["bodies"][:2]
    spec["sensors"] = [{"name": "theta_hub", "body": "hub"},
                       {"name": "alpha_panel", "body": "left1"}]
    description = Multibody.from_dict(spec)
    design = description.numeric()
    resp = simulate(design, "wheel", "theta_hub", r=1e-4, plant=description.nonlinear(),
                    t_end=20.0)
    linear = _linear_on(design, ("wheel", "theta_hub"), 1e-4, resp)
    assert _deviation(resp, linear, design.outputs, 1e-4) <= 1e-8
    assert set(resp.actuators) >= {"wheel", "f0"}


def test_plant_must_have_the_design_models_coordinates_and_inputs():
    """A plant with the design's coordinates has its inputs too; a plant of another
    structure flies a design only when both are stacks (the design moves by station,
    tests/test_reduced_order.py): a tree or a Kane rocket of another size is refused."""
    design = segmented_rocket(3).numeric()
    spec = segmented_rocket(3).to_dict()
    spec["thrusters"] = []
    bare = Multibody.from_dict(spec).nonlinear()
    with pytest.raises(segrocket.ShapeError,
                       match=r"plant has the coordinates \['theta', 'phi1', 'phi2'\] and "
                             r"inputs \['delta'\]; the design model has the coordinates "
                             r"\['theta', 'phi1', 'phi2'\] and inputs \['delta', 'f1'"):
        simulate(design, "delta", "alpha1", plant=bare)
    tree = segrocket.hub_with_appendages().nonlinear()
    with pytest.raises(segrocket.ShapeError, match=r"chain of a model with 3 coordinates .* "
                                                   r"a design moves to another model by"):
        simulate(design, "delta", "alpha1", plant=tree)
    with pytest.raises(segrocket.ShapeError, match=r"plant has 2 segments \(coordinates "
                                                   r"\['theta', 'phi1'\]\)"):
        simulate(design, "delta", "alpha1", plant=derive_nonlinear(2).numeric())
    with pytest.raises(segrocket.ArgumentTypeError,
                       match="plant must be a NonlinearNumericRocket or NonlinearMultibody"):
        simulate(design, "delta", "alpha1", plant=segmented_rocket(3))


def _tapered(n):
    """A 30 m, 150 t rocket in N segments with per-segment values (mass 1.3 .. 0.7 of the
    mean from the bottom up, rods, joints 1.2 .. 0.8 of EI / h, EI = 6e8 N m^2)."""
    s = np.linspace(0.0, 1.0, n)
    m = 1.5e5 / n * (1.3 - 0.6 * s)
    h = np.full(n, 30.0 / n)
    k = 6e8 / (30.0 / n) * (1.2 - 0.4 * np.linspace(0.0, 1.0, n - 1))
    return {"m": tuple(m), "I": tuple(m * h ** 2 / 12), "h": tuple(h), "k": tuple(k),
            "T": 2.3e6}


@pytest.mark.slow
def test_ten_segment_manoeuvre_follows_the_linear_design():
    """N = 10 with per-segment values, steps of (delta, alpha1) over 10 s on the nonlinear
    plant: normalised by the step, the attitudes follow the exact linear response to 1e-5
    for a 0.1 mrad step (measured 2e-6: the loop commands a gimbal angle of ~61 r, whose
    cubic terms dominate), and the deviation grows 100-fold (80 .. 120) per decade of
    step, the cubic scaling of the mirror-symmetric rocket."""
    description = segmented_rocket(10, _tapered(10))
    design, plant = description.numeric(), description.nonlinear()
    devs = []
    for r in (1e-4, 1e-3):
        resp = simulate(design, "delta", "alpha1", r=r, plant=plant, t_end=10.0)
        devs.append(_deviation(resp, _linear_on(design, ("delta", "alpha1"), r, resp),
                               design.outputs, r))
    assert devs[0] <= 1e-5
    assert 80 <= devs[1] / devs[0] <= 120
