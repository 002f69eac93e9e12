"""Data out and in: strict-JSON round trips, .npz files, pandas tables.

The round trips are checked bit for bit against the objects they came from (``==`` on
every array), and the rebuilt loops against their originals' own step responses.
"""

import json
import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import segrocket
from segrocket import ClosedLoop, EquivalentChain, MechanicalPlant, NumericRocket, WBCController
from segrocket._io import decode_float, encode


def _json(data):
    """Through strict JSON text and back (non-finite floats must not appear as NaN)."""
    return json.loads(json.dumps(data, allow_nan=False))


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_floats_survive_strict_json_exactly(x):
    back = decode_float("x", _json(encode(x)))
    assert (math.isnan(back) and math.isnan(x)) or (back == x and math.copysign(1, back)
                                                     == math.copysign(1, x))


@pytest.mark.parametrize("model", [
    "paper", "damped", "nonuniform",
])
def test_numeric_rocket_round_trips_with_its_parameters(vega, model):
    rocket = {"paper": vega,
              "damped": segrocket.rocket_matrices(3, {"zeta": 0.02, "c": 1e5}),
              "nonuniform": segrocket.rocket_matrices(
                  3, {"m": (4e4, 5e4, 6e4), "k": (5e7, 6e7)})}[model]
    back = NumericRocket.from_dict(_json(rocket.to_dict()))
    for key in "MKBCD":
        assert np.array_equal(getattr(back, key), getattr(rocket, key)), key
    assert dict(back.params) == dict(rocket.params)
    assert (back.coordinates, back.inputs, back.outputs) == (
        rocket.coordinates, rocket.inputs, rocket.outputs)
    if rocket.description is not None:
        assert back.description == rocket.description


def test_numeric_rocket_reads_a_dictionary_without_kind(vega):
    """The matrices-and-names dictionary (no ``kind``, no parameters) is read as a model."""
    data = {k: v for k, v in vega.to_dict().items() if k in (
        "M", "K", "B", "C", "coordinates", "inputs", "outputs")}
    assert np.array_equal(NumericRocket.from_dict(data).K, vega.K)


@pytest.mark.parametrize("pair", [("delta", "alpha1"), ("-f3", "alpha3"),
                                  ("delta", {"alpha1": 3.0, "alpha3": 1.0})],
                         ids=["delta,alpha1", "-f3,alpha3", "blend"])
def test_chain_round_trips_every_field(vega, pair):
    chain = segrocket.rocket_chain(vega, *pair)
    back = EquivalentChain.from_dict(_json(chain.to_dict()))
    for name in ("eigenvalues", "masses", "springs", "d", "e", "U", "a", "P", "modes"):
        assert np.array_equal(getattr(back, name), getattr(chain, name)), name
    for name in ("ground_spring", "sign", "coordinates", "input", "output", "condition",
                 "error_bound"):
        assert getattr(back, name) == getattr(chain, name), name
    for name in ("residuals", "input_weights", "output_weights"):
        assert dict(getattr(back, name)) == dict(getattr(chain, name)), name
    assert back.signed_input == chain.signed_input


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 6), st.data())
def test_raw_chains_round_trip(n, data):
    """Chains from arbitrary spectra (``modes`` None, ``condition`` possibly non-finite)."""
    gaps = data.draw(st.lists(st.floats(0.1, 10.0), min_size=n - 1, max_size=n - 1))
    w = np.asarray(data.draw(st.lists(st.floats(0.1, 1.0), min_size=n, max_size=n)))
    lam = np.concatenate([[0.0], np.cumsum(gaps)])
    chain = segrocket.equivalent_chain(lam, w, w)
    back = EquivalentChain.from_dict(_json(chain.to_dict()))
    assert np.array_equal(back.masses, chain.masses) and back.modes is None
    assert np.array_equal(back.springs, chain.springs)


@settings(max_examples=50, deadline=None)
@given(st.floats(1e-3, 1e3), st.floats(1e-3, 1e6))
def test_controller_round_trips(omega, k0):
    ctrl = WBCController(omega=omega, k0=k0)
    back = WBCController.from_dict(_json(ctrl.to_dict()))
    assert (back.omega, back.k0) == (omega, k0)
    assert np.array_equal(back.A, ctrl.A) and np.array_equal(back.B, ctrl.B)


@pytest.mark.parametrize("options", [{}, {"sensor_delay": 0.002, "actuator_lag": 0.003}],
                         ids=["ideal", "delay+lag"])
