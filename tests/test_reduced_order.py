"""Reduced-order design and truth-model evaluation: chains on some of the modes, signals
named by station, and a design flown on another model of the same vehicle."""

import math
from dataclasses import replace

import numpy as np
import pytest

from segrocket import (
    ArgumentTypeError,
    DataError,
    ModalSystem,
    Multibody,
    NameLookupError,
    Normal,
    ParameterError,
    Servo,
    ShapeError,
    SignConditionError,
    TuningError,
    beam_parameters,
    blend_map,
    close_loop,
    derive,
    equivalent_chain,
    feasible_blend,
    hub_with_appendages,
    modal_form,
    monte_carlo,
    rocket_chain,
    rocket_matrices,
    rocket_plant,
    rocket_with_slosh,
    segmented_rocket,
    simulate,
    step_response,
    wbc,
)
from segrocket.model._stations import stations_of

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
    longer = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.5, "k": 1.2e8, "T": 2.3e6})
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


def test_limits_on_a_linear_truth_model_are_integrated_by_station():
    """Limits the loop never reaches: the integrated loop around a linear truth model of
    another size equals its exact linear response (the integrator's rtol is 1e-9); a limit
    that acts bounds the applied gimbal."""
    design, truth = beam(4), beam(8)
    exact = simulate(design, "delta", "alpha1", plant=truth, actuator=Servo(40.0, 0.7),
                     r=1e-3, t_end=2.0)
    free = simulate(design, "delta", "alpha1", plant=truth, r=1e-3, t_end=2.0,
                    actuator=Servo(40.0, 0.7, position_limit=1.0, rate_limit=100.0))
    assert free.plant == "linear, saturated"
    for name in truth.outputs:
        y = np.interp(exact.t, free.t, free.y[name])
        np.testing.assert_allclose(y, exact.y[name], atol=1e-6 * 1e-3)
    clipped = simulate(design, "delta", "alpha1", plant=truth, r=1e-3, t_end=2.0,
                       actuator=Servo(40.0, 0.7, position_limit=1e-4))
    assert clipped.actuator_peaks["delta"] <= 1e-4 * (1 + 1e-12)
    assert exact.actuator_peaks["delta"] > 2e-4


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
    """The truth-model requirement: the N = 10 design (every mode, or rigid + 4 modes) closed around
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


# -- hostile and edge inputs -------------------------------------------------------------

@pytest.mark.parametrize("text", ["alpha@1e400", "alpha@-1e400", "alpha@nan", "alpha@inf",
                                  "alpha@30.001"])
def test_stations_that_are_not_on_the_vehicle_are_refused(text):
    modal = modal_form(beam(4))
    with pytest.raises(NameLookupError, match="from 0 to the vehicle's length 30 m"):
        modal.blends("delta", text)


def test_negative_zero_is_the_base():
    """``alpha@-0`` is the base: the bottom segment, at station +0.0 (not -0.0)."""
    modal = modal_form(beam(4))
    _, _, v = modal.blends("delta", "alpha@-0")
    assert v.label == "alpha1" and math.copysign(1.0, v.stations["alpha1"]) == 1.0
    _, w, _ = modal.blends("f@-0.0", "alpha1")
    assert w.label == "f1" and math.copysign(1.0, w.stations["f1"]) == 1.0


def test_the_engine_named_by_station_keeps_its_own_station():
    """The engine moves by name: ``delta@15`` is the gimbal, recorded at the base (0 m)
    where the thrust acts, not at the station written."""
    chain = rocket_chain(beam(10), "delta@15", "alpha1")
    assert chain.input == "delta" and chain.stations["delta"] == 0.0


def test_a_station_with_a_name_and_by_station_in_one_blend_is_refused():
    modal = modal_form(beam(10))
    for spec in ({"alpha1": 0.5, "alpha@1": 0.5}, {"alpha@1": 0.5, "alpha1": 0.5},
                 "alpha1=0.5,alpha@2=0.5"):
        with pytest.raises(DataError, match="appears twice"):
            modal.blends("delta", spec)


def test_a_station_no_sensor_covers_is_refused():
    """A stack whose attitude sensors cover the two lower segments only: a station in the
    top segment has no sensor (not the nearest one), on a design and when moving to it."""
    spec = segmented_rocket(3).to_dict()
    spec["sensors"] = spec["sensors"][:2]
    partial = Multibody.from_dict(spec).numeric()
    assert partial.outputs == ("alpha1", "alpha2")
    with pytest.raises(NameLookupError, match=r"no output 'alpha' covers 25 m; they cover "
                                              r"alpha1 0\.\.10 m, alpha2 10\.\.20 m"):
        rocket_chain(partial, "delta", "alpha@25")
    design = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6})
    with pytest.raises(NameLookupError, match=r"covers 27\.5 m"):
        rocket_plant(partial, rocket_chain(design, "f6", "alpha6", modes=1))


def test_a_stack_hanging_from_its_root_has_stations_from_its_lowest_end():
    """The root on top and the stack below it: the base is the lowest end (the engine),
    every station in 0..30 m."""
    joint = {"at_parent": [-5.0, 0.0], "at_child": [5.0, 0.0], "stiffness": 6e7}
    hanging = Multibody.from_dict({
        "bodies": [{"name": "top", "mass": 5e4, "inertia": 5e5, "length": 10.0},
                   {"name": "mid", "mass": 5e4, "inertia": 5e5, "length": 10.0,
                    "parent": "top", "joint": joint},
                   {"name": "bot", "mass": 5e4, "inertia": 5e5, "length": 10.0,
                    "parent": "mid", "joint": joint}],
        "thrust": {"body": "bot", "at": [-5.0, 0.0], "force": 2.3e6},
        "thrusters": [{"name": "f1", "body": "bot", "at": [5.0, 0.0],
                       "direction": [0.0, -1.0]}]})
    stations = stations_of(hanging)
    assert stations.length == 30.0
    assert dict(stations.spans) == {"alpha_top": (20.0, 30.0), "alpha_mid": (10.0, 20.0),
                                    "alpha_bot": (0.0, 10.0)}
    assert dict(stations.points) == {"f1": 10.0, "delta": 0.0}


def test_modal_stations_are_checked(vega):
    with pytest.raises(ArgumentTypeError, match="stations must be a Stations"):
        replace(modal_form(vega), stations="alpha@3")


def test_given_modal_data_without_stations_take_the_rockets(vega):
    """rocket_chain(rocket, ..., modal=) with modal data that have no stations still
    accepts station names (the rocket's) and records them."""
    modal = replace(modal_form(vega), stations=None)
    chain = rocket_chain(vega, "delta", "alpha@12", modal=modal, modes=1)
    assert chain.output == "alpha2" and chain.stations["alpha2"] == 12.0


def test_the_reduction_rule_reads_once():
    with pytest.raises(ParameterError, match=r"in 1\.\.2 \(the elastic modes kept; the "
                                             r"model has 2\), got 3$"):
        rocket_chain(derive(3).numeric(), "delta", "alpha1", modes=3)


def test_max_frequency_exactly_at_a_mode_keeps_it():
    """``omega_i <= max_frequency``: a bound equal to a mode's frequency keeps it, the
    next float below drops it."""
    rocket = beam(10)
    omega = float(np.sqrt(modal_form(rocket).eigenvalues[2]))
    assert rocket_chain(rocket, "delta", "alpha1", max_frequency=omega).n == 3
    assert rocket_chain(rocket, "delta", "alpha1",
                        max_frequency=float(np.nextafter(omega, 0.0))).n == 2


def test_a_chain_without_stations_says_so_on_another_model(vega):
    modal = ModalSystem(*(getattr(modal_form(vega), name) for name in (
        "eigenvalues", "modes", "b", "c", "inputs", "outputs", "coordinates")))
    chain = rocket_chain(modal, "delta", "alpha1")
    fine = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6})
    with pytest.raises(ShapeError, match="the chain has no stations"):
        rocket_plant(fine, chain)
    plant = rocket_plant(vega, chain)  # on its own model, by name
    np.testing.assert_array_equal(plant.c, vega.C[0])


