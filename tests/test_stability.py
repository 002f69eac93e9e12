"""critical_thrust and stability_map: divergence and flutter under the follower thrust."""

import mpmath
import numpy as np
import pytest
import sympy as sp

import segrocket
from segrocket import (
    VEGA,
    beam_parameters,
    critical_thrust,
    derive,
    rocket_matrices,
    stability_map,
)


def _mp_elastic_eigenvalues(n, params, thrust, dps=50):
    """The N eigenvalues of M^-1 (K_springs + T K_thrust) in 50-digit arithmetic (mpmath.eig
    on the full, non-deflated model: an independent route to the spectrum)."""
    from segrocket.model._matrices import linear_parts
    parts = linear_parts(n, params)   # K split by its dependence on T (no cancellation)
    with mpmath.workdps(dps):
        M = mpmath.matrix(parts.M.tolist())
        K0 = mpmath.matrix(parts.springs.tolist())
        K1 = mpmath.matrix(parts.K_thrust.tolist())
        A = mpmath.inverse(M) * (K0 + mpmath.mpf(thrust) * K1)
        return mpmath.eig(A, left=False, right=False)


def _mp_unstable(values):
    """Any eigenvalue off the non-negative real axis (beyond 50-digit round-off)."""
    tol = mpmath.mpf("1e-30")
    return any(abs(mpmath.im(v)) > tol or mpmath.re(v) < -tol for v in values)


def test_table1_n3_diverges_at_6k_over_h():
    """NOTES (Table 1 values, N = 3): an elastic eigenvalue reaches zero at T = 6 k / h =
    3.6e7 N (divergence); to 1e-8."""
    crit = critical_thrust(3)
    assert crit.kind == "divergence" and crit.modes == (2,)
    assert crit.thrust == pytest.approx(6 * VEGA["k"] / VEGA["h"], rel=1e-8)
    assert crit.accuracy <= 1e-8 and crit.eigenvalue == 0.0


@pytest.mark.parametrize("n", [2, 3])
def test_divergence_is_the_exact_root_of_the_symbolic_stiffness(n):
    """Independent of the numeric route: with the rigid rotation eliminated (a Schur complement
    of Kane's symbolic M), det K~(T) = 0 solved exactly by SymPy at Table 1 values."""
    rocket = derive(n)
    values = {p: sp.Rational(str(VEGA[p.name])) for p in rocket.parameters if p.name != "T"}
    M, K = rocket.M.xreplace(values), rocket.K.xreplace(values)
    Kt = K[1:, 1:] - M[1:, 0] * K[0, 1:] / M[0, 0]
    T = next(p for p in rocket.parameters if p.name == "T")
    roots = sorted(r for r in sp.solve(sp.factor(Kt.det()), T) if r.is_positive)
    assert critical_thrust(n).thrust == pytest.approx(float(roots[0]), rel=1e-12)


def test_table1_n4_flutters_near_2_45e7():
    """Table 1 values per segment, N = 4: the first loss of stability is a complex pair (flutter)
    near 2.45e7 N, between 2.4e7 and 2.5e7; modes 2 and 3 meet."""
    crit = critical_thrust(4)
    assert crit.kind == "flutter" and crit.modes == (2, 3)
    assert 2.4e7 < crit.thrust < 2.5e7
    assert crit.accuracy <= 1e-8


@pytest.mark.parametrize("n, params", [
    (4, {}),
    (6, {}),
    (8, dict(beam_parameters(8, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0))),
])
def test_flutter_bracket_holds_in_50_digit_arithmetic(n, params):
    """The certified bracket T (1 -+ accuracy), checked with mpmath eigenvalues of the full
    model: every eigenvalue real and >= 0 just below, a complex pair just above."""
    crit = critical_thrust(n, params)
    assert crit.kind == "flutter"
    d = crit.accuracy
    assert not _mp_unstable(_mp_elastic_eigenvalues(n, params, crit.thrust * (1 - d)))
    assert _mp_unstable(_mp_elastic_eigenvalues(n, params, crit.thrust * (1 + d)))


def test_thrust_in_params_is_ignored():
    assert critical_thrust(4, {"T": 1.0}).thrust == critical_thrust(4).thrust


def test_n64_beam_flutters_near_beals_load():
    """The 30 m Vega split into 64 segments flutters (modes 2 and 3) within 0.3 % of Beal's
    P L^2 / EI = 109.69 (T. R. Beal, AIAA J. 3, 1965); the 1/N^2 error is 0.15 % here."""
    crit = critical_thrust(64, beam_parameters(64, length=30.0, mass=1.5e5, EI=6e8,
                                               thrust=0.0))
    assert crit.kind == "flutter" and crit.modes == (2, 3) and crit.accuracy <= 1e-8
    assert crit.thrust * 30.0**2 / 6e8 == pytest.approx(109.69, rel=3e-3)


