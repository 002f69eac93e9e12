"""Thrusters placed along their segments: the parameter ``s``.

Thruster f_i acts at ``s_i h_i`` above the base of segment i (``s = 1``: the top, the
paper's model). The checks: the symbolic model with positions is the paper's at ``s = 1``
(exactly), the two oracle derivations (tests/symbolic_oracles.py) agree with it with the
positions as symbols (exactly), the numeric route agrees with the symbolic one, and two
properties that follow from the geometry alone (not from any formula of the package): B's
thruster column is affine in s between the base and the top of the segment, and a thruster
at the base of segment i + 1 is at the same point, in the same direction at the operating
point, as one at the top of segment i.
"""

import pickle

import numpy as np
import pytest
import sympy as sp

import segrocket
from segrocket import ParameterError, beam_parameters, derive, derive_nonlinear, rocket_matrices
from segrocket.model import _cache as cache
from segrocket.symbolic._canonical import canonical_matrix
from symbolic_oracles import oracle_rocket

#: (N, uniform) of the models derived here (small: the default run stays fast).
MODELS = [(1, True), (2, True), (3, True), (4, True), (2, False), (3, False)]

#: Per-segment values of the non-uniform checks (bottom first), far from uniform.
PER_SEGMENT = {"m": [6.0e4, 4.5e4, 3.0e4, 2.0e4], "I": [7.0e5, 5.0e5, 3.5e5, 2.0e5],
               "h": [12.0, 10.0, 8.0, 6.0], "k": [8.0e7, 6.0e7, 4.0e7], "T": 2.0e6}


def _per_segment(n):
    return {key: (value if key == "T" else value[:n - 1] if key == "k" else value[:n])
            for key, value in PER_SEGMENT.items()}


def _position_symbols(rocket):
    return [p for p in rocket.parameters if p.name == "s" or p.name.startswith("s_")]


# --- the symbolic model -----------------------------------------------------------------

@pytest.mark.parametrize("n, uniform", MODELS)
def test_positions_at_the_top_are_the_paper_model_exactly(n, uniform):
    """derive(N, thruster_positions=True) with s = 1 substituted is derive(N), entry by entry
    (``==`` after the canonical form); M, K and C do not contain s at all."""
    placed, plain = derive(n, uniform=uniform, thruster_positions=True), derive(n, uniform=uniform)
    s = _position_symbols(placed)
    assert len(s) == (1 if uniform else n)
    for name in "MKC":
        assert getattr(placed, name) == getattr(plain, name), name
    at_top = canonical_matrix(placed.B.xreplace(dict.fromkeys(s, sp.S.One)), plain.parameters)
    assert at_top == plain.B
    assert placed.B != plain.B  # the symbols are there


@pytest.mark.parametrize("n, uniform", MODELS)
def test_fast_kane_identical_to_closed_form_with_positions(n, uniform):
    """Fast Kane == closed form (independent geometry) with the position symbols, exactly."""
    fast = derive(n, uniform=uniform, thruster_positions=True, cache=False)
    oracle = oracle_rocket(n, uniform, route="closed-form", positions=True)
    for name in "MKBC":
        assert getattr(fast, name) == getattr(oracle, name), name


@pytest.mark.parametrize("n, uniform", [
    (1, True), (2, True),
    pytest.param(3, True, marks=pytest.mark.slow),  # seconds each from N = 3
    (2, False), pytest.param(3, False, marks=pytest.mark.slow)])
def test_fast_kane_identical_to_straightforward_kane_with_positions(n, uniform):
    """Fast Kane == KanesMethod.linearize of the full nonlinear model (chained frames, the
    thruster point walked up the segment axis), with the position symbols, exactly."""
    fast = derive(n, uniform=uniform, thruster_positions=True)
    oracle = oracle_rocket(n, uniform, route="straightforward", positions=True)
    for name in "MKBC":
        assert getattr(fast, name) == getattr(oracle, name), name


@pytest.mark.parametrize("n, uniform", MODELS)
def test_symbolic_thruster_column_is_affine_between_base_and_top(n, uniform):
    """Every thruster column b(s) of the symbolic B satisfies b(s) = (1 - s) b(0) + s b(1)
    exactly, and the gimbal column does not depend on s."""
    rocket = derive(n, uniform=uniform, thruster_positions=True)
    B, s_all = rocket.B, _position_symbols(rocket)
    for i in range(n):
        s = s_all[0] if uniform else s_all[i]
        col = B[:, 1 + i]
        blend = (1 - s) * col.xreplace({s: 0}) + s * col.xreplace({s: 1})
        assert (col - blend).applyfunc(sp.cancel).is_zero_matrix
    assert not B[:, 0].free_symbols & set(s_all)


