"""The README: its Python example runs as written, and every number it states is checked
against what the code computes (or is a citation of the paper: Eq., Table, Fig., Section)."""

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")

#: The numbers the README states in prose (outside code and citations), each checked below.
STATED = {"3.11", "12", "2"}


@pytest.fixture(scope="module")
def example():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("agg")
    import matplotlib.pyplot as plt

    blocks = re.findall(r"```python\n(.*?)```", TEXT, re.S)
    assert len(blocks) == 1, "the README has one Python example"
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    yield namespace
    plt.close("all")


def test_readme_example_is_the_fig4_pipeline(example):
    """The example screens the paper's 12 pairs (Section 4) and finds the feasible three."""
    assert len(example["pairs"]) == 12
    assert [(p.signed_input, p.output) for p in example["pairs"].feasible] == [
        ("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3")]
    assert len(example["fig"].axes) >= 3
    assert example["chain"].masses.shape == (3,)


def test_readme_wave_trapping_statement(example):
    """'with (-f2, alpha2) the sensor settles while the other segments ring for more than a
    minute' (the paper's Fig. 4b: the sensor settles, the others oscillate long)."""
    trapped = example["responses"]["-f2, alpha2"]
    assert trapped.settling_time["alpha2"] < 5.0
    assert min(trapped.settling_time["alpha1"], trapped.settling_time["alpha3"]) > 60.0


def test_readme_stated_numbers_are_checked():
    """Every number in the README's prose is in STATED (and checked here) or a citation.

    The paragraph after ``<!-- test-time -->`` is the measured duration of the default test
    run (a measurement of the machine, not a result of the code)."""
    prose = re.sub(r"<!-- test-time -->.*?\n\n", "", TEXT, flags=re.S)
    prose = re.sub(r"```.*?```|BSD-3-Clause", "", prose, flags=re.S)
    prose = re.sub(r"`[^`]*`|\([^)]*\.(png|md)\)|<!--.*?-->", "", prose)
    prose = re.sub(r"\b(Eqs?|Table|Fig|Section)\.? ?\d+([-/,] ?\d+)*[a-c]?", "", prose)
    found = set(re.findall(r"\d+(?:\.\d+)?", prose))
    assert found <= STATED, f"unchecked numbers in the README: {sorted(found - STATED)}"
    python = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    assert python == ">=3.11"


def test_readme_figure_paths_exist():
    for path in re.findall(r"\]\((docs/[^)#]+)", TEXT):
        assert (ROOT / path).exists(), path
    assert len(TEXT.splitlines()) <= 200


def test_readme_settling_band_is_two_percent():
    """'2 % settling': the step responses' settling band is 2 % of the final value."""
    from segrocket.wavecontrol._metrics import SETTLING_BAND

    assert SETTLING_BAND == 0.02
