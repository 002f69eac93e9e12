"""Damping of the rocket models: modal damping ratios ``zeta`` and joint dashpots ``c``.

References: the modal damping matrix ``D = M Phi diag(2 zeta_i omega_i) Phi^T M`` over the
mass-normalised modes (A. K. Chopra, *Dynamics of Structures*, ch. 11, superposition of
modal damping matrices; Craig & Kurdila, *Fundamentals of Structural Dynamics*, the
mode-superposition chapter), the first-order (companion) linearisation of the quadratic
pencil ``lambda^2 M + lambda D + K`` (Tisseur & Meerbergen, "The quadratic eigenvalue
problem", SIAM Review 43 (2001), section 3.4), and the energy balance of a mechanical system
with Rayleigh dissipation ``dE/dt = -q'^T D q'`` (no external work: thrust 0, no inputs).
Every reference value here is computed independently of the code under test.
"""

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import segrocket
from segrocket import ParameterError
from segrocket.model._matrices import linear_parts

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}  # the Table 1 vehicle


def _structure(params, n):
    """``M`` of the model and ``K0 = diag(0, k_1, ..., k_{N-1})`` written from the parameters
    (the springs act on the joint angles: Eq. 32 of the paper at T = 0)."""
    k = np.broadcast_to(np.asarray(params.get("k", segrocket.VEGA["k"]), dtype=float), (n - 1,))
    return np.diag(np.concatenate([[0.0], k]))


def _independent_damping(M, K0, zeta, c):
    """``M Phi diag(2 zeta omega) Phi^T M + diag(0, c)`` by a Cholesky reduction and
    ``numpy.linalg.eigh`` (not the generalised scipy solver of the package)."""
    n = M.shape[0]
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)
    w2, V = np.linalg.eigh(Linv @ K0 @ Linv.T)
    Phi = Linv.T @ V                        # Phi^T M Phi = I
    Phi, w2 = Phi[:, 1:], w2[1:]            # the rigid mode (omega = 0) is not damped
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (n - 1,))
    MPhi = M @ Phi
    D = MPhi @ np.diag(2 * zeta * np.sqrt(w2)) @ MPhi.T
    return D + np.diag(np.concatenate([[0.0], np.broadcast_to(c, (n - 1,))]))


def _pencil_eigenvalues(M, D, K):
    """Eigenvalues of ``lambda^2 M + lambda D + K`` from the 2n x 2n companion pencil
    ``[[0, I], [-K, -D]] z = lambda [[I, 0], [0, M]] z`` by the QZ algorithm, after the
    scaling ``lambda = gamma mu`` of Fan, Lin & Van Dooren (SIAM J. Matrix Anal. Appl. 26
    (2004) 252-256): unscaled, ``||K|| / ||M||`` of 1e5 costs the lowest modes 1e-8."""
    n = M.shape[0]
    norm = [np.linalg.norm(X, 2) for X in (M, D, K)]
    gamma = np.sqrt(norm[2] / norm[0])
    delta = 2.0 / (norm[2] + norm[1] * gamma)
    M, D, K = M * gamma**2 * delta, D * gamma * delta, K * delta
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -D]])
    E = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return gamma * scipy.linalg.eig(A, E, right=False)


def _matched_error(got, expected, floor):
    """Largest relative distance of each expected eigenvalue (``|lambda| > floor``) to the
    nearest one of ``got``, and back (so that none is missing on either side)."""
    got = got[np.abs(got) > floor]
    expected = expected[np.abs(expected) > floor]
    assert got.size == expected.size
    gap = np.abs(got[:, None] - expected[None, :]) / np.abs(expected[None, :])
    return max(gap.min(axis=0).max(), gap.min(axis=1).max())


def test_each_elastic_mode_gets_its_ratio_at_zero_thrust():
    """At T = 0 (K symmetric) mode i of ``M q'' + D q' + K q = 0`` is
    ``eta'' + 2 zeta_i omega_i eta' + omega_i^2 eta = 0``: the eigenvalues are
    ``omega_i (-zeta_i +- i sqrt(1 - zeta_i^2))`` (Chopra ch. 11), lowest mode first."""
    n = 6
    params = {**segrocket.beam_parameters(n, **BEAM), "T": 0.0}
    zeta = (0.005, 0.01, 0.02, 0.05, 0.1)
    model = segrocket.rocket_matrices(n, {**params, "zeta": zeta})
    undamped = scipy.linalg.eigvals(model.K, model.M)    # the nonsymmetric solver
    omega = np.sort(np.sqrt(np.abs(undamped.real)))[1:]
    z = np.asarray(zeta)
    expected = np.concatenate([omega * (-z + 1j * np.sqrt(1 - z**2)),
                               omega * (-z - 1j * np.sqrt(1 - z**2))])
    lam = _pencil_eigenvalues(model.M, model.D, model.K)
    assert _matched_error(lam, expected, 1e-6 * omega[0]) < 1e-10
    lam = lam[np.abs(lam) > 1e-6 * omega[0]]
    order = np.argsort(np.abs(lam))[::2]                 # one of each conjugate pair
    np.testing.assert_allclose(-lam[order].real / np.abs(lam[order]), zeta, rtol=1e-10)


