"""Monte-Carlo campaigns: seeding, identical results on every backend, recorded failures,
resume, and the order-statistic bounds against the exact binomial computation."""

import os

import numpy as np
import pytest
from scipy.stats import binom

import segrocket
from segrocket import Fixed, LogNormal, Normal, Uniform
from segrocket.app._monte_carlo import quantile_rank, success_bounds

#: The acceptance campaign: Table 1 rocket, k, m, I +-10 % per segment, T +-5 %, sensor
#: delay 0-5 ms; feasible pairs, settling time and delay margin of (delta, alpha1).
DISPERSIONS = {"k": Uniform(rel=0.1), "m": Uniform(rel=0.1), "I": Uniform(rel=0.1),
               "T": Uniform(rel=0.05), "sensor_delay": Uniform(0.0, 0.005)}
METRICS = ("feasible_pairs", "settling_time", "delay_margin")


@pytest.fixture(scope="module")
def rocket():
    return segrocket.rocket_matrices(3)


@pytest.fixture(scope="module")
def reference(rocket):
    return segrocket.monte_carlo(rocket, DISPERSIONS, 8, metrics=METRICS, seed=7)


def _same(a, b):
    """Bit-identical arrays (NaN where NaN) and statuses."""
    for group in ("parameters", "metrics"):
        x, y = getattr(a, group), getattr(b, group)
        assert list(x) == list(y)
        for k in x:
            assert x[k].tobytes() == y[k].tobytes(), (group, k)
    assert a.status.tolist() == b.status.tolist()
    assert a.done.all() and b.done.all()


def test_draws_are_the_children_of_the_seed_sequence(reference, rocket):
    """Sample i draws from SeedSequence(seed).spawn(n)[i], in the order of the mapping."""
    children = np.random.SeedSequence(7).spawn(8)
    for i in (0, 5, 7):
        rng = np.random.default_rng(children[i])
        expected = {}
        for name, count, nominal in (("k", 2, 6e7), ("m", 3, 5e4), ("I", 3, 5e5)):
            lo, hi = nominal * 0.9, nominal * 1.1
            expected[name] = lo + (hi - lo) * rng.random(count)
        lo, hi = 2.3e6 * 0.95, 2.3e6 * 1.05
        expected["T"] = lo + (hi - lo) * rng.random(())
        expected["sensor_delay"] = 0.005 * rng.random(())
        for name, value in expected.items():
            np.testing.assert_allclose(reference.parameters[name][i], value, rtol=1e-15)


def test_metrics_are_the_public_calls_on_the_dispersed_vehicle(reference, rocket):
    """Each metric recomputed from the drawn parameters with the public functions: the
    nominal design flown on the dispersed rocket, the delay margin of the loop with its
    sensor delay as a Padé cascade (agrees with 'margin of the ideal sensor minus the delay'
    to the Padé accuracy). The campaign's response reports only the attitudes: the same
    rows of the same propagation, to rounding."""
    chain = segrocket.rocket_chain(rocket, "delta", "alpha1")
    for i in (0, 3):
        p = {name: reference.parameters[name][i] for name in ("k", "m", "I", "T")}
        vehicle = segrocket.rocket_matrices(3, {k: (tuple(v) if np.ndim(v) else float(v))
                                                for k, v in p.items()})
        loop = segrocket.close_loop(segrocket.rocket_plant(vehicle, chain),
                                    segrocket.wbc(chain),
                                    sensor_delay=float(reference.parameters["sensor_delay"][i]))
        resp = segrocket.step_response(loop)
        slowest = max(resp.settling_time[a] for a in vehicle.outputs)
        np.testing.assert_allclose(reference.metrics["settling_time"][i], slowest, rtol=1e-12)
        np.testing.assert_allclose(reference.metrics["delay_margin"][i], loop.delay_margin(),
                                   rtol=1e-8)
        feasible = len(segrocket.screen(segrocket.modal_form(vehicle)).feasible)
        assert reference.metrics["feasible_pairs"][i] == feasible


def test_chunk_sizes_give_identical_arrays(reference, rocket):
    for chunk in (1, 5):
        _same(reference, segrocket.monte_carlo(rocket, DISPERSIONS, 8, metrics=METRICS,
                                               seed=7, chunk=chunk))


