"""The source distribution holds everything its test suite needs (tests/ with conftest.py,
derivation/, notebooks/ and their data)."""

import subprocess
import sys
import tarfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tracked():
    """Files under version control (the test needs a git checkout, which CI and developers
    have; an unpacked sdist has no .git, where the test is skipped)."""
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return {line for line in out.splitlines() if line} - {".gitignore"}


def test_manifest_covers_every_tracked_file():
    """Fast proxy of the build: each tracked file is in src/ (packages), a grafted folder or an
    included file of MANIFEST.in, or pyproject.toml."""
    grafts, includes = [], {"pyproject.toml", "MANIFEST.in"}
    for line in (ROOT / "MANIFEST.in").read_text(encoding="utf-8").splitlines():
        words = line.split()
        if words and words[0] == "graft":
            grafts.append(words[1].rstrip("/") + "/")
        elif words and words[0] == "include":
            includes.update(words[1:])
    uncovered = sorted(f for f in _tracked() if not f.startswith("src/segrocket/")
                       and f not in includes and not any(f.startswith(g) for g in grafts))
    assert not uncovered, f"MANIFEST.in leaves out {uncovered}"
    for needed in ("tests/conftest.py", "derivation/records", "notebooks", "README.md",
                   "LICENSE"):
        assert (ROOT / needed).exists()


@pytest.mark.slow
def test_built_sdist_contains_every_tracked_file(tmp_path):
    """Build the sdist as a user would (python -m build --sdist) and compare its members with
    `git ls-files`; CI also runs tests from the unpacked sdist (.ci/run)."""
    _tracked()
    subprocess.run([sys.executable, "-m", "build", "--sdist", "--outdir", str(tmp_path),
                    str(ROOT)], check=True, capture_output=True)
    (archive,) = tmp_path.glob("segrocket-*.tar.gz")
    with tarfile.open(archive) as tar:
        prefix = archive.name.removesuffix(".tar.gz") + "/"
        members = {m.name.removeprefix(prefix) for m in tar.getmembers() if m.isfile()}
    missing = sorted(_tracked() - members)
    assert not missing, f"the sdist lacks {missing}"
    assert {"tests/conftest.py", "LICENSE", "PKG-INFO"} <= members
    with tarfile.open(archive) as tar:
        member = tar.extractfile(prefix + "PKG-INFO")
        assert member is not None
        pkg_info = member.read().decode()
    assert "License-Expression: BSD-3-Clause" in pkg_info  # SPDX (PEP 639)
    assert "License-File: LICENSE" in pkg_info


def test_one_source_of_the_version():
    """The version lives in src/segrocket/_version.py only: pyproject.toml reads it (dynamic),
    the installed metadata agrees, and the license is an SPDX expression."""
    import importlib.metadata
    import tomllib

    import segrocket
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "segrocket._version.__version__"
    assert importlib.metadata.version("segrocket") == segrocket.__version__
    assert project["project"]["license"] == "BSD-3-Clause"
    assert project["project"]["license-files"] == ["LICENSE"]
    assert "BSD 3-Clause License" in (ROOT / "LICENSE").read_text(encoding="utf-8")