def test_result_is_immutable_with_a_path():
    crit = critical_thrust(4)
    assert crit.path_thrusts[0] == 0.0 and np.all(np.diff(crit.path_thrusts) >= 0)
    assert crit.path_eigenvalues.shape == (crit.path_thrusts.size, 4)
    assert not crit.path_thrusts.flags.writeable and not crit.path_eigenvalues.flags.writeable
    with pytest.raises(AttributeError):
        crit.thrust = 0.0
    assert crit.to_dict()["kind"] == "flutter"
    assert "flutter at T =" in repr(crit)


def test_single_segment_has_no_critical_thrust():
    with pytest.raises(segrocket.SegmentCountError, match=">= 2"):
        critical_thrust(1)


def test_stability_map_brackets_the_critical_thrust():
    smap = stability_map(4, n_thrusts=21)
    assert smap.critical.thrust in smap.thrusts
    below = smap.eigenvalues[smap.thrusts < smap.critical.thrust]
    above = smap.eigenvalues[smap.thrusts > smap.critical.thrust]
    assert np.all(below.imag == 0) and np.all(below[:, 1:].real > 0)
    assert np.all(np.abs(above.imag).max(axis=1) > 0)
    assert not smap.eigenvalues.flags.writeable
    assert len(smap.to_dict()["thrusts"]) == smap.thrusts.size


def test_stability_map_agrees_with_modal_form():
    """Below the critical thrust the map's eigenvalues are modal_form's (an independent
    generalised eigen-solve of the full model), to 1e-10."""
    smap = stability_map(5, thrusts=[1e6, 5e6, 1e7])
    for t, values in zip(smap.thrusts[:3], smap.eigenvalues[:3], strict=True):
        modal = segrocket.modal_form(rocket_matrices(5, {"T": float(t)}))
        np.testing.assert_allclose(values.real, modal.eigenvalues, rtol=1e-10, atol=1e-8)


@pytest.mark.parametrize("thrusts, error", [
    ([-1.0, 2.0], segrocket.DataError),
    ([[1.0]], segrocket.ShapeError),
    (["a"], segrocket.ArgumentTypeError),
])
def test_stability_map_bad_thrusts(thrusts, error):
    with pytest.raises(error):
        stability_map(3, thrusts=thrusts)


@pytest.mark.slow
def test_flutter_bracket_in_50_digits_n24_beam():
    params = dict(beam_parameters(24, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0))
    crit = critical_thrust(24, params)
    d = crit.accuracy
    assert d <= 1e-8
    assert not _mp_unstable(_mp_elastic_eigenvalues(24, params, crit.thrust * (1 - d)))
    assert _mp_unstable(_mp_elastic_eigenvalues(24, params, crit.thrust * (1 + d)))


def _pencil(n, params=None):
    from segrocket.core._stability import deflated_pencil
    from segrocket.model._matrices import linear_parts
    return deflated_pencil(linear_parts(n, params))


def _beam(n):
    return dict(beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8, thrust=0.0))


def _matched(values, reference):
    """``reference`` reordered to ``values``, each to its nearest (one to one: the order of
    a complex pair depends on the rounding of its real parts)."""
    nearest = np.abs(values[:, None] - reference[None, :]).argmin(axis=1)
    assert sorted(nearest) == list(range(reference.size))
    return reference[nearest]


@pytest.mark.parametrize("n, params", [(3, None), (10, None), (50, "beam"),
                                       pytest.param(200, "beam", marks=pytest.mark.slow)])
def test_spectrum_agrees_with_a_dense_qz_solve(n, params):
    """The eigenvalues from B(T) = L^T K(T)^-1 L against QZ on the pencil (K(T), S)
    (scipy.linalg.eigvals(A, B), an independent route), below and above the critical
    thrust: the five lowest (the ones that decide stability) to 1e-11, every one within
    the first-order error both routes share, n eps lambda / lambda_1 (the low modes set
    the scale of B, the high ones the scale of S)."""
    import scipy.linalg
    params = _beam(n) if params == "beam" else params
    pencil = _pencil(n, params)
    crit = critical_thrust(n, params)
    for thrust in (0.0, 0.5 * crit.thrust, 0.99 * crit.thrust, 1.2 * crit.thrust):
        ours = pencil.eigenvalues(thrust)
        qz = _matched(ours, scipy.linalg.eigvals(pencil.K0 + thrust * pencil.K1, pencil.S))
        low = min(5, n - 1)
        np.testing.assert_allclose(ours[:low], qz[:low], rtol=1e-11)
        scale = 100 * n * np.finfo(float).eps * np.abs(qz) / np.abs(qz[0])
        assert np.all(np.abs(ours - qz) <= np.maximum(scale, 1e-11) * np.abs(qz))


@pytest.mark.parametrize("n, params", [(4, None), (6, "beam")])
def test_spectrum_agrees_with_50_digits(n, params):
    """Every elastic eigenvalue, below and above the critical thrust, against mpmath.eig of
    the full model in 50 digits (the rigid 0 dropped), to 1e-12."""
    params = _beam(n) if params == "beam" else params or {}
    crit = critical_thrust(n, params)
    for thrust in (0.3 * crit.thrust, 1.1 * crit.thrust):
        mp = np.array([complex(v) for v in _mp_elastic_eigenvalues(n, params, thrust)])
        mp = mp[np.argsort(np.abs(mp))][1:]        # the rigid rotation (0) dropped
        ours = _pencil(n, params).eigenvalues(thrust)
        np.testing.assert_allclose(ours, _matched(ours, mp), rtol=1e-12)


