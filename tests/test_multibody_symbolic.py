"""Kane's method on a Multibody description (segrocket.derive(model)): the paper's Eq. 32 and
33 exactly, the numeric engine on the segmented rocket and on random trees, linear and
nonlinear, the linearisation by a second route, and the errors."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from segrocket import (
    ArgumentTypeError,
    DescriptionError,
    Multibody,
    OptionError,
    ParameterError,
    ShapeError,
    SymbolicMultibody,
    derive,
    hub_with_appendages,
    rocket_with_slosh,
    segmented_rocket,
)


def _close(a, b, rtol):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    if b.size:
        scale = max(float(np.abs(b).max()), 1e-300)
        assert float(np.abs(a - b).max()) <= rtol * scale


def _paper_mapping(n, m, I, h, k, T):
    """The fields of segmented_rocket(n) mapped onto the paper's m, I, h, k, T (Table 1)."""
    mapping = {"T": T, "x_T": -h / 2}
    for i in range(1, n + 1):
        mapping.update({f"m_segment{i}": m, f"I_segment{i}": I, f"h_segment{i}": h,
                        f"x_f{i}": h / 2})
    for j in range(1, n):
        mapping.update({f"k_phi{j}": k, f"xp_phi{j}": h / 2, f"xc_phi{j}": -h / 2})
    return mapping


@pytest.fixture(scope="module")
def paper_rocket(paper_symbols):
    return derive(segmented_rocket(3), exact=True, symbols=_paper_mapping(3, *paper_symbols))


@pytest.fixture(scope="module")
def printed(paper_symbols):
    from segrocket.app._paper_data import eq32
    return eq32(*paper_symbols)


@pytest.mark.parametrize("name", ["M", "K", "B", "C"])
def test_eq32_eq33_from_the_description_exactly(paper_rocket, printed, name):
    """Eq. 32, 33 of the paper: M, K, B and C of derive(segmented_rocket(3)) with the fields
    mapped onto m, I, h, k, T equal the printed matrices exactly (no dashpots: D = 0)."""
    A = getattr(paper_rocket, name)
    assert A.shape == printed[name].shape
    assert (A - printed[name]).applyfunc(sp.simplify).is_zero_matrix
    assert paper_rocket.D.is_zero_matrix


def test_paper_rocket_parameters_are_the_table1_values(paper_rocket, paper_symbols):
    """The symbols take their values from the fields mapped to them alone (Table 1)."""
    m, I, h, k, T = paper_symbols
    assert dict(paper_rocket.parameters) == {m: 5e4, I: 5e5, h: 10.0, k: 6e7, T: 2.3e6}
    assert paper_rocket.coordinates == ("theta", "phi1", "phi2")
    assert paper_rocket.inputs == ("delta", "f1", "f2", "f3")


def _per_segment(n, seed):
    rng = np.random.default_rng(seed)
    return {"m": list(rng.uniform(1e4, 6e4, n)), "I": list(rng.uniform(1e5, 9e5, n)),
            "h": list(rng.uniform(4.0, 16.0, n)), "k": list(rng.uniform(2e7, 9e7, n - 1)),
            "T": 1.7e6, "s": list(rng.uniform(0.0, 1.0, n))}


def _same_model(symbolic, engine, rtol):
    for name in "MDKBC":
        _close(getattr(symbolic, name), getattr(engine, name), rtol)
    assert (symbolic.coordinates, symbolic.inputs, symbolic.outputs) == \
        (engine.coordinates, engine.inputs, engine.outputs)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("uniform", [True, False])
def test_segmented_rocket_numeric_equals_the_engine(n, uniform):
    """derive(segmented_rocket(N, params), exact=True).numeric() equals the engine's model
    (segmented_rocket(N, params).numeric()) to 1e-12, N = 2..5, Table 1 and per-segment."""
    params = None if uniform else _per_segment(n, n)
    model = segmented_rocket(n, params)
    symbolic = derive(model, exact=True).numeric()
    engine = model.numeric()
    _same_model(symbolic, engine, 1e-12)
    assert symbolic.params == engine.params
    assert symbolic.description == model


