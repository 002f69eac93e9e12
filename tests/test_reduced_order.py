"""Reduced-order design and truth-model evaluation: chains on some of the modes, signals
named by station, and a design flown on another model of the same vehicle."""

import numpy as np
import pytest

from segrocket import (
    NameLookupError,
    ParameterError,
    ShapeError,
    SignConditionError,
    TuningError,
    beam_parameters,
    close_loop,
    derive,
    equivalent_chain,
    hub_with_appendages,
    modal_form,
    rocket_chain,
    rocket_matrices,
    rocket_plant,
    segmented_rocket,
    simulate,
    step_response,
    wbc,
)

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}


def beam(n, **extra):
    """The 30 m vehicle of the launcher study as n rigid segments."""
    return rocket_matrices(n, {**beam_parameters(n, **BEAM), **extra})


@pytest.fixture(scope="module")
def vega():
    return derive(3).numeric()


# -- chains on a reduced model ----------------------------------------------------------

@pytest.mark.parametrize("modes", [1, 2, 4])
def test_reduced_chain_is_the_chain_of_the_kept_modal_data(modes):
    """The chain on the rigid mode and the first `modes` elastic modes equals
    equivalent_chain of those modes' eigenvalues and b_i c_i taken from the modal form."""
    rocket = beam(10)
    modal = modal_form(rocket)
    chain = rocket_chain(rocket, "delta", "alpha1", modes=modes)
    keep = slice(0, modes + 1)
    b = modal.b[:, rocket.input_index("delta")]
    c = modal.c[rocket.output_index("alpha1")]
    ref = equivalent_chain(modal.eigenvalues[keep], b[keep], c[keep], allow_sign_flip=True)
    assert chain.n == modes + 1
    np.testing.assert_allclose(chain.masses, ref.masses, rtol=1e-12)
    np.testing.assert_allclose(chain.springs, ref.springs, rtol=1e-12)
    assert chain.sign == ref.sign


def test_reduced_chain_positions_see_only_the_kept_modes():
    """x = P q: a kept mode shape maps to its column of the chain's modal P (Eq. 29); a
    dropped mode maps to 0 (within rounding)."""
    rocket = beam(10)
    modal = modal_form(rocket)
    chain = rocket_chain(rocket, "delta", "alpha1", modes=3)
    V = modal.modes
    for i in range(4):
        np.testing.assert_allclose(chain.P @ V[:, i], chain.P_modal[:, i], atol=1e-12 *
                                   np.abs(chain.P_modal).max())
    for i in range(4, 10):
        assert np.abs(chain.P @ V[:, i]).max() <= 1e-10 * np.abs(chain.P_modal).max()
    assert chain.P.shape == (4, 10) and chain.modes.shape == (10, 4)


def test_max_frequency_keeps_the_modes_below_it():
    rocket = beam(10)
    omega = np.sqrt(modal_form(rocket).eigenvalues)
    by_count = rocket_chain(rocket, "delta", "alpha1", modes=3)
    by_frequency = rocket_chain(rocket, "delta", "alpha1",
                                max_frequency=0.5 * (omega[3] + omega[4]))
    np.testing.assert_array_equal(by_count.masses, by_frequency.masses)


def test_reduced_chain_of_modal_data_equals_the_rocket_route(vega):
    modal = modal_form(vega)
    a = rocket_chain(modal, "delta", "alpha1", modes=1)
    b = rocket_chain(vega, "delta", "alpha1", modes=1)
    assert a.P.shape == (2, 3) and a.P_modal.shape == (2, 2)
    np.testing.assert_array_equal(a.P, b.P)