@pytest.mark.parametrize("n, params", [(4, None), (6, None), (8, "beam")])
def test_flutter_function_bound_covers_the_50_digit_value(n, params):
    """The rounding bound of (lambda_a - lambda_b)^2 from the reordered Schur block holds
    against the same quantity from 50-digit eigenvalues of the full model, near the root
    (where it decides the certificate) and away from it; and it is not vacuous."""
    params = _beam(n) if params == "beam" else params or {}
    crit = critical_thrust(n, params)
    pencil = _pencil(n, params)
    a, b = crit.modes
    below = pencil.eigenvalues(crit.thrust * (1 - 1e-3)).real
    lo = (below[a - 3] + below[a - 2]) / 2 if a > 2 else -np.inf
    hi = (below[b - 2] + below[b - 1]) / 2 if b - 1 < below.size else np.inf
    for rel in (-1e-3, -1e-7, 1e-7, 1e-3):
        thrust = crit.thrust * (1 + rel)
        gap2, err = pencil.pair_gap2(thrust, (lo, hi))
        with mpmath.workdps(50):
            mp = sorted(_mp_elastic_eigenvalues(n, params, thrust),
                        key=lambda v: (float(mpmath.re(v)), float(mpmath.im(v))))
            exact = mpmath.re((mp[a - 1] - mp[b - 1]) ** 2)
        assert abs(gap2 - float(exact)) <= err
        assert err < 0.01 * abs(float(exact))     # decides the sign 1e-7 from the root


@pytest.mark.parametrize("n, params", [(10, None), (50, "beam"),
                                       pytest.param(200, "beam", marks=pytest.mark.slow)])
def test_certificate_holds_in_a_dense_qz_solve(n, params):
    """The certified bracket T (1 -+ accuracy), checked by QZ on the pencil (independent of
    the B(T) route): every eigenvalue real and positive below, a complex pair above."""
    import scipy.linalg
    params = _beam(n) if params == "beam" else params
    crit = critical_thrust(n, params)
    pencil = _pencil(n, params)
    assert crit.kind == "flutter" and crit.accuracy <= 1e-8

    def spectrum(thrust):
        return scipy.linalg.eigvals(pencil.K0 + thrust * pencil.K1, pencil.S)

    below, above = spectrum(crit.thrust * (1 - crit.accuracy)), spectrum(
        crit.thrust * (1 + crit.accuracy))
    assert np.all(below.imag == 0) and np.all(below.real > 0)
    assert np.count_nonzero(np.abs(above.imag) > 1e-7 * np.abs(above)) == 2


def test_exactly_singular_stiffness():
    """Where K(T) is exactly singular B(T) does not exist: the spectrum comes from QZ (a zero
    eigenvalue) and the certified block is refused."""
    from segrocket.core._stability import DeflatedPencil
    pencil = DeflatedPencil(np.eye(2), -np.eye(2), np.diag([1.0, 2.0]), 0)
    np.testing.assert_array_equal(pencil.eigenvalues(1.0), [0.0, 0.0])
    np.testing.assert_allclose(pencil.eigenvalues(0.5), [0.25, 0.5], rtol=1e-15)
    with pytest.raises(segrocket.SpectrumError, match="exactly singular"):
        pencil.cluster(1.0, (-1.0, 1.0))


def test_finite_element_pencil_is_certified_at_64_elements():
    """The free-free unit beam of 64 cubic elements (the finest continuum_beam allows) flutters
    within 1e-3 of Beal's P L^2 / EI = 109.69 (T. R. Beal, AIAA J. 3, 1965), certified to
    1e-8; QZ on the same pencil confirms the bracket."""
    import scipy.linalg

    from segrocket.core._continuum import beam_matrices
    from segrocket.core._stability import elastic_pencil, search_critical
    M, K0, K1, R = beam_matrices(1.0, 1.0, 1.0, 64)
    pencil = elastic_pencil(M, K0, K1, R)
    crit = search_critical(pencil, M.shape[0])
    assert crit.kind == "flutter" and crit.accuracy <= 1e-8
    assert crit.thrust == pytest.approx(109.69, rel=1e-3)
    below, above = (scipy.linalg.eigvals(pencil.K0 + t * pencil.K1, pencil.S)
                    for t in (crit.thrust * (1 - crit.accuracy), crit.thrust * (1 + crit.accuracy)))
    assert np.all(below.imag == 0) and np.all(below.real > 0)
    assert np.count_nonzero(np.abs(above.imag) > 1e-7 * np.abs(above)) == 2


def test_subnormal_spring_is_a_parameter_error():
    """k = 5e-324 puts the thrust scale k / h below the double range: one clear error naming
    the parameter, not a numpy error from an infinite pencil."""
    with pytest.raises(segrocket.ParameterError, match=r"parameter 'k'.*5e-324"):
        critical_thrust(2, {"k": 5e-324})

