"""The figures never touch matplotlib's global state and draw into the axes they are given."""

import subprocess
import sys

import pytest

pytest.importorskip("matplotlib")


@pytest.mark.subprocess
def test_plot_functions_leave_the_backend_unchanged():
    """In a process whose backend is set to something else (svg), every plot function keeps it."""
    code = """
import matplotlib
matplotlib.use("svg")
import matplotlib.pyplot as plt
import segrocket
from segrocket.plotting import plot_chains, plot_robustness, plot_step_responses
vega = segrocket.derive(3).numeric()
chain = segrocket.rocket_chain(vega, "delta", "alpha1")
plot_chains({"a": chain})
plot_step_responses({"a": segrocket.simulate(vega, "delta", "alpha1")})
plot_robustness(segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1",
                                           delays=[0.0], stiffness_errors=[0.0]))
print(matplotlib.get_backend(), matplotlib.rcParams["backend"])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["svg", "svg"]


def test_every_plot_function_draws_into_given_axes(vega):
    import matplotlib.figure

    import segrocket
    from segrocket.plotting import plot_chains, plot_robustness, plot_step_responses

    chains = {p: segrocket.rocket_chain(vega, *p) for p in (("delta", "alpha1"), ("-f3", "alpha3"))}
    fig = matplotlib.figure.Figure()
    axes = fig.subplots(1, 2)
    assert plot_chains(chains, ax=axes) is fig
    assert all(ax.patches for ax in axes)  # the masses were drawn here
    fig = matplotlib.figure.Figure()
    ax = fig.subplots()
    assert plot_step_responses(segrocket.simulate(vega, "delta", "alpha1"), ax=ax) is fig
    attitudes = [line for line in ax.lines if line.get_label().startswith(r"$\alpha")]
    assert len(attitudes) == 3  # three attitudes (and the reference, the settling marks)
    fig = matplotlib.figure.Figure()
    study = segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0],
                                       stiffness_errors=[0.0])
    assert plot_robustness(study, ax=fig.subplots(1, 2)) is fig
    with pytest.raises(segrocket.ShapeError, match="ax must hold 2 axes"):
        plot_chains(chains, ax=fig.subplots())


@pytest.mark.slow
@pytest.mark.subprocess
def test_continuum_figures_leave_the_backend_unchanged_and_use_given_axes():
    """plot_stability_map and plot_convergence: same contract as the others."""
    code = """
import matplotlib
matplotlib.use("svg")
import matplotlib.figure
import segrocket
from segrocket.plotting import plot_convergence, plot_stability_map
smap = segrocket.stability_map(4, n_thrusts=21)
study = segrocket.convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
                              segments=[4, 8, 16], settling=False, reference=False)
fig = matplotlib.figure.Figure()
axes = fig.subplots(1, 2)
assert plot_stability_map(smap, ax=axes) is fig and all(ax.lines for ax in axes)
fig = matplotlib.figure.Figure()
axes = fig.subplots(1, 2)
assert plot_convergence(study, ax=axes) is fig and axes[0].lines
plot_stability_map(smap)
plot_convergence(study)
print(matplotlib.get_backend(), matplotlib.rcParams["backend"])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["svg", "svg"]


def test_continuum_figures_reject_wrong_inputs():
    import matplotlib.figure

    import segrocket
    from segrocket.plotting import plot_convergence, plot_stability_map
    with pytest.raises(segrocket.ArgumentTypeError, match="StabilityMap"):
        plot_stability_map(segrocket.critical_thrust(3))
    with pytest.raises(segrocket.ArgumentTypeError, match="ConvergenceStudy"):
        plot_convergence(segrocket.stability_map(3, n_thrusts=3))
    with pytest.raises(segrocket.ShapeError, match="ax must hold 2 axes"):
        plot_stability_map(segrocket.stability_map(3, n_thrusts=3),
                           ax=matplotlib.figure.Figure().subplots())


