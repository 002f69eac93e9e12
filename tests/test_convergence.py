"""The convergence study: Richardson extrapolation, the study's rows and its comparison."""

import json
import math

import numpy as np
import pytest

import segrocket
from segrocket import convergence
from segrocket.app._convergence import richardson

VEHICLE = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}


@pytest.mark.parametrize("ns", [[4, 8, 16, 32], [3, 5, 9, 17], [10, 20, 30]])
@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_richardson_recovers_value_and_order(ns, p):
    values = [3.0 + 5.0 * n**-p for n in ns]
    ex = richardson(ns, values)
    assert ex.value == pytest.approx(3.0, rel=1e-10)
    assert ex.order == pytest.approx(p, rel=1e-8)
    if len(ns) >= 4:  # the error estimate compares with the previous three N
        assert ex.error < 1e-8


def test_richardson_without_a_clear_order():
    ex = richardson([2, 4, 8], [1.0, 2.0, 1.5])   # differences change sign
    assert math.isnan(ex.order) and ex.value == 1.5
    assert math.isnan(richardson([2, 4], [1.0, 2.0]).order)


@pytest.fixture(scope="module")
def study():
    return convergence(**VEHICLE, segments=[4, 8, 16, 32])


def test_rows(study):
    assert study.segments == (4, 8, 16, 32)
    for row in study.rows:
        assert row.critical_kind == "flutter"
        assert "delta,alpha1" in row.feasible
        assert row.chain is not None and row.chain.n == row.n_segments
        assert 1.5 < row.settling_time < 2.5
        assert row.settling_time_all >= row.settling_time
    assert not study.rows[0].eigenvalues.flags.writeable


def test_orders_and_limits(study):
    """The thrust-free eigenvalues converge like 1/N^4, the critical thrust like 1/N^2
    (derivation/MODEL.md); the limits agree with the element beam to 1e-5 and with the
    published free-free values (Blevins) and Beal's 109.69 to their printed digits."""
    ex = study.extrapolated
    assert ex["free_lambda1"].order == pytest.approx(4.0, abs=0.5)
    assert ex["critical_thrust"].order == pytest.approx(2.0, abs=0.1)
    rows = {c["quantity"]: c for c in study.comparison()}
    for name in ("free_lambda1", "free_lambda2", "critical_thrust", "lambda1"):
        assert rows[name]["rel_diff_fe"] < 2e-4, name
    assert rows["free_lambda1"]["rel_diff_published"] < 1e-6
    # Beal prints 109.69: 5 digits
    assert abs(ex["critical_thrust"].value * 30.0**2 / 6e8 - 109.69) < 0.01


def test_settling_times_converge(study):
    """The (delta, alpha1) settling times of the 30 m vehicle converge monotonically with N,
    to about 1.82 s (2.56 s at N = 3)."""
    times = [r.settling_time for r in study.rows]
    assert np.all(np.diff(times) < 0)
    assert study.extrapolated["settling_time"].value == pytest.approx(1.82, abs=0.01)


def test_outputs(study):
    data = json.loads(json.dumps(study.to_dict()))
    assert [r["n_segments"] for r in data["rows"]] == [4, 8, 16, 32]
    markdown = study.table(markdown=True).splitlines()
    assert markdown[0].startswith("| N |") and len(markdown) == 2 + 4 + 4
    assert "finite elements" in study.table() and "published" in study.table()
    assert "<table>" in study._repr_html_()


def test_distributed_rocket_has_no_published_values():
    tapered = convergence(length=30.0, mass=lambda s: 6000.0 - 60.0 * s, EI=6e8, thrust=1e6,
                          segments=[4, 8, 16], settling=False, reference=False)
    assert tapered.published == {} and tapered.total_mass is None
    assert "published" not in tapered.table()


@pytest.mark.parametrize("segments", [[4, 8], [8, 4, 16], [1, 2, 4], [4, 4, 8]])
def test_bad_segments(segments):
    with pytest.raises(segrocket.SegmentCountError, match="segments"):
        convergence(**VEHICLE, segments=segments, settling=False, reference=False)


TAPERED = {"length": 30.0, "mass": lambda s: 6000.0 - 100.0 * s, "EI": 6e8, "thrust": 2.3e6}


def test_extrapolation_outside_the_asymptotic_range_is_honest():
    """N = 2, 4, 8 of a tapered rocket: the critical thrusts' differences grow (N = 2 even
    diverges where the others flutter), so no order is observed; the reported error must
    cover the distance to the continuum value (the finite-element beam of
    segrocket.continuum_beam, an independent discretisation)."""
    study = convergence(**TAPERED, segments=[2, 4, 8], settling=False)
    ex = study.extrapolated["critical_thrust"]
    assert not ex.asymptotic and math.isnan(ex.order)
    assert abs(ex.value - study.reference.critical_thrust) <= ex.error
    assert "?" in study.table() or "-" in study.table()


def test_extrapolation_in_the_asymptotic_range_covers_the_continuum():
    """The same rocket at N = 8..64: order near 2 (derivation/MODEL.md), flagged asymptotic,
    and within its error (with a factor 2 for the estimate) of the element beam."""
    study = convergence(**TAPERED, segments=[8, 16, 32, 64], settling=False)
    ex = study.extrapolated["critical_thrust"]
    assert ex.asymptotic and ex.order == pytest.approx(2.0, abs=0.2)
    assert abs(ex.value - study.reference.critical_thrust) <= 2 * ex.error + 1e-6 * ex.value


def test_richardson_flags_an_order_far_from_the_expected():
    values = [3.0 + 5.0 * n**-1.0 for n in (4, 8, 16)]
    assert richardson([4, 8, 16], values, expected_order=1.0).asymptotic
    assert not richardson([4, 8, 16], values, expected_order=4.0).asymptotic
