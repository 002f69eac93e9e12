"""Jacobi reconstruction over the whole double range: tiny weights, scaling, data order,
and the a-posteriori check of every method.

References are computed with mpmath (segrocket.core._highprec): Gauss nodes refined by
Newton at 60 digits and weights from the Christoffel function, both correctly rounded.
"""

import numpy as np
import pytest

import segrocket
from segrocket import jacobi_from_spectrum
from segrocket.core import _highprec


def _norm(d, e):
    return np.abs(d).max() + 2 * np.abs(e).max()


def _err(d, e, d0, e0):
    return max(np.abs(d - d0).max(), np.abs(e - e0).max()) / _norm(d0, e0)


@pytest.fixture(scope="module")
def laguerre180():
    """Gauss-Laguerre n = 180: the smallest weight is 1.7e-298."""
    return _highprec.gauss_rule("laguerre", 180)


@pytest.fixture(scope="module")
def hermite200():
    """Gauss-Hermite n = 200: the smallest weight is 1.3e-163."""
    return _highprec.gauss_rule("hermite", 200)


def test_rkpw_gauss_laguerre_weights_down_to_1e_300(laguerre180):
    """Accurate Laguerre data, weights to 1.7e-298: error <= 1e-12 ||J|| (t^2 of a
    weight-sized t would underflow: RKPW carries t^2 / sigma as t (t / sigma))."""
    lam, w, d0, e0 = laguerre180
    assert w.min() < 1e-297
    d, e = jacobi_from_spectrum(lam, w)
    assert _err(d, e, d0, e0) <= 1e-12


@pytest.mark.slow
def test_rkpw_gauss_hermite(hermite200):
    lam, w, d0, e0 = hermite200
    d, e = jacobi_from_spectrum(lam, w)
    assert _err(d, e, d0, e0) <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("family, n", [("laguerre", 150), ("jacobi", 300)])
def test_rkpw_gauss_rules_large(family, n):
    """Gauss rules against 60-digit references (Hermite is tested at n = 200 above, Legendre,
    whose J is known in closed form, at n = 3000 and 5000 in test_jacobi.py)."""
    lam, w, d0, e0 = _highprec.gauss_rule(family, n)
    d, e = jacobi_from_spectrum(lam, w)
    assert _err(d, e, d0, e0) <= 1e-12


@pytest.mark.slow
def test_dense_oracle_refused_on_hermite_tiny_weights(hermite200):
    """The Householder oracle is normwise accurate only: on Hermite data it loses the tiny
    weights (its J is off by O(1e-1) ||J||); the weight check refuses it."""
    lam, w, d0, e0 = hermite200
    raw = jacobi_from_spectrum(lam, w, method="dense", check=False)
    assert _err(*raw, d0, e0) > 1e-6
    with pytest.raises(segrocket.IllConditionedError, match=r"\|log w_J - log w\| = "):
        jacobi_from_spectrum(lam, w, method="dense")


@pytest.mark.parametrize("n, accurate", [(25, True), (30, True), (40, False), (50, False)])
def test_lanczos_on_equal_weights_accepted_only_while_accurate(n, accurate):
    """Equispaced nodes, equal weights: the paper's recursion drifts from n ~ 40 on; what the
    check accepts is accurate, what is inaccurate is refused."""
    lam, w = np.linspace(0.0, 1.0, n), np.full(n, 1.0 / n)
    ref = jacobi_from_spectrum(lam, w)
    raw = jacobi_from_spectrum(lam, w, method="lanczos", check=False)
    if accurate:
        assert _err(*raw, *ref) < 1e-14
        jacobi_from_spectrum(lam, w, method="lanczos")
    else:
        assert _err(*raw, *ref) > 1e-12
        with pytest.raises(segrocket.IllConditionedError):
            jacobi_from_spectrum(lam, w, method="lanczos")


@pytest.mark.parametrize("method", ["rkpw", "lanczos", "dense"])
@pytest.mark.parametrize("power", [-1000, -500, -3, 7, 500, 1000])
def test_power_of_two_scaling_is_exact(method, power):
    """lambda -> 2^k lambda gives J -> 2^k J bit for bit (the data are scaled internally)."""
    rng = np.random.default_rng(1)
    lam, w = np.sort(rng.uniform(0, 3, 12)), rng.uniform(0.1, 1, 12)
    d, e = jacobi_from_spectrum(lam, w, method=method)
    s = 2.0 ** power
    ds, es = jacobi_from_spectrum(lam * s, w, method=method)
    np.testing.assert_array_equal(ds, d * s)
    np.testing.assert_array_equal(es, e * s)


@pytest.mark.parametrize("scale", [1e-150, 1e150, 1e-200, 1e155, 1e300, 1e-300])
def test_decimal_scaling_gives_the_scaled_matrix(scale):
    """lambda -> s lambda for s = 10^k (not exact in binary): J -> s J to 1e-12."""
    rng = np.random.default_rng(2)
    lam, w = np.sort(rng.uniform(0, 3, 20)), rng.uniform(0.1, 1, 20)
    d, e = jacobi_from_spectrum(lam, w)
    ds, es = jacobi_from_spectrum(lam * scale, w)
    assert _err(ds / scale, es / scale, d, e) <= 1e-12


def test_huge_eigenvalues_give_finite_exact_results():
    """[1e199, 1e200] with equal weights: d = mean of the nodes, e = half their distance
    (finite: the data are scaled by a power of two before anything is squared)."""
    d, e = jacobi_from_spectrum([1e199, 1e200], [1.0, 1.0])
    np.testing.assert_allclose(d, [5.5e199, 5.5e199], rtol=1e-14)
    np.testing.assert_allclose(e, [4.5e199], rtol=1e-14)


@pytest.mark.parametrize("method", ["rkpw", "lanczos", "dense"])
def test_independent_of_data_order(method):
    """The data are sorted first: any permutation gives the identical J."""
    rng = np.random.default_rng(3)
    lam, w = rng.uniform(-5, 5, 25), rng.uniform(0.01, 1, 25)
    ref = jacobi_from_spectrum(lam, w, method=method)
    for _ in range(3):
        perm = rng.permutation(25)
        out = jacobi_from_spectrum(lam[perm], w[perm], method=method)
        np.testing.assert_array_equal(out[0], ref[0])
        np.testing.assert_array_equal(out[1], ref[1])


def test_refusal_names_residual_and_bound():
    """A wrong J is never returned silently: the message gives the value and the bound."""
    n = 80
    lam, w = np.linspace(0.0, 1.0, n), np.full(n, 1.0 / n)
    with pytest.raises(segrocket.IllConditionedError) as info:
        jacobi_from_spectrum(lam, w, method="lanczos")
    text = str(info.value)
    assert "bound" in text and "eigenvalue" in text and "method='lanczos'" in text


def test_highprec_reference_is_converged_and_independent():
    """The mpmath references agree at two precisions, and RKPW at 60 digits reproduces the
    exact Hermite recurrence from the rounded data to the rounding of the data."""
    assert _highprec.converged(lambda dps: _highprec.gauss_rule("hermite", 40, dps)[:2]) < 1e-15
    lam, w, d0, e0 = _highprec.gauss_rule("hermite", 40)
    d, e = _highprec.rkpw(lam, w)
    assert _err(d, e, d0, e0) < 1e-14


def test_check_flag_is_validated():
    with pytest.raises(segrocket.ArgumentTypeError, match="check"):
        jacobi_from_spectrum([0.0, 1.0], [1.0, 1.0], check="yes")