def test_symbols_numeric_at_other_values_equals_the_engine():
    """With every field a symbol, numeric(params) rebuilds the description at the new values
    and equals the engine there (1e-12); the other fields keep their numbers."""
    model = rocket_with_slosh(2, tanks=[{"segment": 1, "mass": 4e3, "at": 1.5, "length": 1.1,
                                          "damping": 30.0}])
    rocket = derive(model)
    assert all(isinstance(s, sp.Symbol) for s in rocket.parameters)
    new = {"T": 1.1e6, "k_phi1": 4.5e7, "m_slosh1": 6e3, "L_slosh1": 0.7, "xp_phi1": 4.0}
    symbolic = rocket.numeric(new)
    spec = model.to_dict()
    spec["bodies"][1]["joint"]["at_parent"][0] = 4.0
    spec["bodies"][1]["joint"]["stiffness"] = 4.5e7
    spec["slosh"][0].update(mass=6e3, length=0.7)
    spec["thrust"]["force"] = 1.1e6
    engine = Multibody.from_dict(spec).numeric()
    _same_model(symbolic, engine, 1e-12)
    assert symbolic.description == Multibody.from_dict(spec)


def test_hub_rest_angles_are_exact_and_equal_the_engine():
    """Right-angle rest angles (pi/2 as a float) become exact multiples of pi: the panels'
    cosines vanish exactly; the model equals the engine's to 1e-12."""
    sat = hub_with_appendages(segments=2, damping=5.0)
    rocket = derive(sat, exact=True)
    assert rocket.fields["beta_phi_left1"] == sp.pi / 2
    assert all(not A.free_symbols for A in (rocket.M, rocket.K, rocket.B))
    _same_model(rocket.numeric(), sat.numeric(), 1e-12)


def test_linear_model_is_the_jacobian_of_the_nonlinear_equations():
    """Second route for the linearisation: sympy's Jacobians of the nonlinear forcing and
    mass matrix at rest equal the first-order jets, exactly (a rigid rocket with a spring-mass
    and a pendulum)."""
    model = rocket_with_slosh(1, tanks=[{"segment": 1, "mass": 3e3, "at": -1.0,
                                          "stiffness": 2e5, "damping": 40.0},
                                         {"segment": 1, "mass": 2e3, "at": 0.5, "length": 0.8,
                                          "damping": 7.0}])
    rocket = derive(model, exact=True)
    q = list(rocket.coordinate_symbols)
    qd = [x.diff() for x in q]
    r = list(rocket.input_symbols)
    rest = {**dict.fromkeys(qd, 0), **dict.fromkeys(r, 0)}
    F = rocket.forcing
    at_rest = dict.fromkeys(q, 0)
    K = -F.xreplace(rest).jacobian(q).xreplace(at_rest)
    D = -F.jacobian(qd).xreplace(rest).xreplace(at_rest)
    B = F.xreplace(dict.fromkeys(qd, 0)).jacobian(r).xreplace(rest).xreplace(at_rest)
    M = rocket.mass_matrix.xreplace(at_rest)
    for mine, theirs in ((rocket.M, M), (rocket.K, K), (rocket.D, D), (rocket.B, B)):
        assert (mine - theirs).applyfunc(sp.expand).is_zero_matrix
    assert F.xreplace(rest).xreplace(at_rest).is_zero_matrix   # rest is an equilibrium


# -- random descriptions ------------------------------------------------------------------

_REAL = {"allow_nan": False, "allow_infinity": False}


