"""The symbolic rocket: Kane's method against the paper (Eq. 32, 33) and two independent
derivations (tests/symbolic_oracles.py: a closed form and KanesMethod.linearize)."""

import pytest
import sympy as sp

import segrocket
from segrocket import derive
from symbolic_oracles import oracle_rocket


def _is_zero(matrix):
    return matrix.applyfunc(sp.simplify).is_zero_matrix


@pytest.fixture(scope="module")
def eq32(paper_symbols):
    """Eq. 32 and Eq. 33 as printed in the paper (N = 3, uniform): the one transcription, in
    the paper data shared with the `segrocket paper` report."""
    from segrocket.app._paper_data import eq32 as printed
    return printed(*paper_symbols)


@pytest.mark.parametrize("name", ["M", "K", "B"])
def test_eq32_kane_equals_paper_exactly(eq32, name):
    """Eq. 32: M, K and B of derive(3) equal the printed matrices exactly."""
    rocket = derive(3)
    assert _is_zero(getattr(rocket, name) - eq32[name])


def test_eq33_output_matrix_equals_paper_exactly(eq32):
    """Eq. 33: alpha_i = theta + sum_{j<i} phi_j."""
    assert _is_zero(derive(3).C - eq32["C"])


def test_eq32_straightforward_linearizer_equals_paper(eq32):
    """Eq. 32 from KanesMethod.linearize (sign convention and input order normalised)."""
    rocket = oracle_rocket(3, route="straightforward")
    for name in "MKBC":
        assert _is_zero(getattr(rocket, name) - eq32[name]), name


def _assert_identical(a, b):
    """Entry-by-entry structural equality of the canonical forms (no simplification),
    backed by a simplification of the difference so that a failure is explained."""
    for name in "MKBC":
        A, B = getattr(a, name), getattr(b, name)
        assert A.shape == B.shape, name
        assert A == B, (name, _is_zero(A - B))


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, pytest.param(8, marks=pytest.mark.slow),
                               pytest.param(12, marks=pytest.mark.slow)])
def test_kane_identical_to_closed_form_uniform(n):
    """The closed-form oracle (Lagrange + virtual work): identical matrices, uniform N <= 12."""
    _assert_identical(derive(n, cache=False), oracle_rocket(n, route="closed-form"))


@pytest.mark.parametrize("n", [2, 3, pytest.param(4, marks=pytest.mark.slow),
                               pytest.param(5, marks=pytest.mark.slow)])
def test_kane_identical_to_closed_form_nonuniform(n):
    """The closed-form oracle, per-segment parameters, N = 2..5: identical matrices."""
    _assert_identical(derive(n, uniform=False, cache=False),
                      oracle_rocket(n, uniform=False, route="closed-form"))


@pytest.mark.parametrize("n", [1, 2, pytest.param(3, marks=pytest.mark.slow)])
def test_fast_kane_identical_to_straightforward_kane(n):
    """The fast path (linearised kinematics) equals KanesMethod.linearize exactly, N <= 3
    (N = 3 also by default through Eq. 32, which both routes reproduce; the closed form and
    the multibody engines cover larger N)."""
    _assert_identical(derive(n, cache=False), oracle_rocket(n, route="straightforward"))


