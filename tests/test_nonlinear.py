"""The nonlinear rocket from Kane's method: exact linearisation, an independent Lagrange model,
conservation laws, and convergence to the linear model at small amplitude."""

import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import segrocket
from segrocket import derive, derive_nonlinear


def lagrange_rhs(n, p, x, r):
    """Independent model (not Kane's method, no shared code): Lagrange's equations in the
    absolute angles alpha = C q, written from the kinetic energy about the mass centre

        T = 1/2 sum_i I_i w_i^2 + 1/2 sum_jk G_jk cos(alpha_j - alpha_k) w_j w_k,
        G = L^T diag(m) L,  L_ij = (lever row of G_i relative to the mass centre)_j,

    so M_alpha = diag(I) + G cos(alpha_j - alpha_k) and the velocity terms are
    G_jk sin(alpha_j - alpha_k) w_k^2; virtual work of the follower thrust
    Q_j = T w_j sin(delta + alpha_j - alpha_1), of thruster i
    Q_j = f_i (w_j - h_j [j <= i]) cos(alpha_i - alpha_j), springs -k_j phi_j in q."""
    def seg(name):
        v = np.asarray(p[name], dtype=float)
        return np.broadcast_to(v, (n if name != "k" else n - 1,))
    m, I, h = seg("m"), seg("I"), seg("h")
    k = seg("k") if n > 1 else np.zeros(0)
    G = np.zeros((n, n))
    tops = np.zeros((n, n))
    for i in range(n):
        G[i, :i] = h[:i]
        G[i, i] = h[i] / 2
        tops[i, :i + 1] = h[:i + 1]
    w = m @ G / m.sum()
    L = G - w
    Gm = L.T @ np.diag(m) @ L
    q, qd = x[:n], x[n:]
    a, ad = np.cumsum(q), np.cumsum(qd)
    D = a[:, None] - a[None, :]
    Ma = np.diag(I) + Gm * np.cos(D)
    Q = p["T"] * w * np.sin(r[0] + a - a[0]) - (Gm * np.sin(D)) @ ad**2
    for i in range(n):
        Q = Q + r[1 + i] * (w - tops[i]) * np.cos(a[i] - a)
    C = np.tril(np.ones((n, n)))
    F = C.T @ Q
    F[1:] -= k * q[1:]
    return np.concatenate([qd, np.linalg.solve(C.T @ Ma @ C, F)])


def _params(n, uniform, rng):
    if uniform:
        return {key: value * rng.uniform(0.7, 1.3) for key, value in segrocket.VEGA.items()}
    return {"m": list(5e4 * rng.uniform(0.5, 1.5, n)), "I": list(5e5 * rng.uniform(0.5, 1.5, n)),
            "h": list(10 * rng.uniform(0.5, 1.5, n)), "T": 2.3e6,
            **({"k": list(6e7 * rng.uniform(0.5, 1.5, n - 1))} if n > 1 else {})}


#: N = 4, 5 and the nonuniform N = 3 derive larger nonlinear models (seconds each): slow.
CASES = [(1, True), (2, True), (3, True), pytest.param(4, True, marks=pytest.mark.slow),
         pytest.param(5, True, marks=pytest.mark.slow), (2, False),
         pytest.param(3, False, marks=pytest.mark.slow)]


@pytest.mark.parametrize("n, uniform", CASES)
def test_linearisation_is_identical_to_the_linear_derivation(n, uniform):
    """The exact Jacobian of Kane's nonlinear equations at rest equals derive(N), entry by
    entry in canonical form (==), and numerically at random parameters to 1e-12."""
    nonlinear = derive_nonlinear(n, uniform=uniform)
    linear = derive(n, uniform=uniform)
    for name in "MKBC":
        assert nonlinear.linear_trees[name][1] == linear.trees[name][1], name
    params = _params(n, uniform, np.random.default_rng(n))
    ours, ref = nonlinear.numeric(params).linearized(), linear.numeric(params)
    for name in "MKBC":
        np.testing.assert_allclose(getattr(ours, name), getattr(ref, name), rtol=1e-12,
                                   atol=1e-12 * np.abs(getattr(ref, name)).max())


@pytest.mark.parametrize("n, uniform", CASES)
def test_kane_equations_agree_with_an_independent_lagrange_model(n, uniform):
    """rhs at random large-angle states, rates and inputs: relative error <= 1e-12."""
    rng = np.random.default_rng(10 + n)
    params = _params(n, uniform, rng)
    plant = derive_nonlinear(n, uniform=uniform).numeric(params)
    for _ in range(10):
        x = np.r_[rng.normal(0, 1.0, n), rng.normal(0, 2.0, n)]
        r = np.r_[rng.normal(0, 0.3), rng.normal(0, 1e5, n)]
        ours, ref = plant.rhs(0.0, x, r), lagrange_rhs(n, dict(plant.params), x, r)
        assert np.abs(ours - ref).max() <= 1e-12 * np.abs(ref).max()


