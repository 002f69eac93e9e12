"""The levels of the a-posteriori check (segrocket.core._certify): what each guarantees.

The default check decides every eigenvalue (Sturm counts) and compares the weights at a
sample; ``certify=True`` measures every eigenvalue (LAPACK) and compares every weight.
Injected corruptions of J are caught by the level that claims to catch them; results the
default check passes are within their stated bounds of mpmath references.
"""

import numpy as np
import pytest
import scipy.linalg

import segrocket
from segrocket import equivalent_chain, jacobi_from_spectrum
from segrocket.core import _certify, _highprec, _jacobi
from segrocket.core._certify import EPS, SAMPLE, jacobi_check, jacobi_norm, sample_indices


def _scaled(lam, w):
    s = _jacobi.solve_scaled(lam, w, "rkpw")
    return s.x, s.p, s.d, s.e


def _equispaced(n):
    return np.linspace(0.0, 1.0, n), np.full(n, 1.0 / n)


def test_sturm_counts_are_the_eigenvalue_counts():
    """Against LAPACK's eigenvalues of random Jacobi matrices (points away from them)."""
    rng = np.random.default_rng(3)
    for n in (2, 7, 60):
        d, e = rng.standard_normal(n), rng.uniform(0.1, 2.0, n - 1)
        eig = scipy.linalg.eigvalsh_tridiagonal(d, -e)
        sigma = rng.uniform(eig[0] - 1, eig[-1] + 1, 500)
        near = np.min(np.abs(sigma[:, None] - eig[None, :]), axis=1) < 1e-9
        counts = _certify.sturm_counts(d, e, sigma)
        assert np.array_equal(counts[~near], np.searchsorted(eig, sigma[~near]))


def test_eigenvalues_closer_than_the_bound_pass_the_counts():
    """Data eigenvalues closer than tol_lambda (a rigid mode and a 1e-15 one, as two
    weakly coupled sub-chains give): the intervals overlap, the counts still decide."""
    lam, w = np.array([0.0, 1e-15, 1.0, 2.0]), np.array([0.3, 0.2, 0.25, 0.25])
    x, p, d, e = _scaled(lam, w)
    assert 8 * 4 * EPS * jacobi_norm(d, e) > 1e-15
    for certify in (False, True):
        res, bound, _i = jacobi_check(x, p, d, e, certify=certify)["eigenvalues"]
        assert res <= bound
    shifted = d + 1e-3
    assert jacobi_check(x, p, shifted, e)["eigenvalues"][0] > 1e-4


@pytest.mark.parametrize("certify", [False, True])
def test_a_corrupted_entry_is_caught_at_both_levels(certify, monkeypatch):
    """One diagonal entry deep in J moved by 100 tol_lambda: the spectrum moves past the
    bound, and both levels refuse (the message names residual and bound)."""
    lam, w = _equispaced(200)
    solve = _jacobi._rkpw

    def corrupted(x, p):
        alpha, beta = solve(x, p)
        alpha = alpha.copy()
        alpha[150] += 100 * 8 * 200 * EPS * 2.0
        return alpha, beta

    monkeypatch.setattr(_jacobi, "_rkpw", corrupted)
    with pytest.raises(segrocket.IllConditionedError,
                       match=r"\|eig\(J\) - lambda\| = .* above the bound 8 n eps"):
        jacobi_from_spectrum(lam, w, certify=certify)


@pytest.mark.parametrize("certify", [False, True])
def test_a_reversed_matrix_has_the_spectrum_but_not_the_weights(certify):
    """J reversed (same eigenvalues, weights of the last components): both levels refuse
    it on the weights (Gauss-Legendre data, n = 100)."""
    k = np.arange(1, 100)
    lam, U = scipy.linalg.eigh_tridiagonal(np.zeros(100), -k / np.sqrt(4.0 * k * k - 1.0))
    x, p, d, e = _scaled(lam, U[0] ** 2)
    check = jacobi_check(x, p, d[::-1].copy(), e[::-1].copy(), certify=certify)
    assert check["eigenvalues"][0] <= check["eigenvalues"][1]
    assert check["weights"][0] > check["weights"][1]


def test_weights_off_the_sample_are_only_certified_by_certify():
    """Two equal weights off the sample moved by +-1e-6 relative (their sum and every
    other weight kept): the spectrum is right, the default check (weights at the sample
    only) passes, certify=True refuses -- the guarantee of each level as documented."""
    n = 100
    lam, w = _equispaced(n)
    sample = set(sample_indices(w).tolist())
    i, j = [k for k in range(n) if k not in sample][5:7]
    moved = w.copy()
    moved[i] *= 1 + 1e-6
    moved[j] *= 1 - 1e-6
    _x, _p, d, e = _scaled(lam, moved)
    x, p, *_ = _scaled(lam, w)
    default = jacobi_check(x, p, d, e)
    assert default["eigenvalues"][0] <= default["eigenvalues"][1]
    assert default["weights"][0] <= default["weights"][1]
    full = jacobi_check(x, p, d, e, certify=True)
    assert full["weights"][0] > full["weights"][1] and full["weights"][2] in (i, j)


