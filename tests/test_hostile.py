"""Hostile input: every bad input is one clear SegrocketError, extreme magnitudes are
diagnosed as what they are, every public object pickles, and fuzzing the numeric entry points
raises nothing but SegrocketErrors and returns no NaN. Cache files: tests/test_hostile_cache.py.
"""

import contextlib
import math
import os
import pickle

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import segrocket as sr
from segrocket import (
    ArgumentTypeError,
    DataError,
    NameLookupError,
    OptionError,
    ParameterError,
    SegmentCountError,
    SegrocketError,
    ShapeError,
    SignConditionError,
    SpectrumError,
    TuningError,
)


@pytest.fixture(scope="module")
def modal(vega_modal):
    return vega_modal


@pytest.fixture(scope="module")
def chain(vega):
    return sr.rocket_chain(vega, "delta", "alpha1")


@pytest.fixture(scope="module")
def plant(chain):
    return sr.chain_plant(chain)


# --- the size limit of symbolic derivation -----------------------------------------------

@pytest.mark.parametrize("n", [10**6, 10**20, 2**62, 201])
def test_huge_n_fails_at_once_naming_the_numeric_route(n, monkeypatch):
    """A huge N is refused by the size check before any derivation starts (neither the cache
    nor the derivation is reached), as a SegmentCountError (not OverflowError or MemoryError)."""
    from segrocket.symbolic import _derive

    def never(*args, **kwargs):
        raise AssertionError("the derivation was started")
    monkeypatch.setattr(_derive, "_derive_uncached", never)
    monkeypatch.setattr(_derive, "_derive_cached", never)
    with pytest.raises(SegmentCountError, match=r"limited to N <= 200 segments") as info:
        sr.derive(n)
    assert "segrocket.rocket_matrices" in str(info.value)


@pytest.mark.parametrize("n, uniform", [(10**6, True), (2**62, False)])
def test_nonlinear_model_refuses_a_huge_n_at_once(n, uniform):
    """derive_nonlinear(N) of a model beyond the memory a call may plan for is refused at
    once (integer arithmetic only), naming N and the memory."""
    with pytest.raises(SegmentCountError, match=r"would need about .* of memory") as info:
        sr.derive_nonlinear(n, uniform=uniform)
    shown = str(n) if n < 10**12 else f"{n:.3e}"
    assert str(info.value).startswith(f"derive_nonlinear({shown})")


@pytest.mark.parametrize("n, uniform, cap", [(21, True, 20), (7, False, 6)])
def test_nonlinear_sympy_expressions_are_refused_beyond_the_cap(n, uniform, cap, monkeypatch):
    """Beyond the symbolic cap the numeric model is built (no derivation is needed), and its
    SymPy expressions are refused before the derivation starts, naming N, the cap, the
    reason and the numeric model; the cap itself is accepted by the check."""
    from segrocket.symbolic import _limits, _nonlinear

    def never(*args, **kwargs):
        raise AssertionError("the derivation was started")
    monkeypatch.setattr(_nonlinear, "derive_polynomials", never)
    rocket = sr.derive_nonlinear(n, uniform=uniform, cache=False)
    assert rocket.numeric().mass_matrix(np.zeros(n)).shape == (n, n)
    for name in ("mass_matrix", "forcing", "polynomials", "linear_trees"):
        with pytest.raises(SegmentCountError, match=rf"limited to N <= {cap} segments") as info:
            getattr(rocket, name)
    text = str(info.value)
    assert text.startswith(f"derive_nonlinear({n}")
    assert "time grows" in text and "derive_nonlinear(n_segments).numeric(params)" in text
    assert _limits.MAX_NONLINEAR_SEGMENTS[uniform] == cap
    _limits.check_model_size(cap, uniform, nonlinear=True)


def test_the_route_the_nonlinear_refusal_names_builds_the_model():
    """derive_nonlinear(21).numeric(), one segment beyond the symbolic cap: its mass matrix
    at rest is the linear model's (rocket_matrices, the same engine's linear side)."""
    plant = sr.derive_nonlinear(21).numeric()
    assert plant.n_segments == 21
    M = plant.mass_matrix(np.zeros(21))
    assert np.allclose(M, sr.rocket_matrices(21).M, rtol=1e-12, atol=0)


def test_size_limit_by_estimated_memory():
    with pytest.raises(SegmentCountError, match=r"estimated 12 GiB of memory, more than the "
                                                r"limit of 4 GiB"):
        sr.derive(27, uniform=False)
    from segrocket.symbolic._limits import MAX_DERIVATION_BYTES, estimated_derivation_bytes
    assert estimated_derivation_bytes(21, False) <= MAX_DERIVATION_BYTES \
        < estimated_derivation_bytes(22, False)


