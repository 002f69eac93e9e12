"""Extreme inputs at the model-building entry points: one validation pass.

By class rather than by example: magnitudes at the ends of the double range (every field of
a description, every beam input), sizes whose work would not fit in memory (refused before
any is done), numpy integer types where integers are asked, complex values where real ones
are. Every call either returns finite matrices or raises one SegrocketError naming the
argument; pytest runs with warnings as errors, so an overflow warning on the way fails too.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import segrocket as sr
from segrocket import OptionError, ParameterError, SegmentCountError, SegrocketError
from segrocket._validation import MAX_WORK_BYTES, check_work, integer

# --- the shared integer check and work bound ---------------------------------------------


@pytest.mark.parametrize("value", [3, np.int64(3), np.int32(3), np.uint8(3)])
def test_integer_accepts_python_and_numpy_integers(value):
    assert integer("n", value, low=1) == 3
    assert type(integer("n", value, low=1)) is int


@pytest.mark.parametrize("value, words", [
    (True, "bool"), (np.bool_(True), "bool"), (3.0, "int(3.0)"), (np.float64(3.0), "int("),
    ("3", "str"), (3 + 0j, "complex"), (None, "NoneType")])
def test_integer_refuses_what_is_not_an_integer_naming_its_type(value, words):
    with pytest.raises(OptionError, match=r"n must be an integer >= 1") as info:
        integer("n", value, low=1)
    assert words in str(info.value)


@pytest.mark.parametrize("value, low, high", [(0, 1, None), (11, 1, 10), (1, None, 0)])
def test_integer_refuses_out_of_range_naming_the_range(value, low, high):
    with pytest.raises(OptionError, match=rf"got {value}$"):
        integer("n", value, low=low, high=high)


def test_work_bound_names_the_call_and_the_estimate():
    check_work("small", MAX_WORK_BYTES)
    with pytest.raises(OptionError, match=r"big would need about 8 GiB of memory, more than "
                                          r"the 4 GiB a call may plan for; try less"):
        check_work("big", 2 * MAX_WORK_BYTES, hint="try less")
    with pytest.raises(OptionError):
        check_work("nan", float("nan"))


# --- sizes refused before the work starts ------------------------------------------------

@pytest.mark.parametrize("call", [
    lambda: sr.rocket_matrices(10**6),
    lambda: sr.rocket_matrices(2**62),
    lambda: sr.segmented_rocket(10**7),
    lambda: sr.rocket_with_slosh(10**7),
    lambda: sr.beam_parameters(10**9, length=30, mass=1e5, EI=1e9, thrust=1e6),
], ids=["rocket_matrices", "rocket_matrices-2**62", "segmented_rocket", "rocket_with_slosh",
        "beam_parameters"])
def test_huge_sizes_are_refused_as_segment_counts(call, monkeypatch):
    """No description is built and nothing is assembled: the estimate refuses first."""
    from segrocket.model import _engine, _presets

    def never(*args, **kwargs):
        raise AssertionError("the work was started")
    monkeypatch.setattr(_engine, "structure", never)
    monkeypatch.setattr(_presets, "Multibody", never)
    with pytest.raises(SegmentCountError, match=r"would need about .* of memory"):
        call()


def test_a_huge_description_is_refused_by_the_engine_not_by_memory():
    big = sr.segmented_rocket(7000)          # the description itself is small (3 kB a body)
    with pytest.raises(sr.DescriptionError, match=r"the linear model of 7000 coordinates "
                                                  r"would need about 5.84 GiB"):
        big.numeric()
    with pytest.raises(sr.DescriptionError, match=r"the nonlinear model of 7000"):
        big.nonlinear()


def test_a_broadcast_batch_too_large_is_refused_before_evaluation(vega):
    rocket = sr.derive(3)
    with pytest.raises(ParameterError, match=r"a batch of 1e\+10 parameter sets"):
        rocket.numeric_batch({"m": np.ones((10**5, 1)), "I": np.ones((1, 10**5))})


@pytest.mark.parametrize("call", [
    lambda: sr.rocket_matrices(np.int64(3)),
    lambda: sr.segmented_rocket(np.int32(3)).numeric(),
    lambda: sr.beam_parameters(np.int64(3), length=30, mass=1.5e5, EI=6e8, thrust=2.3e6),
    lambda: sr.hub_with_appendages(segments=np.int64(2)).numeric(),
    lambda: sr.slosh_parameters(1.0, 1.0, 10.0, modes=np.int64(2)),
], ids=["rocket_matrices", "segmented_rocket", "beam_parameters", "hub", "slosh"])
def test_numpy_integers_are_integers(call):
    call()


# --- magnitudes at the ends of the double range ------------------------------------------

def _two_bodies(**fields):
    body = {"name": "a", "mass": 1.0, "inertia": 1.0, "length": 1.0}
    child = {"name": "b", "mass": 1.0, "inertia": 1.0, "length": 1.0, "parent": "a",
             "joint": {"at_parent": [0.5, 0.0], "at_child": [-0.5, 0.0], "stiffness": 1.0,
                       "damping": 0.0}}
    spec = {"bodies": [body, child],
            "slosh": [{"name": "s", "body": "a", "at": [0.0, 0.0], "mass": 0.1,
                       "stiffness": 1.0}],
            "thrust": {"body": "a", "at": [-0.5, 0.0], "force": 1.0, "gimbal": True},
            "thrusters": [{"name": "f", "body": "b", "at": [0.5, 0.0]}],
            "sensors": [{"name": "alpha_a", "body": "a"}, {"name": "alpha_b", "body": "b"}]}
    for place, value in fields.items():
        where, key = place.rsplit(".", 1)
        node = spec
        for part in where.split("."):
            node = node[int(part)] if part.isdigit() else node[part]
        node[key] = value
    return sr.Multibody.from_dict(spec)


_FIELDS = ["bodies.0.mass", "bodies.0.inertia", "bodies.0.length", "bodies.1.mass",
           "bodies.1.joint.stiffness", "bodies.1.joint.damping", "slosh.0.mass",
           "slosh.0.stiffness", "thrust.force"]
_MAGNITUDES = st.floats(min_value=-320.0, max_value=308.0).map(lambda e: float(10.0 ** e))


def test_the_base_description_builds_finite_matrices():
    numeric = _two_bodies().numeric()
    assert numeric.M.shape == (3, 3) and np.isfinite(numeric.K).all()


@settings(max_examples=60, deadline=None)
@given(place=st.sampled_from(_FIELDS), value=_MAGNITUDES)
def test_a_description_at_any_magnitude_gives_finite_matrices_or_a_parameter_error(place,
                                                                                   value):
    """Every field from 1e-320 to 1e308: the numeric model's matrices are finite and its mass
    matrix's diagonal positive, or the call raises a SegrocketError (the range check names
    the description's extreme values); never a warning, an inf or a NaN."""
    if place == "bodies.0.length":      # the points are placed on the body: scale them too
        return
    model = _two_bodies(**{place: value})
    try:
        numeric = model.numeric()
    except (ParameterError, sr.DescriptionError):
        # out of range, or a mass matrix singular in doubles (an inertia below the rounding
        # of m h^2): the message says which
        with pytest.raises((ParameterError, sr.DescriptionError),
                           match=r"double range|not positive definite"):
            model.numeric()
        return
    for name in ("M", "K", "B", "C", "D"):
        assert np.isfinite(getattr(numeric, name)).all(), name
    assert (np.diag(numeric.M) > 0).all()


