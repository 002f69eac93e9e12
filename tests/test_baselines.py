"""The PD and LQG baselines and the LinearController interface of close_loop.

Independent references: the PD law of Franklin, Powell & Emami-Naeini (8th ed., Sec. 4.3)
evaluated directly; the LQR and Kalman gains from ``scipy.linalg.solve_continuous_are``
(Anderson & Moore 1990, Chs. 3 and 8: ``K = R^-1 B^T P``, ``L = P C^T V^-1``); closed-loop
poles from python-control's interconnection of the plant, the controller and the actuator
built here from the model's matrices, not from the loop assembly.
"""

import json
import sys

import numpy as np
import pytest
import scipy.linalg

from segrocket import (
    ArgumentTypeError,
    ClosedLoop,
    DataError,
    LinearController,
    Servo,
    ShapeError,
    TuningError,
    WBCController,
    close_loop,
    derive,
    lqg_controller,
    pd_controller,
    rocket_chain,
    rocket_plant,
    step_response,
    wbc,
)

control = pytest.importorskip("control")


@pytest.fixture(scope="module")
def vega():
    return derive(3).numeric()


@pytest.fixture(scope="module")
def chain(vega):
    return rocket_chain(vega, "delta", "alpha1")


def _plant_ss(plant):
    """The plant ``M q'' + D q' + K q = b f0``, ``x1 = c q`` as a named control system."""
    n = plant.n
    Minv = np.linalg.inv(plant.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ plant.K, -Minv @ plant.damping]])
    B = np.concatenate([np.zeros(n), Minv @ plant.b])[:, None]
    C = np.concatenate([plant.c, np.zeros(n)])[None, :]
    return control.ss(A, B, C, [[0.0]], inputs="f0", outputs="x1", name="plant")


def _loop_poles(plant, ctrl, servo=None):
    """Closed-loop poles of plant, controller and actuator interconnected by python-control."""
    if servo is None:
        act = control.ss([], [], [], [[1.0]], inputs="f_r", outputs="f0", name="act")
    else:
        w, z = servo.bandwidth, servo.damping
        act = control.ss(control.tf([w * w], [1.0, 2 * z * w, w * w]), inputs="f_r",
                         outputs="f0", name="act")
    k = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, inputs=["x1", "f0", "r"],
                   outputs="f_r", name="k")
    sys_ = control.interconnect([_plant_ss(plant), k, act], inputs="r", outputs="x1")
    return np.sort_complex(np.linalg.eigvals(sys_.A))


def _assert_same_poles(a, b, rtol=1e-7):
    a, b = np.sort_complex(a), np.sort_complex(b)
    assert a.shape == b.shape
    scale = max(float(np.abs(a).max()), 1.0)
    # match each pole to its nearest (the sort order of near-equal real parts may differ)
    for p in a:
        assert np.min(np.abs(b - p)) <= rtol * scale


def test_pd_law_matches_franklin_powell_emami_naeini_sec_4_3(chain):
    """f_r = kp (r - x1) - kd s/(tau s + 1) x1 (FPE 8th ed., Sec. 4.3), at several s."""
    kp, kd, tau = 3.0, 0.7, 0.02
    ctrl = pd_controller(chain, kp, kd, tau=tau)
    s = np.array([0.3j, 2.0j, 17.0 + 5.0j, 400.0j])
    H = ctrl.frequency_response(s)
    np.testing.assert_allclose(H[:, 0], -kp - kd * s / (tau * s + 1), rtol=1e-13)
    np.testing.assert_allclose(H[:, 1], 0.0, atol=0)
    np.testing.assert_allclose(H[:, 2], kp, rtol=1e-13)


def test_pd_default_filter_and_bandwidth_rule(chain):
    """tau = (kd/kp)/10 (Astrom & Hagglund 2006, Sec. 3.3, N = 10); the bandwidth form
    kp = m w^2, kd = 2 zeta m w places the rigid chain's poles at w, zeta."""
    ctrl = pd_controller(chain, 4.0, 2.0)
    assert ctrl.parameters["tau"] == pytest.approx(0.05, rel=1e-15)
    m = float(np.sum(chain.masses))
    ctrl = pd_controller(chain, bandwidth=3.0, damping=0.5)
    assert ctrl.parameters["kp"] == pytest.approx(9.0 * m, rel=1e-14)
    assert ctrl.parameters["kd"] == pytest.approx(3.0 * m, rel=1e-14)
    # the rigid body m x'' = f with f = -kp x - kd x' (filter removed): s^2 + 2 zeta w s + w^2
    roots = np.roots([m, ctrl.parameters["kd"], ctrl.parameters["kp"]])
    np.testing.assert_allclose(np.abs(roots), 3.0, rtol=1e-12)
    np.testing.assert_allclose(-roots.real / np.abs(roots), 0.5, rtol=1e-12)


@pytest.mark.parametrize("servo", [None, Servo(50.0, 0.7)])
def test_pd_loop_poles_equal_python_control_interconnection(vega, chain, servo):
    plant = rocket_plant(vega, chain)
    ctrl = pd_controller(chain, bandwidth=2.0)
    loop = close_loop(plant, ctrl, actuator=servo)
    _assert_same_poles(np.linalg.eigvals(loop.A), _loop_poles(plant, ctrl, servo))