def test_rhs_and_mass_matrix_are_vectorised_over_states():
    plant = derive_nonlinear(3).numeric()
    rng = np.random.default_rng(0)
    X = rng.normal(0, 0.5, (4, 5, 6))
    R = rng.normal(0, 0.1, (4, 5, 4))
    batch = plant.rhs(0.0, X, R)
    assert batch.shape == (4, 5, 6)
    np.testing.assert_allclose(batch[2, 3], plant.rhs(0.0, X[2, 3], R[2, 3]), rtol=1e-14)
    assert plant.mass_matrix(X[..., :3]).shape == (4, 5, 3, 3)
    np.testing.assert_allclose(plant.attitudes(X[1, 1, :3]), np.cumsum(X[1, 1, :3]))
    with pytest.raises(segrocket.ShapeError, match="last axis of length 6"):
        plant.rhs(0.0, np.zeros(5))


def test_mass_matrix_is_symmetric_positive_definite_at_any_attitude():
    plant = derive_nonlinear(4).numeric()
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (50, 4))
    M = plant.mass_matrix(q)
    np.testing.assert_allclose(M, np.swapaxes(M, -1, -2), rtol=1e-13)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def _coasting(n):
    """T = 0 (coasting) and no inputs: the Table 1 rocket without thrust."""
    return derive_nonlinear(n).numeric({"T": 0.0})


@pytest.mark.parametrize("n", [1, 2, pytest.param(3, marks=pytest.mark.slow),
                               pytest.param(4, marks=pytest.mark.slow),
                               pytest.param(5, marks=pytest.mark.slow)])
def test_coasting_conserves_angular_momentum_and_energy(n):
    """With T = 0 and no inputs, the angular momentum about the mass centre and the energy
    (kinetic + springs) are constants of the motion: drift <= 1e-8 relative over 5 s of a
    large-amplitude motion (DOP853, rtol 1e-11)."""
    plant = _coasting(n)
    rng = np.random.default_rng(n)
    x0 = np.r_[rng.normal(0, 0.5, n), rng.normal(0, 2.0, n)]
    sol = solve_ivp(lambda t, x: plant.rhs(t, x), (0, 5), x0, method="DOP853", rtol=1e-11,
                    atol=1e-12, dense_output=True)
    X = sol.sol(np.linspace(0, 5, 101)).T
    for quantity in (plant.energy(X), plant.angular_momentum(X)):
        assert np.abs(quantity - quantity[0]).max() <= 1e-8 * abs(quantity[0])


def test_energy_and_momentum_by_hand_for_a_single_body():
    """N = 1: E = I w^2 / 2 and H = I w (the mass centre is the body's own)."""
    plant = derive_nonlinear(1).numeric({"T": 0.0})
    assert plant.energy([0.3, 2.0]) == pytest.approx(0.5 * 5e5 * 4.0, rel=1e-15)
    assert plant.angular_momentum([0.3, 2.0]) == pytest.approx(5e5 * 2.0, rel=1e-15)


@pytest.mark.parametrize("n", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_small_amplitude_response_converges_to_linear_as_amplitude_squared(n):
    """Open-loop response to initial attitudes of amplitude a: the nonlinear - linear
    difference divided by a scales as a^2 (ratio ~100 per decade). The model is mirror
    symmetric (x -> -x maps q, u, r to -q, -u, -r: F is odd and M even in them), so the
    first nonlinear terms are cubic and there is no O(a) term in the normalised error."""
    plant = derive_nonlinear(n).numeric()
    lin = plant.linearized()
    Minv = np.linalg.inv(lin.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ lin.K, np.zeros((n, n))]])
    shape = np.r_[np.linspace(0.5, 1.0, n), np.zeros(n)]
    t = np.linspace(0, 2.0, 41)
    errors = []
    for a in (1e-2, 1e-3, 1e-4):
        sol = solve_ivp(lambda t, x: plant.rhs(t, x), (0, 2.0), a * shape, t_eval=t,
                        method="DOP853", rtol=1e-12, atol=1e-14 * a)
        lin_sol = solve_ivp(lambda t, x: A @ x, (0, 2.0), a * shape, t_eval=t, method="DOP853",
                            rtol=1e-12, atol=1e-14 * a)
        errors.append(np.abs(sol.y - lin_sol.y).max() / a)
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 70) & (ratios < 130)), (errors, ratios)