@pytest.mark.parametrize("n, params", [
    (3, {"zeta": 0.02, "c": 3e5}),
    (5, {"zeta": [0.01, 0.02, 0.03, 0.04], "c": [1e5, 2e5, 3e5, 4e5], "T": 3e6}),
    (10, {**segrocket.beam_parameters(10, **BEAM), "zeta": 0.005, "c": 2e4}),
])
def test_damped_eigenvalues_agree_with_a_dense_solve_of_the_damped_pencil(n, params):
    """The package's damped model under thrust (nonsymmetric K: follower force) against the
    companion linearisation (Tisseur & Meerbergen 2001, sec. 3.4) of the pencil with a ``D``
    built independently from the formula (Chopra ch. 11): 1e-10 relative."""
    pytest.importorskip("control")
    model = segrocket.rocket_matrices(n, params)
    D = _independent_damping(model.M, _structure(params, n), params["zeta"], params["c"])
    assert np.linalg.norm(model.D - D) <= 1e-12 * np.linalg.norm(D)
    expected = _pencil_eigenvalues(model.M, D, model.K)
    got = np.linalg.eigvals(model.to_control().A)
    scale = np.abs(expected).max()
    assert _matched_error(got, expected, 1e-7 * scale) < 1e-10
    # the damping moves every elastic eigenvalue into the left half-plane
    lam = expected[np.abs(expected) > 1e-7 * scale]
    assert lam.real.max() < 0
    undamped = _pencil_eigenvalues(model.M, np.zeros((n, n)), model.K)
    assert np.abs(undamped[np.abs(undamped) > 1e-7 * scale].real).max() < 1e-6 * scale


