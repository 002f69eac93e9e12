"""Settling times and overshoots of the simulated (saturated or nonlinear) loop, located on
the integrator's dense output, against an independent modal reference of the linear loop."""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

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