_LONG = {"bodies.1.joint.at_parent": [0.5e10, 0.0], "bodies.1.joint.at_child": [-0.5e10, 0.0]}


@pytest.mark.parametrize("fields, words", [
    ({"bodies.0.mass": 1e300, "bodies.1.mass": 1e300, **_LONG},
     r"overflow the double range: M\[.*for bodies\[0\]\.mass = 1e\+300"),
    ({"thrust.force": 1e308, **_LONG},
     r"overflow the double range: K\[.*for thrust\.force = 1e\+308"),
], ids=["M", "K"])
def test_the_range_check_names_the_extreme_field(fields, words):
    """Masses of 1e300 kg 1e10 m apart (m l^2 = 1e320), or a thrust of 1e308 N on a lever of
    1e10 m: the matrices leave the range, and the message names the largest value."""
    with pytest.raises(ParameterError, match=words):
        _two_bodies(**fields).numeric()


def test_rocket_matrices_report_overflow_as_derive_does():
    """h = 1e200: m h^2 is above the double range in both routes."""
    with pytest.raises(ParameterError, match=r"overflow the double range: M\[0, 0\]"):
        sr.rocket_matrices(3, {"h": 1e200})
    with pytest.raises(ParameterError, match=r"overflow the double range"):
        sr.derive(3).numeric({"h": 1e200})


