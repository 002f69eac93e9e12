"""The tolerance design: exact decisions on user data, bounds from
the computation for computed data, messages with values and bounds, and chains that are
accurate or refused (mpmath references from segrocket.core._highprec)."""

import numpy as np
import pytest

import segrocket
from segrocket import ModalSystem, equivalent_chain, modal_form, screen
from segrocket.core import _highprec


def _rel(x, ref):
    return float(np.max(np.abs(x - ref) / np.abs(ref)))


def _chain_matrices(m, k):
    kk = np.concatenate([[0.0], k, [0.0]])
    return np.diag(m), np.diag(kk[:-1] + kk[1:]) - np.diag(k, 1) - np.diag(k, -1)


@pytest.fixture(scope="module")
def chain30():
    """A free-free chain of 30 masses, masses and springs uniform in
    [0.5, 2], modal data correctly rounded from 60+ digits."""
    rng = np.random.default_rng(30)
    m, k = rng.uniform(0.5, 2.0, 30), rng.uniform(0.5, 2.0, 29)
    lam, phi = _highprec.chain_modal_data(m, k)
    return m, k, lam, phi


def test_tiny_products_of_exact_data_are_not_called_zero(chain30):
    """b_i c_i down to 1e-30 are data, not zeros: the chain comes back, within its stated
    bound of the 60-digit truth (and within 100x of the data limit or condition eps)."""
    m, k, lam, phi = chain30
    assert (phi * phi).min() < 1e-20
    chain = equivalent_chain(lam, phi, phi)
    mr, kr, _ = _highprec.chain_from_modal(lam, phi, phi)
    eps = 2.0**-53
    floor = max(eps, chain.condition * eps)
    assert _rel(chain.masses, m) <= 100 * max(_rel(mr, m), floor)
    assert _rel(chain.springs, k) <= 100 * max(_rel(kr, k), floor)
    assert max(_rel(chain.masses, m), _rel(chain.springs, k)) <= chain.error_bound


def test_modal_form_bounds_hold_and_decide(chain30):
    """modal_form's error bounds cover the true errors of its eigenvalues and products
    (against 60-digit modal data); products within their bound are reported with value and
    bound, never as '= 0'."""
    m, k, lam, phi = chain30
    e1 = np.eye(30)[0]
    modal = modal_form(*_chain_matrices(m, k), e1, e1)
    err = np.abs(modal.eigenvalues - lam)
    assert np.all(err <= modal.eigenvalue_bound)
    prod, bound = modal.b[:, 0] * modal.c[0], modal.product_bound(0, 0)
    assert np.all(np.abs(prod - phi**2) <= bound)
    verdict = screen(modal)[0]
    if not verdict.feasible:
        assert "within the" in verdict.reason and "= 0 exactly" not in verdict.reason


def test_screen_messages_give_value_and_bound():
    modal = ModalSystem(np.array([0.0, 1.0, 2.0]), np.eye(3), np.array([[1.0], [3.2e-21], [1.0]]),
                        np.array([[1.0, 1.0, 1.0]]), ("u",), ("y",),
                        b_bound=np.array([[1e-17], [4e-17], [1e-17]]))
    reason = screen(modal)[0].reason
    assert "b_i c_i = 3.2e-21 for mode 2, within the 4e-17 accuracy bound" in reason
    exact = ModalSystem(np.array([0.0, 1.0]), np.eye(2), np.array([[1.0], [0.0]]),
                        np.array([[1.0, 1.0]]), ("u",), ("y",))
    assert "b_i c_i = 0 exactly for mode(s) 2" in screen(exact)[0].reason
    assert screen(modal, zero_rtol=0.0)[0].feasible  # the override: exact zeros only


def test_user_eigenvalues_are_taken_as_given():
    """A smallest eigenvalue 1e-9 of the largest is not zeroed: it is a grounded chain with
    a soft ground spring."""
    chain = equivalent_chain([1e-9, 1.0, 2.0], [0.3, 0.3, 0.4], [1.0, 1.0, 1.0])
    assert chain.grounded and chain.ground_spring > 0
    with pytest.raises(segrocket.SpectrumError, match=r"are repeated \(equal\)"):
        equivalent_chain([0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    with pytest.raises(segrocket.SpectrumError, match="within the sum"):
        equivalent_chain([0.0, 1.0, 1.0 + 1e-9], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0],
                         eigenvalue_bound=[0.0, 1e-9, 1e-9])


@pytest.mark.parametrize("scale", [1e150, 1e-150])
def test_scaled_eigenvalues_give_the_same_chain(chain30, scale):
    """lambda -> s lambda (s = 10^+-150): masses equal, springs scaled, to 1e-12."""
    _m, _k, lam, phi = chain30
    ref = equivalent_chain(lam, phi, phi)
    out = equivalent_chain(lam * scale, phi, phi)
    assert _rel(out.masses, ref.masses) <= 1e-12
    assert _rel(out.springs / scale, ref.springs) <= 1e-12


def test_tiny_eigenvalues_accurate_or_refused():
    """[1e-300, 2e-300]: the chain reproduces its data."""
    chain = equivalent_chain([1e-300, 2e-300], [1.0, 1.0], [1.0, 1.0])
    J2 = np.linalg.eigvals(np.linalg.solve(chain.mass_matrix(), chain.stiffness_matrix()
                                           * 1e300))
    np.testing.assert_allclose(np.sort(J2.real), [1.0, 2.0], rtol=1e-12)


def test_underflowing_weight_is_refused_not_called_zero():
    """A product that underflows to 0 is a data error (not "b_i c_i = 0"); one that is
    subnormal cannot be a weight of the Jacobi matrix to double accuracy."""
    with pytest.raises(segrocket.DataError, match="underflows the double range for mode 2"):
        equivalent_chain([0.0, 1.0, 2.0], [1.0, 1e-170, 1.0], [1.0, 1e-170, 1.0])
    with pytest.raises(segrocket.IllConditionedError, match="below the normal double range"):
        equivalent_chain([0.0, 1.0, 2.0], [1.0, 1e-155, 1.0], [1.0, 1e-155, 1.0])


def test_modal_form_rtol_override_restores_the_fixed_rule():
    """rtol = 1e-8 calls eigenvalues 1e-9 apart repeated; the bounds do not."""
    K = np.diag([1.0, 1.0 + 1e-9, 3.0])
    B, C = np.ones((3, 1)), np.ones((1, 3))
    assert modal_form(np.eye(3), K, B, C).n_modes == 3
    with pytest.raises(segrocket.SpectrumError, match="rtol = 1e-08 relative"):
        modal_form(np.eye(3), K, B, C, rtol=1e-8)


def test_vega_chains_carry_condition_and_bound():
    vega = segrocket.derive(3).numeric()
    chain = segrocket.rocket_chain(vega, "delta", "alpha1")
    assert 1 <= chain.condition < 100 and chain.error_bound < 1e-13
    assert chain.residual < 1e-13
