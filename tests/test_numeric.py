"""Lambdified numeric models and parameter validation."""

import math

import numpy as np
import pytest

import segrocket
from segrocket import VEGA, derive


def test_vega_defaults_are_table1():
    """Table 1: m = 5e4 kg, k = 6e7 N m, I = 5e5 kg m^2, h = 10 m, T = 2.3e6 N."""
    assert dict(VEGA) == {"m": 5e4, "I": 5e5, "h": 10.0, "k": 6e7, "T": 2.3e6}


def test_numeric_matches_eq32_with_table1_values():
    """Eq. 32 (the paper's printed matrices, exact rationals at Table 1 values) equals the
    compiled numeric model to 1e-14."""
    import sympy as sp

    from segrocket.paper import eq32
    printed = eq32(*(sp.Rational(str(VEGA[x])) for x in "mIhkT"))
    num = derive(3).numeric()
    for name in "MKBC":
        expected = np.array(printed[name].evalf(30).tolist(), dtype=float)
        np.testing.assert_allclose(getattr(num, name), expected, rtol=1e-14, atol=0)
    assert num.coordinates == ("theta", "phi1", "phi2")


def test_nonuniform_with_equal_values_equals_uniform():
    uni = derive(4).numeric()
    non = derive(4, uniform=False).numeric()
    for name in "MKBC":
        np.testing.assert_allclose(getattr(non, name), getattr(uni, name), rtol=1e-13)


def test_nonuniform_sequences_are_used():
    rocket = derive(3, uniform=False)
    a = rocket.numeric({"m": [4e4, 5e4, 6e4], "k": [5e7, 7e7]})
    assert a.params["m"] == (4e4, 5e4, 6e4)
    assert a.params["I"] == (5e5,) * 3
    assert a.K[2, 2] > a.K[1, 1] - 2e7  # k_2 > k_1 shows in the diagonal
    assert not np.allclose(a.M, derive(3).numeric().M)


def test_lambdified_broadcasts_over_batches():
    """One documented signature f(*values): arrays broadcast to a batch shape."""
    rocket = derive(3)
    values = list(rocket.parameter_values())
    values[4] = np.linspace(1e6, 3e6, 7)  # T
    M, K, B, C = rocket.lambdified(*values)
    assert M.shape == (7, 3, 3) and B.shape == (7, 3, 4) and C.shape == (7, 3, 3)
    single = rocket.numeric({"T": values[4][3]})
    np.testing.assert_allclose(K[3], single.K, rtol=1e-14)
    np.testing.assert_allclose(M[5], single.M, rtol=1e-14)


def test_lambdified_is_built_once():
    rocket = derive(3)
    assert rocket.lambdified is rocket.lambdified


def test_lambdified_wrong_arity():
    with pytest.raises(TypeError, match="expected 5 values"):
        derive(3).lambdified(1.0, 2.0)


def test_input_output_lookup():
    num = derive(3).numeric()
    assert num.input_index("f3") == 3 and num.output_index("alpha1") == 0
    with pytest.raises(segrocket.NameLookupError, match=r"unknown input 'f4'.*delta, f1, f2, f3"):
        num.input_index("f4")


@pytest.mark.parametrize("params, match", [
    ({"mass": 1.0}, "unknown parameter.*'mass'"),
    ({"m": -1.0}, "parameter 'm' must be positive"),
    ({"k": 0.0}, "parameter 'k' must be positive"),
    ({"T": -2.0}, "parameter 'T' must be >= 0"),  # T = 0 is allowed: coasting
    ({"h": math.nan}, "parameter 'h' must be finite"),
    ({"I": math.inf}, "parameter 'I' must be finite"),
    ({"m": "heavy"}, "parameter 'm' must be a real number, got 'heavy'"),
    ({"m": "5e4"}, "parameter 'm' must be a real number, got '5e4'"),
    ({"m": True}, "parameter 'm' must be a real number, got True"),
    ({"m": [1.0, 2.0, 3.0]}, "parameter 'm' is a sequence, but the model is uniform"),
    ({"m": None}, "parameter 'm' must be a real number, got None"),
])
def test_bad_parameters_uniform(params, match):
    with pytest.raises(segrocket.ParameterError, match=match):
        derive(3).numeric(params)


