"""Wave-based control (Eqs. 37-40) and closed-loop step responses (Fig. 4, Section 5)."""

import numpy as np
import pytest

import segrocket
from segrocket import (
    chain_plant,
    close_loop,
    derive,
    rocket_chain,
    rocket_plant,
    simulate,
    step_response,
    wbc,
)
from segrocket.app._paper_data import PAIRS


@pytest.fixture(scope="module")
def responses(vega):
    return {pair: simulate(vega, *pair) for pair in PAIRS}


def test_eq39_state_matrix_as_printed():
    """A_w of Eq. 39 with omega = 2: [[0,1,0,0],[-w2,-w,-w2,0],[0,0,0,1],[-w2,0,-w2,-w]]."""
    c = segrocket.WBCController(2.0, 3.0)
    np.testing.assert_array_equal(c.A, [[0, 1, 0, 0], [-4, -2, -4, 0], [0, 0, 0, 1],
                                        [-4, 0, -4, -2]])
    np.testing.assert_array_equal(c.C, [[3.0, 0, 0, 0]])
    np.testing.assert_array_equal(c.D, [[-3.0, 0, 1.5]])


def test_default_tuning_is_the_papers(vega):
    """Section 4.1: omega = sqrt(k1 / m1), k0 = k1."""
    chain = rocket_chain(vega, "delta", "alpha1")
    c = wbc(chain)
    assert c.omega == pytest.approx(np.sqrt(chain.springs[0] / chain.masses[0]), rel=1e-15)
    assert c.k0 == chain.springs[0]
    assert wbc(chain, omega=3.0, k0=2.0) == segrocket.WBCController(3.0, 2.0)


def test_controller_reproduces_the_wave_equations():
    """f_r = k0 (r/2 + b0 - x1) with b0 = G (x1 - a1), a1 = G (x1 + f0/k0 - b0)."""
    c = segrocket.WBCController(1.7, 2.5)
    for s in [0.4j, 1.0 + 2.0j, 5.0j]:
        G = c.omega**2 / (s**2 + c.omega * s + c.omega**2)
        # solve the wave relations for b0 per unit input
        M = np.array([[1.0, G], [G, 1.0]])  # rows: b0 + G a1 = G x1 ; G b0 + a1 = G x0
        for j, (x1, f0, r) in enumerate([(1, 0, 0), (0, 1, 0), (0, 0, 1)]):
            b0, _a1 = np.linalg.solve(M, [G * x1, G * (x1 + f0 / c.k0)])
            expected = c.k0 * (r / 2 + b0 - x1)
            assert c.frequency_response(s)[0, j] == pytest.approx(expected, rel=1e-12)


def test_statespace_and_transfer_function_forms_agree():
    c = segrocket.WBCController(11.865, 7.89)
    tfs = c.transfer_functions()
    for s in [0.3j, 2.0 + 1.0j, 17.0j]:
        ss_value = c.frequency_response(s)[0]
        tf_value = [np.polyval(num, s) / np.polyval(den, s) for num, den in tfs.values()]
        np.testing.assert_allclose(tf_value, ss_value, rtol=1e-9)
    assert c.to_statespace().A.shape == (4, 4)


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_final_values_and_stability(responses, pair):
    """Every segment and chain mass ends at r (<= 1e-9); all but one structural zero are stable."""
    resp = responses[pair]
    for name, value in resp.final.items():
        assert abs(value - 1.0) <= 1e-9, (name, value)
        assert abs(resp.y[name][-1] - 1.0) <= 1e-3, name  # the simulation agrees
    assert resp.structural_zeros == 1 and not resp.drift_excited
    lam = resp.eigenvalues
    others = lam[np.abs(lam) > 1e-9 * np.abs(lam).max()]
    assert np.all(others.real < 0) and resp.stable and resp.at_rest


@pytest.mark.parametrize("pair", [PAIRS[0], PAIRS[2]], ids=["delta,alpha1", "-f3,alpha3"])
def test_section5_good_pairs_settle_fast(responses, pair):
    """Section 5 / Fig. 4(a), 4(c): every segment settles within 5 s, overshoot below 10 %."""
    resp = responses[pair]
    for name in ("alpha1", "alpha2", "alpha3"):
        assert resp.settling_time[name] < 5.0, (name, resp.settling_time[name])
        assert resp.overshoot[name] < 10.0, (name, resp.overshoot[name])


def test_section5_middle_pair_traps_waves(responses):
    """Section 5 / Fig. 4(b): alpha2 settles within 5 s, alpha1 or alpha3 needs more than 30 s."""
    resp = responses[("-f2", "alpha2")]
    assert resp.settling_time["alpha2"] < 5.0
    assert max(resp.settling_time["alpha1"], resp.settling_time["alpha3"]) > 30.0


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]},{p[1]}")
def test_chain_loop_gives_the_same_sensor_response(vega, responses, pair):
    """Closing the loop on the equivalent chain gives the rocket's sensor response."""
    chain = rocket_chain(vega, *pair)
    rocket_resp = responses[pair]
    chain_resp = step_response(close_loop(chain_plant(chain), wbc(chain)),
                               t_end=rocket_resp.t[-1], n_samples=rocket_resp.t.size)
    np.testing.assert_allclose(chain_resp.y["x1"], rocket_resp.y[pair[1]], atol=1e-9)
    np.testing.assert_allclose(rocket_resp.y["x1"], rocket_resp.y[pair[1]], atol=1e-9)