def test_representable_matrices_do_not_overflow_on_the_way():
    """m = I = 1e300: M ~ 3e302 is representable, and the engine's sums of moments (m h)^2
    / m_total are formed without leaving the range: it equals the symbolic route."""
    params = {"m": 1e300, "I": 1e300}
    engine, symbolic = sr.rocket_matrices(3, params), sr.derive(3).numeric(params)
    for name in ("M", "K", "B"):
        a, b = getattr(engine, name), getattr(symbolic, name)
        assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max(), name


def test_an_inertia_below_the_rounding_of_m_h2_is_a_singular_mass_matrix():
    """m = 1e300, I = 5e5 (Table 1): M's smallest eigenvalue (~I) is below its rounding
    (eps * 3e302): refused as not positive definite rather than returned."""
    with pytest.raises(sr.DescriptionError, match="not positive definite"):
        sr.rocket_matrices(3, {"m": 1e300})


@pytest.mark.parametrize("kwargs, words", [
    ({"length": 1e-320}, r"I = 0\.0 is outside the double range.*length = 1e-320"),
    ({"mass": 1e308}, r"is outside the double range.*mass = 1e\+308"),
    ({"mass": sr.piecewise([0.0, 15.0, 30.0], [1e308, 1e308, 1e308])},
     r"m\[0\] = (nan|inf) is outside the double range.*mass = Profile"),
])
def test_beam_parameters_outside_the_double_range(kwargs, words):
    args = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6, **kwargs}
    with pytest.raises(ParameterError, match=words):
        sr.beam_parameters(3, **args)


def test_beam_parameters_at_large_but_representable_values_are_exact():
    """EI = 1e308 with N = 3 (h = 10 m): k = EI / h = 1e307 is representable."""
    assert sr.beam_parameters(3, length=30.0, mass=1e3, EI=1e308, thrust=1e6)["k"] == 1e307


# --- complex values where real ones are asked --------------------------------------------

@pytest.mark.parametrize("call, words", [
    (lambda: sr.piecewise([0, 1, 2], [1, 2 + 1j, 3]), r"the complex values\[1\] = \(2\+1j\)"),
    (lambda: sr.piecewise([0, 1j, 2], [1, 2, 3]), r"stations must be .*complex"),
    (lambda: sr.beam_parameters(3, length=30, mass=1e3, EI=6e8 + 1j, thrust=1e6),
     r"EI must be a real number, got \(600000000\+1j\)"),
    (lambda: sr.beam_parameters(3, length=30, mass=lambda s: 1e3 + 0j * s, EI=6e8,
                                thrust=1e6), r"mass"),
    (lambda: sr.slosh_parameters(1 + 1j, 1.0, 10.0), r"radius must be a real number"),
    (lambda: _two_bodies(**{"bodies.0.mass": 1 + 1j}), r"bodies\[0\]\.mass must be a real"),
    (lambda: sr.rocket_matrices(3, {"m": 1 + 1j}), r"'m'"),
], ids=["piecewise-values", "piecewise-stations", "beam-EI", "beam-callable", "slosh",
        "multibody", "rocket_matrices"])