@pytest.mark.parametrize("n, uniform", [(2, True), (3, True), (4, True), (3, False)])
def test_symbolic_base_of_next_segment_is_top_of_this_one(n, uniform):
    """A thruster at s = 0 on segment i + 1 has the B column of one at s = 1 on segment i
    (the same point, the same direction at the operating point), exactly."""
    rocket = derive(n, uniform=uniform, thruster_positions=True)
    s_all = _position_symbols(rocket)
    for i in range(n - 1):
        if uniform:
            lower = rocket.B[:, 1 + i].xreplace({s_all[0]: 1})
            upper = rocket.B[:, 2 + i].xreplace({s_all[0]: 0})
        else:
            lower = rocket.B[:, 1 + i].xreplace({s_all[i]: 1})
            upper = rocket.B[:, 2 + i].xreplace({s_all[i + 1]: 0})
        assert (lower - upper).applyfunc(sp.cancel).is_zero_matrix, i


def test_derive_with_positions_numeric_and_default():
    """.numeric({"s": 0.5}) works; without s the thrusters are at the top (s = 1)."""
    placed = derive(3, thruster_positions=True)
    assert placed.thruster_positions and not derive(3).thruster_positions
    assert placed.parameter_names == ("m", "I", "h", "k", "T", "s")
    top = placed.numeric()
    assert top.params["s"] == 1.0
    np.testing.assert_allclose(top.B, derive(3).numeric().B, rtol=1e-15, atol=0)
    half = placed.numeric({"s": 0.5})
    np.testing.assert_array_equal(half.M, top.M)
    np.testing.assert_array_equal(half.K, top.K)
    # f3 half-way up segment 3: 25 m, 10 m above the mass centre (15 m); top: 15 m above
    assert half.B[0, 3] == pytest.approx(-10.0, rel=1e-15)
    assert top.B[0, 3] == pytest.approx(-15.0, rel=1e-15)
    nonuniform = derive(3, uniform=False, thruster_positions=True)
    assert nonuniform.parameter_names[-3:] == ("s_1", "s_2", "s_3")


def test_model_with_positions_is_cached_under_its_own_key():
    """The disk-cache key and file name distinguish the models with and without positions;
    a model read back (or unpickled) keeps its positions."""
    with_path = cache.cache_path(3, True, "kane", positions=True)
    assert with_path != cache.cache_path(3, True, "kane")
    assert "positions" in with_path.name
    assert cache._key(3, True, "kane", True)["thruster_positions"] is True
    rocket = derive(3, thruster_positions=True)
    clone = pickle.loads(pickle.dumps(rocket))
    assert clone.thruster_positions and clone.B == rocket.B
    loaded = cache.load(3, True, "kane", rocket.parameter_names, positions=True)
    assert loaded is not None and loaded["B"][2] == rocket.trees["B"][2]
    assert "thruster positions" in repr(rocket) and "positions" not in repr(derive(3))


# --- the numeric route ------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_rocket_matrices_with_positions_match_symbolic_uniform(n):
    """rocket_matrices with a random scalar s == derive(N, thruster_positions=True).numeric
    to 1e-12 (and with per-segment s against the non-uniform symbolic model, N <= 3)."""
    rng = np.random.default_rng(n)
    placed = derive(n, thruster_positions=True)
    for s in [0.0, 1.0, *rng.uniform(0.0, 1.0, 3)]:
        fast, ref = rocket_matrices(n, {"s": s}), placed.numeric({"s": s})
        for name in "MKBC":
            np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-12,
                                       atol=1e-12 * np.abs(getattr(ref, name)).max(),
                                       err_msg=f"{name}, s = {s}")