def test_a_tree_nonlinear_plant_is_refused(vega):
    with pytest.raises(ShapeError, match="the rocket has no stations"):
        simulate(vega, "delta", "alpha1", plant=hub_with_appendages().nonlinear(), t_end=0.1)


@pytest.mark.parametrize("rel, same", [(1e-12, True), (-1e-12, True), (1e-8, False)])
def test_the_same_vehicle_within_rounding(rel, same):
    """Lengths equal to 1e-9 relative are one vehicle; beyond, the refusal gives both
    lengths to enough digits to see the difference."""
    chain = rocket_chain(beam(10), "delta", "alpha1")
    truth = rocket_matrices(20, beam_parameters(20, **{**BEAM, "length": 30 * (1 + rel)}))
    if same:
        assert rocket_plant(truth, chain).names == truth.outputs
    else:
        with pytest.raises(ShapeError, match=r"30 m vehicle and the rocket is 30\.0000003 m"):
            rocket_plant(truth, chain)


# -- the physics of the move --------------------------------------------------------------

def test_station_names_on_the_own_model_are_the_named_pair():
    """A pair named by station is the pair it resolves to: the same chain, and the same
    plant on its own model, bit for bit."""
    rocket = beam(10)
    by_station = rocket_chain(rocket, "f@5", "alpha@4.5", modes=1)
    by_name = rocket_chain(rocket, "f2", "alpha2", modes=1)
    np.testing.assert_array_equal(by_station.masses, by_name.masses)
    np.testing.assert_array_equal(by_station.P, by_name.P)
    a, b = rocket_plant(rocket, by_station), rocket_plant(rocket, by_name)
    np.testing.assert_array_equal(a.b, b.b)
    np.testing.assert_array_equal(a.c, b.c)
    np.testing.assert_array_equal(a.Y, b.Y)


