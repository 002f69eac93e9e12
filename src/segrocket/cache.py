"""On-disk cache of derived symbolic models.

One JSON file per model, keyed by the number of segments, uniform or
non-uniform, the derivation method, the segrocket version, the SymPy version,
the cache format and a fingerprint of the derivation's source files (so that
a development install whose derivation code changed never reads a stale
model). Files are written atomically (a temporary file in the
same folder, then :func:`os.replace`) and validated on load: a SHA-256 of
the payload, the key fields, the matrix shapes, and a rebuild that accepts
only what a linear model can contain (``Add``, ``Mul``, ``Pow``, integers,
rationals and the model's own parameter symbols), so a cache file can never
execute code. Each entry is stored as its expression tree in JSON with the
arguments in SymPy's storage order and rebuilt unevaluated, so a loaded
model is identical (``==``, same printing) to the derived one. A file that fails any check is
reported with a :class:`CacheWarning` and the model is derived again.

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
import sys
import tempfile
import warnings
from pathlib import Path

import sympy as sp

__all__ = ["CacheWarning", "cache_dir", "cache_path", "load", "store", "clear", "FORMAT"]

#: Version of the file layout; bump it when the layout changes.
FORMAT = 1
_MATRICES = ("M", "K", "B", "C")


class CacheWarning(UserWarning):
    """A cache file was unreadable, corrupt or could not be written (the model is re-derived)."""


class _Invalid(Exception):
    """Internal: why a cache file was rejected."""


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


#: The modules whose code determines a derived model.
_SOURCES = ("symbols.py", "geometry.py", "kane.py", "closed_form.py", "canonical.py", "cache.py")


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """First 12 hex digits of the SHA-256 of the derivation's source files."""
    digest = hashlib.sha256()
    for name in _SOURCES:
        digest.update((Path(__file__).with_name(name)).read_bytes())
    return digest.hexdigest()[:12]


def _key(n: int, uniform: bool, method: str) -> dict:
    from . import __version__
    return {"format": FORMAT, "segrocket": __version__, "sympy": sp.__version__,
            "source": source_fingerprint(), "n_segments": n, "uniform": uniform,
            "method": method}


def cache_path(n: int, uniform: bool, method: str) -> Path:
    """Path of the cache file of one model."""
    k = _key(n, uniform, method)
    kind = "uniform" if uniform else "nonuniform"
    name = (f"rocket-N{n}-{kind}-{method}-segrocket{k['segrocket']}-sympy{k['sympy']}"
            f"-f{FORMAT}-{k['source']}.json")
    return cache_dir() / name


def _digest(payload: dict) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def store(n: int, uniform: bool, method: str, matrices) -> Path | None:
    """Write the matrices atomically; on failure warn and return ``None``."""
    payload = {**_key(n, uniform, method),
               "matrices": {name: {"shape": list(A.shape), "entries": [_tree(e) for e in A]}
                            for name, A in zip(_MATRICES, matrices)}}
    text = json.dumps({"sha256": _digest(payload), "payload": payload})
    path = cache_path(n, uniform, method)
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
        warnings.warn(f"could not write the model cache {path}: {exc}", CacheWarning,
                      stacklevel=3)
        return None
    return path


def load(n: int, uniform: bool, method: str, parameters):
    """The cached ``(M, K, B, C)``, or ``None`` if there is no valid cache file.

    ``parameters`` are the model's symbols: the only symbols a file may use.
    An invalid file gives a :class:`CacheWarning` (naming the file and the
    reason) and ``None``.
    """
    path = cache_path(n, uniform, method)
    try:
        text = path.read_text(encoding="utf-8")
    except (FileNotFoundError, NotADirectoryError):  # nothing cached (yet)
        return None
    except OSError as exc:
        warnings.warn(f"could not read the model cache {path}: {exc}", CacheWarning, stacklevel=3)
        return None
    try:
        return _parse(text, _key(n, uniform, method), n, parameters)
    except _Invalid as exc:
        warnings.warn(f"ignoring the corrupt model cache {path} ({exc}); deriving again",
                      CacheWarning, stacklevel=3)
        return None


def _parse(text, key, n, parameters):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _Invalid(f"not valid JSON: {exc.msg} at character {exc.pos}") from None
    if not isinstance(data, dict) or not isinstance(data.get("payload"), dict):
        raise _Invalid("no payload object")
    payload = data["payload"]
    if data.get("sha256") != _digest(payload):
        raise _Invalid("checksum mismatch: the file was truncated or edited")
    for field, want in key.items():
        if payload.get(field) != want:
            raise _Invalid(f"{field} is {payload.get(field)!r}, expected {want!r}")
    shapes = {"M": (n, n), "K": (n, n), "B": (n, n + 1), "C": (n, n)}
    symbols = {p.name: p for p in parameters}
    matrices = []
    for name in _MATRICES:
        block = payload.get("matrices", {}).get(name)
        if not isinstance(block, dict) or tuple(block.get("shape", ())) != shapes[name]:
            raise _Invalid(f"matrix {name} missing or not of shape {shapes[name]}")
        entries = block.get("entries")
        rows, cols = shapes[name]
        if not isinstance(entries, list) or len(entries) != rows * cols:
            raise _Invalid(f"matrix {name} must have {rows * cols} entries")
        matrices.append(sp.Matrix(rows, cols, [_rebuild(e, symbols) for e in entries]))
    return tuple(matrices)


_CONSTRUCTORS = {"Add": sp.Add, "Mul": sp.Mul, "Pow": sp.Pow}


def _tree(expr):
    """JSON-ready tree of a rational expression, arguments in storage order."""
    if expr.is_Integer:
        return int(expr)
    if expr.is_Rational:
        return ["Rational", int(expr.p), int(expr.q)]
    if expr.is_Symbol:
        return ["Symbol", expr.name]
    name = type(expr).__name__
    if name not in _CONSTRUCTORS:
        raise TypeError(f"cannot cache {expr!r}: not a rational function of the parameters")
    return [name, *(_tree(a) for a in expr.args)]


def _rebuild(node, symbols):
    """Inverse of :func:`_tree`; anything unexpected raises :class:`_Invalid`."""
    if type(node) is int:
        return sp.Integer(node)
    if not isinstance(node, list) or not node or not isinstance(node[0], str):
        raise _Invalid(f"unexpected entry {str(node)[:60]}")
    head, args = node[0], node[1:]
    if head in _CONSTRUCTORS and len(args) >= 2:
        # evaluate=False rebuilds exactly the stored (canonical) tree; evaluating would
        # e.g. distribute 5*(2*I + h) into 10*I + 5*h.
        return _CONSTRUCTORS[head](*(_rebuild(a, symbols) for a in args), evaluate=False)
    if head == "Rational" and len(args) == 2 and all(type(a) is int for a in args) and args[1] > 1:
        return sp.Rational(*args)
    if head == "Symbol" and len(args) == 1 and args[0] in symbols:
        return symbols[args[0]]
    raise _Invalid(f"unexpected entry {str(node)[:60]}")


def clear() -> list[Path]:
    """Delete every segrocket cache file; return the deleted paths."""
    folder = cache_dir()
    removed = []
    for path in sorted(folder.glob("rocket-*.json")) if folder.is_dir() else ():
        path.unlink(missing_ok=True)
        removed.append(path)
    return removed