def test_fig4_has_math_labels_the_band_and_the_slow_settling(vega):
    """alpha_1 as mathtext, the 2 % band, and a time axis that shows the slowest
    output settle ((-f2, alpha2): alpha1 settles after about 73 s), with an inset of
    the first seconds; the other panels stay short."""
    import matplotlib.figure

    import segrocket
    from segrocket.plotting import plot_step_responses

    fig = matplotlib.figure.Figure()
    axes = fig.subplots(1, 2)
    slow = segrocket.simulate(vega, "-f2", "alpha2")
    fast = segrocket.simulate(vega, "delta", "alpha1")
    plot_step_responses({"(-f2, alpha2)": slow, "(delta, alpha1)": fast}, ax=axes)
    assert axes[0].get_title() == r"($-f_2$, $\alpha_2$)"
    labels = [line.get_label() for line in axes[0].lines]
    assert any(label.startswith(r"$\alpha_1$, $t_s$ = 73") for label in labels), labels
    assert axes[0].get_xlim()[1] > slow.settling_time["alpha1"] > 70
    assert axes[1].get_xlim()[1] < 10  # settles in about 3 s: no long axis
    band = [p for p in axes[0].patches if p.get_label() == "2% band"]
    assert band, "no 2 % band"
    assert len(axes[0].child_axes) == 1 and not axes[1].child_axes  # the inset
    assert "[rad]" in axes[0].get_ylabel() and "[s]" in axes[0].get_xlabel()


def test_fig3_boxes_have_area_proportional_to_mass_and_springs_touch_them(vega):
    """Fig. 3 as its docstring says: box area proportional to mass (equal aspect),
    springs from face to face, one scientific number format with units."""
    import matplotlib.figure
    import numpy as np

    import segrocket
    from segrocket.plotting import plot_chains

    chain = segrocket.rocket_chain(vega, "-f2", "alpha2")
    fig = matplotlib.figure.Figure()
    ax = fig.subplots()
    plot_chains({"(-f2, alpha2)": chain}, ax=ax)
    boxes = sorted(ax.patches, key=lambda p: p.get_x())
    areas = np.array([b.get_width() * b.get_height() for b in boxes])
    assert np.allclose(areas / areas.max(), chain.masses / chain.masses.max(), rtol=1e-12)
    assert ax.get_aspect() == 1.0
    springs = [line for line in ax.lines if len(line.get_xdata()) > 5]
    assert len(springs) == 2
    for i, spring in enumerate(sorted(springs, key=lambda line: line.get_xdata()[0])):
        x = spring.get_xdata()
        right = boxes[i].get_x() + boxes[i].get_width()
        assert x[0] == pytest.approx(right) and x[-1] == pytest.approx(boxes[i + 1].get_x())
    texts = " ".join(t.get_text() for t in ax.texts)
    assert r"$m_{1}$ = $2.429\times10^{5}$" in texts  # Table 2: 0.243e6
    assert r"$k_{2}$ = $5.685\times10^{6}$" in texts  # Table 2: 0.568e7
    assert r"N\,s^{2}/rad" in texts and "N/rad" in texts


def test_bode_and_nyquist_wrap_python_control(vega):
    """plot_bode / plot_nyquist draw python-control's diagrams of the loop's exports: the
    Bode magnitude is ``|L(j omega)|`` of segrocket's own frequency response (a second
    method, the Schur form), the Nyquist curve passes through ``L(j omega)`` too, and the
    axes given are drawn into."""
    control = pytest.importorskip("control")
    import matplotlib.figure
    import matplotlib.pyplot as plt
    import numpy as np

    import segrocket
    from segrocket.plotting import plot_bode, plot_nyquist

    resp = segrocket.simulate(vega, "delta", "alpha1")
    omega = np.logspace(-1, 2, 40)
    fig = plot_bode(resp.loop, omega=omega)
    magnitude = fig.axes[0].lines[0].get_ydata()
    ours = resp.loop.frequency_response(omega, at="actuator").magnitude[0]
    assert np.abs(magnitude - ours).max() <= 1e-10 * ours.max()
    closed = plot_bode(resp, at="closed", omega=omega)
    assert len(closed.axes) == 2 * len(resp.loop.names)
    fig = plot_nyquist(resp)
    curve = fig.axes[0].lines[0]
    x, y = curve.get_xdata(), curve.get_ydata()
    L = resp.loop.frequency_response([1.0], at="actuator").values[0, 0]
    assert np.min(np.abs(x + 1j * y - L)) <= 1e-2 * abs(L)
    given = matplotlib.figure.Figure()
    axis = given.subplots()
    assert plot_nyquist(resp.loop.open_loop(), ax=axis) is given and axis.lines
    plt.close("all")
    with pytest.raises(segrocket.ShapeError, match="one input and one output"):
        plot_nyquist(resp.loop.to_control())
    with pytest.raises(segrocket.OptionError, match="at must be one of"):
        plot_bode(resp, at="sensor")
    with pytest.raises(segrocket.ArgumentTypeError, match="expected a ClosedLoop"):
        plot_bode("loop")
    assert control is not None


