"""Sphinx configuration of the segrocket documentation site.

Build (warnings are errors, as in ``.ci/run``; no network access needed)::

    pip install -e '.[docs]'
    sphinx-build -W --keep-going -b html docs docs/_build/html

The guide, the developer notes and the landing page are files under ``docs/``. At the
start of every build this file copies or generates the rest (git-ignored):

* ``derivation/``: ``derivation/MODEL.md`` and the derivation records;
* ``notebooks/``: the notebooks, rendered from their stored outputs (never executed here);
* ``api/index.rst``: the API reference, one entry per name in ``segrocket.__all__``
  (grouped by subpackage), plus :mod:`segrocket.plotting` and :mod:`segrocket.paper`;
* ``_generated/*.md``: the tables whose numbers the code computes (the paper checks, the
  stability margins of the paper's loops, the continuum convergence study, the damped
  critical thrusts of ``bench/damping_paradox.py``), computed by this build so that no
  number in them is older than the code; and two recorded studies, shown with their date and
  commands: the measured times of ``bench/scale.py`` (``dev/scale.json``) and the launcher
  study of ``bench/launcher.py`` (``notebooks/data/launcher_study.json``).
"""

from __future__ import annotations

import ast
import math
import os
import re
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))  # document this checkout's package

import segrocket  # noqa: E402
import segrocket.paper  # noqa: E402
import segrocket.plotting  # noqa: E402

project = "segrocket"
author = "segrocket developers"
copyright = "2025, segrocket developers"  # as in LICENSE
version = release = segrocket.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]
exclude_patterns = ["_build", "_inv", "_generated", "notebooks/_*", "jupyter_execute",
                    "execute_notebooks.py"]
templates_path = ["_templates"]
html_theme = "furo"
html_title = f"segrocket {release}"
html_static_path: list[str] = []

# Markdown (MyST) and notebooks (myst-nb): rendered from the stored outputs, never executed.
nb_execution_mode = "off"
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 4
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

# API reference: autosummary pages from the docstrings (numpydoc format).
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # the numpydoc sections carry the types

#: The citation abbreviations of the docstrings ("Eq. 32", "Fig. 4", "Sec. 7.4"): the API
#: index shows each name's first sentence, which autosummary ends at the first ". " unless
#: what precedes it is a known abbreviation.
CITATION_ABBREVIATIONS = ("Eq.", "Eqs.", "Fig.", "Figs.", "Sec.", "Ref.", "Thm.", "Tab.")


def _summary_abbreviations() -> None:
    import sphinx.ext.autosummary as autosummary
    known = tuple(autosummary.WELL_KNOWN_ABBREVIATIONS)
    autosummary.WELL_KNOWN_ABBREVIATIONS = (  # type: ignore[misc]
        *known, *(a for a in CITATION_ABBREVIATIONS if a not in known))


_summary_abbreviations()
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Links into the projects segrocket builds on. The inventories are local files
# (docs/_inv, written by docs/_inv/make_inventories.py): the build never touches the network.
intersphinx_mapping = {
    "numpy": ("https://numpy.org/doc/stable/", "_inv/numpy.inv"),
    "scipy": ("https://docs.scipy.org/doc/scipy/", "_inv/scipy.inv"),
    "sympy": ("https://docs.sympy.org/latest/", "_inv/sympy.inv"),
    "control": ("https://python-control.readthedocs.io/en/latest/", "_inv/control.inv"),
}
intersphinx_timeout = 1

# --- pages copied from the repository ------------------------------------------------------
_TITLES = {  # API groups: defining subpackage -> title
    "segrocket.symbolic": "Symbolic derivation (SymPy, Kane's method)",
    "segrocket.model": "Numeric models",
    "segrocket.core": "Modal form, screening, equivalent chains, stability",
    "segrocket.wavecontrol": "Wave-based control",
    "segrocket.app": "Studies",
}
_ERRORS = "Errors and warnings"
GENERATED = DOCS / "_generated"


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:  # keep mtimes
        path.write_text(text, encoding="utf-8")


def _stage_tree(source: str, pattern: str) -> None:
    target = DOCS / source
    if target.exists():
        shutil.rmtree(target)
    for path in sorted((ROOT / source).rglob(pattern)):
        rel = path.relative_to(ROOT / source)
        if any(part.startswith(".") for part in rel.parts):
            continue
        (target / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target / rel)