@pytest.mark.parametrize("n", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_fast_kane_identical_to_straightforward_nonuniform(n):
    """Per-segment parameters, N = 2, 3: both Kane paths give identical matrices."""
    _assert_identical(derive(n, uniform=False, cache=False),
                      oracle_rocket(n, uniform=False, route="straightforward"))


@pytest.mark.slow
@pytest.mark.parametrize("n", [16])
def test_kane_identical_to_closed_form_large_n(n):
    """Uniform N = 16: identical to the closed form."""
    _assert_identical(derive(n, cache=False), oracle_rocket(n, route="closed-form"))


@pytest.mark.slow
def test_kane_identical_to_closed_form_nonuniform_large_n():
    """Per-segment parameters, N = 6 (the fast path's sigma ring and exact division by the
    total mass): identical to the closed form."""
    _assert_identical(derive(6, uniform=False, cache=False),
                      oracle_rocket(6, uniform=False, route="closed-form"))


def test_single_segment_is_a_rigid_body(paper_symbols):
    """N = 1: I theta'' = (T h / 2) delta - (h / 2) f1, no stiffness."""
    _m, I, h, _k, T = paper_symbols
    rocket = derive(1)
    assert sp.Matrix([[I]]) == rocket.M
    assert sp.zeros(1, 1) == rocket.K
    assert _is_zero(rocket.B - sp.Matrix([[T * h / 2, -h / 2]]))
    assert rocket.coordinates == ("theta",)
    assert rocket.inputs == ("delta", "f1")
    assert rocket.outputs == ("alpha1",)
    assert rocket.numeric().M.shape == (1, 1)


def test_structure_for_any_n():
    """K has a zero theta column (rigid-body mode) and M is symmetric, for N = 6."""
    rocket = derive(6)
    assert rocket.K[:, 0].is_zero_matrix
    assert _is_zero(rocket.M - rocket.M.T)
    assert rocket.B.shape == (6, 7)


def test_inputs_keep_their_order_beyond_nine_segments():
    """f10 must come after f9 (the linearizer sorts inputs by name)."""
    rocket = derive(10)
    assert rocket.inputs[-2:] == ("f9", "f10")
    assert rocket.input_symbols[-1].name == "f_10"


def test_symbol_names_nonuniform():
    rocket = derive(3, uniform=False)
    assert [str(p) for p in rocket.parameters] == [
        "m_1", "m_2", "m_3", "I_1", "I_2", "I_3", "h_1", "h_2", "h_3", "k_1", "k_2", "T"]


def test_symbol_names_uniform():
    assert [str(p) for p in derive(3).parameters] == ["m", "I", "h", "k", "T"]


def test_repr_and_latex():
    rocket = derive(2)
    assert "SymbolicRocket(N=2, uniform" in repr(rocket)
    latex = rocket._repr_latex_()
    assert latex.startswith("$") and r"\ddot{\theta}" in latex and r"\phi_{1}" in latex
    eom, out = rocket.latex().splitlines()
    assert eom in latex and out in latex


def test_derive_is_cached_in_memory():
    assert derive(3) is derive(3)


@pytest.mark.parametrize("bad", [0, -2, 2.5, 3.0, "3", None, True])
def test_bad_segment_count(bad):
    with pytest.raises(segrocket.SegmentCountError, match="n_segments"):
        derive(bad)


def test_derive_takes_no_method():
    """One derivation route: a ``method`` keyword is Python's TypeError."""
    with pytest.raises(TypeError, match="unexpected keyword argument 'method'"):
        derive(3, method="kane")


def test_symbolic_rocket_is_immutable():
    """The model kept in the memory cache cannot be changed by a caller."""
    rocket = derive(3)
    for name in ("inputs", "M", "_n"):
        with pytest.raises(AttributeError, match="immutable"):
            setattr(rocket, name, None)
    assert derive(3).inputs == ("delta", "f1", "f2", "f3")


def test_model_symbols_are_mechanics_dynamicsymbols():
    """symbols.py builds Function(name)(t) itself (no sympy.physics import on a cache hit):
    they must be exactly the dynamicsymbols of sympy.physics.mechanics."""
    from sympy.physics.mechanics import dynamicsymbols

    from segrocket.symbolic._symbols import model_symbols
    sym = model_symbols(3)
    assert sym.q == tuple(dynamicsymbols("theta phi_1 phi_2"))
    assert sym.inputs == tuple(dynamicsymbols("delta f_1 f_2 f_3"))
    assert sym.q[0].diff(dynamicsymbols._t) == dynamicsymbols("theta", 1)