def test_loop_round_trips_to_the_same_matrices_and_response(vega, options):
    resp = segrocket.simulate(vega, "delta", "alpha1", **options)
    loop = resp.loop
    back = ClosedLoop.from_dict(_json(loop.to_dict()))
    for name in ("A", "B", "Yz", "Vz"):
        assert np.array_equal(getattr(back, name), getattr(loop, name)), name
    assert back.names == loop.names and back.state_names == loop.state_names
    assert (back.actuator_lag, back.sensor_delay) == (loop.actuator_lag, loop.sensor_delay)
    again = segrocket.step_response(back, t_end=float(resp.t[-1]), n_samples=resp.t.size)
    assert np.array_equal(again.t, resp.t)
    for name, y in resp.y.items():
        assert np.array_equal(again.y[name], y), name
    plant = MechanicalPlant.from_dict(_json(loop.plant.to_dict()))
    assert np.array_equal(plant.M, loop.plant.M) and plant.names == loop.plant.names
    assert plant.inputs == loop.plant.inputs and np.array_equal(plant.E, loop.plant.E)
    assert plant.stations == loop.plant.stations
    t = np.linspace(0.0, 1.0, 51)
    push = {loop.plant.inputs[-1]: np.sin(3.0 * t)}  # a disturbance on the last input
    a = loop.forced_response(t, reference=1.0, disturbances=push)
    b = back.forced_response(t, reference=1.0, disturbances=push)
    assert all(np.array_equal(a.y[k], b.y[k]) for k in a.y)


@pytest.mark.parametrize("options", [
    {"actuator": segrocket.Servo(30.0, 0.7, position_limit=0.1, rate_limit=2.0)},
    {"actuator": segrocket.Servo(30.0, None)},
    {"actuator": segrocket.Servo(30.0, 0.7), "sensor_delay": 0.002, "pade_sections": 1},
    {"actuator": segrocket.Servo(80.0, 0.7), "sample_rate": 1000.0},
], ids=["servo", "first-order servo", "servo+one Pade section", "sampled"])
def test_loop_round_trips_its_actuator_delay_and_sampling(vega, options):
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                **options)
    back = ClosedLoop.from_dict(_json(loop.to_dict()))
    assert back.A.shape == loop.A.shape and np.array_equal(back.A, loop.A)
    assert back.servo == loop.servo and back.sample_rate == loop.sample_rate
    assert back.state_names == loop.state_names


def test_a_malformed_servo_is_refused_by_name(vega):
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    data = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain),
                                actuator=segrocket.Servo(30.0, 0.7)).to_dict()
    data["servo"] = {"bandwidth": 30.0}
    with pytest.raises(segrocket.DataError, match="ClosedLoop servo must be a mapping"):
        ClosedLoop.from_dict(data)


@pytest.mark.parametrize(("cls", "data", "error", "match"), [
    (NumericRocket, [1, 2], segrocket.ArgumentTypeError, "needs a mapping"),
    (NumericRocket, {"kind": "EquivalentChain"}, segrocket.DataError, "kind = 'NumericRocket'"),
    (NumericRocket, {"M": [[1.0]], "K": [[1.0]], "B": [[1.0]]}, segrocket.DataError,
     "has no 'C'"),
    (NumericRocket, {"M": [[1.0], [1.0, 2.0]], "K": [[1.0]], "B": [[1.0]], "C": [[1.0]],
                     "coordinates": ["theta"], "inputs": ["delta"], "outputs": ["alpha1"]},
     segrocket.DataError, "M must be a rectangular"),
    (NumericRocket, {"M": [["a"]], "K": [[1.0]], "B": [[1.0]], "C": [[1.0]],
                     "coordinates": ["theta"], "inputs": ["delta"], "outputs": ["alpha1"]},
     segrocket.DataError, "M must be a number, got 'a'"),
    (WBCController, {"kind": "WBCController", "omega": -1.0, "k0": 1.0},
     segrocket.TuningError, "omega"),
    (ClosedLoop, {"kind": "ClosedLoop"}, segrocket.DataError, "has no 'plant'"),
    (EquivalentChain, {"kind": "EquivalentChain"}, segrocket.DataError, "has no"),
])
def test_bad_dictionaries_are_refused_by_name(cls, data, error, match):
    with pytest.raises(error, match=match):
        cls.from_dict(data)