def test_reduced_chain_arguments_are_checked(vega):
    with pytest.raises(ParameterError, match="modes must be"):
        rocket_chain(vega, "delta", "alpha1", modes=0)
    with pytest.raises(ParameterError, match="the model has 2"):
        rocket_chain(vega, "delta", "alpha1", modes=3)
    with pytest.raises(ParameterError, match="not both"):
        rocket_chain(vega, "delta", "alpha1", modes=1, max_frequency=10.0)
    with pytest.raises(ParameterError, match="below the first elastic mode"):
        rocket_chain(vega, "delta", "alpha1", max_frequency=1.0)
    with pytest.raises(ParameterError, match="max_frequency must be positive"):
        rocket_chain(vega, "delta", "alpha1", max_frequency=-1.0)


def test_reduction_lets_a_pair_with_unresolvable_high_modes_design():
    """A pair whose full chain fails the sign condition on its high modes still has the
    chain of its low modes: b_i c_i of (delta, alpha2) of the Vega rocket changes sign at
    mode 3 only."""
    vega = derive(3).numeric()
    with pytest.raises(SignConditionError, match=r"negative for mode\(s\) 3 "):
        rocket_chain(vega, "delta", "alpha2")
    assert rocket_chain(vega, "delta", "alpha2", modes=1).n == 2


# -- station names ----------------------------------------------------------------------

def test_station_names_read_the_segment_that_holds_the_station():
    """On 3 m segments: 4.5 m is in segment 2; a joint (3 m) belongs to the segment below;
    the base and the top end are the end segments."""
    rocket = beam(10)
    modal = modal_form(rocket)
    for text, name in [("alpha@4.5", "alpha2"), ("alpha@3", "alpha1"), ("alpha@0", "alpha1"),
                       ("alpha@30", "alpha10"), ("alpha @ 29.99", "alpha10")]:
        _, _, v = modal.blends("delta", text)
        assert v.label == name, text
    _, w, _ = modal.blends("f@10", "alpha1")   # thrusters at the segment tops 3, 6, 9, 12..
    assert w.label == "f3" and w.stations["f3"] == 10.0


def test_station_blends_keep_their_stations():
    modal = modal_form(beam(10))
    _, _, v = modal.blends("delta", "alpha@1=0.5,alpha@2=0.5,alpha@20=1")
    assert dict(v.weights) == {"alpha1": 0.5, "alpha7": 0.5}
    assert v.stations["alpha1"] == 1.5 and v.stations["alpha7"] == 20.0


@pytest.mark.parametrize("text, match", [
    ("alpha@31", "from 0 to the vehicle's length 30 m"),
    ("alpha@-1", "from 0 to"),
    ("alpha@x", "reads <stem>@<station"),
    ("beta@3", "the output stems with stations are alpha"),
])
def test_bad_station_names_are_refused(text, match):
    modal = modal_form(beam(4))
    with pytest.raises(NameLookupError, match=match):
        modal.blends("delta", text)


def test_station_names_need_a_stack():
    """A hub with appendages is a tree, not a stack: it has no stations."""
    model = hub_with_appendages().numeric()
    with pytest.raises(NameLookupError, match="need a model with stations"):
        rocket_chain(model, model.inputs[0], "alpha@1")


# -- a design flown on another model ----------------------------------------------------

def test_a_design_moves_by_station_to_a_finer_model(vega):
    """The 3-segment (10 m) pair (-f3, alpha3) on a 6-segment (5 m) model: alpha3's
    station (25 m, its midpoint) is in segment 5, thruster f3 (top, 30 m) is f6."""
    fine = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6})
    chain = rocket_chain(vega, "-f3", "alpha3")
    plant = rocket_plant(fine, chain)
    np.testing.assert_array_equal(plant.c, fine.C[4])
    np.testing.assert_array_equal(plant.b, chain.sign * fine.B[:, fine.input_index("f6")])
    assert plant.names == fine.outputs  # no chain positions on another model


def test_the_own_model_is_unchanged_by_the_move(vega):
    chain = rocket_chain(vega, "delta", "alpha1")
    plant = rocket_plant(vega, chain)
    np.testing.assert_array_equal(plant.c, vega.C[0])
    np.testing.assert_array_equal(plant.b, vega.B[:, 0])
    assert plant.names[-3:] == ("x1", "x2", "x3")


