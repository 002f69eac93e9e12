"""Every public result class has a rich display (Jupyter) and a short repr.

Each check is one test over every public result class that lists all offenders at once.
"""

import html
import inspect
import re

import numpy as np
import pytest

import segrocket

#: The longest repr allowed for any result, also at N = 40 (a repr of raw arrays would be
#: thousands of characters; of a 40-segment screening, hundreds of thousands).
REPR_LIMIT = 2000
HTML_LIMIT = 20000

BEAM = {"length": 30.0, "mass": 1.5e5, "EI": 6e8, "thrust": 2.3e6}


def _public_classes():
    classes = []
    for name in segrocket.__all__:
        obj = getattr(segrocket, name)
        if inspect.isclass(obj) and not issubclass(obj, (BaseException, Warning)):
            classes.append(name)
    return sorted(classes)


@pytest.fixture(scope="module")
def examples(vega):
    """One instance of every public result class, large (N = 40) where size matters."""
    s = segrocket
    big = s.rocket_matrices(40, s.beam_parameters(40, **BEAM))
    chain = s.rocket_chain(vega, "-f2", "alpha2")
    big_chain = s.rocket_chain(big, "delta", "alpha1")
    big_plant = s.rocket_plant(big, big_chain)
    nonlinear = s.derive_nonlinear(3)
    pair = s.rocket_chain(vega, "delta", "alpha1")
    tuned = s.close_loop(s.rocket_plant(vega, pair), s.wbc(pair))
    response = s.step_response(tuned)
    return {
        "SymbolicRocket": s.derive(8),
        "NonlinearRocket": nonlinear,
        "SymbolicMultibody": s.derive(s.rocket_with_slosh(8, tanks=[
            {"segment": 2, "mass": 2e3, "at": 0.0, "length": 0.5}]), exact=True),
        "NumericRocket": big,
        "NumericRocketBatch": s.derive(3).numeric_batch({"k": np.linspace(5e7, 7e7, 1000)}),
        "NonlinearNumericRocket": nonlinear.numeric(),
        "ModalSystem": s.modal_form(big),
        "PairScreen": s.screen(s.modal_form(vega)).get("f2", "alpha2"),
        "Screening": s.screen(s.modal_form(big)),
        "EquivalentChain": big_chain,
        "WBCController": s.wbc(chain),
        "MechanicalPlant": big_plant,
        "ClosedLoop": s.close_loop(big_plant, s.wbc(big_chain), sensor_delay=1e-4),
        "FrequencyResponse": s.close_loop(big_plant, s.wbc(big_chain)).frequency_response(
            np.logspace(-1, 3, 200)),
        "StepResponse": s.simulate(big, "delta", "alpha1"),
        "ForcedResponse": s.close_loop(big_plant, s.wbc(big_chain)).forced_response(
            np.linspace(0.0, 1.0, 101), reference=1.0, disturbances={"torque_alpha40": 1e3}),
        "RobustnessStudy": s.robustness_study(s.derive(3), "delta", "alpha1",
                                              delays=[0.0, 0.002, 0.012],
                                              stiffness_errors=[0.0]),
        "CriticalThrust": s.critical_thrust(40),
        "StabilityMap": s.stability_map(4, n_thrusts=101),
        "Servo": s.Servo(50.0, 0.7, position_limit=0.1, rate_limit=0.5),
        "ContinuumBeam": s.continuum_beam(**BEAM),
        "ConvergenceStudy": s.convergence(**BEAM, segments=[4, 8, 16], reference=False,
                                          settling=False),
        "BlendFeasibility": s.feasible_blend(vega, inputs=["f2", "f3"], outputs="alpha2"),
        "BlendMap": s.blend_map(vega, ["f2", "f3"], n_angles=90),
        "BlendOptimum": s.optimise_blend(vega, inputs=["delta", "f3"], outputs=["alpha1"],
                                         maxiter=1, popsize=1),
        "NonlinearStudy": s.nonlinear_study(vega, nonlinear.numeric(), pairs=[("delta", "alpha1")],
                                            steps=[0.1], t_end=1.0),
        "SloshParameters": s.slosh_parameters(1.0, 2.0, 9.81, modes=50),
        "Multibody": s.rocket_with_slosh(40, dict(s.beam_parameters(40, **BEAM)), tanks=[
            {"segment": 2, "mass": 2e3, "at": 0.0, "length": 0.5}]),
        "NonlinearMultibody": s.hub_with_appendages(segments=3).nonlinear(),
        "Profile": s.piecewise([0.0, 27.0, 27.0, 36.0, 36.0, 40.0],
                               [9e3, 9e3, 5e3, 5e3, 2e3, 2e3]),
        "MonteCarloResult": s.monte_carlo(s.rocket_matrices(3), {"k": s.Uniform(rel=0.1)}, 2,
                                          metrics=["masses", "stable"]),
        "Normal": s.Normal(rel=0.1),
        "Uniform": s.Uniform(0.0, 0.005),
        "LogNormal": s.LogNormal([1.0] * 40, 0.1),
        "Fixed": s.Fixed(),
        "SmoothStep": s.SmoothStep(1.5),
        "WBCDesign": s.WBCDesign(tuned.controller, pair, tuned, response, tuned.margins(),
                                 max(response.settling_time.values()),
                                 {"omega": 1.0, "k0": 1.0},
                                 {"gain_margin": 1.0, "phase_margin": 0.0,
                                  "delay_margin": 0.0}, 1),
        "LinearController": s.pd_controller(pair, bandwidth=2.0),
        "TuningFrontier": s.TuningFrontier(
            "delta", "alpha1", np.array([0.0, 1.0]), {"gain_margin": 2.0, "phase_margin": 30.0},
            ("wbc",), {"wbc": np.array([True, False])},
            *({"wbc": np.array([v, np.inf])} for v in (1.8, 12.0)),
            *({"wbc": np.array([v, v / 2])} for v in (2.0, 31.0, 0.02)),
            *({"wbc": np.array([v, np.inf])} for v in (3.0, 40.0)),
            {"wbc": (tuned.controller, None)}, {"wbc": (response, None)}),
    }


