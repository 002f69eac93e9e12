"""Settling times and overshoots of the simulated (saturated or nonlinear) loop, located on
the integrator's dense output, against an independent modal reference of the linear loop;
extreme steps, delays and durations of ``simulate``."""


import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import segrocket
from segrocket import close_loop, derive_nonlinear, rocket_chain, rocket_plant, simulate, wbc
from segrocket.wavecontrol._metrics import SETTLING_BAND

PAIR = ("delta", "alpha1")
OUTPUTS = ("alpha1", "alpha2", "alpha3", "x1", "x2", "x3")


class Modal:
    """The unit-step response ``Yz V diag((exp(lambda t) - 1) / lambda) V^-1 B`` of the
    linear loop from its eigendecomposition (not the matrix exponential of the code under
    test), and its 2 % settling times and peaks found by a fine scan and brentq/minimize."""

    def __init__(self, vega):
        chain = rocket_chain(vega, *PAIR)
        loop = close_loop(rocket_plant(vega, chain), wbc(chain))
        lam, V = scipy.linalg.eig(loop.A)
        self.lam, self.names = lam, loop.names
        self.weights = (loop.Yz @ V) * np.linalg.solve(V, loop.B)[None, :]

    def __call__(self, t, name):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        lam = self.lam
        with np.errstate(invalid="ignore", divide="ignore"):
            phi = np.where(np.abs(lam) < 1e-12, t[:, None],
                           np.expm1(np.multiply.outer(t, lam)) / lam)
        return np.real(phi @ self.weights[self.names.index(name)])

    def settling(self, name, t_max=12.0):
        grid = np.arange(0.0, t_max, 1e-4)
        dev = np.abs(self(grid, name) - 1.0) - SETTLING_BAND
        k = int(np.flatnonzero(dev > 0)[-1])
        return scipy.optimize.brentq(
            lambda t: abs(self(t, name)[0] - 1.0) - SETTLING_BAND, grid[k], grid[k + 1],
            xtol=1e-13)

    def overshoot(self, name, t_max=12.0):
        grid = np.arange(0.0, t_max, 1e-3)
        k = int(np.argmax(self(grid, name)))
        peak = -scipy.optimize.minimize_scalar(
            lambda t: -self(t, name)[0], bounds=(grid[k - 1], grid[k + 1]), method="bounded",
            options={"xatol": 1e-12}).fun
        return max(0.0, peak - 1.0) * 100.0


@pytest.fixture(scope="module")
def modal(vega):
    ref = Modal(vega)
    return {name: (ref.settling(name), ref.overshoot(name)) for name in OUTPUTS}


def _assert_metrics(resp, modal, dt, dp):
    for name in OUTPUTS:
        settling, overshoot = modal[name]
        assert resp.settling_time[name] == pytest.approx(settling, abs=dt), name
        assert resp.overshoot[name] == pytest.approx(overshoot, abs=dp), name


@pytest.mark.parametrize("t_end", [20.0, 120.0, pytest.param(600.0, marks=pytest.mark.slow)])
def test_saturated_linear_metrics_equal_the_exact_response(vega, modal, t_end):
    """A 1 mrad step of the saturated linear loop whose limit is never reached: every
    settling time and overshoot equals the modal reference to 1e-6 s / 1e-4 %, whatever
    t_end (a 2 001-sample grid read 1.959 s / 1.33 % for alpha1 at 600 s; 3.131 s /
    2.98 % is right)."""
    resp = simulate(vega, *PAIR, r=1e-3, saturation={"delta": 1e15}, t_end=t_end)
    assert resp.plant == "linear, saturated"
    _assert_metrics(resp, modal, 1e-6, 1e-4)


@pytest.mark.parametrize("t_end", [20.0, 120.0, pytest.param(600.0, marks=pytest.mark.slow)])
def test_exact_linear_metrics_do_not_depend_on_t_end(vega, modal, t_end):
    """The exact linear response, sampled ever more coarsely as t_end grows, gives the same
    metrics (the locator bounds the response between samples)."""
    _assert_metrics(simulate(vega, *PAIR, r=1e-3, t_end=t_end), modal, 1e-6, 1e-6)


@pytest.fixture(scope="module")
def plant():
    return derive_nonlinear(3).numeric()


def test_tiny_nonlinear_step_has_the_linear_metrics(vega, modal, plant):
    """A 1e-4 rad step of the nonlinear rocket: the metrics of the linear loop to 1e-6 s /
    1e-5 % (its nonlinear terms are O(r^2) relative: ~1e-8 here)."""
    resp = simulate(vega, *PAIR, r=1e-4, plant=plant, t_end=20.0)
    assert resp.plant == "nonlinear"
    _assert_metrics(resp, modal, 1e-6, 1e-5)


@pytest.mark.slow
def test_nonlinear_metrics_depart_from_the_linear_ones_as_the_step_squared(vega, modal,
                                                                          plant):
    """The mirror-symmetric rocket's first nonlinear terms are cubic, so the metrics of an
    r-step depart from the linear ones as r^2: ten times the step, a hundred times the
    departure (to 10 %; 1 mrad: ~1e-5 s, ~1e-4 %)."""
    def departure(r):
        resp = simulate(vega, *PAIR, r=r, plant=plant, t_end=20.0)
        return (max(abs(resp.settling_time[n] - modal[n][0]) for n in OUTPUTS),
                max(abs(resp.overshoot[n] - modal[n][1]) for n in OUTPUTS))
    small, large = departure(1e-4), departure(1e-3)
    assert large[0] / small[0] == pytest.approx(100.0, rel=0.1)
    assert large[1] / small[1] == pytest.approx(100.0, rel=0.1)
    assert large[0] < 2e-5 and large[1] < 2e-4