def test_another_vehicle_is_refused(vega):
    longer = rocket_matrices(3, {"m": 5e4, "I": 5e5, "h": 11.0, "k": 6e7, "T": 2.3e6})
    with pytest.raises(ShapeError, match="30 m vehicle and the rocket is 33 m"):
        rocket_plant(longer, rocket_chain(vega, "delta", "alpha1"))


def test_a_model_without_stations_needs_the_same_coordinates(vega):
    tree = hub_with_appendages().numeric()
    chain = rocket_chain(vega, "delta", "alpha1")
    with pytest.raises(ShapeError, match="stations of its signals"):
        rocket_plant(tree, chain)


def test_truth_model_on_the_design_model_equals_the_design_loop():
    """simulate(..., plant=rocket) and the default (the design model itself) agree."""
    rocket = beam(6, zeta=0.01)
    a = simulate(rocket, "delta", "alpha1")
    b = simulate(rocket, "delta", "alpha1", plant=rocket)
    assert a.settling_time == b.settling_time


def test_limits_are_refused_on_a_linear_truth_model():
    with pytest.raises(TuningError, match="linear truth model"):
        simulate(beam(4), "delta", "alpha1", plant=beam(8), saturation={"delta": 0.1})


def test_design_converges_on_the_finer_truth_model():
    """The full N = 10 chain's WBC flown on a damped N = 40 model: stable, and its
    slowest attitude settles within 2 % of the design model's (the vehicle's settling
    time converges in N)."""
    design = beam(10)
    chain = rocket_chain(design, "delta", "alpha1")
    controller = wbc(chain)
    own = step_response(close_loop(rocket_plant(design, chain), controller))
    truth = beam(40, zeta=0.005)
    flown = step_response(close_loop(rocket_plant(truth, chain), controller))
    assert flown.stable
    slow_own = max(own.settling_time[k] for k in design.outputs)
    slow_truth = max(flown.settling_time[k] for k in truth.outputs)
    assert abs(slow_truth / slow_own - 1) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("modes", [None, 4])
def test_ten_segment_design_on_the_damped_eighty_segment_model(modes):
    """Issue acceptance: the N = 10 design (every mode, or rigid + 4 modes) closed around
    the damped N = 80 model (zeta = 0.005) is stable and its slowest attitude settles
    within 10 % of the design model's (the design model damped alike)."""
    design = beam(10, zeta=0.005)
    own = simulate(design, "delta", "alpha1", modes=modes)
    truth = beam(80, zeta=0.005)
    flown = simulate(design, "delta", "alpha1", modes=modes, plant=truth)
    assert flown.stable
    slow_own = max(own.settling_time[k] for k in design.outputs)
    slow_truth = max(flown.settling_time[k] for k in truth.outputs)
    assert abs(slow_truth / slow_own - 1) < 0.10


@pytest.mark.slow
def test_design_flown_on_the_nonlinear_model_of_a_finer_vehicle():
    """The 3-segment design on the nonlinear 6-segment description of the same vehicle: for
    a 1e-3 rad step the nonlinear response equals the linear truth model's to 1e-6 of the
    step (the nonlinear terms are second order in the attitudes), and the gimbal history is
    named by the plant's input."""
    design = segmented_rocket(3)
    fine = segmented_rocket(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8})
    r = 1e-3
    nonlinear = simulate(design.numeric(), "delta", "alpha1", plant=fine.nonlinear(),
                         t_end=3.0, r=r)
    assert nonlinear.plant == "nonlinear" and set(nonlinear.y) == set(fine.numeric().outputs)
    assert "delta" in nonlinear.actuators
    chain = rocket_chain(design.numeric(), "delta", "alpha1")
    flown = step_response(close_loop(rocket_plant(fine.numeric(), chain), wbc(chain)), r,
                          t_end=3.0, n_samples=nonlinear.t.size)
    for name in fine.numeric().outputs:
        assert np.abs(nonlinear.y[name] - flown.y[name]).max() <= 1e-6 * r