@pytest.mark.parametrize("params, match", [
    ({"m": [1.0, 2.0]}, r"parameter 'm' must have length 3 \(N segments, N = 3\)"),
    ({"k": [1.0, 2.0, 3.0]}, r"parameter 'k' must have length 2 \(N - 1 springs"),
    ({"h": [1.0, -2.0, 3.0]}, r"parameter 'h\[1\]' must be positive"),
    ({"I": [1.0, 2.0, math.nan]}, r"parameter 'I\[2\]' must be finite"),
    ({"T": [1.0, 2.0, 3.0]}, "parameter 'T' .* must be a scalar"),
    ({"m": [[1.0, 2.0, 3.0]]}, "parameter 'm' must have length 3"),
])
def test_bad_parameters_nonuniform(params, match):
    with pytest.raises(segrocket.ParameterError, match=match):
        derive(3, uniform=False).numeric(params)


def test_parameters_must_be_a_mapping():
    with pytest.raises(segrocket.ParameterError, match="must be a mapping"):
        derive(3).numeric([1, 2, 3])


def test_parameter_error_is_a_value_error():
    with pytest.raises(ValueError):
        derive(2).numeric({"m": 0})


# --- many parameter sets at once (vectorised) ---------------------------------------------

def test_batch_mapping_equals_one_set_at_a_time():
    """Arrays of parameters broadcast to a batch; each slice equals the single evaluation."""
    rocket = derive(3)
    rng = np.random.default_rng(1)
    k = rng.uniform(4e7, 8e7, (4, 5))
    T = rng.uniform(1e6, 3e6, (1, 5))
    batch = rocket.numeric_batch({"k": k, "T": T, "m": 4.5e4})
    assert isinstance(batch, segrocket.NumericRocketBatch)
    assert batch.shape == (4, 5) and batch.B.shape == (4, 5, 3, 4) and len(batch) == 4
    one = batch[2, 3]
    assert isinstance(one, segrocket.NumericRocket)
    ref = rocket.numeric({"k": k[2, 3], "T": T[0, 3], "m": 4.5e4})
    for name in "MKBC":
        np.testing.assert_allclose(getattr(one, name), getattr(ref, name), rtol=1e-15)
    assert one.params == ref.params
    assert batch[1].shape == (5,) and len(list(batch[1])) == 5
    with pytest.raises(IndexError, match="at most 2"):
        batch[..., 0]


def test_batch_nonuniform_trailing_axis_is_segments():
    rocket = derive(3, uniform=False)
    m = np.array([[4e4, 5e4, 6e4], [5e4, 5e4, 5e4]])
    batch = rocket.numeric_batch({"m": m, "k": [5e7, 7e7]})
    assert batch.shape == (2,)
    ref = rocket.numeric({"m": [4e4, 5e4, 6e4], "k": [5e7, 7e7]})
    np.testing.assert_allclose(batch[0].M, ref.M, rtol=1e-15)
    np.testing.assert_allclose(batch[1].K, rocket.numeric({"k": [5e7, 7e7]}).K, rtol=1e-15)
    assert batch[0].params["m"] == (4e4, 5e4, 6e4)


def test_batch_from_a_sequence_of_sets_and_from_an_array():
    rocket = derive(2)
    sets = [{"k": 5e7}, {"T": 2e6}, {}]
    batch = rocket.numeric_batch(sets)
    for i, one in enumerate(sets):
        np.testing.assert_allclose(batch[i].K, rocket.numeric(one).K, rtol=1e-15)
    values = np.array([rocket.parameter_values(one) for one in sets])  # order of parameters
    np.testing.assert_array_equal(rocket.numeric_batch(values).K, batch.K)
    nonuni = derive(2, uniform=False)
    row = np.array(nonuni.parameter_values({"m": [4e4, 6e4]}))
    np.testing.assert_allclose(nonuni.numeric_batch(row[None, :])[0].M,
                               nonuni.numeric({"m": [4e4, 6e4]}).M, rtol=1e-15)


@pytest.mark.parametrize("params, match", [
    ({"k": np.array([6e7, -1.0])}, r"'k' must be positive .*parameter set 1 has -1.0"),
    ({"m": np.array([5e4, np.nan, np.inf])},
     r"'m' must be finite; parameter set 1 has nan \(2 off"),
    ({"k": np.ones(3), "T": np.ones(4)}, "do not broadcast"),
    ({"k": np.array(["a", "b"])}, "must be an array of real numbers"),
    ({"k": np.array([6e7 + 1j, 6e7])}, "must be an array of real numbers, got dtype complex"),
    ({"k": np.array([True, False])}, "must be an array of real numbers, got dtype bool"),
    ({"x": np.ones(3)}, "unknown parameter"),
    ([{"k": 6e7}, {"k": 0.0}], r"parameter set 1: parameter 'k' must be positive"),
    ([], "empty sequence"),
    (np.ones((4, 3)), r"shape \(\.\.\., 5\) with the values in the order m, I, h, k, T"),
])
def test_bad_batches_name_the_offending_set(params, match):
    with pytest.raises(segrocket.ParameterError, match=match):
        derive(3).numeric_batch(params)