def test_complex_input_is_refused_not_truncated(call, words):
    with pytest.raises(ParameterError, match=words):
        call()


# --- the overflow range of the inverse eigenvalue problem --------------------------------

@pytest.mark.parametrize("eigenvalues, weights", [
    ([1.0, 2.0**1023], [0.5, 0.5]),
    ([1e307, 1.7e308], [1e308, 1e308]),
    ([1.0, 2.0, 3.0], [1e308, 1e308, 1.7e308]),
])
def test_jacobi_from_spectrum_up_to_the_largest_double(eigenvalues, weights):
    """Data up to 1.7e308 (the power-of-two scaling stops at 2**1023): J's eigenvalues are
    the data within the stated backward-error bound 8 n eps ||J|| (checked here by LAPACK on
    J scaled by 2**-1023)."""
    d, e = sr.jacobi_from_spectrum(eigenvalues, weights)
    scale = 2.0**-1023
    J = np.diag(d * scale) + np.diag(e * scale, 1) + np.diag(e * scale, -1)
    found = np.linalg.eigvalsh(J)
    bound = 8 * len(d) * np.finfo(float).eps * np.abs(J).sum(axis=1).max()
    assert np.all(np.abs(found - np.asarray(eigenvalues) * scale) <= bound)


# --- messages that name the real cause ---------------------------------------------------

def test_optimise_blend_reports_the_limit_no_blend_meets(vega):
    """(delta, alpha1) satisfies Eq. 30/31 but overshoots: the TuningError names the limit,
    not the sign condition."""
    with pytest.raises(sr.TuningError, match=r"overshoots at most max_overshoot = 0 %"):
        sr.optimise_blend(vega, inputs=["delta"], outputs=["alpha1"], max_overshoot=0,
                          maxiter=1, popsize=1, seed=np.int64(0))


# --- grids of the map functions are bounded before they start ----------------------------

@pytest.mark.parametrize("call, words", [
    (lambda v: sr.stability_map(3, n_thrusts=10**9), r"n_thrusts must be an integer in 2"),
    (lambda v: sr.stability_map(3, thrusts=np.zeros(100_001)), r"at most 100000 values"),
    (lambda v: sr.blend_map(v, ["delta", "f3"], n_angles=10**9), r"n_angles must be an int"),
], ids=["stability_map-n", "stability_map-thrusts", "blend_map"])
def test_grids_are_bounded(vega, call, words):
    with pytest.raises(SegrocketError, match=words):
        call(vega)


def test_grids_take_numpy_integers(vega):
    assert sr.stability_map(3, n_thrusts=np.int64(5)).thrusts.size >= 5
    assert sr.blend_map(vega, ["delta", "f3"], n_angles=np.int64(5)).angles.size == 5


@pytest.mark.parametrize("delay", [5e-324, 1e-310])
def test_close_loop_refuses_a_subnormal_delay_as_simulate_does(vega, delay):
    """One check of the delay (the Padé coefficients ~ 1/delay^2 leave the range), at the
    loop's entry point: no ZeroDivisionError from the assembly."""
    chain = sr.rocket_chain(vega, "delta", "alpha1")
    with pytest.raises(sr.TuningError, match=r"sensor_delay = .* is below 1e-300 s"):
        sr.close_loop(sr.rocket_plant(vega, chain), sr.wbc(chain), sensor_delay=delay)


def test_pade_sections_take_numpy_integers(vega):
    chain = sr.rocket_chain(vega, "delta", "alpha1")
    loop = sr.close_loop(sr.rocket_plant(vega, chain), sr.wbc(chain), sensor_delay=1e-3,
                         pade_sections=np.int64(3))
    assert loop.delay_margin() > 0