def test_bode_without_python_control_is_a_clear_import_error(vega, monkeypatch):
    import segrocket
    from segrocket.plotting import plot_bode, plot_nyquist

    resp = segrocket.simulate(vega, "delta", "alpha1")
    monkeypatch.setitem(sys.modules, "control", None)
    for plot in (plot_bode, plot_nyquist):
        with pytest.raises(ImportError, match=r"needs python-control: pip install"):
            plot(resp)


def test_chain_labels_clear_the_boxes_and_weights_print_in_powers_of_ten(vega):
    """No spring label overlaps a mass box (rendered extents, the default figure), and a
    blend weight of 2e-8 is written 2.0 x 10^-8 in the force formula, not "2e-08"."""
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    import segrocket
    from segrocket.plotting import plot_chains

    w = np.array([0.3, 0.2, 0.15, 0.15, 0.1, 0.1])  # six masses: labels wider than the gaps
    chains = {"six": segrocket.equivalent_chain(1e4 * np.array([0.0, 1, 3, 6, 10, 15]),
                                                1e-6 * w, w),
              "-f2,alpha2": segrocket.rocket_chain(vega, "-f2", "alpha2"),
              "blend": segrocket.rocket_chain(vega, {"delta": 1.0, "f3": 2e-8}, "alpha1")}
    fig = plot_chains(chains)
    axes = fig.axes
    renderer = FigureCanvasAgg(fig).get_renderer()
    for axis in axes:
        boxes = [p.get_window_extent(renderer) for p in axis.patches]
        springs = [t.get_window_extent(renderer) for t in axis.texts
                   if t.get_text().startswith("$k_")]
        assert springs and boxes
        assert not any(s.overlaps(b) for s in springs for b in boxes)
    formula = [t.get_text() for t in axes[2].texts if t.get_text().startswith("$f_0$ =")]
    assert formula == [r"$f_0$ = $\delta$ + $2.0\times10^{-8}$ $f_3$"]
    plt.close(fig)


def test_step_response_legends_are_readable(vega):
    """Fig. 4's legends at 8 pt or more (readable at notebook width)."""
    import segrocket
    from segrocket.plotting import plot_step_responses

    fig = plot_step_responses({p: segrocket.simulate(vega, *p) for p in (("-f2", "alpha2"),)})
    sizes = [t.get_fontsize() for ax in fig.axes if ax.get_legend()
             for t in ax.get_legend().get_texts()]
    assert sizes and min(sizes) >= 8
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_stability_map_legend_names_only_what_is_visible():
    """The default map scales the real-part axis to the modes that lose stability; a mode
    drawn outside that range is listed as off scale, every other one has points in view
    (the 16-segment beam of notebook 03, where mode 4 lies above the axis)."""
    import numpy as np

    import segrocket
    from segrocket.plotting import plot_stability_map

    beam = segrocket.beam_parameters(16, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    smap = segrocket.stability_map(16, beam, n_thrusts=21)
    fig = plot_stability_map(smap)
    axis = fig.axes[0]
    low, high = axis.get_ylim()
    labels = [t.get_text() for t in axis.get_legend().get_texts()]
    assert any("off scale" in label for label in labels)
    for line in axis.lines:
        if line.get_label().startswith("mode"):
            y = np.asarray(line.get_ydata())
            visible = bool(np.any((y >= low) & (y <= high)))
            assert visible != ("off scale" in line.get_label()), line.get_label()
    import matplotlib.pyplot as plt

    plt.close(fig)
