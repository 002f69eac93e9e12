"""Modal form of the rocket (Eq. 34, 35) and spectrum errors."""

from fractions import Fraction

import numpy as np
import pytest

import segrocket
from segrocket import derive, modal_form
from segrocket.app._paper_data import EIGENVALUES, EQ34_B, EQ35_C, within_printed


def test_eq34_eigenvalues_exact_fractions(vega_modal):
    """Eq. 34 eigenvalues are 0, 674/11 and 5244/17 with Table 1 values."""
    exact = [0.0, float(Fraction(674, 11)), float(Fraction(5244, 17))]
    np.testing.assert_allclose(vega_modal.eigenvalues, exact, rtol=1e-12, atol=0)
    assert vega_modal.eigenvalues[0] == 0.0  # the rigid-body mode is exactly zero


def test_eq34_eigenvalues_vs_printed_and_the_309_misprint(vega_modal):
    """Eq. 34 prints 0, 61.3, 309.0: the first two agree; 309.0 is a misprint for 308.47.

    No reading of the model gives both 61.3 and 309.0, and Table 2 is only reproduced
    with 308.47 (see test_chain.py), so the printed third eigenvalue is wrong.
    """
    lam = vega_modal.eigenvalues
    assert within_printed(lam[0], EIGENVALUES[0]) and within_printed(lam[1], EIGENVALUES[1])
    assert not within_printed(lam[2], EIGENVALUES[2])
    assert within_printed(lam[2], "308.5")


def test_eq34_b_to_printed_digits(vega_modal):
    """Eq. 34: all 12 entries of b = V^-1 M^-1 B, to the printed digits."""
    for i, row in enumerate(EQ34_B):
        for j, text in enumerate(row):
            assert within_printed(vega_modal.b[i, j], text), (i, j, vega_modal.b[i, j], text)


def test_eq35_c_to_printed_digits(vega_modal):
    """Eq. 35: all 9 entries of c = C V, to the printed digits."""
    for i, row in enumerate(EQ35_C):
        for j, text in enumerate(row):
            assert within_printed(vega_modal.c[i, j], text), (i, j, vega_modal.c[i, j], text)


def test_modes_are_unit_norm_with_last_component_positive(vega_modal):
    V = vega_modal.modes
    np.testing.assert_allclose(np.linalg.norm(V, axis=0), 1.0, rtol=1e-14)
    assert np.all(V[-1] > 0) or np.all(V[-1][V[-1] != 0] > 0)


def test_modal_form_diagonalises_independently():
    """Check against a dense route: V^-1 M^-1 K V is diagonal with the eigenvalues."""
    rocket = derive(4).numeric()
    modal = modal_form(rocket)
    V = modal.modes
    D = np.linalg.solve(V, np.linalg.solve(rocket.M, rocket.K) @ V)
    scale = modal.eigenvalues.max()
    np.testing.assert_allclose(D, np.diag(modal.eigenvalues), atol=1e-9 * scale)


def test_modal_statespace_matches_modal_sum(vega_modal):
    ss = vega_modal.to_statespace()
    s = 1j * 3.7
    G = ss.C @ np.linalg.solve(s * np.eye(6) - ss.A, ss.B)
    expected = vega_modal.c @ np.diag(1 / (s**2 + vega_modal.eigenvalues)) @ vega_modal.b
    np.testing.assert_allclose(G, expected, rtol=1e-10)


def test_generic_arrays_and_names():
    modal = modal_form(np.eye(2), [[1.0, -1.0], [-1.0, 1.0]], [1.0, 0.0], [1.0, 0.0])
    np.testing.assert_allclose(modal.eigenvalues, [0.0, 2.0], atol=1e-15)
    assert modal.inputs == ("u1",) and modal.outputs == ("y1",)
    assert "ModalSystem(n=2" in repr(modal) and "<table>" in modal._repr_html_()


def test_divergence_is_named():
    """N = 3 with T above 6 k / h = 3.6e7 N: an eigenvalue crosses zero (divergence)."""
    with pytest.raises(segrocket.SpectrumError, match=r"negative.*divergence"):
        modal_form(derive(3).numeric({"T": 3.7e7}))
    modal_form(derive(3).numeric({"T": 3.5e7}))  # still stable just below


def test_flutter_is_named():
    """N = 4: the first loss of stability is a complex pair (flutter), near T = 2.45e7 N."""
    modal_form(derive(4).numeric({"T": 2.4e7}))
    with pytest.raises(segrocket.SpectrumError, match="complex: flutter"):
        modal_form(derive(4).numeric({"T": 2.5e7}))


def test_repeated_eigenvalues_rejected():
    with pytest.raises(segrocket.SpectrumError, match="repeated"):
        modal_form(np.eye(2), np.eye(2), np.ones((2, 1)), np.ones((1, 2)))


@pytest.mark.parametrize("args, error, match", [
    ((np.eye(2), np.eye(3), np.ones((2, 1)), np.ones((1, 2))),
     segrocket.ShapeError, "K must have shape"),
    ((np.eye(2), np.eye(2), np.ones((3, 1)), np.ones((1, 2))),
     segrocket.ShapeError, "B must have shape"),
    ((np.eye(2), np.diag([1.0, np.nan]), np.ones((2, 1)), np.ones((1, 2))),
     segrocket.DataError, "K must be finite"),
    ((np.eye(2), np.diag([1.0, 2.0]), np.ones((2, 1)), np.ones((1, 3))),
     segrocket.ShapeError, "C must have shape"),
])
def test_bad_shapes_and_values(args, error, match):
    with pytest.raises(error, match=match):
        modal_form(*args)


