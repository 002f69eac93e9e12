"""The segrocket package at another git revision, importable next to this checkout.

``baseline_segrocket(rev)`` checks ``rev`` out with ``git worktree add --detach`` into a
temporary directory and imports its ``src/segrocket`` under the name
``segrocket_baseline``, so that a benchmark times this checkout and the baseline in the
same process, under the same load. The worktree is removed when the process exits.
"""

from __future__ import annotations

import atexit
import importlib
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

__all__ = ["baseline_segrocket"]

ROOT = Path(__file__).resolve().parents[1]
NAME = "segrocket_baseline"


def baseline_segrocket(rev: str = "66e0470") -> ModuleType:
    """The package ``segrocket`` as it is at git revision ``rev``, as a module object."""
    if NAME in sys.modules:
        return sys.modules[NAME]
    tmp = Path(tempfile.mkdtemp(prefix="segrocket-baseline-"))
    tree = tmp / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                    str(tree), rev], check=True)
    atexit.register(subprocess.run, ["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                     str(tree)], check=False)
    (tmp / "path").mkdir()
    (tmp / "path" / NAME).symlink_to(tree / "src" / "segrocket", target_is_directory=True)
    sys.path.insert(0, str(tmp / "path"))
    module = importlib.import_module(NAME)
    lazy = getattr(module, "_LAZY", None)
    if isinstance(lazy, dict):  # the facade names its submodules absolutely
        for name, where in lazy.items():
            lazy[name] = NAME + where.removeprefix("segrocket")
    return module
