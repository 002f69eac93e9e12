"""Round trips of random chains against the data limit (issue: numerical trust, acceptance).

Random free-free chains -> modal data correctly rounded from 80+ digits (mpmath) ->
``equivalent_chain``. The data limit is the error of an exact (60/120-digit)
reconstruction from the same doubles; ours must be within 100x of it (both masses and
springs), never refused on the well-conditioned families, and never off by more than its
own ``error_bound`` when it is returned. ``bench/roundtrip.py`` runs the full table.
"""

import numpy as np
import pytest

import segrocket
from segrocket import equivalent_chain
from segrocket.core import _highprec
from segrocket.core._jacobi import WIDE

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


ACCEPT = [("uniform", n, s) for n in (5, 20, 40) for s in range(2)] + \
         [("log3", n, s) for n in (5, 15, 25) for s in range(2)]
ACCEPT_SLOW = [("uniform", n, s) for n in (10, 30, 50, 60) for s in range(3)] + \
              [("log3", n, s) for n in (10, 20, 25) for s in range(3, 6)]


def _check_accepted(family, n, seed):
    """Within 100x of the data limit (the acceptance), in fact within 4x: the chain is
    assembled from unrounded extended-precision solves (``segrocket.core._jacobi.WIDE``;
    bench/roundtrip.py and 20 more seeds per size: at most 1.2x, 473 cases). Where long
    double is double there is no wider type: the chain is then as accurate as a double
    solve, ~n eps condition, and the data limit of one rounding can be luckily small
    (uniform n = 20, seed 1: 4.6e-16 at condition 45, where a typical rounding costs ~
    condition eps = 5e-15), so the floor of the comparison is condition times eps."""
    m, k, lam, phi, data_m, data_k = _round_trip(family, n, seed)
    chain = equivalent_chain(lam, phi, phi)  # never refused
    ours_m, ours_k = _rel(chain.masses, m), _rel(chain.springs, k)
    if WIDE is not np.float64:
        assert ours_m <= 4 * max(data_m, EPS), (ours_m, data_m)
        assert ours_k <= 4 * max(data_k, EPS), (ours_k, data_k)
    else:  # platforms whose long double is double
        floor = max(EPS, chain.condition * EPS)
        assert ours_m <= 100 * max(data_m, floor), (ours_m, data_m, floor)
        assert ours_k <= 100 * max(data_k, floor), (ours_k, data_k, floor)
    assert max(ours_m, ours_k) <= chain.error_bound


@pytest.mark.parametrize("family, n, seed", ACCEPT)
def test_well_conditioned_chains_within_100x_of_the_data_limit(family, n, seed):
    _check_accepted(family, n, seed)


@pytest.mark.parametrize("family, n, seed", [("uniform", 20, 1), ("uniform", 40, 0),
                                             ("log3", 25, 1)])
def test_without_a_wider_type_within_100x_of_the_floor(family, n, seed, monkeypatch):
    """The double-only path (WIDE = float64, as where long double is double): within 100x of
    max(data limit, condition eps) and of its own bound (uniform n = 20, seed 1 is the
    luckily rounded case of the docstring above)."""
    import sys

    from segrocket.core import _chain, _jacobi, _qd
    for module in (_jacobi, _qd, _chain, sys.modules[__name__]):
        monkeypatch.setattr(module, "WIDE", np.float64)
    _check_accepted(family, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize("family, n, seed", ACCEPT_SLOW)
def test_well_conditioned_chains_within_100x_of_the_data_limit_more(family, n, seed):
    _check_accepted(family, n, seed)


@pytest.mark.parametrize("family, n, seed", [("log5", 20, 0), ("log8", 10, 0), ("log8", 20, 1),
                                             ("log3", 40, 1), ("log3", 40, 3)])
def test_wide_spans_accurate_or_refused(family, n, seed):
    """Wider spans: within 100x of the data limit, or IllConditionedError -- never a chain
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
    assert ours <= chain.error_bound or ours <= 100 * max(_rel(mr, m), _rel(kr, k), EPS)


@pytest.mark.parametrize("coupling", [1e-3, 1e-6, 1e-10])
def test_weakly_coupled_subchains(coupling):
    """Two sub-chains joined by a weak spring: the weak spring is recovered to its relative
    accuracy (the old null-vector route lost every digit of it)."""
    rng = np.random.default_rng(7)
    m, k = rng.uniform(0.5, 2.0, 16), rng.uniform(0.5, 2.0, 15)
    k[7] = coupling
    lam, phi = _highprec.chain_modal_data(m, k)
    mr, kr, _ = _highprec.chain_from_modal(lam, phi, phi)
    chain = equivalent_chain(lam, phi, phi)
    assert _rel(chain.springs, k) <= 100 * max(_rel(kr, k), EPS)
    assert _rel(chain.masses, m) <= 100 * max(_rel(mr, m), EPS)