# --- one table of bad inputs: (call, error class, message pattern) -----------------------

def _bad_inputs():
    """``(id, call, error, pattern)``; ``call`` takes the fixtures (vega, modal, chain, plant)."""
    nan, inf = float("nan"), float("inf")
    r3 = lambda: sr.derive(3)  # noqa: E731
    r3n = lambda: sr.derive(3, uniform=False)  # noqa: E731
    deep: object = 1.0
    for _ in range(500):
        deep = [deep]
    rows = [
        # derive
        ("derive-float", lambda f: sr.derive(3.0), SegmentCountError, r"got the float 3\.0"),
        ("derive-bool", lambda f: sr.derive(True), SegmentCountError, "integer >= 1, got True"),
        ("derive-zero", lambda f: sr.derive(0), SegmentCountError, ">= 1 .*got 0"),
        ("derive-negative", lambda f: sr.derive(-2), SegmentCountError, "got -2"),
        ("derive-str", lambda f: sr.derive("3"), SegmentCountError, "got '3' of type str"),
        ("derive-none", lambda f: sr.derive(None), SegmentCountError, "got None"),
        ("uniform-no", lambda f: sr.derive(3, uniform="no"), ArgumentTypeError,
         "uniform must be True or False, got 'no'"),
        ("uniform-int", lambda f: sr.derive(3, uniform=1), ArgumentTypeError,
         "uniform must be True or False, got 1"),
        ("cache-str", lambda f: sr.derive(3, cache="yes"), ArgumentTypeError,
         "cache must be True or False"),
        # numeric parameters
        ("m-str", lambda f: r3().numeric({"m": "5e4"}), ParameterError,
         "parameter 'm' must be a real number, got '5e4' of type str"),
        ("m-bool", lambda f: r3().numeric({"m": True}), ParameterError,
         "parameter 'm' must be a real number, got True"),
        ("m-complex", lambda f: r3().numeric({"m": 1 + 2j}), ParameterError,
         "parameter 'm' must be a real number, got .*complex"),
        ("m-nan", lambda f: r3().numeric({"m": nan}), ParameterError,
         "parameter 'm' must be finite, got nan"),
        ("k-inf", lambda f: r3().numeric({"k": inf}), ParameterError,
         "parameter 'k' must be finite, got inf"),
        ("m-negative", lambda f: r3().numeric({"m": -1}), ParameterError,
         r"parameter 'm' must be positive \(kg\), got -1.0"),
        ("k-zero", lambda f: r3().numeric({"k": 0}), ParameterError,
         "parameter 'k' must be positive"),
        ("T-negative", lambda f: r3().numeric({"T": -1.0}), ParameterError,
         r"parameter 'T' must be >= 0 \(N\), got -1.0"),
        ("m-huge-int", lambda f: r3().numeric({"m": 10**400}), ParameterError,
         "parameter 'm' must be a real number within the double range"),
        ("unknown-key", lambda f: r3().numeric({"mass": 1.0}), ParameterError,
         "unknown parameter.*'mass'.*the parameters are m, I, h, k, T"),
        ("not-a-mapping", lambda f: r3().numeric("m=1"), ParameterError,
         "parameters must be a mapping.*got str"),
        ("str-array", lambda f: r3().numeric(np.array([["a"] * 5])), ParameterError,
         "numeric.. takes one parameter set"),
        ("str-array-batch", lambda f: r3().numeric_batch(np.array([["a"] * 5])), ParameterError,
         "a parameter array must hold real numbers, got dtype <U1"),
        ("bool-batch", lambda f: r3().numeric_batch({"m": np.array([True])}), ParameterError,
         "parameter 'm' must be an array of real numbers, got dtype bool"),
        ("batch-negative", lambda f: r3().numeric_batch({"k": np.array([1e7, -1.0])}),
         ParameterError, r"'k' must be positive .*parameter set 1 has -1.0"),
        ("batch-T-negative", lambda f: r3().numeric_batch({"T": np.array([0.0, -1.0])}),
         ParameterError, r"'T' must be >= 0 .*parameter set 1 has -1.0"),
        ("batch-no-broadcast", lambda f: r3().numeric_batch({"m": np.ones(2), "k": np.ones(3)}),
         ParameterError, "do not broadcast"),
        ("seq-uniform", lambda f: r3().numeric({"m": [1.0, 2.0, 3.0]}), ParameterError,
         "is a sequence, but the model is uniform"),
        ("seq-length", lambda f: r3n().numeric({"k": [1.0, 2.0, 3.0]}), ParameterError,
         r"parameter 'k' must have length 2 \(N - 1 springs"),
        ("seq-ragged", lambda f: r3n().numeric({"m": [[1.0, 2.0], [3.0]]}), ParameterError,
         "got a ragged or too deeply nested sequence"),
        ("seq-deep", lambda f: r3n().numeric({"m": deep}), ParameterError,
         "got a ragged or too deeply nested sequence"),
        ("seq-str-entry", lambda f: r3n().numeric({"h": [1.0, "2", 3.0]}), ParameterError,
         r"parameter 'h\[1\]' must be a real number, got '2'"),
        ("T-sequence", lambda f: r3n().numeric({"T": [1.0, 2.0]}), ParameterError,
         "'T' .*must be a scalar"),
        # overflow of the evaluated matrices, named as a parameter error
        ("overflow-M", lambda f: r3().numeric({"m": 1e300, "h": 1e10}), ParameterError,
         r"overflow the double range: M\[0, 0\] is inf .*m = 1e\+300, .*h = 1e\+10"),
        ("overflow-K", lambda f: r3().numeric({"k": 1e308, "T": 1e308}), ParameterError,
         r"overflow the double range: K\[0, 1\] is -inf"),
        ("overflow-batch", lambda f: r3().numeric_batch({"m": np.array([1.0, 1e300]),
                                                         "h": 1e10}),
         ParameterError, r"M\[0, 0\] of parameter set 1 is inf .*for m = 1e\+300"),
        ("overflow-nonuniform", lambda f: r3n().numeric({"m": [1e300, 1.0, 1.0], "h": 1e10}),
         ParameterError, r"overflow the double range.*m = \[1e\+300, 1, 1\]"),
        # wbc
        ("omega-str", lambda f: sr.wbc(f["chain"], omega="3"), TuningError,
         "omega must be a real number, got '3' of type str"),
        ("k0-bool", lambda f: sr.wbc(f["chain"], k0=True), TuningError,
         "k0 must be a real number, got True of type bool"),
        ("omega-negative", lambda f: sr.wbc(f["chain"], omega=-1.0), TuningError,
         "omega must be positive, got -1.0"),
        ("omega-nan", lambda f: sr.wbc(f["chain"], omega=nan), TuningError,
         "omega must be finite, got nan"),
        ("k0-zero", lambda f: sr.wbc(f["chain"], k0=0.0), TuningError, "k0 must be positive"),
        ("wbc-not-chain", lambda f: sr.wbc(f["modal"]), ArgumentTypeError,
         "chain must be a EquivalentChain .*got ModalSystem"),
        # screen
        ("zero_rtol-negative", lambda f: sr.screen(f["modal"], zero_rtol=-1), DataError,
         "zero_rtol must be >= 0, got -1.0"),
        ("zero_rtol-nan", lambda f: sr.screen(f["modal"], zero_rtol=nan), DataError,
         "zero_rtol must be finite, got nan"),
        ("zero_rtol-str", lambda f: sr.screen(f["modal"], zero_rtol="0"), DataError,
         "zero_rtol must be a real number, got '0'"),
        ("screen-rocket", lambda f: sr.screen(f["vega"]), ArgumentTypeError,
         r"modal must be a ModalSystem \(see modal_form\), got NumericRocket"),
        # equivalent_chain
        ("chain-rtol-negative", lambda f: sr.equivalent_chain([0, 1], [1, 1], [1, 1], rtol=-1),
         DataError, "rtol must be >= 0, got -1.0"),
        ("chain-rtol-nan", lambda f: sr.equivalent_chain([0, 1], [1, 1], [1, 1], rtol=nan),
         DataError, "rtol must be finite"),
        ("chain-zero_rtol", lambda f: sr.equivalent_chain([0, 1], [1, 1], [1, 1], zero_rtol=-1),
         DataError, "zero_rtol must be >= 0"),
        ("sign-flip-no", lambda f: sr.equivalent_chain([0, 1], [-1, -1], [1, 1],
                                                       allow_sign_flip="no"),
         ArgumentTypeError, "allow_sign_flip must be True or False, got 'no'"),
        ("chain-method", lambda f: sr.equivalent_chain([0, 1], [1, 1], [1, 1], method="qr"),
         OptionError, "method must be one of 'rkpw'"),
        ("chain-lengths", lambda f: sr.equivalent_chain([0, 1], [1, 1, 1], [1, 1]), ShapeError,
         "must have the same length, got 2, 3 and 2"),
        ("chain-nan", lambda f: sr.equivalent_chain([0, nan], [1, 1], [1, 1]), DataError,
         r"eigenvalues must be finite; entries \[1\] are \[nan\]"),
        ("chain-strings", lambda f: sr.equivalent_chain(["a", "b"], [1, 1], [1, 1]),
         ArgumentTypeError, "eigenvalues must be a 1-D array of real numbers"),
        ("chain-empty", lambda f: sr.equivalent_chain([], [], []), ShapeError,
         "eigenvalues must not be empty"),
        ("chain-2d", lambda f: sr.equivalent_chain([[0, 1]], [1, 1], [1, 1]), ShapeError,
         "eigenvalues must be 1-D, got shape"),
        ("chain-negative-eig", lambda f: sr.equivalent_chain([-1, 1], [1, 1], [1, 1]),
         SpectrumError, "negative"),
        ("chain-mixed-signs", lambda f: sr.equivalent_chain([0, 1], [1, -1], [1, 1]),
         SignConditionError, "sign of b_i c_i differs"),
        # products and scales outside the double range (not "b_i c_i = 0")
        ("bc-overflow", lambda f: sr.equivalent_chain([0, 1, 2], [1e200] * 3, [1e200] * 3),
         DataError, r"b_i c_i overflows the double range for mode 1: b_i = 1e\+200"),
        ("bc-underflow", lambda f: sr.equivalent_chain([0, 1, 2], [1e-200] * 3, [1e-200] * 3),
         DataError, "b_i c_i underflows the double range .*not zero in exact arithmetic"),
        ("first-mass", lambda f: sr.equivalent_chain([0, 1, 2], [1e-160] * 3, [1e-160] * 3),
         DataError, "inverse, the chain's first mass"),
        ("a-ratio", lambda f: sr.equivalent_chain([0.0], [1e17], [1e-300]), DataError,
         r"b_i / c_i = 1e317 for mode 1 .*a_i = sqrt\(b_i / c_i\)"),
        ("ground-spring", lambda f: sr.equivalent_chain([1e-300], [1e10], [1.0]), DataError,
         "static compliance of the grounded chain"),
        # close_loop: str / None / arrays
        ("delay-str", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]),
                                              sensor_delay="0.1"),
         TuningError, "sensor_delay must be a real number, got '0.1' of type str"),
        ("delay-none", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]),
                                               sensor_delay=None),
         TuningError, "sensor_delay must be a real number, got None"),
        ("delay-array", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]),
                                                sensor_delay=np.array([0.1, 0.2])),
         TuningError, "sensor_delay must be a real number, got array"),
        ("delay-negative", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]),
                                                   sensor_delay=-0.1),
         TuningError, r"sensor_delay must be >= 0 \(s\), got -0.1"),
        ("lag-nan", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]), actuator_lag=nan),
         TuningError, "actuator_lag must be finite, got nan"),
        ("lag-bool", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]), actuator_lag=True),
         TuningError, "actuator_lag must be a real number, got True"),
        ("pade-zero", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]), pade_sections=0),
         TuningError, "pade_sections must be an integer in 1..50, got 0"),
        ("pade-bool", lambda f: sr.close_loop(f["plant"], sr.wbc(f["chain"]),
                                              pade_sections=True),
         TuningError, "pade_sections must be an integer in 1..50, got True"),
        ("loop-plant", lambda f: sr.close_loop(f["chain"], sr.wbc(f["chain"])),
         ArgumentTypeError, "plant must be a MechanicalPlant"),
        ("loop-controller", lambda f: sr.close_loop(f["plant"], 3.0), ArgumentTypeError,
         r"controller must be a LinearController \(see wbc, pd_controller, .*\), got float"),
        # modal_form
        ("modal-0x0", lambda f: sr.modal_form(np.zeros((0, 0)), np.zeros((0, 0)),
                                              np.zeros((0, 1)), np.zeros((1, 0))),
         ShapeError, r"M must be square and non-empty, got shape \(0, 0\)"),
        ("modal-rtol-str", lambda f: sr.modal_form(f["vega"].M, f["vega"].K, f["vega"].B,
                                                   f["vega"].C, rtol="x"),
         DataError, "rtol must be a real number, got 'x'"),
        ("modal-rtol-zero", lambda f: sr.modal_form(f["vega"], rtol=0.0), DataError,
         "rtol must be positive, got 0.0"),
        ("modal-missing", lambda f: sr.modal_form(np.eye(2)), ArgumentTypeError,
         "modal_form needs M, K, B and C"),
        ("modal-nonsquare", lambda f: sr.modal_form(np.ones((2, 3)), np.ones((2, 3)),
                                                    np.ones(2), np.ones(2)),
         ShapeError, "M must be square"),
        ("modal-nan", lambda f: sr.modal_form(f["vega"].M, f["vega"].K * nan, f["vega"].B,
                                              f["vega"].C),
         DataError, "K must be finite; it holds NaN or inf"),
        ("modal-strings", lambda f: sr.modal_form([["a"]], [[1.0]], [1.0], [1.0]),
         ArgumentTypeError, "M must be a 2-D array of real numbers"),
        ("modal-names", lambda f: sr.modal_form(np.eye(2), np.eye(2), np.ones((2, 1)),
                                                np.ones((1, 2)), inputs=("a", "b")),
         ShapeError, "2 input names for 1 columns of B"),
        ("modal-singular", lambda f: sr.modal_form(np.zeros((2, 2)), np.eye(2), np.ones(2),
                                                   np.ones(2)),
         SpectrumError, "mass matrix is singular to working precision"),
        # extreme magnitudes (K ~ 1e308 is not a "singular mass matrix")
        ("K-overflow", lambda f: sr.modal_form(np.eye(2), [[1e308, -1e308], [-1e308, 1e308]],
                                               np.ones(2), np.ones(2)),
         DataError, (r"eigenvalues of K v = λ M v overflow the double range: max \|K\| = 1e\+308 "
                     r"against the smallest singular value of M, 1")),
        ("B-overflow", lambda f: sr.modal_form(np.eye(2) * 1e-10, np.eye(2), np.ones(2) * 1e300,
                                               np.ones(2)),
         DataError, "modal inputs b = V.-1 M.-1 B overflow the double range"),
        ("screen-overflow", lambda f: sr.screen(sr.ModalSystem(
            f["modal"].eigenvalues, f["modal"].modes, f["modal"].b * 1e200,
            f["modal"].c * 1e200, f["modal"].inputs, f["modal"].outputs)),
         DataError, r"b_i c_i overflows the double range for pair \(delta, alpha1\), mode 1"),
        # rocket_chain
        ("rocket_chain-modal-str", lambda f: sr.rocket_chain(f["vega"], "delta", "alpha1",
                                                             modal="x"),
         ArgumentTypeError, r"modal must be a ModalSystem \(see modal_form\), got str"),
        ("rocket_chain-modal-size", lambda f: sr.rocket_chain(
            f["vega"], "delta", "alpha1", modal=sr.modal_form(sr.derive(4).numeric())),
         ShapeError, "modal is the modal form of another model .4 modes.*3-segment rocket"),
        ("rocket_chain-rocket", lambda f: sr.rocket_chain("vega", "delta", "alpha1"),
         ArgumentTypeError, "rocket must be a NumericRocket or ModalSystem, got str"),
        ("rocket_chain-input", lambda f: sr.rocket_chain(f["vega"], "f9", "alpha1"),
         NameLookupError, "unknown input 'f9'; the inputs are delta, f1, f2, f3"),
        ("rocket_chain-input-int", lambda f: sr.rocket_chain(f["vega"], 5, "alpha1"),
         NameLookupError, "a name must be a string, got 5"),
        ("rocket_chain-output", lambda f: sr.rocket_chain(f["vega"], "delta", "alpha0"),
         NameLookupError, "unknown output 'alpha0'"),
        ("rocket_chain-sign", lambda f: sr.rocket_chain(f["vega"], "f1", "alpha1"),
         SignConditionError, r"pair \(f1, alpha1\): sign of b_i c_i differs"),
        ("index-name", lambda f: f["vega"].input_index("gimbal"), NameLookupError,
         "unknown input 'gimbal'"),
        # robustness_study
        ("robust-delays-scalar", lambda f: sr.robustness_study(sr.derive(3), "delta", "alpha1",
                                                               delays=0.001),
         ShapeError, r"delays must be 1-D, got shape \(\)"),
        ("robust-numeric", lambda f: sr.robustness_study(f["vega"], "delta", "alpha1"),
         ArgumentTypeError, r"model must be a SymbolicRocket .*pass derive\(N\), not"),
        ("robust-delays-negative", lambda f: sr.robustness_study(sr.derive(3), "delta",
                                                                 "alpha1", delays=[-1.0]),
         TuningError, "delays must be >= 0"),
        ("robust-stiffness", lambda f: sr.robustness_study(sr.derive(3), "delta", "alpha1",
                                                           delays=[0.0],
                                                           stiffness_errors=[-1.0]),
         TuningError, "stiffness_errors must be > -1"),
        ("robust-delays-str", lambda f: sr.robustness_study(sr.derive(3), "delta", "alpha1",
                                                            delays=["a"]),
         ArgumentTypeError, "delays must be a 1-D array of real numbers"),
        # simulate / step_response / jacobi
        ("simulate-not-rocket", lambda f: sr.simulate(f["modal"], "delta", "alpha1"),
         ArgumentTypeError, "rocket must be a NumericRocket"),
        ("step-not-loop", lambda f: sr.step_response(f["plant"]), ArgumentTypeError,
         r"loop must be a ClosedLoop \(see close_loop\)"),
        ("jacobi-method", lambda f: sr.jacobi_from_spectrum([0, 1], [0.5, 0.5], method="x"),
         OptionError, "method must be one of"),
        ("jacobi-weights", lambda f: sr.jacobi_from_spectrum([0, 1], [1.0, -1.0]), DataError,
         "weights must be positive"),
        ("jacobi-nan", lambda f: sr.jacobi_from_spectrum([0, 1], [nan, 1.0]), DataError,
         "weights must be finite"),
        ("pair-unknown", lambda f: f["modal"].pair("delta", "beta"), NameLookupError,
         "unknown output 'beta'; the outputs are alpha1, alpha2, alpha3"),
        ("screen-get", lambda f: sr.screen(f["modal"]).get("-f2", "alpha2"), NameLookupError,
         r"no screened pair \('-f2', 'alpha2'\)"),
    ]
    return [pytest.param(call, error, pattern, id=name) for name, call, error, pattern in rows]