def test_actuator_lag_and_sensor_delay(vega):
    """Small non-ideal effects keep the loop stable and the final value; a larger delay
    destabilises."""
    lagged = simulate(vega, "delta", "alpha1", actuator_lag=0.005)
    assert lagged.stable and abs(lagged.final["alpha3"] - 1) < 1e-6
    delayed = simulate(vega, "delta", "alpha1", sensor_delay=0.002)
    assert delayed.stable and abs(delayed.final["alpha1"] - 1) < 1e-5
    ideal = simulate(vega, "delta", "alpha1")
    assert delayed.settling_time["alpha1"] > ideal.settling_time["alpha1"]
    unstable = simulate(vega, "delta", "alpha1", sensor_delay=0.02)
    assert not unstable.stable and unstable.settling_time["alpha1"] == np.inf  # no false "settled"


def test_pade_cascade_matches_the_delay():
    from scipy.signal import StateSpace, freqresp

    from segrocket.wavecontrol._loop_matrices import _pade_delay
    w = np.array([1.0, 10.0, 40.0])
    _, H = freqresp(StateSpace(*_pade_delay(0.1, 6)), w)
    np.testing.assert_allclose(H, np.exp(-1j * w * 0.1), atol=1e-2)
    np.testing.assert_allclose(np.abs(H), 1.0, rtol=1e-12)



@pytest.mark.parametrize("sections", [1, 3, 6])
def test_pade_cascade_is_the_product_of_its_sections(sections):
    """The cascade's transfer function is the [2/2] Pade approximant of exp(-s h),
    (1 - s h/2 + (s h)^2/12) / (1 + s h/2 + (s h)^2/12) (Baker & Graves-Morris, Pade
    Approximants, Table 1.2.1), to the power of the number of sections, h = delay /
    sections."""
    from segrocket.wavecontrol._loop_matrices import _pade_delay
    delay = 0.012
    A, B, C, D = _pade_delay(delay, sections)
    h = delay / sections
    for s in (0.3j, 50.0 + 80.0j, 900.0j):
        gain = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D)[0, 0]
        x = s * h
        expected = ((1 - x / 2 + x * x / 12) / (1 + x / 2 + x * x / 12)) ** sections
        assert gain == pytest.approx(expected, rel=1e-11)


def test_robustness_study_shapes_and_nominal_point(vega):
    study = segrocket.robustness_study(derive(3), "delta", "alpha1", delays=[0.0, 0.004],
                                       stiffness_errors=[-0.3, 0.0, 0.3])
    assert study.far == "alpha3"
    nominal = simulate(vega, "delta", "alpha1")
    assert study.delay_sensor[0] == pytest.approx(nominal.settling_time["alpha1"])
    assert study.stiffness_far[1] == pytest.approx(nominal.settling_time["alpha3"])
    assert np.all(np.isfinite(study.stiffness_sensor))
    assert study.to_dict()["input"] == "delta"


@pytest.mark.parametrize("kwargs, match", [
    ({"omega": 0.0}, "omega must be positive, got 0.0"),
    ({"omega": -1.0}, "omega must be positive, got -1.0"),
    ({"k0": 0.0}, "k0 must be positive"), ({"k0": np.nan}, "k0 must be finite, got nan"),
    ({"omega": np.inf}, "omega must be finite, got inf"),
    ({"omega": "3"}, "omega must be a real number, got '3'"),
    ({"k0": True}, "k0 must be a real number, got True"),
])
def test_invalid_tuning(vega, kwargs, match):
    with pytest.raises(segrocket.TuningError, match=match):
        wbc(rocket_chain(vega, "delta", "alpha1"), **kwargs)


def test_invalid_plant_and_pair(vega):
    chain = rocket_chain(vega, "delta", "alpha1")
    with pytest.raises(segrocket.ArgumentTypeError, match="chain must be a EquivalentChain"):
        wbc(vega)
    with pytest.raises(segrocket.ArgumentTypeError, match="plant must be a MechanicalPlant"):
        close_loop(vega, wbc(chain))
    with pytest.raises(segrocket.SignConditionError, match=r"pair \(f1, alpha1\)"):
        simulate(vega, "f1", "alpha1")
    with pytest.raises(segrocket.TuningError, match="sensor_delay must be"):
        close_loop(rocket_plant(vega, chain), wbc(chain), sensor_delay=-1.0)


def test_sensor_rows_is_numpys_isclose_test():
    """``sensor_rows`` is ``numpy.isclose`` (its documented formula |a - b| <= atol + rtol
    |b|, equal infinities close) row by row, on near and far rows and infinities."""
    from segrocket.wavecontrol._loop_matrices import sensor_rows
    rng = np.random.default_rng(7)
    found = set()
    for trial in range(300):
        Y = rng.normal(size=(4, 3)) * 10.0 ** rng.integers(-10, 4)
        c = Y[trial % 4] * (1.0 + rng.choice([0.0, 1e-9, 1e-6, 1e-3]))
        if trial % 10 == 0:
            Y[trial % 4, 0] = c[0] = np.inf
        expected = np.flatnonzero(np.all(np.isclose(Y, c[None, :]), axis=1))
        np.testing.assert_array_equal(sensor_rows(Y, c), expected)
        found.add(expected.size)
    assert {0, 1} <= found  # no row and one row close (several: rows within atol)