def test_a_dispersed_model_of_the_design_is_flown_by_name(vega):
    """The design's model with other numbers (here 10 % longer segments: another vehicle
    length) keeps the design's signals by name, as a robustness or Monte-Carlo study
    needs; a campaign dispersing h flies every sample."""
    longer = rocket_matrices(3, {"m": 5e4, "I": 5e5, "h": 11.0, "k": 6e7, "T": 2.3e6})
    chain = rocket_chain(vega, "-f3", "alpha@25")
    plant = rocket_plant(longer, chain)
    np.testing.assert_array_equal(plant.b, chain.sign * longer.B[:, 3])
    np.testing.assert_array_equal(plant.c, longer.C[2])
    assert plant.names[-3:] == ("x1", "x2", "x3")
    result = monte_carlo(vega, {"h": Normal(10.0, 0.2)}, 2, metrics=("stable",))
    assert list(result.status) == ["ok", "ok"]


def test_moved_thrusters_act_at_the_nearest_thruster():
    """A design with thrusters mid-segment on unequal segments (5, 10, 15 m: thrusters at
    2.5, 10, 22.5 m) moved to 6 equal segments with thrusters a quarter up each (1.25,
    6.25, ..., 26.25 m): each force is the truth model's thruster nearest its station,
    positions computed here from the geometry; a blend's weights follow, and two design
    thrusters on one truth thruster add."""
    design = rocket_matrices(3, {"m": [6e4, 5e4, 4e4], "I": 5e5, "h": [5.0, 10.0, 15.0],
                                 "k": 6e7, "T": 2.3e6, "s": 0.5})
    truth = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6,
                                "s": 0.25})
    at_design = {"f1": 2.5, "f2": 10.0, "f3": 22.5}
    at_truth = [5.0 * (j + 0.25) for j in range(6)]

    def nearest(station):
        return int(np.argmin([abs(x - station) for x in at_truth]))

    chain = rocket_chain(design, {"f1": 1.0, "f3": -0.5}, "alpha@12", modes=1)
    assert dict(chain.input_weights) == {"f1": 1.0, "f3": -0.5}
    b = rocket_plant(truth, chain).b
    expected = np.zeros(truth.n_segments)
    for name, weight in chain.input_weights.items():
        expected += weight * truth.B[:, 1 + nearest(at_design[name])]
    np.testing.assert_allclose(b, chain.sign * expected, rtol=0, atol=1e-15 * np.abs(b).max())
    assert [nearest(at_design[n]) for n in ("f1", "f3")] == [0, 4]  # 1.25 m, 21.25 m
    # the 6-segment design's thrusters at 5 and 10 m both move to the 3-segment f1 (10 m)
    fine = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6})
    two = rocket_chain(fine, {"f1": 1.0, "f2": 0.5}, "alpha1", modes=1)
    vega = derive(3).numeric()
    np.testing.assert_allclose(rocket_plant(vega, two).b,
                               two.sign * 1.5 * vega.B[:, vega.input_index("f1")],
                               rtol=1e-15)