@st.composite
def descriptions(draw, max_bodies=6):
    """Trees of 2..max_bodies bodies (random parents, hinges, rest angles, masses, inertias,
    springs, dashpots) with spring and pendulum slosh masses, thrusters and torques; a straight one
    (every hinge and slosh mass on the root's axis, rest angles 0) may have a thrust."""
    straight = draw(st.booleans())
    coord = st.floats(-3.0, 3.0, **_REAL)
    nb = draw(st.integers(2, max_bodies))
    bodies = [{"name": "b0", "mass": draw(st.floats(50.0, 5e3)),
               "inertia": draw(st.floats(10.0, 5e3)), "length": 2.0}]
    for i in range(1, nb):
        joint = {"at_parent": [draw(coord), 0.0 if straight else draw(coord)],
                 "at_child": [draw(coord), 0.0 if straight else draw(coord)],
                 "stiffness": draw(st.floats(0.0, 1e5)), "damping": draw(st.floats(0.0, 50.0)),
                 "angle": 0.0 if straight else draw(st.floats(-math.pi, math.pi)),
                 "name": f"q{i}"}
        bodies.append({"name": f"b{i}", "mass": draw(st.floats(5.0, 2e3)),
                       "inertia": draw(st.floats(1.0, 2e3)), "length": 1.0,
                       "parent": f"b{draw(st.integers(0, i - 1))}", "joint": joint})
    body = st.integers(0, nb - 1).map(lambda i: f"b{i}")
    slosh = []
    for k in range(draw(st.integers(0, 2))):
        entry = {"name": f"s{k}", "body": draw(body), "mass": draw(st.floats(1.0, 300.0)),
                 "at": [draw(coord), 0.0 if straight else draw(coord)],
                 "damping": draw(st.floats(0.0, 20.0))}
        if draw(st.booleans()):
            entry["stiffness"] = draw(st.floats(1.0, 1e4))
        else:
            entry["length"] = draw(st.floats(0.1, 2.0))
        slosh.append(entry)
    thrusters = []
    for k in range(draw(st.integers(0, 2))):
        angle = draw(st.floats(-math.pi, math.pi))
        thrusters.append({"name": f"f{k}", "body": draw(body), "at": [draw(coord), draw(coord)],
                          "direction": [math.cos(angle), math.sin(angle)]})
    torques = []
    for k in range(draw(st.integers(0, 2))):
        b = draw(st.integers(0, nb - 1))
        torques.append({"name": f"w{k}", "body": f"b{b}",
                        "reaction": b > 0 and draw(st.booleans())})
    spec = {"bodies": bodies, "slosh": slosh, "thrusters": thrusters, "torques": torques}
    if straight and draw(st.booleans()):
        spec["thrust"] = {"body": "b0", "at": [draw(st.floats(-2.0, 0.0)), 0.0],
                          "force": draw(st.floats(0.0, 2e4)), "gimbal": draw(st.booleans())}
    sensors = [{"name": f"y_{b['name']}", "body": b["name"]} for b in bodies]
    sensors += [{"name": f"y_{s['name']}", "slosh": s["name"]} for s in slosh]
    spec["sensors"] = sensors
    return Multibody.from_dict(spec)


def _check_random(model, seed):
    rocket = derive(model, exact=True)
    _same_model(rocket.numeric(), model.numeric(), 1e-10)
    rng = np.random.default_rng(seed)
    n, nu = len(rocket.coordinates), len(rocket.inputs)
    q, qd, u = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.8, 0.8, n), rng.uniform(-1, 1, nu)
    mine = rocket.accelerations(q, qd, u)
    engine = model.nonlinear().accelerations(q, qd, u)
    assert np.abs(mine - engine).max() <= 1e-10 * max(np.abs(engine).max(), 1.0)


_SETTINGS = {"deadline": None, "derandomize": True, "database": None,
             "suppress_health_check": [HealthCheck.too_slow]}


@settings(max_examples=2, **_SETTINGS)
@given(model=descriptions(max_bodies=4), seed=st.integers(0, 2**31))
def test_random_descriptions_equal_the_engine(model, seed):
    """Random trees of 2..4 bodies (2..6 in the slow run): symbolic M, D, K, B, C equal the
    engine's to 1e-10 (relative), and the nonlinear symbolic equations at a random state give
    the engine's accelerations."""
    _check_random(model, seed)


