"""tuning_frontier: WBC, PD and LQG designs against required delay margin.

Every recorded design is checked by closing its loop again here, around the truth model,
and by the margins of that loop's python-control export found here by direct evaluation of
its frequency response (an independent margin computation); the WBC points against tune_wbc
for the same requirement.
"""

import json

import matplotlib
import numpy as np
import pytest
import scipy.optimize

from segrocket import (
    OptionError,
    TuningError,
    TuningFrontier,
    close_loop,
    derive,
    rocket_chain,
    rocket_plant,
    step_response,
    tune_wbc,
    tuning_frontier,
)

matplotlib.use("Agg")

control = pytest.importorskip("control")


@pytest.fixture(scope="module")
def vega():
    return derive(3).numeric()


@pytest.fixture(scope="module")
def pd_front(vega):
    return tuning_frontier(vega, "delta", "alpha1", delay_margins=[0.01, 1.0],
                           phase_margin=20.0, families=("pd",))


def _crossover_margins(sys):
    """Phase margin [deg] (smallest in magnitude) and delay margin [s] of ``L`` by direct
    evaluation of ``C (j w - A)^-1 B + D``: every ``|L| = 1`` on a dense grid (refined
    around the open-loop poles) located by brentq; the delay margin is the smallest
    ``((arg L + pi) mod 2 pi) / w`` over the crossings (the delay that puts the loop on
    ``-1``)."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    eye = np.eye(A.shape[0])

    def L(w):
        return complex((C @ np.linalg.solve(1j * w * eye - A, B) + D)[0, 0])

    poles = np.abs(np.linalg.eigvals(A).imag)
    poles = poles[poles > 1e-6]
    w = np.concatenate([np.geomspace(1e-3, 1e4, 6000),
                        *(p * (1 + np.array([-1.0, 1.0])[:, None]
                               * np.geomspace(1e-9, 0.2, 80)).ravel() for p in poles)])
    w = np.unique(w[w > 0])
    with np.errstate(all="ignore"):
        f = np.log(np.abs(np.array([L(x) for x in w])))
    pms, dms = [], []
    for i in np.flatnonzero(np.isfinite(f[:-1]) & np.isfinite(f[1:]) & (f[:-1] * f[1:] < 0)):
        wc = scipy.optimize.brentq(lambda x: np.log(abs(L(x))), w[i], w[i + 1], xtol=1e-14,
                                   rtol=1e-13)
        phase = np.angle(L(wc))
        pms.append(180.0 - abs(np.degrees(phase)))
        dms.append(((phase + np.pi) % (2 * np.pi)) / wc)
    return min(pms), min(dms)


def _check_point(front, family, j, vega, chain):
    """The recorded design meets the requirements on a loop closed again here, with the
    recorded settling time, overshoot and actuator peak."""
    ctrl = front.controllers[family][j]
    loop = close_loop(rocket_plant(vega, chain), ctrl)
    m = loop.margins()
    need = front.requirements
    assert m["gain_margin"] >= need["gain_margin"]
    assert abs(m["phase_margin"]) >= need["phase_margin"]
    assert m["delay_margin"] >= front.delay_margins[j]
    # the margins of the same open loop by direct evaluation (an independent search)
    pm, dm = _crossover_margins(loop.open_loop())
    assert pm == pytest.approx(abs(m["phase_margin"]), rel=1e-6)
    assert dm == pytest.approx(m["delay_margin"], rel=1e-6)
    assert front.delay_margin[family][j] == pytest.approx(m["delay_margin"], rel=1e-9)
    resp = step_response(loop)
    attitudes = [n for n in vega.outputs if n in resp.final]
    assert front.settling_time[family][j] == pytest.approx(
        max(resp.settling_time[a] for a in attitudes), rel=1e-9)
    assert front.overshoot[family][j] == pytest.approx(
        max(resp.overshoot[a] for a in attitudes), rel=1e-9)
    assert front.peak_actuator[family][j] == pytest.approx(
        float(np.abs(resp.actuators["f0"]).max()), rel=1e-9)


def test_pd_frontier_points_meet_their_margins_on_the_truth_loop(pd_front, vega):
    chain = rocket_chain(vega, "delta", "alpha1")
    assert pd_front.feasible["pd"].tolist() == [True, False]
    _check_point(pd_front, "pd", 0, vega, chain)


def test_infeasible_point_records_the_best_margins_reached(pd_front):
    """No NaN: the 1 s point is infeasible, its delay margin the best any PD reached
    (at least the feasible point's, below the 1 s asked)."""
    best = pd_front.delay_margin["pd"][1]
    assert pd_front.delay_margin["pd"][0] <= best < 1.0
    assert pd_front.controllers["pd"][1] is None
    assert np.isinf(pd_front.settling_time["pd"][1])
    for name in ("settling_time", "overshoot", "gain_margin", "phase_margin", "delay_margin",
                 "peak_actuator", "peak_rate"):
        assert not np.isnan(getattr(pd_front, name)["pd"]).any()


def test_frontier_is_immutable_and_tabulated(pd_front):
    with pytest.raises(ValueError):
        pd_front.settling_time["pd"][0] = 0.0
    with pytest.raises(AttributeError):
        pd_front.families = ()
    frame = pd_front.to_pandas()
    assert frame.shape[0] == 2
    assert frame["feasible"].tolist() == [True, False]
    assert frame.attrs["phase_margin"] == 20.0
    data = json.loads(json.dumps(pd_front.to_dict()))
    assert data["families"]["pd"]["controllers"][1] is None
    assert data["families"]["pd"]["controllers"][0]["name"] == "pd"
    text = repr(pd_front)
    assert "infeasible" in text and "best" in text


def test_plot_tuning_frontier(pd_front):
    from segrocket.plotting import plot_tuning_frontier
    fig = plot_tuning_frontier(pd_front)
    (line,) = fig.axes[0].lines
    np.testing.assert_allclose(line.get_xdata(), [10.0])
    np.testing.assert_allclose(line.get_ydata(), pd_front.settling_time["pd"][:1])
    import matplotlib.pyplot as plt
    plt.close(fig)
    from segrocket import ArgumentTypeError
    with pytest.raises(ArgumentTypeError, match="TuningFrontier"):
        plot_tuning_frontier("front")


def test_frontier_refusals(vega):
    with pytest.raises(TuningError, match="sample_rate"):
        tuning_frontier(vega, "delta", "alpha1", sample_rate=-100.0)
    with pytest.raises(OptionError, match="families"):
        tuning_frontier(vega, "delta", "alpha1", families=("pid",))
    with pytest.raises(OptionError, match="families"):
        tuning_frontier(vega, "delta", "alpha1", families=())
    with pytest.raises(TuningError, match="delay_margins"):
        tuning_frontier(vega, "delta", "alpha1", delay_margins=[-0.01])
    with pytest.raises(TuningError, match="gain_margin"):
        tuning_frontier(vega, "delta", "alpha1", gain_margin=0.5, families=("pd",))
    with pytest.raises(TuningError, match="phase_margin"):
        tuning_frontier(vega, "delta", "alpha1", phase_margin=190.0, families=("pd",))


@pytest.mark.slow
def test_frontier_of_every_family(vega):
    """WBC points are tune_wbc's for their requirement (or a faster one found for a stricter
    requirement); every feasible point meets its margins on its loop closed again here."""
    delays = [0.0, 0.01, 0.03]
    front = tuning_frontier(vega, "delta", "alpha1", delay_margins=delays, phase_margin=20.0)
    assert isinstance(front, TuningFrontier)
    chain = rocket_chain(vega, "delta", "alpha1")
    for family in front.families:
        settle = front.settling_time[family]
        ok = front.feasible[family]
        assert np.all(np.diff(settle[ok]) >= 0)   # a stricter requirement is never faster
        for j in np.flatnonzero(ok):
            _check_point(front, family, j, vega, chain)
    for j, d in enumerate(delays):
        try:
            design = tune_wbc(vega, "delta", "alpha1", phase_margin=20.0, delay_margin=d)
        except TuningError:
            assert not front.feasible["wbc"][j]
            continue
        assert front.settling_time["wbc"][j] <= design.settling_time * (1 + 1e-12)