def test_slosh_sensors_move_by_name():
    """A blend of an attitude and a slosh sensor (no station) on a wet 3-segment model:
    on a wet 6-segment model the attitude moves by station and the slosh sensor by name;
    a model without that sensor refuses it."""
    tank = [{"segment": 1, "mass": 5e3, "at": 2.0, "length": 1.2, "name": "lox"}]

    def wet(n, params=None):
        spec = rocket_with_slosh(n, params, tanks=tank).to_dict()
        spec["sensors"] = [*spec["sensors"], {"name": "lox_angle", "slosh": "lox"}]
        return Multibody.from_dict(spec).numeric()

    fine = {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8}
    chain = rocket_chain(wet(3), "f2", {"alpha1": 1.0, "lox_angle": 0.01}, modes=1)
    assert chain.stations["lox_angle"] is None and chain.stations["alpha1"] == 5.0
    truth = wet(6, fine)
    weights = chain.output_weights
    np.testing.assert_allclose(rocket_plant(truth, chain).c,
                               weights["alpha1"] * truth.C[0] + weights["lox_angle"]
                               * truth.C[truth.output_index("lox_angle")], rtol=1e-15)
    with pytest.raises(NameLookupError, match="'lox_angle' of the design model maps by name"):
        rocket_plant(segmented_rocket(6, fine).numeric(), chain)


def test_the_sensor_of_a_moved_design_is_named_on_the_truth_model(vega):
    """The loop's sensor is the row that reads it: a single sensor by its truth-model name
    (vega's alpha3, 20..30 m, reads segment 5 of 6), a blend no row reads by its blend over
    the truth model's outputs, on the linear and the nonlinear truth model alike; on the
    own model x1 when every mode is kept (it is then the sensor), the blend when not."""
    fine = {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8}
    truth = segmented_rocket(6, {**fine, "T": 2.3e6}).numeric()
    controller_of = {}

    def sensor(rocket, chain):
        loop = close_loop(rocket_plant(rocket, chain), controller_of.setdefault(
            id(chain), wbc(chain)))
        return loop.names[loop.sensor_index], loop

    single = rocket_chain(vega, "-f3", "alpha3")
    assert sensor(truth, single)[0] == "alpha5"
    blend = {"alpha1": 0.5, "alpha3": 0.5}
    full = rocket_chain(vega, "delta", blend)
    name, loop = sensor(truth, full)
    assert name == "alpha1=0.5,alpha5=0.5"
    np.testing.assert_allclose(loop.plant.Y[-1], 0.5 * (truth.C[0] + truth.C[4]), rtol=1e-15)
    assert sensor(vega, full)[0] == "x1"
    assert sensor(vega, rocket_chain(vega, "delta", blend, modes=1))[0] == \
        "alpha1=0.5,alpha3=0.5"
    flown = simulate(vega, "-f3", "alpha3", plant=segmented_rocket(6, fine).nonlinear(),
                     t_end=0.2, r=1e-3)
    assert flown.sensor == "alpha5" and "alpha5" in flown.y