@pytest.mark.parametrize("call, error, pattern", _bad_inputs())
def test_bad_input_is_one_clear_error(call, error, pattern, vega, modal, chain, plant):
    """Each bad input gives its SegrocketError (also the matching built-in) and a message that
    names the argument, the value and the rule, on one line."""
    with pytest.raises(error, match=pattern) as info:
        call({"vega": vega, "modal": modal, "chain": chain, "plant": plant})
    assert isinstance(info.value, SegrocketError)
    assert isinstance(info.value, (ValueError, TypeError, KeyError))
    assert "\n" not in str(info.value)


def test_the_table_has_at_least_80_cases():
    assert len(_bad_inputs()) >= 80


# --- coasting: T = 0 ------------------------------------------------------------------------

def _free_chain_eigenvalues(n, m, I, h, k, digits=40):
    """Independent reference: a free planar chain of n rigid bodies (engine off), from first
    principles in absolute angles a_i, in mpmath. Lateral position of mass centre i relative
    to the base: y_i = sum_{j<i} h a_j + h a_i / 2; kinetic energy about the system mass centre
    (the free translation drops out), springs k (a_{i+1} - a_i)^2 / 2."""
    mp = mpmath.mp.clone()
    mp.dps = digits
    G = mp.matrix(n, n)
    for i in range(n):
        for j in range(i):
            G[i, j] = mp.mpf(h)
        G[i, i] = mp.mpf(h) / 2
    P = mp.eye(n) - mp.ones(n, n) / n  # removes the mass-centre translation
    M = mp.mpf(I) * mp.eye(n) + mp.mpf(m) * (G.T * P * G)
    D = mp.matrix(n - 1, n)
    for i in range(n - 1):
        D[i, i], D[i, i + 1] = -1, 1
    K = mp.mpf(k) * (D.T * D)
    L = mp.cholesky(M)
    Linv = mp.inverse(L)
    values = mp.eigsy(Linv * K * Linv.T, eigvals_only=True)
    return sorted(float(v) for v in values)