def _stage_derivation() -> None:
    _stage_tree("derivation", "*.md")
    records = sorted((DOCS / "derivation" / "records").glob("*.md"),  # uniform first, by N
                     key=lambda p: (not p.stem.startswith("uniform"),
                                    int(re.sub(r"\D", "", p.stem) or 0)))
    text = ("# Derivation records\n\nGenerated by `segrocket records --out derivation/records`; "
            "each holds M, K, B, C of one model as LaTeX.\n\n```{toctree}\n:maxdepth: 1\n\n"
            + "\n".join(f"records/{p.stem}" for p in records) + "\n```\n")
    _write(DOCS / "derivation" / "records.md", text)


def _stage_notebooks() -> None:
    _stage_tree("notebooks", "*.ipynb")
    (DOCS / "notebooks").mkdir(exist_ok=True)
    shutil.copy2(ROOT / "notebooks" / "README.md", DOCS / "notebooks" / "_readme.md")
    names = sorted(p.stem for p in (DOCS / "notebooks").glob("*.ipynb"))
    text = ("# Notebooks\n\n```{include} _readme.md\n:start-line: 1\n```\n\n"
            "Rendered here with the outputs stored in the repository (the site does not run "
            "them; `python docs/execute_notebooks.py` executes them in place).\n\n"
            "```{toctree}\n:maxdepth: 1\n\n" + "\n".join(names) + "\n```\n")
    _write(DOCS / "notebooks" / "index.md", text)


def _api_groups() -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {title: [] for title in [*_TITLES.values(), _ERRORS]}
    lazy: dict[str, str] = segrocket._LAZY
    for name in segrocket.__all__:
        if name.startswith("__"):
            continue
        module = lazy.get(name)
        if module is None:
            obj = getattr(segrocket, name)
            title = _ERRORS if isinstance(obj, type) and issubclass(obj, Warning | Exception) \
                else "Other"
        else:
            package = ".".join(module.split(".")[:2])
            title = _TITLES.get(package, package)
        groups.setdefault(title, []).append(name)
    return {t: names for t, names in groups.items() if names}


def _stage_api() -> None:
    lines = ["API reference", "=============", "",
             "Every public name of :mod:`segrocket` (``segrocket.__all__``), grouped by the",
             "stage of the pipeline that defines it, then the two public namespaces",
             ":mod:`segrocket.plotting` and :mod:`segrocket.paper`. ``import segrocket`` loads",
             "each name on first use.", "", ".. currentmodule:: segrocket", ""]
    for title, names in _api_groups().items():
        lines += [title, "-" * len(title), "", ".. autosummary::", "   :toctree: generated",
                  "", *(f"   {n}" for n in names), ""]
    for module in (segrocket.plotting, segrocket.paper):
        lines += [module.__name__, "-" * len(module.__name__), "",
                  f".. automodule:: {module.__name__}", "   :no-members:", "",
                  f".. currentmodule:: {module.__name__}", "", ".. autosummary::",
                  "   :toctree: generated", "", *(f"   {n}" for n in module.__all__), ""]
    _write(DOCS / "api" / "index.rst", "\n".join(lines))


# --- tables computed by this build -----------------------------------------------------------
def _md_table(header: list[str], rows: list[list[str]], align: str = "") -> str:
    align = align or "l" * len(header)
    rule = ["---:" if a == "r" else ":---" for a in align]
    lines = [header, rule, *rows]
    return "\n".join("| " + " | ".join(r) + " |" for r in lines) + "\n"


def _generate_paper() -> None:
    result = segrocket.paper.reproduce_paper(GENERATED / "paper", figures=False)
    checks = result["checks"]
    rows = [[c["name"], str(c["ours"]), str(c["paper"]),
             "misprint" if c.get("misprint") else ("yes" if c["passed"] else "**no**")]
            for c in checks]
    passed = sum(c["passed"] for c in checks)
    _write(GENERATED / "paper_checks.md",
           f"{passed} of {len(checks)} checks pass.\n\n"
           + _md_table(["check", "segrocket", "paper", "agrees"], rows))
    misprints = [[k, v] for k, v in segrocket.paper.MISPRINTS.items()]
    _write(GENERATED / "misprints.md", _md_table(["where", "misprint"], misprints))