@pytest.mark.parametrize("params", [{"k": np.array([6e7, 5e7])}, [{"k": 6e7}], np.ones((2, 5))])
def test_numeric_takes_one_set_and_points_to_numeric_batch(params):
    """One documented return type per method: numeric() -> NumericRocket only."""
    with pytest.raises(segrocket.ParameterError, match="use numeric_batch"):
        derive(3).numeric(params)


def test_numeric_results_are_read_only():
    vega = derive(3).numeric()
    with pytest.raises(ValueError, match="read-only"):
        vega.M[0, 0] = 1.0
    with pytest.raises(TypeError):
        vega.params["k"] = 1.0


def test_bad_nonuniform_batch():
    rocket = derive(3, uniform=False)
    with pytest.raises(segrocket.ParameterError,
                       match=r"last axis of length 3 .*got shape \(4, 2\)"):
        rocket.numeric_batch({"m": np.ones((4, 2))})
    with pytest.raises(segrocket.ParameterError, match=r"'k\[1\]' must be positive.*set 1 has -3"):
        rocket.numeric_batch({"k": np.array([[1.0, 1.0], [1.0, -3.0]])})


# --- the compiled evaluator against an independent route (sympy.lambdify) -------------------

@pytest.mark.parametrize("n, uniform", [(1, True), (3, True), (6, True), (3, False)])
def test_compiled_matrices_agree_with_sympy_lambdify(n, uniform):
    """rocket.lambdified (code generated from the expression trees) equals sympy.lambdify
    of the symbolic matrices, on random parameter sets."""
    import sympy as sp
    rocket = derive(n, uniform=uniform)
    rng = np.random.default_rng(n)
    values = [rng.uniform(0.5, 2.0, 50) * v for v in rocket.parameter_values()]
    ours = rocket.lambdified(*values)
    for A, name in zip(ours, "MKBC", strict=True):
        f = sp.lambdify(rocket.parameters, getattr(rocket, name), modules="numpy")
        for i in (0, 17, 49):
            ref = np.asarray(f(*(v[i] for v in values)), dtype=float)
            np.testing.assert_allclose(A[i], ref, rtol=1e-13, atol=0, err_msg=name)


@pytest.mark.parametrize("n, uniform", [(1, True), (2, True), (5, True), (1, False), (4, False)])
def test_parameter_names_match_the_symbols(n, uniform):
    rocket = derive(n, uniform=uniform)
    assert rocket.parameter_names == tuple(str(p) for p in rocket.parameters)


def test_expression_trees_round_trip_exactly():
    """to_sympy(to_tree(e)) is the identical expression for every entry (N = 4, non-uniform)."""
    from segrocket.symbolic._trees import to_sympy, to_tree
    rocket = derive(4, uniform=False)
    symbols = {p.name: p for p in rocket.parameters}
    for name in "MKBC":
        for e in getattr(rocket, name):
            back = to_sympy(to_tree(e), symbols)
            assert back == e and str(back) == str(e)


def test_uniform_batches_use_the_monomial_form():
    """A uniform model's entries are a few parameter monomials (1, k, h, T h, I,
    m h^2) times constant matrices; batches evaluate that way, equal to the expression
    trees to 1e-14, and the constant C is one read-only array, not a copy per set."""
    from segrocket.model._compiled import CompiledMatrices
    rocket = derive(6)
    assert rocket.lambdified.monomial_form
    trees = CompiledMatrices(rocket.parameter_names,
                             [(shape, t) for shape, t, _ in (rocket.trees[k] for k in "MKBC")],
                             monomials=False)
    rng = np.random.default_rng(3)
    values = [VEGA[name] * rng.uniform(0.8, 1.2, 5000) for name in rocket.parameter_names]
    for fast, slow in zip(rocket.lambdified(*values), trees(*values), strict=True):
        assert np.abs(fast - slow).max() <= 1e-14 * np.abs(slow).max()
    C = rocket.lambdified(*values)[3]
    assert C.strides[0] == 0 and not C.flags.writeable
    batch = rocket.numeric_batch({"T": values[4]})
    assert batch.C.strides[0] == 0 and np.array_equal(batch[7].C, np.tril(np.ones((6, 6))))


def test_nonuniform_models_keep_the_trees():
    """Per-segment models have sums in denominators (the total mass): no monomial form."""
    assert not derive(3, uniform=False).lambdified.monomial_form
