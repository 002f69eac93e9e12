"""The notebooks in notebooks/ execute, every figure cell shows a figure, key numbers appear.

Executing them (a kernel each, up to 20 s) is slow-marked; the default run checks the same
on the outputs stored in the files (which the documentation site renders), and that the
precomputed results the notebooks read exist with the command that writes them.
"""

import json
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))

#: Text each notebook must print (numbers computed by the notebook, checked against the paper).
EXPECTED = {
    # Table 2, (delta, alpha1): m = 0.05607, 0.06851, 0.24228 (NOTES, to printed digits)
    "01_paper_reproduction": ["[0.05607 0.06851 0.24228]", "stable: True, at rest: True"],
    "02_exploring_n_segments": ["models: first flexible frequency", "N= 3 (delta, alpha1"],
    # NOTES: N = 3 (Table 1 values) diverges at 6 k / h = 3.6e7 N; Beal (1965): the free-free
    # beam flutters at P L^2 / EI = 109.69 (chains extrapolated with order 2, and our elements)
    "03_continuum_limit": ["divergence at T = 36000000 N",
                           "extrapolated (order 2.00): P L^2/EI = 109.69",
                           "finite elements: P L^2/EI = 109.689"],
    # the linearisation is the linear model to rounding; the limited run respects the 0.1 rad limit
    # (the study's rows come from notebooks/data/nonlinear_study.json)
    "04_nonlinear_validation": ["{'M': True, 'K': True, 'B': True, 'C': True}",
                                "peak |delta| = 0.1", "deviation / r"],
    # Section 5: 3 of the 12 single pairs are feasible; optimise_blend's result re-simulates
    # exactly through simulate (the searches come from notebooks/data/blend_study.json)
    "05_blending": ["feasible single pairs: ['delta,alpha1', '-f2,alpha2', '-f3,alpha3']",
                    "re-simulated to 1e-9 s: True", "positions: {'f1'"],
    # python-control reproduces the exact step response; the margins (ours, certified on
    # closed-loop eigenvalues) agree with python-control's stability_margins (test_control_interop)
    "06_python_control": ["equals segrocket's step response to 1e-9: True",
                          "(delta, alpha1): gain margin 1.866 (5.42 dB)",
                          "python-control: gain margin 3.144, phase margin 15.61 deg",
                          "LQR: phase margin"],
    # the paper's rule follows the bottom segment; with the 50 rad/s servo and 100 Hz no WBC
    # tuning keeps gain margin 2 (the f0 path -G^2/(1 - G^2) is +1/2 at the filter frequency)
    "07_launcher_design": ["no tuning visited meets the margins",
                           "f0 -> f_r at the filter frequency: (0.5+0j)",
                           "phase margin >= 30: True",
                           "recorded by python bench/launcher.py --write"],
    # the paper's question on the multibody systems: the wet rocket keeps the dry rocket's two
    # feasible pairs with one more chain mass per slosh mode; the uneven hub's collocated pair
    "08_multibody": ["EquivalentChain(delta, alpha1; n=5, free-free)",
                     "wheel  theta_hub        yes       +1    +++++",
                     "r = 0.001 rad: largest |alpha1 / r - linear| over 20 s"],
    # Hanson and Beard (NASA/TP-2010-216447): 0 failures in 852 samples show p >= 0.9973 at
    # 90 %, 22 samples bound the 90th percentile by their maximum; a worst case reruns exactly
    "09_monte_carlo": ["outcomes: ok 60", "0 failures in 852 samples: p >= 0.9973",
                       "at 90 % confidence: 22", "rerun reproduces the sample: True",
                       "exit code 0 - the file holds {'ok': 8}"],
}
#: A cell that calls one of these draws a figure.
FIGURE_CALL = re.compile(r"\bplot_\w+\(|plt\.subplots\(")


def test_there_are_notebooks():
    assert [p.stem for p in NOTEBOOKS] == sorted(EXPECTED)


def _text(outputs):
    parts = []
    for out in outputs:
        if out.get("output_type") == "stream":
            parts.append(out.get("text", ""))
        elif "data" in out:
            parts.append(out["data"].get("text/plain", ""))
    return "".join(parts)