def test_coasting_n3_is_a_rigid_rotation_and_two_flexible_modes():
    """N = 3, T = 0 (Table 1 otherwise): eigenvalues equal the free chain of rigid bodies built
    independently from first principles in 40-digit mpmath (NOTES: with T = 0 the model is a
    free chain of rigid bodies, one rigid rotation and N - 1 flexible modes)."""
    coasting = sr.derive(3).numeric({"T": 0.0})
    assert coasting.params["T"] == 0.0
    np.testing.assert_array_equal(coasting.K, coasting.K.T)  # no follower force: symmetric
    modal = sr.modal_form(coasting)
    reference = _free_chain_eigenvalues(3, 5e4, 5e5, 10.0, 6e7)
    assert modal.eigenvalues[0] == 0.0 and abs(reference[0]) < 1e-30
    np.testing.assert_allclose(modal.eigenvalues[1:], reference[1:], rtol=1e-12)
    rigid = modal.modes[:, 0]  # theta alone: every segment turns together
    np.testing.assert_allclose(np.abs(rigid), [1.0, 0.0, 0.0], atol=1e-12)
    assert np.all(modal.eigenvalues[1:] > 0)


@pytest.mark.parametrize("n", [2, 4, 5])
def test_coasting_matches_the_free_chain_for_other_n(n):
    params = {"m": 3e4, "I": 2e5, "h": 7.0, "k": 4e7, "T": 0.0}
    modal = sr.modal_form(sr.derive(n).numeric(params))
    reference = _free_chain_eigenvalues(n, 3e4, 2e5, 7.0, 4e7)
    np.testing.assert_allclose(modal.eigenvalues[1:], reference[1:], rtol=1e-11)
    assert modal.eigenvalues[0] == 0.0