def test_a_chunk_equals_its_samples_evaluated_one_by_one(rocket):
    """A chunk searches its delay margins together; each sample evaluated on its own (its
    metrics by the per-vehicle route: the plain ``ClosedLoop.delay_margin`` of the loop
    without its sensor delay) gives the same feasible pairs and settling time, and the
    same delay margin to 1e-10 (the accuracy of the crossover refinement); failed samples
    (a sensor delay beyond the margin) fail the same way."""
    from segrocket.app._monte_carlo import _BUILTIN, _build, _run_chunk, _Sample, _UnstableError
    dispersions = {**DISPERSIONS, "sensor_delay": Uniform(0.0, 0.012)}
    campaign, _ = _build(rocket, dispersions, METRICS, 3, "delta", "alpha1", "nominal")
    _, status, _, _, values = _run_chunk(campaign, list(range(12)))
    assert "unstable" in status and "ok" in status
    for row in range(12):
        sample = _Sample(campaign, campaign.draw(row))
        alone = []
        for metric in METRICS:
            try:
                alone.append(float(_BUILTIN[metric](sample)))
            except _UnstableError:
                alone.append(np.nan)
        assert status[row] == ("ok" if np.isfinite(alone).all() else "unstable")
        assert values[row, :2].tobytes() == np.array(alone[:2]).tobytes()
        np.testing.assert_allclose(values[row, 2], alone[2], rtol=1e-10)


def test_a_controller_per_sample_keeps_each_loop_s_own_margin_search(rocket):
    """design="sample" (a controller per sample): the delay margin is the plain
    ``ClosedLoop.delay_margin`` of the sample's own design, the same for any chunk."""
    dispersions = {"k": Uniform(rel=0.1), "sensor_delay": Uniform(0.0, 0.003)}
    runs = [segrocket.monte_carlo(rocket, dispersions, 3, metrics=["delay_margin"], seed=2,
                                  design="sample", chunk=chunk) for chunk in (1, 3)]
    _same(*runs)
    again = runs[0].rerun(2)
    chain = segrocket.rocket_chain(again["rocket"], "delta", "alpha1")
    ideal = segrocket.close_loop(segrocket.rocket_plant(again["rocket"], chain),
                                 segrocket.wbc(chain))
    delay = float(runs[0].parameters["sensor_delay"][2])
    assert runs[0].metrics["delay_margin"][2] == ideal.delay_margin() - delay


@pytest.mark.subprocess
def test_process_pool_gives_identical_arrays(reference, rocket):
    result = segrocket.monte_carlo(rocket, DISPERSIONS, 8, metrics=METRICS, seed=7,
                                   backend="processes", chunk=4)
    _same(reference, result)