def test_limits_on_a_moved_design_name_the_inputs_it_drives(vega):
    """On the nonlinear model of a finer vehicle the design's f3 (30 m) drives f6: a limit on
    the plant's own f3 (15 m, not driven) would limit nothing, and is refused."""
    plant = segmented_rocket(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8}).nonlinear()
    with pytest.raises(TuningError, match="'f3', which the design does not drive on this "
                                          "plant: its inputs moved by station to f6"):
        simulate(vega, "-f3", "alpha3", plant=plant, t_end=0.2, saturation={"f3": 1e5})
    limited = simulate(vega, "-f3", "alpha3", plant=plant, t_end=0.2, r=1e-2,
                       saturation={"f6": 1e3})
    peak = np.abs(limited.actuators["f6"]).max()  # unlimited: about 9e4 N
    assert 1e3 * (1 - 1e-9) <= peak <= 1e3 * (1 + 1e-12)


@pytest.mark.slow
def test_thruster_design_by_station_on_the_damped_eighty_segment_model():
    """The truth-model requirement for a pair named by station: the N = 10 design on the rigid
    mode and the first elastic mode of the thruster nearest 15 m and the attitude at 20 m
    (f5, alpha7), flown on the damped N = 80 model (f40, alpha54), is stable and its
    slowest attitude settles within 10 % of the design model's (t_end 45 s: the default,
    from the slowest mode, would need more samples than a step response takes)."""
    design = beam(10, zeta=0.005)
    own = simulate(design, "f@15", "alpha@20", modes=1, t_end=45.0)
    truth = beam(80, zeta=0.005)
    flown = simulate(design, "f@15", "alpha@20", modes=1, plant=truth, t_end=45.0)
    assert own.sensor == "alpha7" and flown.sensor == "alpha54"
    assert flown.stable
    slow_own = max(own.settling_time[k] for k in design.outputs)
    slow_truth = max(flown.settling_time[k] for k in truth.outputs)
    assert abs(slow_truth / slow_own - 1) < 0.10


def test_blend_searches_take_station_names(vega):
    """feasible_blend and blend_map accept station names as every pair does: the same
    verdicts and maps as the names they resolve to (f2, f3 at 20 and 30 m; alpha2 holds
    15 m)."""
    by_station = feasible_blend(vega, inputs=["f@20", "f@30"], outputs="alpha@15")
    by_name = feasible_blend(vega, inputs=["f2", "f3"], outputs="alpha2")
    assert by_station.inputs == by_name.inputs and by_station.outputs == by_name.outputs
    assert by_station.feasible == by_name.feasible
    a = blend_map(vega, ["f@20", "f@30"], ["alpha@15"], n_angles=91)
    b = blend_map(vega, ["f2", "f3"], ["alpha2"], n_angles=91)
    assert a.feasible_ranges("alpha2") == b.feasible_ranges("alpha2")


def test_a_moved_thruster_is_the_force_at_the_nearest_station():
    """Independent of the thruster list: the generalised force of a lateral force at a
    point is affine in the point's position along its segment (virtual work of a rigid
    body, small angles), and a force at a joint is the same from either side. From the
    truth model's thrusters at the segment bases (s = 0) and tops (s = 1) the force at
    any station follows; the design's f2 (20 m) moved to 6 segments with thrusters a
    quarter up (1.25, 6.25, ..., 16.25, 21.25 m, ...) is the force at 21.25 m, the
    nearest."""
    six = {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6}
    base, top = rocket_matrices(6, {**six, "s": 0.0}), rocket_matrices(6, {**six, "s": 1.0})
    for j in range(1, 6):  # the joint above segment j: top of j is the base of j + 1
        np.testing.assert_allclose(top.B[:, j], base.B[:, j + 1], rtol=1e-13, atol=1e-13 *
                                   np.abs(top.B[:, j]).max())

    def force_at(station):
        j = min(int(station // 5.0), 5)           # 0-based segment holding the station
        sigma = station / 5.0 - j
        return (1 - sigma) * base.B[:, 1 + j] + sigma * top.B[:, 1 + j]

    vega = derive(3).numeric()
    chain = rocket_chain(vega, "f2", "alpha2")
    truth = rocket_matrices(6, {**six, "s": 0.25})
    b = rocket_plant(truth, chain).b
    np.testing.assert_allclose(b, chain.sign * force_at(21.25), rtol=1e-12,
                               atol=1e-12 * np.abs(b).max())
    assert np.abs(b - chain.sign * force_at(20.0)).max() > 1e-3 * np.abs(b).max()
