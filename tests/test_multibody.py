"""The multibody description and its numeric engine: the rocket's matrices, physics checks,
the nonlinear model against the linear one, the plain-data round trips and the errors."""

import json

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import segrocket
from rocket_closed_form import closed_form_matrices
from segrocket import (
    DescriptionError,
    Multibody,
    OptionError,
    ParameterError,
    hub_with_appendages,
    rocket_matrices,
    rocket_with_slosh,
    segmented_rocket,
)


def _per_segment(n, seed=0):
    rng = np.random.default_rng(seed)
    return {"m": list(rng.uniform(1e4, 6e4, n)), "I": list(rng.uniform(1e5, 9e5, n)),
            "h": list(rng.uniform(4.0, 16.0, n)), "k": list(rng.uniform(2e7, 9e7, n - 1)),
            "T": 1.7e6, "s": list(rng.uniform(0.0, 1.0, n))}


def _close(a, b, rtol):
    scale = max(float(np.abs(b).max()), 1e-300)
    assert float(np.abs(np.asarray(a) - np.asarray(b)).max()) <= rtol * scale


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("uniform", [True, False])
def test_engine_equals_the_closed_form_formulas(n, uniform):
    """The engine on segmented_rocket(N) equals the closed O(N^2) formulas of MODEL.md
    (an independent implementation, tests/rocket_closed_form.py) to 1e-12, N = 1..8."""
    params = None if uniform else _per_segment(max(n, 2), n)
    if params is not None and n == 1:
        params = {key: value[:1] if isinstance(value, list) else value
                  for key, value in params.items() if key != "k"}
    M, springs, K1, b, Bt, C = closed_form_matrices(n, params)
    T = segrocket.model._parameters.resolve_any(params, n)["T"]
    model = segmented_rocket(n, params).numeric()
    _close(model.M, M, 1e-12)
    _close(model.K, springs + T * K1, 1e-12)
    _close(model.B, np.column_stack([T * b, Bt]), 1e-12)
    assert np.array_equal(model.C, C)
    assert np.array_equal(model.D, np.zeros((n, n)))


@pytest.mark.parametrize("n, uniform", [(2, True), (3, True), (5, True), (8, True), (2, False),
                                        (3, False), (4, False)])
def test_engine_equals_the_symbolic_derivation(n, uniform):
    """The engine equals Kane's method (segrocket.derive) evaluated at the same values, 1e-12."""
    params = None if uniform else {k: v for k, v in _per_segment(n, 7).items() if k != "s"}
    symbolic = segrocket.derive(n, uniform=uniform).numeric(params)
    model = segmented_rocket(n, params).numeric()
    for name in "MKBC":
        _close(getattr(model, name), getattr(symbolic, name), 1e-12)
    assert (model.coordinates, model.inputs, model.outputs) == \
        (symbolic.coordinates, symbolic.inputs, symbolic.outputs)


