"""rocket_matrices: the SymPy-free O(N^2) route against the symbolic derivations and mpmath."""

import subprocess
import sys

import mpmath
import numpy as np
import pytest

import segrocket
from segrocket import derive, rocket_matrices
from symbolic_oracles import oracle_rocket


def _assert_same(fast, ref, tol=1e-12):
    """Entry-wise to ``tol`` relative to the largest entry of each matrix."""
    for name in "MKBC":
        a, b = getattr(fast, name), getattr(ref, name)
        assert a.shape == b.shape, name
        scale = max(np.abs(b).max(), 1e-300)
        assert np.abs(a - b).max() <= tol * scale, (name, np.abs(a - b).max() / scale)
    assert fast.inputs == ref.inputs and fast.outputs == ref.outputs


def _random_params(n, seed):
    rng = np.random.default_rng(seed)
    return {"m": list(rng.uniform(2e4, 8e4, n)), "I": list(rng.uniform(1e5, 9e5, n)),
            "h": list(rng.uniform(4.0, 16.0, n)), "k": list(rng.uniform(2e7, 9e7, n - 1)),
            "T": float(rng.uniform(1e6, 4e6))}


@pytest.mark.parametrize("n", range(1, 7))
def test_equals_kane_uniform(n):
    """Table 1 values: identical to the default Kane derivation, N = 1..6, to 1e-12."""
    _assert_same(rocket_matrices(n), derive(n).numeric())


@pytest.mark.parametrize("n", [*range(7, 12), pytest.param(12, marks=pytest.mark.slow)])
def test_equals_closed_form_uniform(n):
    """N = 7..12 against the closed-form symbolic oracle (tests/symbolic_oracles.py; fast;
    Kane's in -m slow)."""
    params = {"m": 4e4, "I": 3e5, "h": 7.0, "k": 5e7, "T": 3e6}
    _assert_same(rocket_matrices(n, params), oracle_rocket(n, route="closed-form").numeric(params))


@pytest.mark.slow
@pytest.mark.parametrize("n", range(7, 13))
def test_equals_kane_uniform_large(n):
    _assert_same(rocket_matrices(n), derive(n).numeric())


@pytest.mark.parametrize("n", [2, 3, 4, pytest.param(5, marks=pytest.mark.slow)])
def test_equals_kane_nonuniform(n):
    """Per-segment random values: identical to derive(N, uniform=False) to 1e-12."""
    params = _random_params(n, seed=n)
    _assert_same(rocket_matrices(n, params), derive(n, uniform=False).numeric(params))


@pytest.mark.slow
def test_equals_kane_nonuniform_n6():
    params = _random_params(6, seed=6)
    _assert_same(rocket_matrices(6, params), derive(6, uniform=False).numeric(params))


def _mp_reference(params, n, dps=40):
    """The model from its definitions (derivation/MODEL.md, closed form) in 40-digit
    arithmetic, dense, without the O(N^2) rearrangement."""
    with mpmath.workdps(dps):
        m, I, h = ([mpmath.mpf(x) for x in params[k]] for k in ("m", "I", "h"))
        k, T = [mpmath.mpf(x) for x in params["k"]], mpmath.mpf(params["T"])
        G = mpmath.matrix(n, n)       # lever rows of the segment mass centres
        tops = mpmath.matrix(n, n)
        for i in range(n):
            for j in range(n):
                G[i, j] = h[j] if j < i else (h[i] / 2 if j == i else 0)
                tops[i, j] = h[j] if j <= i else 0
        total = sum(m)
        w = [sum(m[i] * G[i, j] for i in range(n)) / total for j in range(n)]
        C = mpmath.matrix(n, n)
        for i in range(n):
            for j in range(i + 1):
                C[i, j] = 1
        Ma = mpmath.matrix(n, n)
        for a in range(n):
            for b in range(n):
                Ma[a, b] = (I[a] if a == b else 0) + sum(
                    m[i] * (G[i, a] - w[a]) * (G[i, b] - w[b]) for i in range(n))
        Ka = mpmath.matrix(n, n)
        for a in range(n):
            Ka[a, 0] += T * w[a]
            Ka[a, a] -= T * w[a]
        Ba = mpmath.matrix(n, n + 1)
        for a in range(n):
            Ba[a, 0] = T * w[a]
            for i in range(n):
                Ba[a, 1 + i] = w[a] - tops[i, a]
        M, K, B = C.T * Ma * C, C.T * Ka * C, C.T * Ba
        for j in range(1, n):
            K[j, j] += k[j - 1]
        return [np.array(X.tolist(), dtype=float) for X in (M, K, B, C)]


def test_large_nonuniform_model_against_mpmath():
    """N = 40 random segments: every matrix to 1e-13 of its largest entry against a 40-digit
    evaluation of the defining formulas (the O(N^2) recurrences lose no accuracy)."""
    n = 40
    params = _random_params(n, seed=40)
    fast = rocket_matrices(n, params)
    for name, ref in zip("MKBC", _mp_reference(params, n), strict=True):
        got = getattr(fast, name)
        assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max(), name


def test_structure_at_n_1000():
    """N = 1000: M symmetric positive definite, K's theta column zero, shapes."""
    rocket = rocket_matrices(1000, segrocket.beam_parameters(1000, length=30.0, mass=1.5e5,
                                                             EI=6e8, thrust=2.3e6))
    assert rocket.M.shape == (1000, 1000) and rocket.B.shape == (1000, 1001)
    assert np.array_equal(rocket.M, rocket.M.T)
    np.linalg.cholesky(rocket.M)
    assert not rocket.K[:, 0].any()
    assert not rocket.M.flags.writeable


def test_zero_thrust_is_a_free_chain():
    """T = 0 (not allowed by SymbolicRocket.numeric): K is the springs alone, symmetric, and
    the gimbal column of B vanishes (NOTES: a free chain of rigid bodies)."""
    rocket = rocket_matrices(4, {"T": 0.0})
    assert np.array_equal(rocket.K, np.diag([0.0, 6e7, 6e7, 6e7]))
    assert not rocket.B[:, 0].any()
    assert rocket.params["T"] == 0.0


def test_scalars_make_a_uniform_model_and_sequences_a_nonuniform_one():
    assert rocket_matrices(3).params["m"] == 5e4
    assert rocket_matrices(3, {"m": [5e4, 5e4, 4e4]}).params["m"] == (5e4, 5e4, 4e4)


@pytest.mark.parametrize("params, match", [
    ({"T": -1.0}, "'T' must be >= 0"),
    ({"m": 0.0}, "'m' must be positive"),
    ({"k": [1.0]}, "length 2"),
    ({"x": 1.0}, "unknown parameter"),
    ([1, 2], "must be a mapping"),
])
def test_bad_parameters(params, match):
    with pytest.raises(segrocket.ParameterError, match=match):
        rocket_matrices(3, params)


@pytest.mark.subprocess
def test_needs_no_sympy():
    code = ("import sys, segrocket; segrocket.rocket_matrices(50); "
            "print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