def test_npz_files_hold_the_matrices(vega, tmp_path):
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    loop = segrocket.simulate(vega, "delta", "alpha1", actuator_lag=0.003).loop
    with np.load(vega.save_npz(tmp_path / "rocket.npz")) as data:
        assert all(np.array_equal(data[k], getattr(vega, k)) for k in "MKBCD")
    path = chain.save_npz(tmp_path / "chain")
    assert path.name == "chain.npz"
    with np.load(path) as data:
        assert np.array_equal(data["masses"], chain.masses)
        assert np.array_equal(data["P"], chain.P) and float(data["ground_spring"]) == 0.0
    with np.load(loop.save_npz(tmp_path / "loop")) as data:
        assert np.array_equal(data["A"], loop.A)
        assert data["state_names"].tolist() == list(loop.state_names)
        L = loop.open_loop(minimal=False)
        assert np.array_equal(data["A_open"], L.A) and np.array_equal(data["C_open"], L.C)


def test_step_response_table_is_the_response(vega):
    pytest.importorskip("pandas")
    resp = segrocket.simulate(vega, "delta", "alpha1")
    frame = resp.to_pandas()
    assert np.array_equal(frame.index.to_numpy(), resp.t)
    assert list(frame.columns) == [*resp.y, *resp.actuators]
    for name, y in {**resp.y, **resp.actuators}.items():
        assert np.array_equal(frame[name].to_numpy(), y)
    assert frame.attrs["final"] == dict(resp.final)
    simulated = segrocket.simulate(vega, "delta", "alpha1", saturation={"delta": 0.5},
                                   t_end=2.0)
    frame = simulated.to_pandas()
    assert set(simulated.actuators) <= set(frame.columns)
    for name, u in simulated.actuators.items():
        assert np.array_equal(frame[name].to_numpy(), u)


def test_study_tables(vega):
    pytest.importorskip("pandas")
    loop = segrocket.simulate(vega, "delta", "alpha1").loop
    fr = loop.frequency_response([0.5, 2.0])
    frame = fr.to_pandas()
    assert np.array_equal(frame.index.to_numpy(), fr.omega)
    assert all(np.array_equal(frame[k].to_numpy(), fr[k]) for k in fr.outputs)
    study = segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1",
                                       delays=[0.0, 0.001], stiffness_errors=[0.1])
    table = study.to_pandas()
    assert table["perturbation"].tolist() == ["delay", "delay", "stiffness_error"]
    assert np.array_equal(table["value"].to_numpy(), [0.0, 0.001, 0.1])
    sensor = table[f"settling_{study.output}"].to_numpy()
    assert np.array_equal(sensor, np.concatenate([study.delay_sensor, study.stiffness_sensor]))


def test_tables_without_pandas_are_a_clear_import_error(vega, monkeypatch):
    resp = segrocket.simulate(vega, "delta", "alpha1")
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"pip install 'segrocket\[tables\]'"):
        resp.to_pandas()


def test_stability_map_table_is_the_map():
    pytest.importorskip("pandas")
    smap = segrocket.stability_map(4, n_thrusts=11)
    frame = smap.to_pandas()
    assert np.array_equal(frame.index.to_numpy(), smap.thrusts)
    for i in range(smap.eigenvalues.shape[1]):
        assert np.array_equal(frame[f"lambda{i + 1}"].to_numpy(), smap.eigenvalues[:, i])
    assert np.array_equal(frame["stable"].to_numpy(), smap.stable)
    assert frame.attrs["critical"]["thrust"] == smap.critical.thrust


def test_to_xarray_is_the_table_as_a_dataset(vega):
    """to_xarray() holds the same columns over the same index as to_pandas(), and the
    same attrs, for a time response and a study over a multi-index."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("pandas")
    resp = segrocket.simulate(vega, "delta", "alpha1")
    data = resp.to_xarray()
    assert isinstance(data, xr.Dataset)
    assert np.array_equal(data["t"].to_numpy(), resp.t)
    for name, y in {**resp.y, **resp.actuators}.items():
        assert np.array_equal(data[name].to_numpy(), y)
    assert data.attrs["final"] == dict(resp.final)
    study = segrocket.stability_map(3, n_thrusts=11)
    frame, data = study.to_pandas(), study.to_xarray()
    assert set(data.data_vars) == set(frame.columns)
    assert data.attrs == frame.attrs


def test_to_xarray_without_xarray_says_how_to_install_it(vega, monkeypatch):
    pytest.importorskip("pandas")
    import sys
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match=r"to_xarray\(\) needs xarray: pip install"):
        segrocket.simulate(vega, "delta", "alpha1").to_xarray()