@pytest.mark.slow
def test_dask_cluster_gives_identical_arrays_and_survives_a_killed_worker(rocket):
    """A LocalCluster of 2 worker processes, one killed after the first chunk: no sample is
    lost and the arrays equal the in-process run's (and those of two chunk sizes)."""
    distributed = pytest.importorskip("distributed")
    n = 40
    local = segrocket.monte_carlo(rocket, DISPERSIONS, n, metrics=METRICS, seed=3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        _same(local, segrocket.monte_carlo(rocket, DISPERSIONS, n, metrics=METRICS, seed=3,
                                           backend=client, chunk=7))
        killed = []

        def kill_one(message):
            if not killed:
                victim = sorted(client.scheduler_info()["workers"])[0]
                # a task that ends the worker's process abruptly (the nanny starts another)
                distributed.fire_and_forget(client.submit(os._exit, 1, workers=[victim],
                                                          allow_other_workers=False,
                                                          pure=False))
                killed.append(victim)

        result = segrocket.monte_carlo(rocket, DISPERSIONS, n, metrics=METRICS, seed=3,
                                       backend=client, chunk=2, progress=kill_one)
        assert killed and killed[0] not in client.scheduler_info()["workers"]
    _same(local, result)


def test_failures_are_recorded_with_their_class(rocket):
    """Negative masses (ParameterError) and a sensor delay beyond the delay margin
    (unstable) are outcomes, not crashes; the other metrics of the sample keep values."""
    result = segrocket.monte_carlo(rocket, {"m": Normal(rel=1.5),
                                            "sensor_delay": Uniform(0.0, 0.03)}, 30,
                                   metrics=["delay_margin", "stable"], seed=2)
    outcomes = result.outcomes()
    assert set(outcomes) == {"ok", "ParameterError", "unstable"}
    assert sum(outcomes.values()) == 30
    bad_mass = result.status == "ParameterError"
    assert np.all(result.parameters["m"][bad_mass].min(axis=1) <= 0)
    assert np.all(np.isnan(result.metrics["delay_margin"][bad_mass]))
    assert all("m" in msg for msg in result.messages[bad_mass])
    unstable = result.status == "unstable"
    assert np.all(result.metrics["stable"][unstable] == 0)
    assert np.all(result.metrics["stable"][result.ok] == 1)


def test_peak_actuator_agrees_with_the_integrated_response(rocket):
    """The nominal vehicle (Fixed dispersion): the peak gimbal command of the exact sampled
    response agrees with simulate's integrated history (DOP853, a non-binding limit)."""
    result = segrocket.monte_carlo(rocket, {"T": Fixed()}, 1,
                                   metrics=["peak_actuator", "settling_time"])
    resp = segrocket.simulate(rocket, "delta", "alpha1", saturation={"delta": 1e9})
    peak = np.abs(resp.actuators["delta"]).max()
    np.testing.assert_allclose(result.metrics["peak_actuator"][0], peak, rtol=1e-3)
    np.testing.assert_allclose(result.nominal["settling_time"][0],
                               result.metrics["settling_time"][0], rtol=0)


def _build_four(params):
    return segrocket.rocket_matrices(4, {"k": params["k"]})


def test_callable_model_matches_the_rocket_route():
    k = Uniform([5e7, 5.5e7, 6e7], [6e7, 6.5e7, 7e7])
    direct = segrocket.monte_carlo(segrocket.rocket_matrices(4), {"k": k}, 3,
                                   metrics=["masses", "settling_time"])
    built = segrocket.monte_carlo(_build_four, {"k": k}, 3, metrics=["masses",
                                                                     "settling_time"])
    assert built.metrics["masses"].shape == (3, 4)
    for name in ("masses", "settling_time"):
        np.testing.assert_allclose(built.metrics[name], direct.metrics[name], rtol=1e-12)


_CALLS = {"n": 0, "stop_at": None}


def _interrupting(rocket, params):
    """A user metric (the first mass) that raises KeyboardInterrupt once, at a given call."""
    _CALLS["n"] += 1
    if _CALLS["n"] == _CALLS["stop_at"]:
        _CALLS["stop_at"] = None
        raise KeyboardInterrupt
    return float(rocket.M[0, 0])


def test_interrupted_campaign_resumes_to_the_same_file(tmp_path, rocket):
    metrics = {"M11": _interrupting, "ts": "settling_time"}
    whole = tmp_path / "whole.npz"
    _CALLS.update(n=0, stop_at=None)
    full = segrocket.monte_carlo(rocket, DISPERSIONS, 10, metrics=metrics, chunk=3,
                                 path=whole)
    part = tmp_path / "part.npz"
    _CALLS.update(n=0, stop_at=1 + 7)  # the nominal call, then the 7th sample (chunk 3)
    with pytest.raises(KeyboardInterrupt):
        segrocket.monte_carlo(rocket, DISPERSIONS, 10, metrics=metrics, chunk=3, path=part)
    partial = segrocket.MonteCarloResult.load(part)
    assert partial.done.tolist() == [True] * 6 + [False] * 4
    _CALLS.update(n=0)
    resumed = segrocket.monte_carlo(rocket, DISPERSIONS, 10, metrics=metrics, chunk=3,
                                    path=part)
    assert _CALLS["n"] == 1 + 4  # the nominal vehicle, then only the 4 missing samples
    assert part.read_bytes() == whole.read_bytes()
    _same(full, resumed)
    _same(full, segrocket.MonteCarloResult.load(whole))


def test_a_file_of_another_campaign_is_refused(tmp_path, rocket):
    path = tmp_path / "c.npz"
    segrocket.monte_carlo(rocket, {"T": Uniform(rel=0.05)}, 2, metrics=["stable"], path=path)
    with pytest.raises(segrocket.OptionError, match="another campaign"):
        segrocket.monte_carlo(rocket, {"T": Uniform(rel=0.05)}, 2, metrics=["stable"],
                              path=path, seed=1)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(segrocket.DataError, match="not a readable"):
        segrocket.MonteCarloResult.load(junk)


def test_result_is_immutable_and_tabulates(reference):
    with pytest.raises(ValueError, match="read-only"):
        reference.metrics["settling_time"][0] = 0.0
    frame = reference.to_pandas()
    assert list(frame.columns[:5]) == ["sample", "status", "k[1]", "k[2]", "m[1]"]
    assert len(frame) == 8
    assert repr(reference).startswith("MonteCarloResult(8 samples")
    assert "<table>" in reference._repr_html_()
    worst = reference.worst("settling_time", 2)
    values = reference.metrics["settling_time"]
    assert [w["value"] for w in worst] == sorted(values, reverse=True)[:2]
    again = reference.rerun(worst[0]["index"])
    assert again["metrics"]["settling_time"] == worst[0]["value"]


def test_clopper_pearson_bounds_are_the_exact_binomial_tails():
    """Lower bound p: P(X >= k | p) = 1 - c; upper: P(X <= k | p) = 1 - c (Clopper and
    Pearson 1934), by scipy.stats.binom; the zero-failure case is 0.1 ** (1/852) =
    0.9973 (Hanson and Beard, NASA/TP-2010-216447)."""
    for k, n, c in ((852, 852, 0.9), (840, 852, 0.9), (3, 10, 0.95), (0, 5, 0.9)):
        lower, upper = success_bounds(k, n, c)
        if k > 0:
            assert binom.sf(k - 1, n, lower) == pytest.approx(1 - c, rel=1e-9)
        else:
            assert lower == 0.0
        if k < n:
            assert binom.cdf(k, n, upper) == pytest.approx(1 - c, rel=1e-9)
        else:
            assert upper == 1.0
    assert round(success_bounds(852, 852, 0.9)[0], 4) == 0.9973
    np.testing.assert_allclose(success_bounds(852, 852, 0.9)[0], 0.1 ** (1 / 852), rtol=1e-12)


def test_order_statistic_rank_is_the_smallest_with_enough_binomial_mass():
    """r = min{r : P(Binomial(n, p) <= r - 1) >= c}, by brute force over every rank."""
    for n, p, c in ((22, 0.9, 0.9), (100, 0.95, 0.9), (1000, 0.99, 0.95), (45, 0.95, 0.9),
                    (10, 0.5, 0.5)):
        ranks = [r for r in range(1, n + 1) if binom.cdf(r - 1, n, p) >= c]
        assert quantile_rank(n, p, c) == (ranks[0] if ranks else None)


def test_quantile_bound_picks_that_order_statistic(reference):
    values = np.sort(reference.metrics["settling_time"])
    rank = quantile_rank(8, 0.5, 0.9)
    bound = reference.quantile_bound("settling_time", 0.5)
    assert bound["rank"] == rank and bound["value"] == values[rank - 1]
    low = reference.quantile_bound("delay_margin", 0.5, side="lower")
    assert low["value"] == np.sort(reference.metrics["delay_margin"])[::-1][rank - 1]
    assert reference.quantile_bound("settling_time", 0.99)["value"] == np.inf


def test_distributions_draw_what_they_say():
    rng = np.random.default_rng(0)
    x = Normal(2.0, 0.5).draw(rng, None, (20000,))
    assert abs(x.mean() - 2.0) < 0.02 and abs(x.std() - 0.5) < 0.01
    y = LogNormal(rel=0.2).draw(rng, np.array(3.0), (20000,))
    assert abs(np.median(y) / 3.0 - 1) < 0.01
    assert abs(np.std(np.log(y)) - np.log(1.2)) < 0.005
    assert Uniform(rel=0.1).center(np.array(5.0)) == 5.0
    assert Fixed(3.0).draw(rng, None, ()).item() == 3.0


@pytest.mark.parametrize("call, error, match", [
    (lambda r: Normal(1.0, 0.1, rel=0.1), segrocket.ParameterError, "exactly one"),
    (lambda r: Uniform(2.0, 1.0), segrocket.ParameterError, "low <= high"),
    (lambda r: Uniform(1.0), segrocket.ParameterError, "low and high"),
    (lambda r: segrocket.monte_carlo(r, {"zeta": Normal(rel=0.1)}, 2),
     segrocket.ParameterError, "unknown parameter 'zeta'"),
    (lambda r: segrocket.monte_carlo(r, {"k": 0.1}, 2), segrocket.ArgumentTypeError,
     "distribution"),
    (lambda r: segrocket.monte_carlo(r, {}, 0), segrocket.OptionError, "n must be"),
    (lambda r: segrocket.monte_carlo(r, {}, 2, metrics=["speed"]), segrocket.OptionError,
     "'speed'"),
    (lambda r: segrocket.monte_carlo(r, {}, 2, backend="threads"), segrocket.OptionError,
     "backend"),
    (lambda r: segrocket.monte_carlo(r, {"k": Uniform([1, 2, 3], [2, 3, 4])}, 2),
     segrocket.ShapeError, "shape"),
    (lambda r: segrocket.monte_carlo(r, {}, 2, input="f2"), segrocket.SignConditionError,
     "f2"),
])
def test_bad_campaigns_are_refused_up_front(rocket, call, error, match):
    with pytest.raises(error, match=match):
        call(rocket)