@pytest.mark.parametrize("n", [2, 3])
def test_rocket_matrices_per_segment_positions_match_symbolic(n):
    """Per-segment s (random in [0, 1]) with uniform and with per-segment other parameters:
    rocket_matrices == the non-uniform symbolic model to 1e-12."""
    rng = np.random.default_rng(10 + n)
    placed = derive(n, uniform=False, thruster_positions=True)
    for others in ({}, _per_segment(n)):
        for _ in range(3):
            s = rng.uniform(0.0, 1.0, n)
            params = {**others, "s": s}
            fast, ref = rocket_matrices(n, params), placed.numeric(params)
            assert fast.params["s"] == tuple(s)
            for name in "MKBC":
                np.testing.assert_allclose(getattr(fast, name), getattr(ref, name),
                                           rtol=1e-12,
                                           atol=1e-12 * np.abs(getattr(ref, name)).max())
    # a scalar s with per-segment other parameters: every thruster at the same fraction
    scalar = rocket_matrices(n, {**_per_segment(n), "s": 0.3})
    np.testing.assert_allclose(scalar.B, placed.numeric({**_per_segment(n), "s": 0.3}).B,
                               rtol=1e-12, atol=1e-12)


def test_numeric_batch_with_positions_matches_rocket_matrices():
    """numeric_batch over s (uniform: shape S; non-uniform: S + (N,)) and the ndarray form."""
    s = np.linspace(0.0, 1.0, 5)
    batch = derive(3, thruster_positions=True).numeric_batch({"s": s})
    for j, x in enumerate(s):
        np.testing.assert_allclose(batch.B[j], rocket_matrices(3, {"s": x}).B, rtol=1e-12,
                                   atol=1e-9)
    rng = np.random.default_rng(3)
    per = rng.uniform(0.0, 1.0, (4, 3))
    model = derive(3, uniform=False, thruster_positions=True)
    batch = model.numeric_batch({"s": per})
    rows = model.numeric_batch([{"s": row} for row in per])
    values = np.array([model.parameter_values({"s": row}) for row in per])
    by_array = model.numeric_batch(values)
    for j in range(4):
        ref = rocket_matrices(3, {"s": per[j]}).B
        for B in (batch.B[j], rows.B[j], by_array.B[j]):
            np.testing.assert_allclose(B, ref, rtol=1e-12, atol=1e-9)


def test_default_output_unchanged_without_s():
    """No s: rocket_matrices and derive(N).numeric() are what they were (no 's' recorded)."""
    plain = rocket_matrices(3)
    assert "s" not in plain.params and "s" not in derive(3).numeric().params
    np.testing.assert_array_equal(rocket_matrices(3, {"s": 1.0}).B, plain.B)
    np.testing.assert_array_equal(rocket_matrices(3, {"s": [1, 1, 1]}).B, plain.B)
    assert "s" not in segrocket.VEGA


@pytest.mark.parametrize("n", [3, 40])
def test_numeric_thruster_column_is_affine_between_base_and_top(n):
    """rocket_matrices: B(s) = (1 - s) B(0) + s B(1) column by column (uniform and
    per-segment s, and with per-segment masses and heights)."""
    rng = np.random.default_rng(n)
    others = {"m": rng.uniform(1e4, 6e4, n), "h": rng.uniform(5.0, 12.0, n)}
    for base_params in ({}, others):
        at_base = rocket_matrices(n, {**base_params, "s": 0.0}).B
        at_top = rocket_matrices(n, {**base_params, "s": 1.0}).B
        s = rng.uniform(0.0, 1.0, n)
        mixed = rocket_matrices(n, {**base_params, "s": s}).B
        blend = (1 - s) * at_base[:, 1:] + s * at_top[:, 1:]
        scale = np.abs(at_top[:, 1:]).max()
        np.testing.assert_allclose(mixed[:, 1:], blend, rtol=0, atol=1e-13 * scale)
        np.testing.assert_array_equal(mixed[:, 0], at_top[:, 0])


@pytest.mark.parametrize("n", [2, 3, 40])
def test_numeric_base_of_next_segment_is_top_of_this_one(n):
    """rocket_matrices: thruster i + 1 at s = 0 has the column of thruster i at s = 1."""
    rng = np.random.default_rng(n)
    params = {"m": rng.uniform(1e4, 6e4, n), "h": rng.uniform(5.0, 12.0, n)}
    for i in range(n - 1):
        s_low = np.full(n, 0.5)
        s_low[i] = 1.0
        s_up = np.full(n, 0.5)
        s_up[i + 1] = 0.0
        lower = rocket_matrices(n, {**params, "s": s_low}).B[:, 1 + i]
        upper = rocket_matrices(n, {**params, "s": s_up}).B[:, 2 + i]
        np.testing.assert_allclose(upper, lower, rtol=0, atol=1e-13 * np.abs(lower).max())