@pytest.mark.parametrize("r", [1e300, -1e300, 1e-300])
def test_extreme_steps_scale_the_unit_response(vega, r):
    """The linear response is linear in r: at r = +-1e300 and 1e-300 the samples are r times
    those of r = 1 and the metrics the same (it was NaN inside y, every settling 0.0)."""
    unit = simulate(vega, *PAIR)
    resp = simulate(vega, *PAIR, r=r)
    assert resp.stable
    for name in unit.y:
        assert np.all(np.isfinite(resp.y[name]))
        np.testing.assert_allclose(resp.y[name] / r, unit.y[name], rtol=1e-12, atol=1e-15)
        assert resp.final[name] == pytest.approx(r * unit.final[name], rel=1e-12)
        assert resp.settling_time[name] == unit.settling_time[name]
        assert resp.overshoot[name] == unit.overshoot[name]


def test_a_step_whose_response_overflows_is_refused(vega):
    with pytest.raises(segrocket.TuningError,
                       match=r"r = 1\.79e\+308 overflows .* below 1\.7\de\+308"):
        simulate(vega, *PAIR, r=1.79e308)


@pytest.mark.parametrize("kw", [{"sensor_delay": 1e-100}, {"sensor_delay": 1e-16},
                                {"actuator_lag": 1e-200}, {"actuator_lag": 1e-15}])
def test_negligible_lag_or_delay_gives_the_ideal_response(vega, kw):
    """Lags and delays far below the loop's time scales: the ideal loop's metrics (to
    1e-8 s; a 1e-16 s delay gave settling inf and 14 % overshoot, 1e-100 s settling one
    sample)."""
    ideal = simulate(vega, *PAIR)
    resp = simulate(vega, *PAIR, **kw)
    assert resp.stable and resp.loop is not None and resp.loop.n_states > ideal.loop.n_states
    for name in ideal.y:
        assert resp.settling_time[name] == pytest.approx(ideal.settling_time[name], abs=1e-8)
        assert resp.overshoot[name] == pytest.approx(ideal.overshoot[name], abs=1e-8)


@pytest.mark.parametrize("delay", [5e-324, 1e-310])
def test_subnormal_sensor_delay_is_refused(vega, delay):
    with pytest.raises(segrocket.TuningError, match=r"sensor_delay = .* is below 1e-300 s"):
        simulate(vega, *PAIR, sensor_delay=delay)


@pytest.mark.parametrize("kw", [{"saturation": {"delta": 0.1}},
                                {"plant": "nonlinear", "actuator_lag": 1e-9}])
def test_long_simulated_run_is_refused_before_it_starts(vega, plant, kw, monkeypatch):
    """1e6 s of an integrated loop (millions of steps), or 10 s of a 1 ns actuator lag
    (an explicit integrator steps at ~1e-9 s), is refused before the integration starts
    (the integrator is replaced by one that fails the test), with the longest t_end
    allowed."""
    import scipy.integrate

    def never(*args, **kwargs):
        raise AssertionError("the integration was started")
    monkeypatch.setattr(scipy.integrate, "solve_ivp", never)
    kw = {**kw, "plant": plant} if kw.get("plant") else kw
    t_end = 10.0 if "actuator_lag" in kw else 1e6
    with pytest.raises(segrocket.TuningError, match="periods of the fastest closed-loop mode"):
        simulate(vega, *PAIR, t_end=t_end, **kw)


def test_locator_finds_an_excursion_between_grid_points():
    """A parabolic bump 2 ms wide, 1e-9 above the band at its top, inside a 1 s interval
    whose knots are at the final value: the polynomial leaves the band, but no point of
    the interval's 48-point search grid does; the last crossing is the bump's top (to its
    half-width), not the next knot, and the overshoot its height."""
    from segrocket.wavecontrol._metrics import NODES, locate
    t = np.linspace(0.0, 10.0, 11)
    centre, height = 7.3456, SETTLING_BAND + 1e-9
    x = np.linspace(-1.0, 1.0, NODES)

    def nodes(ks, rows):
        times = t[ks][:, None] + (x[None, :] + 1.0) / 2.0 * (t[ks + 1] - t[ks])[:, None]
        bump = 1.0 + height - 1e-3 * (times - centre) ** 2  # above the band for |dt| < 1 ms
        return np.where(ks[:, None] == 7, bump, 1.0)

    settling, overshoot = locate(t, np.ones((1, t.size)), np.array([1.0]), nodes)
    assert settling[0] == pytest.approx(centre, abs=1e-3)
    assert overshoot[0] == pytest.approx(height * 100, rel=1e-9)


def test_a_demand_far_beyond_the_limit_is_integrated_at_the_limits_scale(vega):
    """With |delta| <= 0.1 rad a step of 1e3 rad and one of 1e300 rad both hold the gimbal at
    the limit from the start: the same trajectory (the integrator's tolerance follows the
    limit, not |r|, which would drown the states at 1e300)."""
    kw = {"saturation": {"delta": 0.1}, "t_end": 5.0}
    big = segrocket.simulate(vega, "delta", "alpha1", r=1e300, **kw)
    large = segrocket.simulate(vega, "delta", "alpha1", r=1e3, **kw)
    assert np.abs(big.actuators["delta"]).max() == pytest.approx(0.1)
    scale = np.abs(large.y["alpha1"]).max()
    assert scale > 1.0                          # the vehicle turns at the limit's pace
    assert np.abs(big.y["alpha1"] - large.y["alpha1"]).max() <= 1e-6 * scale
