"""Round trips of random chains against mpmath references (the accuracy contract).

Random free-free chains -> modal data correctly rounded from 80+ digits (mpmath) ->
``equivalent_chain``. The contract: a chain that is returned is within its own
``error_bound = 8 n eps condition`` of the true masses and springs (both levels of the
check), and never refused on the well-conditioned families. The data limit (the error
of an exact 60/120-digit reconstruction from the same doubles) is what rounding the data
costs; ``bench/roundtrip.py`` prints the ratios to it.
"""

import numpy as np
import pytest

import segrocket
from segrocket import equivalent_chain
from segrocket.core import _highprec

EPS = 2.0**-53


def _case(family, n, seed):
    rng = np.random.default_rng(1000 * n + seed)
    if family == "uniform":
        return rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n - 1)
    decades = int(family[3:])
    return 10.0 ** rng.uniform(0, decades, n), 10.0 ** rng.uniform(0, decades, n - 1)


def _rel(x, ref):
    return float(np.max(np.abs(x - ref) / np.abs(ref)))


def _round_trip(family, n, seed):
    m, k = _case(family, n, seed)
    lam, phi = _highprec.chain_modal_data(m, k)
    mr, kr, _ = _highprec.chain_from_modal(lam, phi, phi)
    return m, k, lam, phi, _rel(mr, m), _rel(kr, k)


ACCEPT = [("uniform", n, s) for n in (5, 20) for s in range(2)] + \
         [("log3", n, s) for n in (5, 15) for s in range(2)]
ACCEPT_SLOW = [("uniform", n, s) for n in (10, 30, 40, 50, 60) for s in range(3)] + \
              [("log3", n, s) for n in (10, 20, 25) for s in range(6)]


def _check_accepted(family, n, seed, certify=False):
    """Never refused, and within the stated bound ``error_bound`` of the true chain; the
    bound is itself no wider than the data allow by more than the condition's measure
    (``error_bound <= 8 n condition eps``: it is that, and the condition is finite)."""
    m, k, lam, phi, _data_m, _data_k = _round_trip(family, n, seed)
    chain = equivalent_chain(lam, phi, phi, certify=certify)  # never refused
    ours = max(_rel(chain.masses, m), _rel(chain.springs, k))
    assert ours <= chain.error_bound, (ours, chain.error_bound)
    assert chain.error_bound == 8 * n * EPS * chain.condition
    assert chain.error_bound < 1e-9


@pytest.mark.parametrize("family, n, seed", ACCEPT)
def test_well_conditioned_chains_within_their_stated_bound(family, n, seed):
    _check_accepted(family, n, seed)


@pytest.mark.parametrize("family, n, seed", [
    ("uniform", 20, 1),
    pytest.param("uniform", 40, 0, marks=pytest.mark.slow),
    pytest.param("log3", 25, 1, marks=pytest.mark.slow)])
def test_certified_chains_within_their_stated_bound(family, n, seed):
    """The full certificate returns the same chain, within the same bound."""
    _check_accepted(family, n, seed, certify=True)
    *_, lam, phi, _dm, _dk = _round_trip(family, n, seed)
    full, default = (equivalent_chain(lam, phi, phi, certify=c) for c in (True, False))
    assert np.array_equal(full.masses, default.masses)
    assert full.error_bound == default.error_bound


@pytest.mark.slow
@pytest.mark.parametrize("family, n, seed", ACCEPT_SLOW)
def test_well_conditioned_chains_within_their_stated_bound_more(family, n, seed):
    _check_accepted(family, n, seed)


@pytest.mark.parametrize("family, n, seed", [
    ("log5", 20, 0), ("log8", 10, 0), ("log8", 20, 1),
    pytest.param("log3", 40, 1, marks=pytest.mark.slow),
    pytest.param("log3", 40, 3, marks=pytest.mark.slow)])
def test_wide_spans_accurate_or_refused(family, n, seed):
    """Wider spans: within the stated bound, or IllConditionedError -- never a chain
    off by more than its own error bound."""
    m, k = _case(family, n, seed)
    lam, phi = _highprec.chain_modal_data(m, k)
    mr, kr, _ = _highprec.chain_from_modal(lam, phi, phi)
    message = ""
    try:
        chain = equivalent_chain(lam, phi, phi)
    except segrocket.IllConditionedError as exc:
        message = str(exc)
    if message:
        assert "bound" in message or "max_error" in message or "double range" in message
        return
    ours = max(_rel(chain.masses, m), _rel(chain.springs, k))
    assert ours <= chain.error_bound, (ours, chain.error_bound, _rel(mr, m), _rel(kr, k))


@pytest.mark.parametrize("coupling", [1e-3, 1e-6, 1e-10])
def test_weakly_coupled_subchains(coupling):
    """Two sub-chains joined by a weak spring: the weak spring is recovered to its relative
    accuracy, within the stated bound (a null-vector route loses every digit of it)."""
    rng = np.random.default_rng(7)
    m, k = rng.uniform(0.5, 2.0, 16), rng.uniform(0.5, 2.0, 15)
    k[7] = coupling
    lam, phi = _highprec.chain_modal_data(m, k)
    _mr, kr, _ = _highprec.chain_from_modal(lam, phi, phi)
    chain = equivalent_chain(lam, phi, phi)
    assert max(_rel(chain.springs, k), _rel(chain.masses, m)) <= chain.error_bound
    assert _rel(chain.springs, k) <= 100 * max(_rel(kr, k), chain.condition * EPS)
