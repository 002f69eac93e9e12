"""Package-level behaviour: light import, lazy public names; the packaging metadata."""

import email.parser
import importlib
import pkgutil
import re
import subprocess
import sys
import tomllib
import types
import zipfile
from pathlib import Path

import pytest

import segrocket


@pytest.mark.subprocess
def test_import_segrocket_is_light():
    """``import segrocket`` and the CLI module load neither SymPy nor SciPy."""
    code = ("import sys, segrocket, segrocket.app._cli; "
            "print(sorted(m for m in ('sympy', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves_even_after_all_submodules_are_imported():
    """A submodule named like a public function would shadow it once imported."""
    for info in pkgutil.walk_packages(segrocket.__path__, "segrocket."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
    for name in segrocket.__all__:
        value = getattr(segrocket, name)
        assert not isinstance(value, types.ModuleType), name
    assert set(segrocket.__all__) <= set(dir(segrocket))


@pytest.mark.subprocess
def test_heavy_modules_are_loaded_only_where_used():
    """Importing the numeric stages (and running the paper's linear pipeline) loads neither
    scipy.signal, scipy.integrate, scipy.optimize, matplotlib nor python-control: each is
    imported inside the function that needs it (start-up of `segrocket paper`)."""
    code = ("import sys, segrocket, segrocket.core, segrocket.model, segrocket.wavecontrol; "
            "v = segrocket.NumericRocket([[2.0]], [[0.0]], [[1.0, 1.0]], [[1.0]], ('theta',), "
            "('delta', 'f1'), ('alpha1',)); segrocket.modal_form(v); "
            "print(sorted(m for m in ('scipy.signal', 'scipy.integrate', 'scipy.optimize', "
            "'matplotlib', 'control', 'sympy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --- packaging metadata -------------------------------------------------------------------
ROOT = Path(__file__).resolve().parents[1]


def _project():
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _in_sdist(relative):
    """Whether a repository path ships in the sdist: a file under a folder MANIFEST.in grafts
    (and does not prune), or one it includes."""
    grafts, prunes, includes = [], [], set()
    for line in (ROOT / "MANIFEST.in").read_text(encoding="utf-8").splitlines():
        words = line.split()
        if words and words[0] in ("graft", "prune"):
            (grafts if words[0] == "graft" else prunes).append(words[1].rstrip("/") + "/")
        elif words and words[0] == "include":
            includes.update(words[1:])
    return (ROOT / relative).is_file() and (relative in includes or (
        any(relative.startswith(g) for g in grafts)
        and not any(relative.startswith(p) for p in prunes)))


def test_python_classifiers_are_the_versions_ci_runs():
    """The `Programming Language :: Python :: 3.x` classifiers: from requires-python's floor to
    the newest interpreter .ci/run runs the suite on (its background jobs)."""
    project = _project()
    floor = project["requires-python"].removeprefix(">=")
    jobs = re.findall(r'"py(3\.\d+) 3\.\d+ -"', (ROOT / ".ci" / "run").read_text())
    newest = max(int(v.split(".")[1]) for v in jobs)
    claimed = {c.rsplit(" :: ", 1)[1] for c in project["classifiers"]
               if re.fullmatch(r"Programming Language :: Python :: 3\.\d+", c)}
    assert claimed == {f"3.{m}" for m in range(int(floor.split(".")[1]), newest + 1)}
    assert {"Programming Language :: Python :: 3",
            "Programming Language :: Python :: 3 :: Only"} <= set(project["classifiers"])


def test_typed_topic_and_audience_classifiers():
    """`Typing :: Typed` only with the py.typed marker shipped (PEP 561); a Topic and an
    Intended Audience; no `License ::` classifier beside the SPDX expression (PEP 639:
    setuptools >= 77 refuses both)."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    classifiers = config["project"]["classifiers"]
    assert "Typing :: Typed" in classifiers
    assert (ROOT / "src" / "segrocket" / "py.typed").is_file()
    assert "py.typed" in config["tool"]["setuptools"]["package-data"]["segrocket"]
    assert "Topic :: Scientific/Engineering :: Physics" in classifiers
    assert any(c.startswith("Intended Audience :: ") for c in classifiers)
    assert not any(c.startswith("License ::") for c in classifiers)
    assert classifiers == sorted(classifiers) and len(set(classifiers)) == len(classifiers)
    floor = re.fullmatch(r"setuptools>=(\d+)", config["build-system"]["requires"][0])
    assert floor and int(floor.group(1)) >= 77


def test_keywords_start_with_the_papers():
    """The paper's printed keywords (as quoted in docs/cite.md) are the first keywords."""
    cite = (ROOT / "docs" / "cite.md").read_text(encoding="utf-8")
    printed = re.search(r"Keywords \(as printed\): (.*?)\.\n", cite, re.S).group(1)
    paper = [k.strip().lower() for k in printed.replace("\n", " ").split(",")]
    assert _project()["keywords"][:len(paper)] == paper


def test_project_urls_are_https():
    """Each Project-URL (none until the project has a public host) is an https URL."""
    for label, target in _project().get("urls", {}).items():
        assert target.startswith("https://"), (label, target)


def _images(markdown):
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)", markdown) + re.findall(
        r"<img[^>]*\bsrc=\"([^\"]+)\"", markdown)


def test_readme_images_ship_with_the_long_description():
    """Every image of the README (the long description) is an https URL or a file the sdist
    carries beside it."""
    assert _project()["readme"] == "README.md"
    images = _images((ROOT / "README.md").read_text(encoding="utf-8"))
    assert images
    for target in images:
        assert target.startswith("https://") or _in_sdist(target), target


@pytest.mark.slow
@pytest.mark.subprocess
def test_built_wheel_metadata(tmp_path):
    """Build the wheel as a user would and read its METADATA: the license as pip >= 25 shows
    it (License-Expression, Metadata-Version >= 2.4) with the license file, the classifiers,
    keywords, URLs and the Markdown long description with its images."""
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path),
                    str(ROOT)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("segrocket-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        (meta_name,) = [n for n in names if n.endswith(".dist-info/METADATA")]
        meta = email.parser.Parser().parsestr(archive.read(meta_name).decode("utf-8"))
    project = _project()
    version = tuple(int(x) for x in meta["Metadata-Version"].split("."))
    assert version >= (2, 4)
    assert meta["License-Expression"] == project["license"] == "BSD-3-Clause"
    assert meta.get_all("License-File") == ["LICENSE"]
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "segrocket/py.typed" in names
    assert meta.get_all("Classifier") == project["classifiers"]
    assert meta["Keywords"].split(",") == project["keywords"]
    assert (meta.get_all("Project-URL") or []) == [
        f"{k}, {v}" for k, v in project.get("urls", {}).items()]
    assert meta["Requires-Python"] == project["requires-python"]
    assert meta["Description-Content-Type"] == "text/markdown"
    body = meta.get_payload()
    assert body.strip() == (ROOT / "README.md").read_text(encoding="utf-8").strip()
    for target in _images(body):
        assert target.startswith("https://") or _in_sdist(target), target
