"""On-disk cache of derived symbolic models.

One JSON file per model, keyed by the number of segments, uniform or
non-uniform, with or without thruster positions, the derivation method, the
segrocket version, the SymPy version, the cache format and a fingerprint of
the derivation's source files (so that a development install whose derivation
code changed never reads a stale model). Files are written atomically (a
temporary file in the same folder, then :func:`os.replace`) and validated on
load: a SHA-256 of the payload, the key fields, the matrix shapes, and every
entry's expression tree (:mod:`segrocket.model._compiled`: only sums,
products, integer powers, rationals and the model's own parameter names), so a
cache file can never execute code. The trees keep SymPy's argument order and
are rebuilt unevaluated, so a loaded model is identical (``==``, same
printing) to the derived one. Loading imports no SymPy: a cache hit is
evaluated numerically straight from the trees, and SymPy is loaded only if the
symbolic matrices are asked for.

The checksum detects corruption (a truncated write, a stray edit); it is not
a signature. Someone who can write to your cache folder and recomputes the
checksum can change the numbers, as they could edit the installed package;
they cannot make segrocket run code. A file that fails any check is
reported with a one-line :class:`CacheWarning` and the model is derived again
(and the file replaced).

Any file at a cache path is read safely: only a regular file (not a FIFO, a
device or a folder; a symbolic link only to a file inside the cache folder),
of at most :data:`MAX_FILE_BYTES`, UTF-8, JSON nested at most
:data:`MAX_JSON_DEPTH` deep, integers of at most
:data:`~segrocket.model._compiled.MAX_INT_DIGITS` digits and trees within the
bounds of :func:`~segrocket.model._compiled.validate_tree`; anything else is
a corrupt file, never an exception or a hang. A process killed while writing
leaves a temporary ``*.tmp`` file beside the models; :func:`list_files` shows
such files and :func:`clear` removes them.

The folder is ``$SEGROCKET_CACHE_DIR`` if set, otherwise the per-user cache
folder of the platform (``$XDG_CACHE_HOME/segrocket`` or
``~/.cache/segrocket`` on Linux, ``~/Library/Caches/segrocket`` on macOS,
``%LOCALAPPDATA%\\segrocket\\Cache`` on Windows).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from .._errors import CacheWarning
from ._compiled import MAX_INT_DIGITS, MAX_TREE_DEPTH, InvalidTreeError, validate_tree

__all__ = ["cache_dir", "cache_path", "load", "store", "clear", "list_files", "FORMAT",
           "Entries", "MAX_FILE_BYTES", "MAX_JSON_DEPTH"]

#: A cached model: ``{name: ((rows, cols), trees, texts)}`` for M, K, B, C.
Entries = dict[str, tuple[tuple[int, int], list[Any], list[str]]]

#: Version of the file layout; bump it when the layout changes.
FORMAT = 2
_MATRICES = ("M", "K", "B", "C")

#: Largest cache file read [bytes]; the largest model derive() accepts (non-uniform
#: N = 21, about 8e6 tree nodes) needs about 150 MB.
MAX_FILE_BYTES = 256 * 2**20

#: Deepest JSON nesting accepted: the file's own levels (6) around trees of at most
#: MAX_TREE_DEPTH levels.
MAX_JSON_DEPTH = MAX_TREE_DEPTH + 8

#: Names of the files the cache writes: models, and temporaries of interrupted writes.
_MODEL_GLOB = "rocket-*.json"
_TEMP_GLOB = "rocket-*.json.*.tmp"


class InvalidCacheError(Exception):
    """Why a cache file was rejected (raised by the payload parsers, turned into a warning)."""


_InvalidCacheError = InvalidCacheError  # the name used inside this module
_T = TypeVar("_T")


def cache_dir() -> Path:
    """The folder holding the cache files (not created here)."""
    override = os.environ.get("SEGROCKET_CACHE_DIR")
    if override:
        return Path(override).expanduser()
    home = Path.home()
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA")
        return (Path(base) if base else home / "AppData" / "Local") / "segrocket" / "Cache"
    if sys.platform == "darwin":
        return home / "Library" / "Caches" / "segrocket"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else home / ".cache") / "segrocket"


#: The modules whose code determines a derived model (relative to the package folder).
_SOURCES = ("symbolic/_symbols.py", "symbolic/_geometry.py", "symbolic/_kane.py",
            "symbolic/_canonical.py", "symbolic/_trees.py", "model/_compiled.py",
            "model/_cache.py")


def _package_root() -> Path:
    return Path(__file__).resolve().parent.parent


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """First 12 hex digits of the SHA-256 of the derivation's source files."""
    digest = hashlib.sha256()
    root = _package_root()
    for name in _SOURCES:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()[:12]