@pytest.mark.slow
@settings(max_examples=8, **_SETTINGS)
@given(model=descriptions(), seed=st.integers(0, 2**31))
def test_random_descriptions_equal_the_engine_many(model, seed):
    """The same as test_random_descriptions_equal_the_engine on many more trees, of 2..6
    bodies."""
    _check_random(model, seed)


def test_nonlinear_rocket_equals_the_engine_with_symbols():
    """With symbols, the nonlinear equations at a state and at other parameter values equal
    the engine's accelerations (the 3-segment rocket, 1e-10)."""
    model = segmented_rocket(3)
    rocket = derive(model, exact=True, symbols={"T": "T", "k_phi2": "k"})
    q, qd, u = [0.3, -0.2, 0.25], [0.4, 0.1, -0.3], [0.02, 100.0, -50.0, 20.0]
    engine = model.with_values({"T": 1e6, "phi2.stiffness": 3e7}).nonlinear()
    mine = rocket.accelerations(q, qd, u, {"T": 1e6, "k": 3e7})
    engine = engine.accelerations(q, qd, u)
    assert np.abs(mine - engine).max() <= 1e-10 * np.abs(engine).max()


# -- errors ---------------------------------------------------------------------------------

def test_errors_name_the_argument():
    model = segmented_rocket(2)
    with pytest.raises(ParameterError, match="'m_segment9'"):
        derive(model, symbols={"m_segment9": 1})
    with pytest.raises(ParameterError, match="different values"):
        derive(segmented_rocket(2, {"m": [1e4, 2e4]}), symbols={"m_segment1": "m",
                                                                 "m_segment2": "m"})
    with pytest.raises(ParameterError, match="the description has"):
        derive(model, symbols={"c_phi1": 3})
    h = sp.Symbol("h")
    with pytest.raises(ParameterError, match="gets no value"):
        derive(model, symbols={"xp_phi1": h / 2})
    with pytest.raises(ArgumentTypeError, match="symbols"):
        derive(model, symbols=[("T", 1)])
    with pytest.raises(ArgumentTypeError, match="exact"):
        derive(model, exact="yes")
    with pytest.raises(OptionError, match="uniform"):
        derive(model, uniform=False)
    with pytest.raises(OptionError, match="symbols and exact"):
        derive(2, exact=True)
    rocket = derive(model, exact=True, symbols={"T": "T"})
    with pytest.raises(ParameterError, match="'k'"):
        rocket.numeric({"k": 1.0})
    with pytest.raises(ParameterError, match="T"):
        rocket.numeric({"T": "big"})
    with pytest.raises(ShapeError, match="q must have shape"):
        rocket.accelerations([0.0], [0.0, 0.0], [0.0, 0.0, 0.0])


def test_thrust_off_the_mass_centre_is_no_equilibrium():
    """As for the engine: a thrusting vehicle whose thrust line misses the mass centre has no
    rest, and derive says so (DescriptionError)."""
    spec = segmented_rocket(2).to_dict()
    spec["thrust"]["at"] = [-5.0, 1.0]
    model = Multibody.from_dict(spec)
    with pytest.raises(DescriptionError, match="not an equilibrium"):
        model.numeric()
    with pytest.raises(DescriptionError, match="not an equilibrium"):
        derive(model, exact=True)


def test_display_and_plain_data():
    rocket = derive(segmented_rocket(2), exact=True, symbols={"T": "T"})
    assert isinstance(rocket, SymbolicMultibody)
    assert repr(rocket).startswith("SymbolicMultibody('2-segment rocket'")
    assert "<table>" in rocket._repr_html_()
    data = rocket.to_dict()
    assert data["parameters"] == {"T": 2.3e6}
    (T,) = rocket.parameters
    assert sp.sympify(data["K"][1][1], locals={"T": T}) == rocket.K[1, 1]