def _check_outputs(nb, stem):
    code = [c for c in nb.cells if c.cell_type == "code"]
    figure_cells = [c for c in code if FIGURE_CALL.search(c.source)]
    assert figure_cells, "a notebook without figures"
    for cell in figure_cells:
        images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
        assert images, f"no figure displayed by the cell:\n{cell.source}"
    errors = [o for c in code for o in c.outputs if o.get("output_type") == "error"]
    assert not errors, errors
    text = "".join(_text(c.outputs) for c in code)
    for expected in EXPECTED[stem]:
        assert expected in text, expected


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_outputs_show_the_figures_and_numbers(path):
    """The stored notebook was executed in order (every code cell ran, counts 1, 2, ...)
    and its outputs hold every figure and expected number."""
    nb = nbformat.read(path, as_version=4)
    counts = [c.execution_count for c in nb.cells if c.cell_type == "code"]
    assert counts == list(range(1, len(counts) + 1)), counts
    _check_outputs(nb, path.stem)


DATA = {"04_nonlinear_validation": ("nonlinear_study.json", "bench/nonlinear_study.py", ""),
        "05_blending": ("blend_study.json", "bench/blend_study.py", ""),
        "07_launcher_design": ("launcher_study.json", "bench/launcher.py",
                               " --figure docs/images/launcher_frontier.png")}


@pytest.mark.parametrize("stem", sorted(DATA))
def test_precomputed_results_name_their_command(stem):
    """A notebook that reads precomputed results says, in a cell, the command that writes
    them, and the file records the same command."""
    name, script, more = DATA[stem]
    folder = NOTEBOOKS[0].parent
    command = f"python {script} --write notebooks/data/{name}{more}"
    data = json.loads((folder / "data" / name).read_text(encoding="utf-8"))
    assert data["command"] == command
    nb = nbformat.read(folder / f"{stem}.ipynb", as_version=4)
    assert any(command in c.source for c in nb.cells if c.cell_type == "markdown")
    assert any(f"data/{name}" in c.source for c in nb.cells if c.cell_type == "code")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes_and_shows_its_figures(path):
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    _check_outputs(nb, path.stem)


@pytest.mark.slow
def test_stored_nonlinear_rows_are_what_the_code_computes(vega):
    """The first pair and step of notebooks/data/nonlinear_study.json, recomputed now, give
    the stored rows (to 1e-6 relative: the integrator's tolerances are far tighter)."""
    import segrocket

    folder = NOTEBOOKS[0].parent
    data = json.loads((folder / "data" / "nonlinear_study.json").read_text(encoding="utf-8"))
    study = data["study"]
    pair, step = tuple(study["pairs"][0]), study["steps"][0]
    again = segrocket.nonlinear_study(vega, segrocket.derive_nonlinear(3).numeric(), pairs=[pair],
                                      steps=[step], t_end=study["t_end"])
    stored = [row for row in data["rows"] if row["pair"] == again.rows[0]["pair"]
              and row["step"] == step]
    assert len(stored) == len(again.rows) == 2
    for kept, computed in zip(stored, again.rows, strict=True):
        assert kept.keys() == computed.keys()
        for key, value in computed.items():
            if isinstance(value, float):
                assert value == pytest.approx(kept[key], rel=1e-6), key
            else:
                assert value == kept[key], key


@pytest.mark.slow
def test_stored_launcher_rows_are_what_the_code_computes():
    """The N = 10 rows of notebooks/data/launcher_study.json (the paper's rule and the
    design tuned on margins with the ideal actuator), recomputed now by bench/launcher.py's
    own functions, give the stored numbers (to 1e-9 relative: both are deterministic)."""
    import importlib.util

    folder = NOTEBOOKS[0].parent
    spec = importlib.util.spec_from_file_location("launcher",
                                                  folder.parent / "bench" / "launcher.py")
    assert spec is not None and spec.loader is not None
    launcher = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launcher)
    data = json.loads((folder / "data" / "launcher_study.json").read_text(encoding="utf-8"))
    rocket = launcher.vehicle(10)
    kept = next(r for r in data["paper_rule"] if r["N"] == 10)
    again = launcher.paper_rule(rocket)
    assert again["stable"] == kept["stable"]
    assert again["omega"] == pytest.approx(kept["omega"], rel=1e-9)
    assert again["settling"] == pytest.approx(kept["settling"], rel=1e-9)
    for key, value in again["margins"].items():
        assert value == pytest.approx(kept["margins"][key], rel=1e-9), key
    kept = next(r for r in data["tuned_ideal"] if r["N"] == 10)
    again = launcher.tuned_ideal(rocket, data["requirements"]["gain_margin"])
    for key in ("omega", "k0", "settling"):
        assert again[key] == pytest.approx(kept[key], rel=1e-9), key