@pytest.mark.parametrize("servo", [None, Servo(50.0, 0.7)])
def test_lqg_loop_poles_equal_python_control_interconnection(vega, chain, servo):
    plant = rocket_plant(vega, chain)
    ctrl = lqg_controller(chain, r=1e-4, v=1e-4)
    loop = close_loop(plant, ctrl, actuator=servo)
    _assert_same_poles(np.linalg.eigvals(loop.A), _loop_poles(plant, ctrl, servo))


def _design(chain):
    """The chain from f0 to x1, states [x, x'], from its mass and stiffness matrices."""
    n = chain.n
    Minv = np.linalg.inv(chain.mass_matrix())
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Minv @ chain.stiffness_matrix(), np.zeros((n, n))]])
    B = np.concatenate([np.zeros(n), Minv[:, 0]])[:, None]
    C = np.concatenate([np.eye(n)[0], np.zeros(n)])[None, :]
    return A, B, C


def test_lqr_and_kalman_gains_equal_scipy_riccati_anderson_moore(chain):
    """K = B^T P / r with P the stabilising CARE solution (Anderson & Moore, Ch. 3); the
    Kalman gain L = P_e C^T / v of the dual CARE (Ch. 8); N = -1 / (C (A - B K)^-1 B)."""
    q, r, w, v = 2.0, 3e-4, 1.5, 2e-5
    ctrl = lqg_controller(chain, r=r, v=v, q=q, w=w)
    A, B, C = _design(chain)
    P = scipy.linalg.solve_continuous_are(A, B, q * C.T @ C, [[r]])
    K = B.T @ P / r
    np.testing.assert_allclose(-ctrl.C, K, rtol=1e-6)
    Pe = scipy.linalg.solve_continuous_are(A.T, C.T, w * B @ B.T, [[v]])
    L = Pe @ C.T / v
    np.testing.assert_allclose(ctrl.B[:, 0:1], L, rtol=1e-6)
    np.testing.assert_allclose(ctrl.B[:, 1:2], B, rtol=1e-14)
    np.testing.assert_allclose(ctrl.A, A - L @ C, rtol=1e-6, atol=1e-6 * np.abs(A).max())
    N = -1.0 / (C @ np.linalg.solve(A - B @ K, B))[0, 0]
    assert ctrl.D[0, 2] == pytest.approx(N, rel=1e-6)


def test_lqg_on_a_rocket_pair_equals_lqg_on_its_chain(vega):
    """With modes=1 the design chain is the reduced model's; the rocket form builds it."""
    a = lqg_controller(vega, "delta", "alpha1", r=1e-3, v=1e-3, modes=1)
    b = lqg_controller(rocket_chain(vega, "delta", "alpha1", modes=1), r=1e-3, v=1e-3)
    assert a.order == 4
    np.testing.assert_array_equal(a.A, b.A)


def test_baselines_settle_where_wbc_settles(vega, chain):
    """The reference scaling: the PD and LQG steps end at the WBC step's final values
    (x1 = r on a plant with a rigid mode)."""
    plant = rocket_plant(vega, chain)
    ref = step_response(close_loop(plant, wbc(chain)))
    for ctrl in (pd_controller(chain, bandwidth=2.0), lqg_controller(chain, r=1e-4, v=1e-4)):
        resp = step_response(close_loop(plant, ctrl))
        assert resp.stable
        for name in plant.names:
            assert resp.final[name] == pytest.approx(ref.final[name], rel=1e-9)


def test_pd_margins_equal_python_control_stability_margins(vega, chain):
    """ClosedLoop.margins of a PD loop against control.stability_margins of L = -K P."""
    plant = rocket_plant(vega, chain)
    ctrl = pd_controller(chain, bandwidth=2.0)
    m = close_loop(plant, ctrl).margins()
    kx = control.ss(ctrl.A, ctrl.B[:, :1], ctrl.C, ctrl.D[:, :1])
    L = -kx * _plant_ss(plant)
    _, pm, _, _, wgc, _ = control.stability_margins(L)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-6)
    assert m["gain_crossover"] == pytest.approx(wgc, rel=1e-6)
    assert m["delay_margin"] == pytest.approx(np.radians(pm) / wgc, rel=1e-6)


def test_loop_of_a_linear_controller_round_trips_through_json(vega, chain):
    loop = close_loop(rocket_plant(vega, chain), pd_controller(chain, bandwidth=2.0),
                      sensor_delay=0.002)
    back = ClosedLoop.from_dict(json.loads(json.dumps(loop.to_dict())))
    np.testing.assert_array_equal(back.A, loop.A)
    assert back.controller.name == "pd"
    assert back.state_names[2 * 3] == "x1_filtered"
    wbc_back = ClosedLoop.from_dict(close_loop(rocket_plant(vega, chain), wbc(chain)).to_dict())
    assert isinstance(wbc_back.controller, WBCController)