def test_coasting_gimbal_has_no_effect_and_screening_says_so():
    coasting = sr.derive(3).numeric({"T": 0})
    assert not np.any(coasting.B[:, 0])
    pairs = sr.screen(sr.modal_form(coasting))
    verdict = pairs.get("delta", "alpha1")
    assert not verdict.feasible
    assert verdict.reason.startswith("delta has no effect at T = 0")
    assert "delta has no effect at T = 0" in pairs.table()
    with pytest.raises(SignConditionError, match=r"exactly for every mode: the input has no "
                                                 r"effect.*delta at T = 0"):
        sr.rocket_chain(coasting, "delta", "alpha1")
    response = sr.simulate(coasting, "-f3", "alpha3")  # the lateral thrusters still work
    assert response.stable and abs(response.final["alpha1"] - 1.0) < 1e-9


def test_coasting_everywhere_batch_and_nonuniform():
    batch = sr.derive(3).numeric_batch({"T": np.array([0.0, 2.3e6])})
    assert not np.any(batch.B[0, :, 0]) and np.all(batch.B[1, :, 0] != 0)
    custom = sr.derive(3, uniform=False).numeric({"T": 0, "m": [6e4, 5e4, 4e4]})
    assert not np.any(custom.B[:, 0])


# --- pickling -------------------------------------------------------------------------------