def test_mirror_symmetry_the_equations_are_odd():
    """F(-q, -u, -r) = -F(q, u, r) and M(-q) = M(q) (reflection x -> -x of the plane)."""
    plant = derive_nonlinear(4).numeric()
    rng = np.random.default_rng(7)
    q, u, r = rng.normal(0, 1, 4), rng.normal(0, 2, 4), np.r_[0.2, rng.normal(0, 1e5, 4)]
    np.testing.assert_allclose(plant.forcing(-q, -u, -r), -plant.forcing(q, u, r), rtol=1e-12,
                               atol=1e-9 * np.abs(plant.forcing(q, u, r)).max())
    np.testing.assert_allclose(plant.mass_matrix(-q), plant.mass_matrix(q), rtol=1e-14)


def test_nonlinear_objects_pickle_and_are_immutable():
    rocket = derive_nonlinear(2)
    plant = rocket.numeric()
    again = pickle.loads(pickle.dumps(plant))
    x = np.array([0.2, -0.1, 0.3, 0.0])
    np.testing.assert_array_equal(again.rhs(0.0, x), plant.rhs(0.0, x))
    copy = pickle.loads(pickle.dumps(rocket))
    np.testing.assert_array_equal(copy.numeric().rhs(0.0, x), plant.rhs(0.0, x))
    with pytest.raises(AttributeError, match="immutable"):
        rocket.speeds = ()


def test_symbolic_display_of_the_nonlinear_equations():
    import sympy as sp
    rocket = derive_nonlinear(2)
    M = rocket.mass_matrix
    assert M.shape == (2, 2) and rocket.forcing.shape == (2, 1)
    assert any(e.has(sp.cos) for e in M)  # the attitudes enter through cos(alpha_j)
    assert "NonlinearRocket(N=2, uniform" in repr(rocket)


# --- the engine against Kane's SymPy expressions ------------------------------------------

def _kane_functions(rocket):
    """Kane's M(q), F(q, u, r), E and H of ``rocket`` (SymPy, derived by Kane's method),
    lambdified over (q, u, r, parameters)."""
    import sympy as sp

    from segrocket.symbolic._symbols import model_symbols
    sym = model_symbols(rocket.n_segments, rocket.uniform)
    args = [*sym.q, *sym.u, *sym.inputs, *sym.parameters]
    blocks = rocket._sympy()
    return {name: sp.lambdify(args, blocks[name], "numpy") for name in "MFEH"}


def _values(plant, uniform):
    """The parameter values in the order of the symbolic parameters."""
    p, n = plant.params, plant.n_segments
    names = [x for x in ("m", "I", "h", "k", "T") if n > 1 or x != "k"]
    if uniform:
        return [p[x] for x in names]
    return [v for x in names for v in (p[x] if x != "T" else (p[x],))]


def _engine_equals_kane(n, uniform, seed):
    rocket = derive_nonlinear(n, uniform=uniform)
    kane = _kane_functions(rocket)
    rng = np.random.default_rng(seed)
    plant = rocket.numeric(_params(n, uniform, rng))
    values = _values(plant, uniform)
    for _ in range(5):
        q, u = rng.uniform(-np.pi, np.pi, n), rng.normal(0, 2.0, n)
        r = np.r_[rng.normal(0, 0.3), rng.normal(0, 1e5, n)]
        x = np.r_[q, u]
        args = [*q, *u, *r, *values]
        M, F = np.asarray(kane["M"](*args), float), np.asarray(kane["F"](*args), float)[:, 0]
        E, H = (float(np.asarray(kane[b](*args[:2 * n] + [0.0] * (n + 1) + values)).item())
                for b in "EH")
        ours = plant.mass_matrix(q)
        assert np.abs(ours - M).max() <= 1e-12 * np.abs(M).max()
        assert np.abs(plant.forcing(q, u, r) - F).max() <= 1e-12 * np.abs(F).max()
        assert plant.energy(x) == pytest.approx(E, rel=1e-12)
        assert plant.angular_momentum(x) == pytest.approx(H, rel=1e-12, abs=1e-12 * abs(E))
        accel = np.linalg.solve(M, F)
        assert np.abs(plant.rhs(0.0, x, r)[n:] - accel).max() \
            <= 1e-12 * np.linalg.cond(M) * np.abs(accel).max()