def test_wbc_is_a_linear_controller(chain):
    ctrl = wbc(chain)
    assert isinstance(ctrl, LinearController)
    assert ctrl.order == 4 and ctrl.name == "wbc"
    assert dict(ctrl.parameters) == {"omega": ctrl.omega, "k0": ctrl.k0}


def test_linear_controller_is_immutable_and_checked():
    ctrl = LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]])
    with pytest.raises(AttributeError):
        ctrl.name = "x"
    with pytest.raises(ValueError):
        ctrl.A[0, 0] = 3.0
    with pytest.raises(ShapeError, match="B must have shape"):
        LinearController([[-1.0]], [[1.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]])
    with pytest.raises(DataError, match="D must be finite"):
        LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, np.nan, 1.0]])
    with pytest.raises(DataError, match="states must name"):
        LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]],
                         states=("a", "b"))


def test_baseline_refusals(vega, chain):
    with pytest.raises(TuningError, match="either kp and kd or bandwidth"):
        pd_controller(chain, 1.0, 1.0, bandwidth=2.0)
    with pytest.raises(TuningError, match="give kp and kd"):
        pd_controller(chain, 1.0)
    with pytest.raises(TuningError, match="kp"):
        pd_controller(chain, -1.0, 1.0)
    with pytest.raises(TuningError, match="tau"):
        pd_controller(chain, 1.0, 1.0, tau=0.0)
    with pytest.raises(ArgumentTypeError, match="chain"):
        pd_controller(vega, 1.0, 1.0)
    with pytest.raises(TuningError, match="input, output and modes"):
        lqg_controller(chain, "delta", "alpha1", r=1.0, v=1.0)
    with pytest.raises(TuningError, match="needs its input and output"):
        lqg_controller(vega, r=1.0, v=1.0)
    with pytest.raises(TuningError, match="r"):
        lqg_controller(chain, r=0.0, v=1.0)
    with pytest.raises(ArgumentTypeError, match="model"):
        lqg_controller("vega", "delta", "alpha1", r=1.0, v=1.0)
    with pytest.raises(ArgumentTypeError, match="LinearController"):
        close_loop(rocket_plant(vega, chain), "pd")


def test_lqg_without_python_control_says_how_to_install(chain, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match="segrocket\\[control\\]"):
        lqg_controller(chain, r=1.0, v=1.0)


def _zoh_loop(plant, ctrl, T):
    """The sampled loop built by python-control (Franklin, Powell & Workman, *Digital
    Control of Dynamic Systems*, 3rd ed., Secs. 4.3 and 6.3): the plant and the controller
    discretised by c2d(zoh), the command through a one-sample delay z^-1."""
    n = plant.n
    Minv = np.linalg.inv(plant.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ plant.K, -Minv @ plant.damping]])
    B = np.concatenate([np.zeros(n), Minv @ plant.b])[:, None]
    C = np.vstack([np.concatenate([plant.c, np.zeros(n)]), np.zeros(2 * n),
                   np.hstack([plant.Y, np.zeros_like(plant.Y)])])
    D = np.zeros((C.shape[0], 1))
    D[1, 0] = 1.0       # the applied force of the ideal actuator is the held command
    names = [f"y{i}" for i in range(plant.Y.shape[0])]

    def disc(sys, name):
        d = control.c2d(sys, T, "zoh")
        return control.ss(d.A, d.B, d.C, d.D, T, inputs=sys.input_labels,
                          outputs=sys.output_labels, name=name)

    P = disc(control.ss(A, B, C, D, inputs=["u"], outputs=["x1", "f0", *names]), "P")
    K = disc(control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, inputs=["x1", "f0", "r"],
                        outputs=["fr"]), "K")
    Z = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], T, inputs=["fr"], outputs=["u"],
                   name="Z")
    return control.interconnect(
        [P, K, Z], connections=[["P.u", "Z.u"], ["K.x1", "P.x1"], ["K.f0", "P.f0"],
                                ["Z.fr", "K.fr"]], inplist=["K.r"],
        outlist=[f"P.{y}" for y in names], dt=T)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("kind", ["pd", "lqg"])
def test_sampled_baseline_step_is_the_zoh_loop_of_python_control(vega, chain, kind):
    """close_loop(..., sample_rate=) of a baseline at the sample instants: python-control's
    ZOH loop of the same plant and controller, to 1e-9."""
    plant = rocket_plant(vega, chain)
    ctrl = (pd_controller(chain, bandwidth=2.0) if kind == "pd"
            else lqg_controller(chain, r=1e-4, v=1e-4))
    fs = 200.0
    loop = close_loop(plant, ctrl, sample_rate=fs)
    resp = step_response(loop, t_end=3.0)
    T = 1.0 / fs
    ks = np.arange(round(resp.t[-1] / T) + 1)
    p = (resp.t.size - 1) // (ks.size - 1)
    out = control.step_response(_zoh_loop(plant, ctrl, T), T=ks * T)
    for i, name in enumerate(loop.names):
        assert np.abs(out.outputs[i].ravel() - resp.y[name][::p]).max() < 1e-9
