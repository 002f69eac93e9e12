"""A git revision of segrocket, importable next to the checked-out one (for benchmarks).

``import_revision("66e0470")`` checks the revision out with ``git worktree add --detach``
into a temporary directory and imports its ``src/segrocket`` under another module name
(default ``segrocket_baseline``), so that a benchmark can time both in the same process,
under the same load, interleaved. The worktree is removed when the process exits.

The package names its own submodules by absolute strings (``"segrocket.core"`` in its
lazy imports); the loader rewrites those strings to the alias as it compiles each module
(in memory: the checkout itself is untouched).

    from _baseline import import_revision
    old = import_revision("66e0470")
    old.rocket_chain(...)
"""

from __future__ import annotations

import atexit
import importlib.abc
import importlib.machinery
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

__all__ = ["import_revision", "short_revision"]

ROOT = Path(__file__).resolve().parents[1]


def short_revision(revision: str) -> str:
    """The abbreviated commit id of ``revision`` in this repository."""
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", revision],
                          check=True, capture_output=True, text=True).stdout.strip()


def import_revision(revision: str, alias: str = "segrocket_baseline") -> ModuleType:
    """Import segrocket at ``revision`` (a git revision of this repository) as ``alias``.

    Raises ``subprocess.CalledProcessError`` if git cannot check the revision out.
    """
    if alias in sys.modules:
        return sys.modules[alias]
    tmp = Path(tempfile.mkdtemp(prefix="segrocket-baseline-"))
    target = tmp / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                    str(target), revision], check=True, capture_output=True)
    atexit.register(_remove, target, tmp)
    sys.meta_path.insert(0, _AliasFinder(alias, target / "src" / "segrocket"))
    return importlib.import_module(alias)


def _remove(target: Path, tmp: Path) -> None:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(target)],
                   check=False, capture_output=True)
    subprocess.run(["rm", "-rf", str(tmp)], check=False)


class _AliasLoader(importlib.abc.Loader):
    """Executes one module of the checkout with ``"segrocket.`` strings renamed."""

    def __init__(self, alias: str, path: Path) -> None:
        self.alias, self.path = alias, path

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        text = self.path.read_text(encoding="utf-8")
        for quote in ('"', "'"):
            text = text.replace(f"{quote}segrocket.", f"{quote}{self.alias}.")
        exec(compile(text, str(self.path), "exec", dont_inherit=True), module.__dict__)


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds ``alias`` and ``alias.<sub>`` in the checkout's package directory."""

    def __init__(self, alias: str, package: Path) -> None:
        self.alias, self.package = alias, package

    def find_spec(self, fullname: str, path: object = None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != self.alias and not fullname.startswith(self.alias + "."):
            return None
        base = self.package.joinpath(*fullname.split(".")[1:])
        if (base / "__init__.py").is_file():
            file, locations = base / "__init__.py", [str(base)]
        elif base.with_suffix(".py").is_file():
            file, locations = base.with_suffix(".py"), None
        else:
            return None
        return importlib.util.spec_from_file_location(
            fullname, file, loader=_AliasLoader(self.alias, file),
            submodule_search_locations=locations)