def test_name_count_mismatch():
    with pytest.raises(segrocket.ShapeError, match="input names"):
        modal_form(np.eye(2), np.diag([1.0, 2.0]), np.ones((2, 1)), np.ones((1, 2)),
                   inputs=["a", "b"])


def _beam30(n):
    """The 30 m vehicle of the scale checks: 1.5e5 kg, EI = 6e8 N m^2, 2.3 MN of thrust."""
    return segrocket.rocket_matrices(n, segrocket.beam_parameters(
        n, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))


@pytest.mark.parametrize("n, seed", [(8, 1), (12, 2)])
def test_bounds_cover_the_40_digit_truth(n, seed):
    """Random non-uniform rockets: every eigenvalue and every product b_i c_i (the modal
    residue, independent of the scaling of the mode) is within its stated bound of
    mpmath's 40-digit eigen-decomposition of M^-1 K."""
    mp = pytest.importorskip("mpmath")
    rng = np.random.default_rng(seed)
    params = {"m": tuple(rng.uniform(1e4, 3e4, n)), "I": tuple(rng.uniform(1e5, 1e6, n)),
              "h": tuple(rng.uniform(1.0, 4.0, n)), "k": tuple(rng.uniform(5e7, 2e8, n - 1)),
              "T": float(rng.uniform(1e5, 2e6))}
    rocket = segrocket.rocket_matrices(n, params)
    modal = modal_form(rocket)
    with mp.workdps(40):
        A = mp.inverse(mp.matrix(rocket.M.tolist())) * mp.matrix(rocket.K.tolist())
        vals, vecs = mp.eig(A)
        left = mp.inverse(vecs) * mp.inverse(mp.matrix(rocket.M.tolist()))  # rows: V^-1 M^-1
        order = sorted(range(n), key=lambda i: float(mp.re(vals[i])))
        lam = np.array([float(mp.re(vals[i])) for i in order])
        j, k = rocket.inputs.index("delta"), rocket.outputs.index("alpha1")
        Bm, Cm = mp.matrix(rocket.B.tolist()), mp.matrix(rocket.C.tolist())
        res = np.array([float(mp.re(mp.fsum(Cm[k, q] * vecs[q, i] for q in range(n))
                                    * mp.fsum(left[i, q] * Bm[q, j] for q in range(n))))
                        for i in order])
    assert np.all(np.abs(modal.eigenvalues - lam) <= modal.eigenvalue_bound)
    prod = modal.b[:, j] * modal.c[k]
    assert np.all(np.abs(prod - res) <= modal.product_bound(j, k))


def _refined_qz(rocket):
    """scipy's QZ eigenvalues, each corrected by its two-sided Rayleigh quotient with
    residuals in extended precision (error second order in QZ's: ~1e-12 relative)."""
    import scipy.linalg
    w, left, right = scipy.linalg.eig(rocket.K, rocket.M, left=True)
    ld = np.longdouble
    M, K = rocket.M.astype(ld), rocket.K.astype(ld)
    x, y, lam = right.real.astype(ld), left.real.astype(ld), w.real.astype(ld)
    r = K @ x - (M @ x) * lam
    lam = lam + np.einsum("ij,ij->j", y, r) / np.einsum("ij,ij->j", y, M @ x)
    return np.sort(lam.astype(float))


def test_n200_spectrum_distinct_and_chain_by_the_sign_condition():
    """N = 200: the modal form exists (its eigenvalues agree with scipy's QZ within the
    bounds), one rigid mode, and (delta, alpha1) has a chain (Eq. 30 holds beyond the
    per-mode bounds)."""
    rocket = _beam30(200)
    modal = modal_form(rocket)
    qz = _refined_qz(rocket)
    assert np.count_nonzero(modal.eigenvalues == 0) == 1
    assert np.all(np.abs(modal.eigenvalues[1:] - qz[1:])
                  <= modal.eigenvalue_bound[1:] + 1e-11 * qz[1:])
    assert np.all(np.diff(modal.eigenvalues) > 10 * (modal.eigenvalue_bound[1:]
                                                      + modal.eigenvalue_bound[:-1]))
    chain = segrocket.rocket_chain(rocket, "delta", "alpha1", modal=modal)
    assert chain.sign == 1 and chain.n == 200


@pytest.mark.slow
def test_n1000_modal_form():
    """N = 1000: one rigid mode and every neighbouring pair of eigenvalues separated by more
    than their bounds (so the spectrum is decided distinct by the bounds, not assumed); the
    agreement of the bounds with refined QZ is checked at N = 200 in the default run."""
    rocket = _beam30(1000)
    modal = modal_form(rocket)
    assert np.count_nonzero(modal.eigenvalues == 0) == 1
    assert np.all(np.diff(modal.eigenvalues) > modal.eigenvalue_bound[1:]
                  + modal.eigenvalue_bound[:-1])
