"""Sign screening of the 12 actuator/sensor pairs (Eq. 30, 31; Section 4)."""

import numpy as np
import pytest

import segrocket
from segrocket import derive, screen
from segrocket.core._screening import feasible_count, sign_condition


@pytest.fixture(scope="module")
def pairs(vega_modal):
    return screen(vega_modal)


def test_exactly_three_of_twelve_pairs_are_feasible(pairs):
    """Section 4: only (delta, alpha1), (-f2, alpha2) and (-f3, alpha3) satisfy Eq. 30/31."""
    assert len(pairs) == 12
    assert [(p.signed_input, p.output) for p in pairs.feasible] == [
        ("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3")]
    assert [p.sign for p in pairs.feasible] == [1, -1, -1]


def test_failing_pairs_say_which_modes(pairs):
    p = pairs.get("delta", "alpha2")
    assert not p.feasible and p.sign == 0
    assert p.positive_modes == (1, 2) and p.negative_modes == (3,)
    assert "positive for mode(s) 1, 2, negative for mode(s) 3" in p.reason


def test_zero_product_means_uncontrollable_or_unobservable():
    sign, reason, zero, _pos, _neg = sign_condition([1.0, 0.0, 2.0])
    assert sign == 0 and zero == (2,) and "uncontrollable or unobservable" in reason


def test_all_negative_is_eq31():
    assert sign_condition(np.array([-1.0, -2.0]))[0] == -1


def test_table_is_aligned(pairs):
    lines = pairs.table().splitlines()
    assert len(lines) == 13
    assert lines[0].startswith("input") and "feasible" in lines[0]
    assert "Screening(12 pairs, 3 feasible)" in repr(pairs)


def test_screen_type_error():
    with pytest.raises(segrocket.ArgumentTypeError, match="modal must be a ModalSystem"):
        screen(derive(3).numeric())


@pytest.mark.parametrize(("n", "params"), [
    (2, {}), (5, {}), (3, {"T": 0.0}), (4, {"s": 0.0}), (3, {"h": (1.0, 30.0, 2.0)}),
    (3, {"k": (6.3e7, 5.7e7), "m": (5.2e4, 4.9e4, 5.0e4), "T": 2.35e6})])
def test_feasible_count_is_the_screenings_count(n, params):
    """``feasible_count`` (every pair's sign condition at once) counts the pairs that
    ``screen`` finds feasible (Eq. 30/31, each pair's sign_condition)."""
    modal = segrocket.modal_form(segrocket.rocket_matrices(n, params))
    assert feasible_count(modal) == len(screen(modal).feasible)


def test_feasible_count_refuses_what_is_not_a_modal_system():
    with pytest.raises(segrocket.ArgumentTypeError, match="modal"):
        feasible_count("modal")