def _public_objects():
    rocket = sr.derive(3)
    vega = rocket.numeric()  # after numeric(): the compiled function must not be pickled
    modal = sr.modal_form(vega)
    pairs = sr.screen(modal)
    chain = sr.rocket_chain(vega, "-f3", "alpha3")
    free = sr.equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0])
    grounded = sr.equivalent_chain([1.0, 3.0], [0.5, 0.5], [1.0, 1.0])
    controller = sr.wbc(chain)
    plant = sr.rocket_plant(vega, chain)
    loop = sr.close_loop(plant, controller, sensor_delay=0.002, actuator_lag=0.01)
    return {
        "SymbolicRocket": rocket, "SymbolicRocket-fresh": sr.derive(2, cache=False),
        "NumericRocket": vega,
        "NumericRocketBatch": rocket.numeric_batch({"k": np.array([5e7, 6e7])}),
        "ModalSystem": modal, "Screening": pairs, "PairScreen": pairs[0],
        "EquivalentChain": chain, "EquivalentChain-free": free,
        "EquivalentChain-grounded": grounded, "WBCController": controller,
        "MechanicalPlant": plant, "ClosedLoop": loop, "StepResponse": sr.step_response(loop),
        "RobustnessStudy": sr.robustness_study(rocket, "-f3", "alpha3", delays=[0.0],
                                               stiffness_errors=[0.0]),
        "VEGA": sr.VEGA,
    }