def test_every_public_result_class_is_covered(examples):
    assert set(examples) == set(_public_classes())


def _display_problems(name, obj):
    """What is wrong with the repr and rich display of ``obj`` (a list, empty if nothing)."""
    problems = []
    if type(obj).__name__ != name:
        problems.append(f"{name}: the example is a {type(obj).__name__}")
    text = repr(obj)
    if len(text) > REPR_LIMIT:
        problems.append(f"repr of {name} has {len(text)} characters")
    if not text.startswith(name):
        problems.append(f"repr of {name} starts {text[:40]!r}")
    rich = getattr(obj, "_repr_html_", None) or getattr(obj, "_repr_latex_", None)
    if rich is None:
        return [*problems, f"{name} has no _repr_html_ or _repr_latex_"]
    out = rich()
    if not (isinstance(out, str) and out):
        return [*problems, f"the rich display of {name} is {out!r}"]
    if hasattr(obj, "_repr_html_"):
        if len(out) > HTML_LIMIT:
            problems.append(f"HTML of {name} has {len(out)} characters")
        if not out.count("<table>") == out.count("</table>") >= 1:
            problems.append(f"HTML of {name} has unbalanced or no tables")
        if re.search(r"<(script|style)", out) is not None:
            problems.append(f"HTML of {name} has a script or style element")
    return problems


def test_rich_display_and_short_repr(examples):
    problems = [p for name in _public_classes() for p in _display_problems(name, examples[name])]
    assert not problems, "\n".join(problems)


UNITS = {
    "NumericRocket": ["kg", "kg m^2", "N m/rad", "N"],
    "NumericRocketBatch": ["N m/rad"],
    "NonlinearNumericRocket": ["kg", "[rad/s]"],
    "ModalSystem": ["λ [1/s²]", "ω [rad/s]", "c[alpha1]", "b[delta]"],
    "EquivalentChain": ["[s^2]", "[rad/rad]"],  # the (delta, alpha1) chain: u and y in rad
    "WBCController": ["[rad/s]", "f_r"],
    "ClosedLoop": ["ω =", "rad/s", "delay 0.0001 s"],
    "StepResponse": ["settling 2% [s]", "overshoot [%]", "(sensor)"],
    "RobustnessStudy": ["[s]", "ms", "does not settle"],
    "CriticalThrust": ["[N]", "flutter", "[1/s²]"],
    "StabilityMap": ["[N]", "flutter"],
    "ContinuumBeam": ["[1/s²]", "flutter"],
}


def test_displays_carry_units(examples):
    missing = [(name, piece) for name, expected in UNITS.items()
               for piece in expected if piece not in html.unescape(examples[name]._repr_html_())]
    assert not missing, missing


def test_modal_html_holds_c_and_units_of_a_force_chain(vega, vega_modal):
    """ModalSystem's HTML holds c; EquivalentChain's carries the units of a force chain."""
    modal = vega_modal
    page = html.unescape(modal._repr_html_())
    assert all(f"c[{y}]" in page for y in vega.outputs)
    assert f"{modal.c[2, 1]:.4g}" in page
    chain = segrocket.rocket_chain(vega, "-f2", "alpha2")
    assert chain.units == ("N s^2/rad", "N/rad")
    page = chain._repr_html_()
    assert "N s^2/rad" in page and "[N/rad]" in page
    assert "N s^2/rad" in repr(chain)
    raw = segrocket.equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0])
    assert raw.units == ("", "")  # unknown for raw modal data


def test_large_results_are_summarised(examples):
    """The 40-segment results say how much they hold without printing it."""
    assert "(40)" in repr(examples["NumericRocket"])
    assert "M, K: (40, 40)" in repr(examples["NumericRocket"])
    assert "feasible pairs (.table() lists all)" in repr(examples["Screening"])
    assert len(examples["Screening"].table().splitlines()) == 41 * 40 + 1  # still all there
    assert "outputs shown: the sensor and the slowest" in repr(examples["StepResponse"])
    assert "<array of shape (40, 41)" in repr(examples["ModalSystem"])