def _wide_range_rockets(count, seed):
    """Rockets of N = 2..6 segments, m, I, h, k log-uniform over 1e-3..1e5 per segment,
    the thrusters at s = 0.25..1 of their segment."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(2, 7))
        m, I, h = (tuple(10 ** rng.uniform(-3, 5, n)) for _ in range(3))
        yield n, {"m": m, "I": I, "h": h, "k": tuple(10 ** rng.uniform(-3, 5, n - 1)),
                  "s": tuple(rng.uniform(0.25, 1.0, n))}


def _exact_rocket(n, params):
    """``(M, K_thrust, b_thrust, B_thrusters)`` of the segmented rocket in 50 digits, each
    with the sum of the absolute values of its exact terms per entry.

    ``M = J^T diag(m) J + A^T diag(I) A`` (the kinetic energy about the mass centre:
    ``J[e, a]`` the lateral motion of segment e per unit coordinate a with the mass
    centre held, ``A`` the segment attitudes, derivation/MODEL.md "Translation is
    eliminated at the system mass centre"); ``K_thrust[a, b] = -r_max(a, b)`` (b >= 1),
    ``b_thrust = r``, ``B[a, i] = r_a - max(p_i - z_a, 0)`` with ``r_a = Q1_a / M_t``
    (derivation/MODEL.md, "Numeric route"; tests/rocket_closed_form.py in floats).
    """
    m, I, h, s = ([mpmath.mpf(x) for x in params[key]] for key in ("m", "I", "h", "s"))
    z = [mpmath.mpf(0)]
    for x in h:
        z.append(z[-1] + x)
    zc = [z[i] + h[i] / 2 for i in range(n)]
    total = mpmath.fsum(m)
    r = [mpmath.fsum(m[i] * (zc[i] - z[a]) for i in range(a, n)) / total for a in range(n)]
    J = [[(zc[e] - z[a] if e >= a else 0) - r[a] for a in range(n)] for e in range(n)]
    M, M_terms = mpmath.matrix(n, n), mpmath.matrix(n, n)
    K1, K1_terms = mpmath.matrix(n, n), mpmath.matrix(n, n)
    B, B_terms = mpmath.matrix(n, n), mpmath.matrix(n, n)
    p = [z[i] + s[i] * h[i] for i in range(n)]
    for a in range(n):
        for b in range(n):
            gram = [m[e] * J[e][a] * J[e][b] for e in range(n)] + I[max(a, b):]
            M[a, b] = mpmath.fsum(gram)
            M_terms[a, b] = mpmath.fsum(abs(x) for x in gram)
            K1[a, b] = -r[max(a, b)] if b else 0
            K1_terms[a, b] = abs(K1[a, b])
            lever = max(p[b] - z[a], 0)
            B[a, b] = r[a] - lever
            B_terms[a, b] = r[a] + lever
    return (M, M_terms), (K1, K1_terms), (mpmath.matrix(r), mpmath.matrix(r)), (B, B_terms)


@pytest.mark.parametrize("n, params", list(_wide_range_rockets(20, seed=5)))
def test_assembly_is_componentwise_accurate_on_wide_range_rockets(n, params):
    """Every entry of M, K_thrust, b_thrust and the thruster columns of B within 16 eps of
    the sum of the absolute values of its exact terms (the Gram form of the kinetic
    energy and the closed formulas of derivation/MODEL.md in 50 digits), on rockets whose
    per-segment values span 1e-3..1e5: lever arms and moments summed from terms of one
    sign, positions differenced before they are multiplied."""
    parts = segrocket.model._matrices.linear_parts(n, params)
    with mpmath.workdps(50):
        exact = _exact_rocket(n, params)
        for name, (value, terms) in zip(("M", "K_thrust", "b_thrust", "B_thrusters"), exact,
                                        strict=True):
            got = np.atleast_2d(getattr(parts, name).T).T
            worst = max(abs(mpmath.mpf(float(got[i, j])) - value[i, j]) / terms[i, j]
                        for i in range(value.rows) for j in range(value.cols)
                        if terms[i, j] != 0)
            assert worst <= 16 * np.finfo(float).eps, (name, float(worst))


def test_rocket_matrices_carries_its_description(vega):
    fast = rocket_matrices(3)
    assert isinstance(fast.description, Multibody)
    assert fast.description == segmented_rocket(3)
    _close(fast.description.numeric({"T": 0.0}).K, rocket_matrices(3, {"T": 0.0}).K, 1e-15)
    _close(fast.M, vega.M, 1e-13)


def test_free_body_with_spring_slosh_has_the_closed_form_eigenvalue():
    """A free body (mass M, inertia I) with a spring-mass slosh (m_s, k) at lever arm l:
    the elastic eigenvalue is k (1/m_s + 1/M + l^2/I) (two-body reduced mass with the
    rotation of the body about the joint mass centre)."""
    M, inertia, ms, k, arm = 1000.0, 800.0, 50.0, 2e4, 1.5
    body = Multibody.from_dict({
        "bodies": [{"name": "body", "mass": M, "inertia": inertia, "length": 4.0}],
        "slosh": [{"name": "s", "body": "body", "at": [arm, 0.0], "mass": ms, "stiffness": k}]})
    lin = body.numeric()
    eig = np.sort(np.linalg.eigvals(np.linalg.solve(lin.M, lin.K)).real)
    assert abs(eig[0]) <= 1e-12 * eig[1]
    assert eig[1] == pytest.approx(k * (1 / ms + 1 / M + arm ** 2 / inertia), rel=1e-13)


def test_pendulum_slosh_is_restored_by_the_thrust_acceleration():
    """A pendulum of length L carrying a small mass aboard a thrusting body: its stiffness
    is m_s L T / M_t (the axial acceleration a = T / M_t), its frequency sqrt(a / L) as the
    mass vanishes."""
    M, ms, L, T = 1e4, 1e-3, 0.8, 2e5
    rocket = Multibody.from_dict({
        "bodies": [{"name": "body", "mass": M, "inertia": 1e5, "length": 10.0}],
        "slosh": [{"name": "p", "body": "body", "at": [1.0, 0.0], "mass": ms, "length": L}],
        "thrust": {"body": "body", "at": [-5.0, 0.0], "force": T}})
    lin = rocket.numeric()
    assert lin.K[1, 1] == pytest.approx(ms * L * T / (M + ms), rel=1e-14)
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(lin.M, lin.K)).real)[-1]
    assert omega2 == pytest.approx(T / (M + ms) / L, rel=1e-6)


def _tree():
    """A tree of four bodies (an arm across the root's axis, a second branch, a grandchild)
    with a spring-mass and a pendulum, a thruster, a wheel and a hinge motor; no thrust."""
    return Multibody.from_dict({
        "bodies": [
            {"name": "a", "mass": 100.0, "inertia": 50.0, "length": 2.0},
            {"name": "b", "mass": 20.0, "inertia": 5.0, "length": 1.0, "parent": "a",
             "joint": {"at_parent": [1.0, 0.3], "at_child": [-0.5, 0.1], "angle": 0.4,
                       "stiffness": 300.0}},
            {"name": "c", "mass": 10.0, "inertia": 2.0, "length": 1.0, "parent": "a",
             "joint": {"at_parent": [-0.2, -1.0], "at_child": [-0.5, 0.0], "angle": -1.2,
                       "stiffness": 100.0}},
            {"name": "d", "mass": 5.0, "inertia": 1.0, "length": 1.0, "parent": "b",
             "joint": {"at_parent": [0.5, 0.0], "at_child": [-0.5, 0.0], "angle": 0.7,
                       "stiffness": 50.0}}],
        "slosh": [{"name": "s1", "body": "b", "at": [0.1, 0.05], "mass": 3.0, "stiffness": 40.0},
                  {"name": "p1", "body": "a", "at": [0.3, 0.2], "mass": 4.0, "length": 0.5}],
        "thrusters": [{"name": "f1", "body": "d", "at": [0.3, 0.1], "direction": [0.6, 0.8]}],
        "torques": [{"name": "w", "body": "a"}, {"name": "hm", "body": "c", "reaction": True}]})


MODELS = {
    "rocket": lambda: segmented_rocket(4, {"s": 0.3}),
    "wet rocket": lambda: rocket_with_slosh(4, tanks=[
        {"segment": 1, "mass": 5e3, "at": 2.0, "length": 1.2},
        {"segment": 3, "mass": 3e3, "at": -1.0, "stiffness": 4e5, "damping": 100.0}]),
    "hub": lambda: hub_with_appendages(segments=2, damping=5.0),
    "tree": _tree,
}


@pytest.mark.parametrize("name", MODELS)
def test_nonlinear_model_linearises_to_the_linear_one(name):
    """Central differences of the nonlinear accelerations at rest equal -M^-1 K, -M^-1 D and
    M^-1 B of the linear model (to the differences' truncation, 1e-8)."""
    model = MODELS[name]()
    lin, plant = model.numeric(), model.nonlinear()
    n, nu = lin.M.shape[0], lin.B.shape[1]
    zero, none, h = np.zeros(n), np.zeros(nu), 1e-6

    def diff(f, count):
        return np.column_stack([(f(h * e) - f(-h * e)) / (2 * h) for e in np.eye(count)])

    Minv = np.linalg.inv(lin.M)
    _close(diff(lambda dq: plant.accelerations(dq, zero, none), n), -Minv @ lin.K, 1e-8)
    _close(diff(lambda du: plant.accelerations(zero, zero, du), nu), Minv @ lin.B, 1e-8)
    if lin.D.any():
        _close(diff(lambda dv: plant.accelerations(zero, dv, none), n), -Minv @ lin.D, 1e-8)
    _close(plant.mass_matrix(zero), lin.M, 1e-14)


@pytest.mark.parametrize("name", ["tree", "hub",
                                  pytest.param("wet rocket", marks=pytest.mark.slow)])
def test_free_motion_conserves_energy_and_angular_momentum(name):
    """With no thrust, no inputs and no dashpots, a large free motion (0.3 rad, 0.5 rad/s)
    keeps the energy and the angular momentum about the mass centre to 1e-10 over 5 s."""
    model = MODELS[name]()
    spec = model.to_dict()
    spec.pop("thrust", None)
    for body in spec["bodies"]:
        if "joint" in body:
            body["joint"]["damping"] = 0.0
    for slosh in spec["slosh"]:
        slosh["damping"] = 0.0
    plant = Multibody.from_dict(spec).nonlinear()
    n, u = plant.size, np.zeros(len(plant.inputs))
    rng = np.random.default_rng(1)
    q0, v0 = rng.normal(0, 0.3, n), rng.normal(0, 0.5, n)
    sol = solve_ivp(lambda t, x: plant.rhs(t, x, u), (0.0, 5.0), np.concatenate([q0, v0]),
                    method="DOP853", rtol=1e-12, atol=1e-12)
    q1, v1 = sol.y[:n, -1], sol.y[n:, -1]
    e0, h0 = plant.energy(q0, v0), plant.angular_momentum(q0, v0)
    assert abs(plant.energy(q1, v1) - e0) <= 1e-10 * abs(e0)
    assert abs(plant.angular_momentum(q1, v1) - h0) <= 1e-10 * max(abs(h0), e0 * 5.0)


def test_plain_data_round_trips(tmp_path):
    model = _tree()
    assert Multibody.from_dict(model.to_dict()) == model
    assert Multibody.from_dict(json.loads(json.dumps(model.to_dict()))) == model
    path = model.save(tmp_path / "tree.json")
    assert Multibody.load(path) == model
    toml = tmp_path / "hub.toml"
    toml.write_text('''
root_coordinate = "theta"
[[bodies]]
name = "hub"
mass = 800.0
inertia = 400.0
length = 2.0
[[bodies]]
name = "panel"
mass = 40.0
inertia = 30.0
length = 3.0
parent = "hub"
joint = {at_parent = [0.0, 1.0], at_child = [-1.5, 0.0], angle = 1.5, stiffness = 2000.0}
[[torques]]
name = "wheel"
body = "hub"
''', encoding="utf-8")
    hub = Multibody.load(toml)
    assert hub.numeric().inputs == ("wheel",)
    assert hub.bodies[1].joint.angle == 1.5


def test_with_values_replaces_numbers():
    rocket = segmented_rocket(3)
    assert rocket.with_values({"T": 0.0}).thrust.force == 0.0
    heavier = rocket.with_values({"segment2.mass": 8e4, "phi1.stiffness": 1e7})
    assert heavier.bodies[1].mass == 8e4 and heavier.bodies[1].joint.stiffness == 1e7
    _close(heavier.numeric().M, rocket_matrices(3, {"m": [5e4, 8e4, 5e4]}).M, 1e-14)
    with pytest.raises(ParameterError, match="names no numeric field"):
        rocket.with_values({"segment9.mass": 1.0})
    with pytest.raises(ParameterError, match="mass must be positive"):
        rocket.with_values({"segment2.mass": -1.0})


@pytest.mark.parametrize("change, error, match", [
    (lambda s: s["bodies"].append(dict(s["bodies"][1])), DescriptionError, "two bodies"),
    (lambda s: s["bodies"][1].update(parent="nowhere"), DescriptionError, "not a body listed"),
    (lambda s: s["bodies"][0].update(parent="segment2"), DescriptionError, "is the root"),
    (lambda s: s["bodies"][1].pop("joint"), DescriptionError, "needs a parent and a joint"),
    (lambda s: s["bodies"][1].update(mass=0.0), ParameterError, r"bodies\[1\].mass"),
    (lambda s: s["bodies"][1].update(colour="red"), ParameterError, "unknown field"),
    (lambda s: s["bodies"][1]["joint"].update(stiffness=-1.0), ParameterError, ">= 0"),
    (lambda s: s["thrust"].update(body="segment7"), DescriptionError, "does not have"),
    (lambda s: s["thrusters"][0].update(direction=[1.0, 1.0]), ParameterError, "unit vector"),
    (lambda s: s["thrusters"][1].update(name="f1"), DescriptionError, "used twice"),
    (lambda s: s["sensors"].append({"name": "x", "slosh": "tank"}), DescriptionError,
     "slosh mass 'tank'"),
    (lambda s: s.update(slosh=[{"name": "t", "body": "segment1", "at": [0, 0], "mass": 1.0}]),
     ParameterError, "exactly one of 'stiffness'"),
    (lambda s: s["bodies"][2].update(joint={"at_parent": [0.0], "at_child": [0, 0],
                                            "stiffness": 1.0}), ParameterError, r"\[x, y\]"),
])
def test_bad_descriptions_are_named(change, error, match):
    spec = segmented_rocket(3).to_dict()
    change(spec)
    with pytest.raises(error, match=match):
        Multibody.from_dict(spec)


def test_thrust_across_hinged_panels_is_no_equilibrium():
    """Panels across the axis of a thrusting hub are loaded at their hinges: refused."""
    spec = hub_with_appendages().to_dict()
    spec["thrust"] = {"body": "hub", "at": [-1.0, 0.0], "force": 1e3}
    with pytest.raises(DescriptionError, match="not an equilibrium"):
        Multibody.from_dict(spec).numeric()


def test_file_errors(tmp_path):
    with pytest.raises(OptionError, match=r"\.toml or \.json"):
        Multibody.load(tmp_path / "model.yaml")
    with pytest.raises(ParameterError, match="cannot read"):
        Multibody.load(tmp_path / "missing.json")
    with pytest.raises(OptionError, match="JSON"):
        segmented_rocket(2).save(tmp_path / "model.toml")


def test_nonlinear_shapes_are_checked():
    plant = segmented_rocket(2).nonlinear()
    with pytest.raises(segrocket.ShapeError, match=r"q must have shape \(2,\)"):
        plant.accelerations(np.zeros(3), np.zeros(2), np.zeros(3))


def _elastic_eigenvalues(model):
    return np.linalg.eigvals(np.linalg.solve(model.M, model.K))


def test_critical_thrust_of_models_and_descriptions():
    """The same certified thrust from N, the numeric model and its description."""
    base = segrocket.critical_thrust(4)
    for source in (rocket_matrices(4), segmented_rocket(4), segrocket.derive(4).numeric()):
        assert segrocket.critical_thrust(source).thrust == base.thrust


def test_critical_thrust_with_a_spring_slosh_mass_is_certified_by_dense_eigenvalues():
    """A spring-mass slosh on segment 2: stable just below the certified thrust, unstable
    just above, checked on the full linear model with dense eigenvalues."""
    wet = rocket_with_slosh(4, tanks=[{"segment": 2, "mass": 3e3, "at": 0.0,
                                       "stiffness": 5e5}])
    crit = segrocket.critical_thrust(wet)
    below = _elastic_eigenvalues(wet.numeric({"T": crit.thrust * (1 - 1e-6)}))
    above = _elastic_eigenvalues(wet.numeric({"T": crit.thrust * (1 + 1e-6)}))
    assert np.all(np.abs(below.imag) <= 1e-9 * np.abs(below).max()) and below.real.min() > -1e-9
    assert np.abs(above.imag).max() > 0 or above.real.min() < 0
    assert crit.n_segments == 5


def test_critical_thrust_refuses_what_it_cannot_search():
    pendulum = rocket_with_slosh(3, tanks=[{"segment": 1, "mass": 1e3, "at": 0.0,
                                            "length": 1.0}])
    with pytest.raises(DescriptionError, match="'slosh1' have none"):
        segrocket.critical_thrust(pendulum)
    with pytest.raises(DescriptionError, match="needs a thrust"):
        segrocket.critical_thrust(hub_with_appendages())
    plain = segrocket.NumericRocket(*(np.asarray(getattr(rocket_matrices(2), x))
                                      for x in "MKBC"), ("theta", "phi1"),
                                    ("delta", "f1", "f2"), ("alpha1", "alpha2"))
    with pytest.raises(segrocket.ArgumentTypeError, match="description"):
        segrocket.critical_thrust(plain)


def test_tanks_given_by_geometry_are_sized_at_the_thrust_acceleration():
    """rocket_with_slosh sizes a tank with slosh_parameters at a = T / sum(m) and moves the
    sloshing mass out of its segment: the vehicle's mass is unchanged."""
    params = {"m": [6e4, 5e4, 3e4], "T": 2.0e6}
    wet = rocket_with_slosh(3, params, tanks=[
        {"segment": 2, "radius": 1.2, "fill_height": 3.0, "density": 820.0, "modes": 2,
         "bottom": -1.0, "kind": "spring", "name": "fuel"}])
    sized = segrocket.slosh_parameters(1.2, 3.0, 2.0e6 / 1.4e5, modes=2, density=820.0)
    assert [s.name for s in wet.slosh] == ["fuel1", "fuel2"]
    np.testing.assert_array_equal([s.mass for s in wet.slosh], sized.mass)
    np.testing.assert_array_equal([s.stiffness for s in wet.slosh], sized.stiffness)
    np.testing.assert_array_equal([s.at[0] for s in wet.slosh], -1.0 + sized.height)
    total = sum(b.mass for b in wet.bodies) + sum(s.mass for s in wet.slosh)
    assert total == pytest.approx(1.4e5, rel=1e-15)
    assert wet.bodies[1].mass == pytest.approx(5e4 - sized.mass.sum(), rel=1e-15)


@pytest.mark.parametrize("tank, match", [
    ({"segment": 1, "radius": 1.0, "fill_height": 1.0, "mass": 10.0, "length": 1.0},
     "not both or neither"),
    ({"segment": 1}, "not both or neither"),
    ({"segment": 4, "mass": 10.0, "length": 1.0}, "segment number 1..3"),
    ({"segment": 1, "mass": 6e4, "length": 1.0}, "not less than the mass"),
    ({"segment": 1, "mass": 10.0, "length": 1.0, "colour": "red"}, "unknown field"),
])
def test_bad_tanks_are_named(tank, match):
    with pytest.raises(ParameterError, match=match):
        rocket_with_slosh(3, tanks=[tank])


def test_dashpots_reach_the_closed_loop_and_the_exports():
    """The hub's hinge dashpots: the WBC loop's linear response equals the nonlinear plant's
    (which integrates M q'' + D q' + ... exactly) for a small step, and differs from the
    undamped loop's; the python-control export carries -M^-1 D."""
    spec = hub_with_appendages(segments=1, damping=50.0).to_dict()
    spec["bodies"][2]["mass"] *= 1.3          # unequal panels: the wheel sees every mode
    damped = Multibody.from_dict(spec)
    model = damped.numeric()
    assert model.D[1, 1] == 50.0
    r = 1e-4
    linear = segrocket.simulate(model, "wheel", "theta_hub", t_end=20.0)
    flown = segrocket.simulate(model, "wheel", "theta_hub", plant=damped.nonlinear(), r=r,
                               t_end=20.0)
    y_lin = np.interp(flown.t, linear.t, linear.y["theta_hub"])
    assert np.abs(flown.y["theta_hub"] / r - y_lin).max() < 1e-3
    for body in spec["bodies"][1:]:
        body["joint"]["damping"] = 0.0
    undamped = segrocket.simulate(Multibody.from_dict(spec).numeric(), "wheel", "theta_hub",
                                  t_end=20.0)
    y_und = np.interp(flown.t, undamped.t, undamped.y["theta_hub"])
    assert np.abs(y_und - y_lin).max() > 1e-2
    control = pytest.importorskip("control")
    sys = model.to_control()
    assert isinstance(sys, control.StateSpace)
    n = model.M.shape[0]
    _close(sys.A[n:, n:], -np.linalg.solve(model.M, model.D), 1e-12)


def test_built_from_its_classes_a_description_is_validated_too():
    from segrocket.model._multibody import Body, Joint
    root = Body("hub", 100.0, 10.0, 1.0)
    arm = Body("arm", 5.0, 1.0, 1.0, "hub", Joint((0.5, 0.0), (-0.5, 0.0), 10.0))
    model = Multibody((root, arm))
    assert model.numeric().coordinates == ("theta", "phi_arm")
    assert model.replace(name="two bodies").name == "two bodies"
    with pytest.raises(ParameterError, match="mass must be positive"):
        Multibody((root, Body("arm", -5.0, 1.0, 1.0, "hub", arm.joint)))
    with pytest.raises(segrocket.ArgumentTypeError, match="from_dict"):
        Multibody([{"name": "hub", "mass": 1.0, "inertia": 1.0, "length": 1.0}])
    with pytest.raises(segrocket.ArgumentTypeError, match="from_dict"):
        model.replace(slosh=[{"name": "s", "body": "hub", "at": [0, 0], "mass": 1.0,
                              "stiffness": 1.0}])