@functools.lru_cache(maxsize=1)
def _sympy_version() -> str:
    from importlib.metadata import version  # no SymPy import on a cache hit
    return version("sympy")


def _key(n: int, uniform: bool, method: str, positions: bool = False) -> dict[str, Any]:
    from .._version import __version__
    return {"format": FORMAT, "segrocket": __version__, "sympy": _sympy_version(),
            "source": source_fingerprint(), "n_segments": n, "uniform": uniform,
            "thruster_positions": positions, "method": method}


def cache_path(n: int, uniform: bool, method: str, positions: bool = False) -> Path:
    """Path of the cache file of one model (``positions``: with thruster positions)."""
    k = _key(n, uniform, method, positions)
    kind = ("uniform" if uniform else "nonuniform") + ("-positions" if positions else "")
    name = (f"rocket-N{n}-{kind}-{method}-segrocket{k['segrocket']}-sympy{k['sympy']}"
            f"-f{FORMAT}-{k['source']}.json")
    return cache_dir() / name


def _digest(payload: dict[str, Any]) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def store(n: int, uniform: bool, method: str, trees: Entries, *,
          positions: bool = False) -> Path | None:
    """Write a model atomically; on failure warn and return ``None``.

    ``trees`` is ``{name: (shape, trees, texts)}`` for M, K, B, C (see
    :attr:`segrocket.SymbolicRocket.trees`): every entry as its expression
    tree and as its printed text (for printing without SymPy).
    """
    body = {"matrices": {name: {"shape": list(trees[name][0]), "entries": trees[name][1],
                                "text": trees[name][2]} for name in _MATRICES}}
    return store_payload(n, uniform, method, body, positions=positions)


def store_payload(n: int, uniform: bool, method: str, body: dict[str, Any], *,
                  positions: bool = False) -> Path | None:
    """Write ``body`` (JSON-ready) under the key of one model, atomically, with its checksum;
    on failure warn and return ``None``."""
    payload = {**_key(n, uniform, method, positions), **body}
    text = json.dumps({"sha256": _digest(payload), "payload": payload})
    path = cache_path(n, uniform, method, positions)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=path.parent,
                                         prefix=path.name + ".", suffix=".tmp",
                                         delete=False) as fh:
            tmp = Path(fh.name)
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        _warn(f"could not write the model cache {path}: {exc.strerror or exc}")
        return None
    return path


def load(n: int, uniform: bool, method: str, parameter_names: tuple[str, ...], *,
         positions: bool = False) -> Entries | None:
    """The cached model as ``{name: (shape, trees, texts)}`` for M, K, B, C, or ``None``.

    ``parameter_names`` are the only symbol names a file may use. An invalid
    file gives a one-line :class:`CacheWarning` (naming the file and the
    reason) and ``None``; no file makes this raise or hang.
    """
    names = set(parameter_names)
    return load_payload(n, uniform, method,
                        lambda payload: _parse_matrices(payload, n, names), positions=positions)


def load_payload(n: int, uniform: bool, method: str, parse: Callable[[dict[str, Any]], _T], *,
                 positions: bool = False) -> _T | None:
    """The cached payload of one model, read safely and checked (checksum, key), then
    ``parse(payload)``; ``None`` if there is none or it is invalid (one-line warning).

    ``parse`` raises :class:`InvalidCacheError` (with the reason) for a payload it rejects.
    """
    path = cache_path(n, uniform, method, positions)
    try:
        text = _read(path)
        if text is None:  # nothing cached (yet)
            return None
        return parse(_parse(text, _key(n, uniform, method, positions)))
    except _InvalidCacheError as exc:
        _warn(f"ignoring the corrupt model cache {path} ({exc}); deriving again")
    except OSError as exc:
        _warn(f"could not read the model cache {path}: {exc.strerror or exc}; deriving again")
    return None


def _warn(message: str) -> None:
    warnings.warn(" ".join(message.split()), CacheWarning, stacklevel=5)  # derive()'s caller