def test_beam_parameters_pass_the_position_through():
    """beam_parameters(..., thruster_position=s) adds 's' for rocket_matrices."""
    p = beam_parameters(3, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
                        thruster_position=0.5)
    assert p["s"] == 0.5
    np.testing.assert_allclose(rocket_matrices(3, p).B[:, 1:],
                               rocket_matrices(3, {**p, "s": 0.5}).B[:, 1:])
    per = beam_parameters(3, length=30.0, mass=[6e4, 5e4, 4e4], EI=6e8, thrust=2.3e6,
                          thruster_position=[0.0, 0.5, 1.0])
    assert per["s"] == (0.0, 0.5, 1.0)
    assert "s" not in beam_parameters(3, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    with pytest.raises(ParameterError, match=r"'s'.*\[0, 1\]"):
        beam_parameters(3, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
                        thruster_position=1.5)


# --- bad input ---------------------------------------------------------------------------

BAD_S = [
    (1.5, r"'s' \(thruster position\) must be in \[0, 1\].*got 1.5"),
    (-0.1, r"must be in \[0, 1\].*got -0.1"),
    (float("nan"), r"'s' \(thruster position\) must be finite"),
    (float("inf"), r"must be finite"),
    ("0.5", r"'s' \(thruster position\) must be a real number.*str"),
    (True, r"'s' \(thruster position\) must be a real number.*bool"),
    ([0.5, 0.5], r"'s' \(thruster position\) must be a scalar or have length 3"),
    ([[0.5, 0.5, 0.5]], r"must be a scalar or have length 3.*shape \(1, 3\)"),
    ([0.5, 2.0, 0.5], r"'s\[1\]' \(thruster position\) must be in \[0, 1\]"),
    ([0.5, None, 0.5], r"'s\[1\]'.*must be a real number"),
]


@pytest.mark.parametrize("value, message", BAD_S)
def test_bad_positions_rejected_by_rocket_matrices(value, message):
    with pytest.raises(ParameterError, match=message):
        rocket_matrices(3, {"s": value})


@pytest.mark.parametrize("value, message", BAD_S)
def test_bad_positions_rejected_by_the_symbolic_model(value, message):
    with pytest.raises(ParameterError, match=message):
        derive(3, uniform=False, thruster_positions=True).numeric({"s": value})


def test_uniform_symbolic_model_takes_one_position():
    with pytest.raises(ParameterError, match=r"'s'.*sequence.*uniform=False"):
        derive(3, thruster_positions=True).numeric({"s": [0.5, 0.5, 0.5]})


@pytest.mark.parametrize("value", [0.5, [1.0, 0.5, 1.0], 0.0])
def test_model_without_positions_refuses_s_other_than_one(value):
    """derive(N).numeric({"s": 0.5}) says what to use instead; s = 1 is accepted."""
    with pytest.raises(ParameterError, match=r"segment tops \(s = 1\).*"
                       r"derive\(N, thruster_positions=True\).*rocket_matrices"):
        derive(3).numeric({"s": value})
    with pytest.raises(ParameterError, match=r"thruster_positions=True"):
        derive(3).numeric_batch({"s": np.full(4, value if np.ndim(value) == 0 else 0.5)})
    np.testing.assert_array_equal(derive(3).numeric({"s": 1.0}).B, derive(3).numeric().B)
    assert derive(3).numeric({"s": 1.0}).params["s"] == 1.0
    with pytest.raises(ParameterError, match=r"must be in \[0, 1\]"):
        derive(3).numeric({"s": 2.0})


def test_nonlinear_model_refuses_s_other_than_one():
    """The nonlinear model keeps its thrusters at the tops: s != 1 is a clear error."""
    plant = derive_nonlinear(2)
    with pytest.raises(ParameterError, match=r"nonlinear model.*no thruster positions.*"
                       r"thruster_positions=True"):
        plant.numeric({"s": 0.5})
    assert plant.numeric({"s": 1.0}).n_segments == 2


def test_thruster_positions_flag_must_be_a_bool():
    with pytest.raises(segrocket.ArgumentTypeError, match="thruster_positions"):
        derive(2, thruster_positions="yes")


def test_unknown_key_message_names_s():
    with pytest.raises(ParameterError, match=r"the parameters are m, I, h, k, T \(and s"):
        rocket_matrices(3, {"position": 0.5})