def _same(a, b):
    """Equal as data: arrays equal, mappings and sequences element by element, dataclass
    fields, and repr (which shows every model and result)."""
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    if isinstance(a, dict) or hasattr(a, "keys"):
        return set(a) == set(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if hasattr(a, "__dataclass_fields__"):
        return all(_same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


@pytest.mark.parametrize("name", list(_public_objects()))
def test_every_public_object_pickles(name):
    obj = _public_objects()[name]
    copy = pickle.loads(pickle.dumps(obj))
    assert type(copy) is type(obj)
    assert repr(copy) == repr(obj)
    if isinstance(obj, sr.SymbolicRocket):
        assert copy.trees == obj.trees and copy.parameter_names == obj.parameter_names
        assert np.array_equal(copy.numeric().K, obj.numeric().K)
    else:
        assert _same(obj, copy)


@pytest.mark.parametrize("error", [getattr(sr, n) for n in sr.__all__
                                   if isinstance(getattr(sr, n), type)
                                   and issubclass(getattr(sr, n), Exception)])
def test_every_error_pickles(error):
    exc = error("parameter 'm' must be positive, got -1.0")
    copy = pickle.loads(pickle.dumps(exc))
    assert type(copy) is error and str(copy) == str(exc)


# --- fuzzing the numeric entry points -------------------------------------------------------

_ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
_ANY_VALUE = st.one_of(_ANY_FLOAT, st.integers(-10**400, 10**400), st.booleans(), st.none(),
                       st.text(max_size=3), st.complex_numbers(max_magnitude=1e3),
                       st.lists(_ANY_FLOAT, max_size=4))
#: Examples per fuzz test; SEGROCKET_FUZZ_EXAMPLES=5000 for a deeper run.
_FUZZ = settings(max_examples=int(os.environ.get("SEGROCKET_FUZZ_EXAMPLES", "150")), deadline=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture])


def _finite(obj):
    """Every float array field of a result is finite (no NaN, no inf)."""
    fields = getattr(obj, "__dataclass_fields__", {})
    for name in fields:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            assert np.all(np.isfinite(value)), (name, value)
    return obj


@_FUZZ
@given(params=st.dictionaries(st.sampled_from("mIhkT"), _ANY_VALUE, max_size=5))
def test_fuzz_numeric(params):
    for rocket in (sr.derive(3), sr.derive(2, uniform=False)):
        with contextlib.suppress(SegrocketError):
            _finite(rocket.numeric(params))


@_FUZZ
@given(params=st.dictionaries(st.sampled_from("mIhkT"), hnp.arrays(
    np.float64, st.sampled_from([(), (3,), (2, 3)]), elements=_ANY_FLOAT), max_size=5))
def test_fuzz_numeric_batch(params):
    for rocket in (sr.derive(3), sr.derive(3, uniform=False)):
        with contextlib.suppress(SegrocketError):
            _finite(rocket.numeric_batch(params))


def _matrix(rows, cols):
    return hnp.arrays(np.float64, (rows, cols), elements=_ANY_FLOAT)


@_FUZZ
@given(args=st.integers(1, 4).flatmap(lambda n: st.tuples(
    _matrix(n, n), _matrix(n, n), _matrix(n, 2), _matrix(2, n))))
def test_fuzz_modal_form_and_screen(args):
    try:
        modal = _finite(sr.modal_form(*args))
    except SegrocketError:
        return
    try:
        pairs = sr.screen(modal)
    except SegrocketError:
        return
    assert all(np.all(np.isfinite(p.products)) for p in pairs)


def _vector(n, elements):
    return hnp.arrays(np.float64, (n,), elements=elements)


#: Eigenvalues up to 1e150 and weights up to 1e300 (the inverse solvers scale the whole
#: double range); b and c anywhere, with NaN, inf, 0 and subnormals.
_EIGENVALUE = st.one_of(st.floats(-1e150, 1e150), st.sampled_from([0.0, 5e-324, float("nan")]))
_FACTOR = st.one_of(_ANY_FLOAT, st.sampled_from([0.0, 1e-300, -1e-300, 5e-324, 1e300]))


@_FUZZ
@given(data=st.integers(1, 6).flatmap(lambda n: st.tuples(
    _vector(n, _EIGENVALUE), _vector(n, _FACTOR), _vector(n, _FACTOR))),
    method=st.sampled_from(["rkpw", "lanczos", "dense"]))
def test_fuzz_equivalent_chain_and_jacobi(data, method):
    lam, b, c = data
    with contextlib.suppress(SegrocketError):
        _finite(sr.equivalent_chain(lam, b, c, method=method, allow_sign_flip=True))
    weights = np.where(np.abs(b) > 1e300, 1.0, b)  # a sum of weights above the double range:
    try:                                             # the solvers' internal scaling
        d, e = sr.jacobi_from_spectrum(lam, weights, method=method)
        assert np.all(np.isfinite(d)) and np.all(np.isfinite(e))
    except SegrocketError:
        pass


@_FUZZ
@given(omega=_ANY_VALUE, k0=_ANY_VALUE, lag=_ANY_VALUE, delay=_ANY_VALUE)
def test_fuzz_controller_and_loop(chain, plant, omega, k0, lag, delay):
    try:
        controller = sr.wbc(chain, omega=omega, k0=k0)
        _finite(sr.close_loop(plant, controller, actuator_lag=lag, sensor_delay=delay))
    except SegrocketError:
        pass


def test_a_subnormal_eigenvalue_is_refused_not_nan():
    """Hypothesis found it: eigenvalues (5e-324, 0.5) make the springs' data w / lambda
    overflow; the chain is refused by name instead of a NaN warning inside the solver."""
    with pytest.raises(sr.IllConditionedError, match="w_i / lambda_i overflow"):
        sr.equivalent_chain(np.array([5e-324, 0.5]), np.array([1.0, 1.0]),
                            np.array([1e-300, 1e-300]), method="rkpw", allow_sign_flip=True)