@pytest.mark.parametrize("n, uniform", [(2, True), (3, True), (2, False)])
def test_engine_equals_kanes_sympy_equations(n, uniform):
    """The numeric model (the multibody engine's structured form) against Kane's equations
    derived with SymPy (Kane and Levinson 1985; lambdified): M(q), F(q, u, r), the energy
    and the angular momentum about the mass centre agree to 1e-12 relative at random
    attitudes in [-pi, pi], rates, inputs and parameters; the accelerations to cond(M)
    1e-12."""
    _engine_equals_kane(n, uniform, seed=20 + n)


@pytest.mark.slow
def test_engine_equals_kanes_sympy_equations_at_five_segments():
    """As above at N = 5 (Kane's derivation takes seconds there)."""
    _engine_equals_kane(5, True, seed=25)


def test_joint_dashpots_act_in_the_nonlinear_equations():
    """The dashpots ``c`` add the generalised force -c phi' on each joint angle (virtual
    work of a torsional dashpot, e.g. Greenwood, Advanced Dynamics, ch. 2) at any attitude,
    and the linearisation carries them as D = diag(0, c) (derive(N).numeric({"c": c}).D)."""
    rocket = derive_nonlinear(3)
    c = [1e5, 3e5]
    damped, plain = rocket.numeric({"c": c}), rocket.numeric()
    rng = np.random.default_rng(4)
    q, u = rng.uniform(-1, 1, 3), rng.normal(0, 2, 3)
    change = damped.forcing(q, u) - plain.forcing(q, u)
    np.testing.assert_allclose(change, -np.r_[0.0, c] * u, rtol=1e-9,
                               atol=1e-9 * np.abs(plain.forcing(q, u)).max())
    np.testing.assert_array_equal(damped.linearized().D, derive(3).numeric({"c": c}).D)
    with pytest.raises(segrocket.ParameterError, match=r"'zeta' .* no modal damping"):
        rocket.numeric({"zeta": 0.02})


# --- no disk cache: nothing is derived to build the numeric model -------------------------

def test_one_model_object_per_size_keeps_what_it_derives(monkeypatch):
    """derive_nonlinear returns one object per (N, uniform) unless cache=False; its SymPy
    expressions are derived once, on first access, and never for .numeric()."""
    from segrocket.symbolic import _nonlinear
    calls = []
    derive_polynomials = _nonlinear.derive_polynomials
    monkeypatch.setattr(_nonlinear, "derive_polynomials",
                        lambda *a: calls.append(a) or derive_polynomials(*a))
    assert derive_nonlinear(1) is derive_nonlinear(1)
    fresh = derive_nonlinear(1, cache=False)
    assert fresh is not derive_nonlinear(1)
    fresh.numeric().rhs(0.0, [0.1, 0.2])
    assert calls == []
    assert fresh.mass_matrix.shape == (1, 1) and fresh.forcing.shape == (1, 1)
    assert calls == [(1, True)]


def test_the_nonlinear_model_reads_and_writes_no_cache_file(tmp_path, monkeypatch):
    """A file the expression cache once wrote (method "nonlinear") is never read, and nothing
    is written: the model is the engine's whatever the folder holds."""
    from segrocket.model import _cache
    monkeypatch.setenv("SEGROCKET_CACHE_DIR", str(tmp_path))
    stale = tmp_path / "rocket-N3-uniform-nonlinear-segrocket0.1.0-sympy1.14.0-f2-0.json"
    stale.write_text('{"sha256": "0", "payload": {"monomials": [[99]]}}')

    def never(*args, **kwargs):
        raise AssertionError("a cache file was opened")
    monkeypatch.setattr(_cache, "_read", never)
    monkeypatch.setattr(_cache, "store_payload", never)
    plant = derive_nonlinear(3, cache=False).numeric()
    x, r = np.r_[0.3, -0.2, 0.1, 1.0, -2.0, 0.5], np.r_[0.1, 1e5, 0.0, -1e5]
    ref = lagrange_rhs(3, dict(plant.params), x, r)
    assert np.abs(plant.rhs(0.0, x, r) - ref).max() <= 1e-12 * np.abs(ref).max()
    assert sorted(tmp_path.iterdir()) == [stale]


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_fresh_process_builds_the_forty_segment_model_without_sympy(tmp_path):
    """derive_nonlinear(40).numeric() in a new process: no SymPy import, no cache file."""
    import os
    import subprocess
    import sys
    env = {**os.environ, "SEGROCKET_CACHE_DIR": str(tmp_path)}
    code = ("import sys, numpy as np, segrocket; p = segrocket.derive_nonlinear(40).numeric(); "
            "x = p.rhs(0.0, np.full(80, 0.01)); "
            "print(x.shape == (80,), bool(np.isfinite(x).all()), 'sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                         text=True).stdout.split()
    assert out == ["True", "True", "False"]
    assert list(tmp_path.iterdir()) == []