def test_small_matrices_get_every_weight_at_the_default_level():
    """Up to SAMPLE the sample is every index: the weight numbers of both levels agree."""
    lam, w = _equispaced(SAMPLE)
    x, p, d, e = _scaled(lam, w)
    assert np.array_equal(sample_indices(p), np.arange(SAMPLE))
    assert jacobi_check(x, p, d, e)["weights"] == jacobi_check(x, p, d, e,
                                                              certify=True)["weights"]
    assert sample_indices(np.ones(SAMPLE + 1)).size <= SAMPLE


def test_certificate_is_the_check_point_by_point():
    """certify=True's weight residual and bound: those of the twisted factorisation at
    each point alone (J at lambda, lambda -+ tol, and the two probes of J)."""
    lam, w, *_ = _highprec.gauss_rule("hermite", 40)
    x, p, d, e = _scaled(lam, w)
    n = x.shape[0]
    tol = 8 * n * EPS * jacobi_norm(d, e)
    sd1, se1, sd2, se2 = _certify._probe_signs(n)
    probes = [(d + tol * sd1, e * (1 + 8 * n * EPS * se1)),
              (d + tol * sd2, e * (1 + 8 * n * EPS * se2))]
    ratios = []
    for k in range(n):
        at = _certify.twisted_log_weights(d, e, x[k:k + 1])[0][0]
        others = [_certify.twisted_log_weights(d, e, x[k:k + 1] + s)[0][0] for s in (tol, -tol)]
        others += [_certify.twisted_log_weights(dp, ep, x[k:k + 1])[0][0] for dp, ep in probes]
        bound = 8 * n * EPS + n * n * EPS + max(abs(o - at) for o in others)
        ratios.append((abs(at - np.log(p[k])), bound))
    worst = max(range(n), key=lambda k: ratios[k][0] / ratios[k][1])
    res, bound, index = jacobi_check(x, p, d, e, certify=True)["weights"]
    assert index == worst
    assert res == pytest.approx(ratios[worst][0], rel=1e-12, abs=1e-15)
    assert bound == pytest.approx(ratios[worst][1], rel=1e-12)
    eig = scipy.linalg.eigvalsh_tridiagonal(d, -e)
    assert jacobi_check(x, p, d, e, certify=True)["eigenvalues"][0] == np.abs(eig - x).max()


@pytest.mark.parametrize("family, n", [
    ("legendre", 60), ("laguerre", 50),
    pytest.param("legendre", 100, marks=pytest.mark.slow),
    pytest.param("hermite", 100, marks=pytest.mark.slow)])
def test_default_check_passes_results_within_the_bound_of_mpmath(family, n):
    """Gauss rules with 60-digit references (bench/roundtrip.py families): the result of
    the default check has every eigenvalue within 8 n eps ||J|| of the data, and is within
    1e-12 ||J*|| of the true Jacobi matrix (the round-trip bench's bar)."""
    lam, w, d0, e0 = _highprec.gauss_rule(family, n)
    d, e = jacobi_from_spectrum(lam, w)
    eig = scipy.linalg.eigvalsh_tridiagonal(d, -e)
    assert np.abs(eig - lam).max() <= 8 * n * EPS * jacobi_norm(d, e)
    norm = jacobi_norm(d0, e0)
    assert max(np.abs(d - d0).max(), np.abs(e - e0).max()) <= 1e-12 * norm


def test_chain_levels_share_condition_and_bound(vega):
    """The condition and error_bound of a chain do not depend on the level; the residuals
    of the full certificate cover every mode."""
    default = segrocket.rocket_chain(vega, "delta", "alpha1")
    full = segrocket.rocket_chain(vega, "delta", "alpha1", certify=True)
    assert (default.condition, default.error_bound) == (full.condition, full.error_bound)
    assert np.array_equal(default.masses, full.masses)
    assert full.residuals["weights"] <= 1e-13


def test_chain_of_a_corrupted_solve_is_refused(monkeypatch):
    """A corrupted co-diagonal in the chain's solves: the default check refuses it."""
    solve = _jacobi._rkpw

    def corrupted(x, p):
        alpha, beta = solve(x, p)
        beta = beta.copy()
        beta[len(beta) // 2] *= 1.001
        return alpha, beta

    lam, bc = np.linspace(0.0, 1.0, 40), np.full(40, np.sqrt(1.0 / 40))
    equivalent_chain(lam, bc, bc)
    monkeypatch.setattr(_jacobi, "_rkpw", corrupted)
    with pytest.raises(segrocket.IllConditionedError, match="does not reproduce"):
        equivalent_chain(lam, bc, bc)


def test_certify_is_validated(vega):
    with pytest.raises(segrocket.OptionError, match="certify=True asks for the full check"):
        jacobi_from_spectrum([0.0, 1.0], [1.0, 1.0], check=False, certify=True)
    for call in (lambda: jacobi_from_spectrum([0.0, 1.0], [1.0, 1.0], certify="yes"),
                 lambda: equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0], certify=1),
                 lambda: segrocket.rocket_chain(vega, "delta", "alpha1", certify=None)):
        with pytest.raises(segrocket.ArgumentTypeError, match="certify must be True or False"):
            call()