def _read(path: Path) -> str | None:
    """The text of the cache file at ``path``, ``None`` if there is none; an
    :class:`_InvalidCacheError` for anything but a bounded regular UTF-8 file."""
    try:
        info = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    if stat.S_ISLNK(info.st_mode):
        target = os.path.realpath(path)
        folder = os.path.realpath(path.parent)
        if os.path.commonpath([target, folder]) != folder:
            raise _InvalidCacheError(f"a symbolic link to {target}, outside the cache folder")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)  # non-blocking: a FIFO cannot hang the open
    except FileNotFoundError:  # a dangling link, or removed meanwhile
        raise _InvalidCacheError("a symbolic link to a missing file") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise _InvalidCacheError("not a regular file (a FIFO, a device or a folder)")
    with os.fdopen(fd, "rb") as fh:
        if info.st_size > MAX_FILE_BYTES:
            raise _InvalidCacheError(f"{info.st_size} bytes, more than the limit of "
                                     f"{MAX_FILE_BYTES}")
        data = fh.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise _InvalidCacheError(f"more than the limit of {MAX_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _InvalidCacheError(f"not UTF-8 text (byte {exc.start})") from None


def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _InvalidCacheError(f"an integer of {len(text)} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _no_constant(text: str) -> None:
    raise _InvalidCacheError(f"{text} is not a valid value")


def _check_depth(data: Any) -> None:
    """Reject JSON nested deeper than :data:`MAX_JSON_DEPTH` (iteratively: no recursion)."""
    stack = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_JSON_DEPTH:
            raise _InvalidCacheError(f"nested more than {MAX_JSON_DEPTH} levels deep")
        children = node.values() if isinstance(node, dict) else node
        stack.extend((c, depth + 1) for c in children if isinstance(c, (list, dict)))


def _short(value: Any) -> str:
    text = repr(value) if isinstance(value, (int, float, str, bool)) or value is None \
        else f"a {type(value).__name__}"
    return text if len(text) <= 60 else text[:57] + "..."


def _parse(text: str, key: dict[str, Any]) -> dict[str, Any]:
    """The checked payload of a cache file's text (JSON, depth, checksum, key fields)."""
    try:
        data = json.loads(text, parse_int=_parse_int, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise _InvalidCacheError(f"not valid JSON: {exc.msg} at character {exc.pos}") from None
    except RecursionError:
        raise _InvalidCacheError("JSON nested too deeply to read") from None
    if not isinstance(data, dict) or not isinstance(data.get("payload"), dict):
        raise _InvalidCacheError("no payload object")
    _check_depth(data)
    payload = data["payload"]
    if data.get("sha256") != _digest(payload):
        raise _InvalidCacheError("checksum mismatch: the file was truncated or edited")
    for field, want in key.items():
        if payload.get(field) != want:
            raise _InvalidCacheError(f"{field} is {_short(payload.get(field))}, "
                                     f"expected {want!r}")
    return payload  # type: ignore[no-any-return]


def _parse_matrices(payload: dict[str, Any], n: int, names: set[str]) -> Entries:
    """The M, K, B, C blocks of a linear model's payload, every tree validated."""
    shapes = {"M": (n, n), "K": (n, n), "B": (n, n + 1), "C": (n, n)}
    blocks = payload.get("matrices")
    out: Entries = {}
    for name in _MATRICES:
        block = blocks.get(name) if isinstance(blocks, dict) else None
        if not isinstance(block, dict) or block.get("shape") != list(shapes[name]):
            raise _InvalidCacheError(f"matrix {name} missing or not of shape {shapes[name]}")
        rows, cols = shapes[name]
        entries, texts = block.get("entries"), block.get("text")
        if not isinstance(entries, list) or len(entries) != rows * cols:
            raise _InvalidCacheError(f"matrix {name} must have {rows * cols} entries")
        if not isinstance(texts, list) or len(texts) != rows * cols:
            raise _InvalidCacheError(f"matrix {name} must have {rows * cols} text")
        if not all(isinstance(t, str) for t in texts):
            raise _InvalidCacheError(f"matrix {name} has a non-string text")
        try:
            for tree in entries:
                validate_tree(tree, names)
        except InvalidTreeError as exc:
            raise _InvalidCacheError(f"matrix {name}: {exc}") from None
        out[name] = ((rows, cols), entries, texts)
    return out


def list_files() -> tuple[list[Path], list[Path]]:
    """``(models, temporaries)`` in the cache folder: the model files, and the temporary
    files left by interrupted writes (both sorted; empty if there is no folder).

    Raises
    ------
    OSError
        If the folder exists but cannot be listed.
    """
    folder = cache_dir()
    if not folder.is_dir():
        return [], []
    return sorted(folder.glob(_MODEL_GLOB)), sorted(folder.glob(_TEMP_GLOB))


def clear() -> list[Path]:
    """Delete every segrocket cache file and orphaned temporary file; return the paths.

    Raises
    ------
    OSError
        One line naming how many files could not be removed and why (e.g. a
        read-only folder), after trying every file.
    """
    models, temporaries = list_files()
    removed, failed = [], []
    for path in models + temporaries:
        try:
            path.unlink(missing_ok=True)
        except OSError as exc:
            failed.append(f"{path.name}: {exc.strerror or exc}")
        else:
            removed.append(path)
    if failed:
        raise OSError(f"could not remove {len(failed)} of {len(failed) + len(removed)} "
                      f"file(s) from {cache_dir()} ({failed[0]})")
    return removed