def _generate_margins() -> None:
    vega = segrocket.derive(3).numeric()
    rows = []
    for u, y, label in (("delta", "alpha1", "(δ, α₁)"), ("-f2", "alpha2", "(−f₂, α₂)"),
                        ("-f3", "alpha3", "(−f₃, α₃)")):
        chain = segrocket.rocket_chain(vega, u, y)
        loop = segrocket.close_loop(segrocket.rocket_plant(vega, chain), segrocket.wbc(chain))
        m = loop.margins()
        rows.append([label, f"{m['gain_margin']:.3f} ({m['gain_margin_db']:.2f} dB)",
                     f"{m['phase_crossover']:.2f}", f"{m['phase_margin']:.2f}°",
                     f"{m['gain_crossover']:.2f}", f"{1e3 * m['delay_margin']:.2f} ms"])
    _write(GENERATED / "margins.md", _md_table(
        ["loop", "gain margin", "phase crossover [rad/s]", "phase margin",
         "gain crossover [rad/s]", "delay margin"], rows, "lrrrrr"))


def _generate_convergence() -> None:
    study = segrocket.convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6)
    rows = []
    for c in study.comparison():
        def fmt(x: object) -> str:
            return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.9g}"
        rows.append([str(c.get("quantity", "")), fmt(c.get("extrapolated")),
                     fmt(c.get("order")), fmt(c.get("finite_elements")),
                     fmt(c.get("published"))])
    _write(GENERATED / "convergence.md", study.table(markdown=True) + "\n")
    _write(GENERATED / "convergence_comparison.md", _md_table(
        ["quantity", "chains, extrapolated", "observed order", "finite elements",
         "published"], rows, "lrrrr"))


def _generate_damping_paradox() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("damping_paradox",
                                                  ROOT / "bench" / "damping_paradox.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _write(GENERATED / "damping_paradox.md", module.markdown())


def _generate_launcher() -> None:
    """The launcher study's tables, rendered by ``bench/launcher.py`` from its record
    ``notebooks/data/launcher_study.json`` (minutes of tuning: recorded with its command,
    date and revision, not recomputed by the build)."""
    import importlib.util
    import json

    spec = importlib.util.spec_from_file_location("launcher", ROOT / "bench" / "launcher.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    record = json.loads((ROOT / "notebooks" / "data" / "launcher_study.json").read_text(
        encoding="utf-8"))
    _write(GENERATED / "launcher.md",
           f"Recorded by `{record['command']}` on {record['date']} (revision "
           f"{record['revision']}, segrocket {record['segrocket']}, Python "
           f"{record['python']}, {record['seconds']} s).\n\n" + module.tables(record) + "\n")


def _generate_benchmarks() -> None:
    parts = []
    for script in sorted((ROOT / "bench").glob("*.py")):
        if script.name.startswith("_"):
            continue
        doc = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8"))) or ""
        parts.append(f"## `bench/{script.name}`\n\n```text\n{doc.strip()}\n```\n")
    _write(GENERATED / "benchmarks.md", "\n".join(parts))


def _generate_scale() -> None:
    """The recorded table of ``bench/scale.py`` (``dev/scale.json``): measured times, so
    recorded once with the machine, date and commands, not measured by the build."""
    import json

    record = json.loads((DOCS / "dev" / "scale.json").read_text(encoding="utf-8"))

    def cell(x: object, fmt: str) -> str:
        return "" if x is None or x == "" else format(x, fmt)

    rows = [[str(r["N"]), r["stage"], cell(r["time"], ".3g"), r["reference"],
             cell(r["reference_time"], ".3g"), cell(r["ratio"], ".2f"), r["outcome"],
             r["note"]] for r in record["rows"]]
    runs = "\n".join(f"{run['command']}    # {run['date']}, {run['revision']}, load average "
                     f"{run['load_average']}" for run in record["runs"])
    _write(GENERATED / "scale.md",
           f"Recorded with segrocket {record['segrocket']}, Python {record['python']}, on "
           f"`{record['machine']}` ({record['cores']} cores), one BLAS thread, best of "
           f"interleaved runs. The commands, each with its date, git revision and the "
           f"machine's load average:\n\n"
           f"```text\n{runs}\n```\n\n"
           + _md_table(["N", "stage", "segrocket [s]", "reference", "reference [s]",
                        "ratio", "outcome", "note"], rows, "rlrlrrll"))


def _generate_cli_help() -> None:
    from segrocket.app._cli import build_parser

    os.environ["COLUMNS"] = "100"  # argparse wraps the help at the terminal width

    _write(GENERATED / "cli_help.md", "```\n" + build_parser().format_help() + "```\n")


_stage_derivation()
_stage_notebooks()
_stage_api()
_generate_paper()
_generate_margins()
_generate_convergence()
_generate_damping_paradox()
_generate_cli_help()
_generate_scale()
_generate_launcher()
_generate_benchmarks()