def test_modal_damping_is_dissipative_symmetric_and_spares_the_rigid_mode():
    """``D`` symmetric positive semidefinite, ``D e_theta = 0`` (the rigid mode, a rotation
    of the whole rocket, is the coordinate theta with every joint at rest)."""
    n = 12
    model = segrocket.rocket_matrices(n, {**segrocket.beam_parameters(n, **BEAM),
                                          "zeta": 0.03})
    D = model.D
    scale = np.abs(D).max()
    np.testing.assert_array_equal(D, D.T)
    assert np.linalg.eigvalsh(D).min() > -1e-13 * scale
    assert np.abs(D[:, 0]).max() < 1e-14 * scale
    # the same D at every thrust: a property of the structure
    other = segrocket.rocket_matrices(n, {**segrocket.beam_parameters(n, **BEAM),
                                          "zeta": 0.03, "T": 0.0})
    np.testing.assert_allclose(other.D, D, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("uniform, params", [
    (True, {"zeta": [0.01, 0.05], "c": 1e5, "T": 2e6}),
    (False, {"m": [4e4, 5e4, 6e4], "k": [5e7, 7e7], "zeta": 0.02, "c": [1e5, 3e5]}),
])
def test_symbolic_numeric_model_has_the_damping_of_rocket_matrices(uniform, params):
    """``derive(N).numeric(params)`` against ``rocket_matrices`` (two routes to M)."""
    symbolic = segrocket.derive(3, uniform=uniform).numeric(params)
    fast = segrocket.rocket_matrices(3, params)
    np.testing.assert_allclose(symbolic.D, fast.D, rtol=0, atol=1e-12 * np.abs(fast.D).max())
    assert symbolic.params["zeta"] == fast.params["zeta"]


def test_dashpot_power_equals_the_energy_loss_rate_of_the_nonlinear_model():
    """With T = 0 and no inputs the energy balance is ``dE/dt = -q'^T D q'``,
    ``D = diag(0, c)``: checked to 1e-8 at states of a large-amplitude trajectory, ``dE/dt``
    by a Richardson-extrapolated central difference of ``energy`` along the flow."""
    n = 4
    c = np.array([2e5, 1e5, 5e4])
    plant = segrocket.segmented_rocket(n, {"T": 0.0, "c": list(c)}).nonlinear()
    u = np.zeros(len(plant.inputs))
    D = np.diag(np.concatenate([[0.0], c]))

    def flow(x):
        return np.concatenate([x[n:], plant.accelerations(x[:n], x[n:], u)])

    def energy(x):
        return plant.energy(x[:n], x[n:])

    x0 = np.array([0.0, 0.4, -0.3, 0.5, 0.2, 3.0, -2.0, 1.0])
    run = solve_ivp(lambda t, x: flow(x), (0.0, 0.5), x0, method="DOP853", rtol=1e-10,
                    atol=1e-12, t_eval=np.linspace(0.0, 0.5, 6))
    assert run.success
    for x in run.y.T:
        f = flow(x)
        qd = x[n:]

        def slope(tau, x=x, f=f):
            return (energy(x + tau * f) - energy(x - tau * f)) / (2 * tau)
        tau = 2e-4
        rate = (4 * slope(tau / 2) - slope(tau)) / 3
        power = -qd @ D @ qd
        assert abs(rate - power) <= 1e-8 * abs(power)
    # the energy falls along the run: the dashpots dissipate
    e = [energy(x) for x in run.y.T]
    assert np.all(np.diff(e) < 0)


def test_nonlinear_dashpots_linearise_to_the_linear_damping():
    """The description with dashpots linearises to ``D = diag(0, c)``, as in
    ``rocket_matrices``."""
    params = {"c": [1e5, 2e5], "T": 2e6}
    linear = segrocket.segmented_rocket(3, params).numeric()
    np.testing.assert_array_equal(linear.D, np.diag([0.0, 1e5, 2e5]))
    np.testing.assert_array_equal(segrocket.rocket_matrices(3, params).D, linear.D)


def _dense_loop(model, chain, ctrl):
    """The WBC loop assembled densely as the pencil ``E z' = A z`` (no inverse of M):
    ``M q'' + D q' + K q = b f``, ``f = C_w w + D_w[x1] x1 + D_w[r] r``,
    ``w' = A_w w + B_w [x1, f, r]``, ``x1 = c q`` (plant input ``sign B w_in``, sensor
    ``v C`` of the chain's pair)."""
    n = model.n_segments
    w_in = np.zeros(len(model.inputs))
    for name, value in chain.input_weights.items():
        w_in[model.input_index(name)] = value
    v = np.zeros(len(model.outputs))
    for name, value in chain.output_weights.items():
        v[model.output_index(name)] = value
    b, c = chain.sign * model.B @ w_in, v @ model.C
    Aw, Bw, Cw, Dw = ctrl.A, ctrl.B, ctrl.C[0], ctrl.D[0]
    f_q, f_w = Dw[0] * c, Cw                    # f as a function of q and w (D_w[f] = 0)
    A = np.zeros((2 * n + 4, 2 * n + 4))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -model.K + np.outer(b, f_q)
    A[n:2 * n, n:2 * n] = -model.D
    A[n:2 * n, 2 * n:] = np.outer(b, f_w)
    A[2 * n:, :n] = np.outer(Bw[:, 0], c) + np.outer(Bw[:, 1], f_q)
    A[2 * n:, 2 * n:] = Aw + np.outer(Bw[:, 1], f_w)
    E = np.eye(2 * n + 4)
    E[n:2 * n, n:2 * n] = model.M
    rows = slice(n, 2 * n)      # the force balance in units of M: the pencil well scaled
    A[rows] /= np.linalg.norm(model.M, 2)
    E[rows] /= np.linalg.norm(model.M, 2)
    return scipy.linalg.eig(A, E, right=False)


def test_closed_loops_margins_and_responses_carry_the_damping():
    """The loop, its margins, its python-control form and its step response of a damped
    rocket differ from the undamped ones, and the closed-loop eigenvalues are those of a
    dense assembly of the damped loop; the chain stays designed on the undamped modes."""
    pytest.importorskip("control")
    damped = segrocket.rocket_matrices(3, {"zeta": 0.05, "c": 2e5})
    undamped = segrocket.rocket_matrices(3)
    pair = ("delta", "alpha1")
    chain = segrocket.rocket_chain(damped, *pair)
    bare_chain = segrocket.rocket_chain(undamped, *pair)
    np.testing.assert_array_equal(chain.springs, bare_chain.springs)
    np.testing.assert_array_equal(chain.masses, bare_chain.masses)
    ctrl = segrocket.wbc(chain)
    loop = segrocket.close_loop(segrocket.rocket_plant(damped, chain), ctrl)
    bare = segrocket.close_loop(segrocket.rocket_plant(undamped, chain), ctrl)
    expected = _dense_loop(damped, chain, ctrl)
    scale = np.abs(expected).max()
    floor = 1e-7 * scale
    assert _matched_error(np.linalg.eigvals(loop.A), expected, floor) < 1e-11
    assert _matched_error(np.linalg.eigvals(loop.to_control().A), expected, floor) < 1e-11
    shift = _matched_error(np.linalg.eigvals(bare.A), expected, floor)
    assert shift > 1e-3                                  # the damping moved the poles
    margins, bare_margins = loop.margins(), bare.margins()
    assert any(abs(margins[k] - bare_margins[k]) > 1e-6 * abs(bare_margins[k])
               for k in margins if np.isfinite(bare_margins[k]))
    step = segrocket.simulate(damped, *pair)
    bare_step = segrocket.simulate(undamped, *pair)
    assert _matched_error(np.asarray(step.eigenvalues), expected, floor) < 1e-11
    gap = max(np.abs(step.y[k] - bare_step.y[k]).max() for k in step.y)
    assert gap > 1e-3 * max(np.abs(bare_step.y[k]).max() for k in bare_step.y)


@pytest.mark.parametrize("call, match", [
    (lambda: segrocket.rocket_matrices(3, {"zeta": -0.1}), r"'zeta'.*>= 0"),
    (lambda: segrocket.rocket_matrices(3, {"zeta": [0.1]}), r"'zeta'.*length 2"),
    (lambda: segrocket.rocket_matrices(3, {"c": [1.0, np.nan]}), r"'c\[1\]'.*finite"),
    (lambda: segrocket.rocket_matrices(3, {"c": "1"}), r"'c'"),
    (lambda: segrocket.derive(3).numeric({"c": [1.0, 2.0, 3.0]}), r"'c'.*length 2"),
    (lambda: segrocket.derive(3).numeric_batch({"zeta": 0.1}), r"'zeta'.*batch"),
    (lambda: segrocket.segmented_rocket(3, {"zeta": 0.1}), r"'zeta'.*rocket_matrices"),
    (lambda: segrocket.rocket_with_slosh(3, {"zeta": 0.1}), r"'zeta'.*rocket_matrices"),
    (lambda: segrocket.rocket_matrices(3, {"damping": 0.1}), r"zeta.*modal damping"),
])
def test_bad_damping_is_a_parameter_error_naming_it(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_no_damping_leaves_the_paper_model_undamped():
    """Without ``zeta`` and ``c`` (and with zeros) ``D`` is zero: the paper's model."""
    assert not segrocket.rocket_matrices(3).D.any()
    assert not segrocket.rocket_matrices(3, {"zeta": 0.0, "c": 0.0}).D.any()
    assert not segrocket.derive(3).numeric().D.any()
    one = segrocket.rocket_matrices(1, {"zeta": 0.1, "c": 1.0})   # no elastic mode, no joint
    assert one.D.shape == (1, 1) and not one.D.any()


def _scan_abscissa(model, parts, thrust):
    """The largest real part of the elastic eigenvalues of the full damped model at
    ``thrust`` (``K = K_springs + T K_thrust``): QZ on the companion pencil
    (``_pencil_eigenvalues``), the rigid rotation's double 0 (the two eigenvalues nearest 0)
    dropped."""
    lam = _pencil_eigenvalues(model.M, model.D, parts.springs + thrust * parts.K_thrust)
    lam = lam[np.argsort(np.abs(lam))[2:]]
    return lam.real.max()


@pytest.mark.parametrize("n, params", [
    (3, {"zeta": 0.01}),                                   # divergence at 6 k / h
    (6, {"c": 1e5}),
    pytest.param(8, {**segrocket.beam_parameters(8, **BEAM), "zeta": 0.02, "c": 1e4},
                 marks=pytest.mark.slow),
])
def test_critical_thrust_with_damping_agrees_with_a_dense_scan(n, params):
    """The damped critical thrust against a dense scan in T of the spectral abscissa of the
    companion linearisation (Tisseur & Meerbergen 2001, sec. 3.4), refined by bisection on
    the scan's own verdict: the first sign change, to 1e-7 relative."""
    crit = segrocket.critical_thrust(n, params)
    assert crit.damped and crit.accuracy <= 1e-6
    model, parts = segrocket.rocket_matrices(n, params), linear_parts(n, params)
    grid = np.linspace(0.0, 1.2 * crit.thrust, 121)[1:]
    signs = np.array([_scan_abscissa(model, parts, t) for t in grid]) > 0
    first = int(np.argmax(signs))
    assert signs[first] and not signs[:first].any()
    lo, hi = grid[first - 1], grid[first]
    for _ in range(30):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _scan_abscissa(model, parts, mid) < 0 else (lo, mid)
    assert abs((lo + hi) / 2 - crit.thrust) <= 1e-7 * crit.thrust
    assert crit.path_eigenvalues.shape == (crit.path_thrusts.size, 2 * n)


def _first_order_limit(n, D1):
    """The vanishing-damping limit of the critical thrust for ``D = eps D1``, eps -> 0: the
    least T at which the first-order decay rate ``-y^T D1 x / (2 y^T M x)`` of an undamped
    mode (right and left modes of ``K(T) x = omega^2 M x``) reaches 0 (Kirillov 2013, ch. 1:
    the perturbation of a simple imaginary eigenvalue), by bisection."""
    parts = linear_parts(n)

    def stable(t):
        w2, left, right = scipy.linalg.eig(parts.springs + t * parts.K_thrust, parts.M,
                                           left=True, right=True)
        keep = np.abs(w2) > 1e-9 * np.abs(w2).max()
        w2, left, right = w2[keep], left[:, keep].real, right[:, keep].real
        if np.any(np.abs(w2.imag) > 1e-9 * np.abs(w2)):
            return False
        rate = -np.einsum("ij,ik,kj->j", left, D1, right) / np.einsum(
            "ij,ik,kj->j", left, parts.M, right)
        return bool(np.all(rate < 0))

    grid = np.linspace(0.0, segrocket.critical_thrust(n).thrust, 41)[1:]
    first = next(i for i, t in enumerate(grid) if not stable(t))
    lo, hi = grid[first - 1], grid[first]
    for _ in range(36):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return (lo + hi) / 2


@pytest.mark.parametrize("kind", ["zeta", "c"])
def test_vanishing_damping_lowers_the_flutter_thrust(kind):
    """The destabilisation paradox (Ziegler 1952; Bolotin 1963; Kirillov 2013): for N = 10
    (Table 1 values per segment) the critical thrust with vanishing damping tends to the
    first-order limit computed from the undamped modes, well below the undamped flutter
    thrust; the limit depends on the kind of damping, not its amount."""
    n = 10
    parts = linear_parts(n)
    D1 = (_independent_damping(parts.M, parts.springs, 1.0, 0.0) if kind == "zeta"
          else np.diag(np.concatenate([[0.0], np.ones(n - 1)])))
    limit = _first_order_limit(n, D1)
    small = segrocket.critical_thrust(n, {kind: 1e-4 if kind == "zeta" else 1e4})
    assert abs(small.thrust - limit) <= 1e-6 * limit
    undamped = segrocket.critical_thrust(n)
    assert small.thrust < 0.96 * undamped.thrust


def test_zero_damping_keeps_the_undamped_search():
    """``zeta = 0`` and ``c = 0`` give D = 0: the undamped result, bit for bit; a damped
    numeric model gives the damped result of its parameters."""
    bare = segrocket.critical_thrust(4)
    zero = segrocket.critical_thrust(4, {"zeta": 0.0, "c": 0.0})
    assert not zero.damped and zero.thrust == bare.thrust and zero.modes == bare.modes
    params = {"zeta": 0.01, "c": 1e4}
    model = segrocket.rocket_matrices(5, params)
    assert segrocket.critical_thrust(model).thrust == segrocket.critical_thrust(5, params).thrust


def test_damping_that_leaves_a_mode_free_is_refused():
    """A mode with zeta = 0 and no dashpot does not decay at T = 0: no margin to lose."""
    with pytest.raises(ParameterError, match="without decay at zero thrust"):
        segrocket.critical_thrust(4, {"zeta": [0.01, 0.0, 0.02]})


def test_damped_stability_map_changes_sign_at_the_critical_thrust():
    """The map of a damped rocket holds the 2 N eigenvalues lambda: every elastic one in the
    left half-plane below the critical thrust, one in the right half-plane above."""
    smap = segrocket.stability_map(5, {"zeta": 0.02}, n_thrusts=21)
    assert smap.eigenvalues.shape == (smap.thrusts.size, 10) and smap.critical.damped
    abscissa = smap.eigenvalues[:, 2:].real.max(axis=1)
    inside = smap.thrusts != smap.critical.thrust
    assert np.array_equal((abscissa < 0)[inside], smap.stable[inside])
