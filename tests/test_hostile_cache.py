"""Hostile cache files: any file at a cache path gives one one-line CacheWarning and a
re-derivation, never an exception or a hang, and the next process finds a valid file again.
Also the CLI's handling of cache failures (one line, silent with -q, exit 2)."""

import contextlib
import io
import json
import os
import tempfile
import threading
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from segrocket import CacheWarning, derive
from segrocket.app._cli import main
from segrocket.model import _cache as cache
from segrocket.model._compiled import InvalidTreeError, validate_tree
from segrocket.symbolic import _derive as derive_module

N = 2  # small models: the point is the file, not the derivation


@pytest.fixture(scope="module")
def fresh():
    """The N = 2 model derived once (a 'derivation' in these tests returns it: fast)."""
    return derive(N, cache=False)


@pytest.fixture
def folder(tmp_path, monkeypatch, fresh):
    monkeypatch.setenv("SEGROCKET_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(derive_module, "_derive_uncached", lambda n, u, positions=False: fresh)
    derive_module._derive_cached.cache_clear()
    (tmp_path / "cache").mkdir()
    yield tmp_path / "cache"
    derive_module._derive_cached.cache_clear()


def _path():
    return cache.cache_path(N, True, "kane")


def _valid_text(fresh):
    """The text store() writes for the model (written and read back once)."""
    cache.store(N, True, "kane", fresh.trees)
    return _path().read_text(encoding="utf-8")


def _heals(fresh, reason):
    """derive() in a 'new process': exactly one one-line CacheWarning naming ``reason``, the
    right model, and then a valid file that the next process loads without a warning."""
    derive_module._derive_cached.cache_clear()
    with pytest.warns(CacheWarning) as record:
        rocket = derive(N)
    messages = [str(w.message) for w in record if issubclass(w.category, CacheWarning)]
    assert len(messages) == 1 and reason in messages[0], messages
    assert "\n" not in messages[0]
    assert rocket.loaded_from is None
    assert np.array_equal(rocket.numeric().K, fresh.numeric().K)
    derive_module._derive_cached.cache_clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = derive(N)
    assert again.loaded_from == _path() and _path().is_file() and not _path().is_symlink()
    return messages[0]


def _resigned(fresh, mutate):
    """A valid file whose payload is changed by ``mutate`` and then checksummed again."""
    data = json.loads(_valid_text(fresh))
    mutate(data["payload"])
    data["sha256"] = cache._digest(data["payload"])
    return json.dumps(data)


def _nest(tree, depth):
    for _ in range(depth):
        tree = ["Add", tree, 0]
    return tree


def _set_entry(value):
    def mutate(payload):
        payload["matrices"]["M"]["entries"][0] = value
    return mutate


HOSTILE_TEXT = [
    ("not-utf8", lambda fresh: b"\xff\xfe" + _valid_text(fresh).encode(), "not UTF-8 text"),
    ("truncated", lambda fresh: _valid_text(fresh)[:100].encode(), "not valid JSON"),
    ("empty", lambda fresh: b"", "not valid JSON"),
    ("deep-json", lambda fresh: b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    ("deep-json-parseable", lambda fresh: json.dumps(
        {"sha256": "", "payload": {"x": _nest(0, 200)}}).encode(), "nested more than 48"),
    ("5000-digit-int", lambda fresh: _valid_text(fresh).replace(
        '"format": 2', '"format": 1' + "0" * 5000).encode(), "an integer of 5001 digits"),
    ("nan-constant", lambda fresh: _valid_text(fresh).replace('"format": 2', '"format": NaN')
     .encode(), "NaN is not a valid value"),
    ("tree-depth-300", lambda fresh: _resigned(fresh, _set_entry(_nest(["Symbol", "m"], 300)))
     .encode(), "nested more than 48"),
    ("tree-depth-42", lambda fresh: _resigned(fresh, _set_entry(_nest(["Symbol", "m"], 41)))
     .encode(), "expression tree deeper than 40 levels"),
    ("pow-10**300", lambda fresh: _resigned(fresh, _set_entry(["Pow", ["Symbol", "m"], 10**300]))
     .encode(), "an integer of 301 digits"),
    ("pow-10**4000", lambda fresh: _resigned(fresh, _set_entry(["Pow", ["Symbol", "m"],
                                                                10**4000])).encode(),
     "an integer of 4001 digits"),
    ("pow-17", lambda fresh: _resigned(fresh, _set_entry(["Pow", ["Symbol", "m"], 17])).encode(),
     "power exponent 17 outside -16..16"),
    ("pow-0", lambda fresh: _resigned(fresh, _set_entry(["Pow", ["Symbol", "m"], 0])).encode(),
     "power exponent 0"),
    ("pow-of-zero", lambda fresh: _resigned(fresh, _set_entry(["Pow", 0, -1])).encode(),
     "unexpected power of a number"),
    ("int-31-digits", lambda fresh: _resigned(fresh, _set_entry(10**30)).encode(),
     "an integer of 31 digits"),
    ("symbol-list", lambda fresh: _resigned(fresh, _set_entry(["Symbol", ["m"]])).encode(),
     "unexpected entry"),
    ("float", lambda fresh: _resigned(fresh, _set_entry(1.5)).encode(), "unexpected entry 1.5"),
    ("shape-int", lambda fresh: _resigned(fresh, lambda p: p["matrices"]["M"].update(shape=5))
     .encode(), "matrix M missing or not of shape (2, 2)"),
    ("text-int", lambda fresh: _resigned(fresh, lambda p: p["matrices"]["C"]["text"]
                                         .__setitem__(0, 7)).encode(),
     "matrix C has a non-string text"),
    ("key-huge", lambda fresh: _resigned(fresh, lambda p: p.update(method=["x"] * 10**5))
     .encode(), "method is a list, expected 'kane'"),
    ("payload-list", lambda fresh: b'{"sha256": "", "payload": []}', "no payload object"),
]


@pytest.mark.parametrize("make, reason", [pytest.param(m, r, id=i) for i, m, r in HOSTILE_TEXT])
def test_hostile_file_heals(folder, fresh, make, reason):
    content = make(fresh)
    _path().write_bytes(content)
    _heals(fresh, reason)


def test_fifo_does_not_hang(folder, fresh):
    os.mkfifo(_path())
    done = []
    worker = threading.Thread(target=lambda: done.append(_heals(fresh, "not a regular file")),
                              daemon=True)
    worker.start()
    worker.join(timeout=60)
    assert done, "derive() hung on a FIFO at the cache path"


def test_symlink_to_a_device_is_rejected(folder, fresh):
    _path().symlink_to("/dev/zero")
    assert "outside the cache folder" in _heals(fresh, "a symbolic link to /dev/zero")


def test_symlink_out_of_the_folder_is_rejected_even_to_a_valid_model(folder, fresh, tmp_path):
    outside = tmp_path / "elsewhere.json"
    outside.write_text(_valid_text(fresh))
    _path().unlink()
    _path().symlink_to(outside)
    _heals(fresh, "outside the cache folder")
    assert outside.read_text() == _valid_text(fresh)  # the target is never written


def test_symlink_inside_the_folder_is_read(folder, fresh):
    inside = folder / "copy.json"
    inside.write_text(_valid_text(fresh))
    _path().unlink()
    _path().symlink_to(inside)
    derive_module._derive_cached.cache_clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert derive(N).loaded_from == _path()


def test_dangling_symlink(folder, fresh):
    _path().symlink_to(folder / "missing.json")
    _heals(fresh, "a symbolic link to a missing file")


def test_oversized_file(folder, fresh, monkeypatch):
    monkeypatch.setattr(cache, "MAX_FILE_BYTES", 1000)
    _path().write_bytes(b" " * 1001)
    derive_module._derive_cached.cache_clear()
    with pytest.warns(CacheWarning, match="1001 bytes, more than the limit of 1000"):
        derive(N)


def test_folder_at_the_cache_path(folder, fresh):
    """A folder cannot be replaced by a file: two one-line warnings, the model still comes."""
    _path().mkdir()
    derive_module._derive_cached.cache_clear()
    with pytest.warns(CacheWarning) as record:
        rocket = derive(N)
    messages = [str(w.message) for w in record]
    assert "not a regular file" in messages[0] and "could not write" in messages[1]
    assert np.array_equal(rocket.numeric().M, fresh.numeric().M)


@pytest.mark.parametrize("tree, reason", [
    (["Rational", 10**40, 3], "integer of more than 30 digits"),
    (["Rational", 1, 10**40], "integer of more than 30 digits"),
    (10**40, "integer of more than 30 digits"),
    (["Pow", ["Symbol", "m"], -17], "outside -16..16"),
    (_nest(1, 40), "deeper than 40"),
    ({"Symbol": "m"}, "unexpected entry <dict>"),
    (["Symbol", {"m": 1}], "unexpected entry"),
    ([], r"unexpected entry \[\]"),
    (True, "unexpected entry True"),
])
def test_validate_tree_rejects_with_its_own_error(tree, reason):
    """validate_tree never raises anything but InvalidTreeError (no RecursionError, no
    TypeError from an unhashable name, no str() of a huge value)."""
    with pytest.raises(InvalidTreeError, match=reason):
        validate_tree(tree, {"m"})


# --- hypothesis: random bytes and random checksummed trees always heal ----------------------

_JSON = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10**40, 10**40), st.floats(), st.text(
        max_size=5), st.sampled_from(["Add", "Mul", "Pow", "Rational", "Symbol", "m", "I", "h"])),
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.dictionaries(st.text(max_size=3), children, max_size=3)),
    max_leaves=30)
_FUZZ = settings(max_examples=int(os.environ.get("SEGROCKET_FUZZ_EXAMPLES", "100")),
                 deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@contextlib.contextmanager
def _scratch_cache(fresh):
    """A fresh cache folder and memory cache for one hypothesis example."""
    with tempfile.TemporaryDirectory() as tmp, \
            mock.patch.dict(os.environ, {"SEGROCKET_CACHE_DIR": tmp}), \
            mock.patch.object(derive_module, "_derive_uncached", return_value=fresh):
        derive_module._derive_cached.cache_clear()
        yield Path(tmp)
        derive_module._derive_cached.cache_clear()


def _load_never_fails(fresh):
    """derive() returns a model (the fresh one after one CacheWarning, or the file's if it is a
    valid model); its numeric form is finite or a ParameterError; the next run is clean."""
    derive_module._derive_cached.cache_clear()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        rocket = derive(N)
    assert all(issubclass(w.category, CacheWarning) for w in record), record
    assert len(record) <= 1 and all("\n" not in str(w.message) for w in record)
    if record:
        assert rocket.loaded_from is None and rocket is fresh
        derive_module._derive_cached.cache_clear()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert derive(N).loaded_from == _path()
    else:  # a checksummed valid model: only the numbers may differ (the threat model)
        from segrocket import ParameterError
        try:
            model = rocket.numeric()
            assert all(np.all(np.isfinite(getattr(model, x))) for x in "MKBC")
        except ParameterError:
            pass


@_FUZZ
@given(content=st.binary(max_size=3000))
def test_fuzz_random_bytes_heal(fresh, content):
    with _scratch_cache(fresh):
        _path().write_bytes(content)
        _load_never_fails(fresh)


@_FUZZ
@given(data=st.data())
def test_fuzz_checksummed_hostile_trees_heal(fresh, data):
    with _scratch_cache(fresh):
        valid = json.loads(_valid_text(fresh))
        payload = valid["payload"]
        name = data.draw(st.sampled_from("MKBC"))
        entries = payload["matrices"][name]["entries"]
        index = data.draw(st.integers(0, len(entries) - 1))
        entries[index] = data.draw(_JSON)
        if data.draw(st.booleans()):  # sometimes a second, key-level edit
            key = data.draw(st.sampled_from(sorted(payload)))
            payload[key] = data.draw(_JSON)
        valid["sha256"] = cache._digest(payload)
        _path().write_text(json.dumps(valid))
        _load_never_fails(fresh)


# --- temporaries of interrupted writes; the CLI --------------------------------------------

def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_orphaned_temporaries_are_listed_and_cleared(folder, fresh):
    _valid_text(fresh)
    orphan = folder / (_path().name + ".k3j9x.tmp")  # what a process killed in fsync leaves
    orphan.write_text("{")
    assert cache.list_files() == ([_path()], [orphan])
    code, out, _ = _run(["cache"])
    assert code == 0 and "orphaned temporary files of interrupted writes (1;" in out
    assert orphan.name in out
    code, out, _ = _run(["cache", "--clear"])
    assert code == 0 and "removed 1 cached model(s) and 1 orphaned temporary file(s)" in out
    assert not list(folder.iterdir())


def test_clear_on_a_read_only_folder_is_one_line_exit_2(folder, fresh, monkeypatch):
    """As root a chmod does not stop unlink, so the refusal is simulated."""
    _valid_text(fresh)

    def refuse(self, missing_ok=False):
        raise PermissionError(13, "Permission denied", str(self))
    monkeypatch.setattr(Path, "unlink", refuse)
    code, out, err = _run(["cache", "--clear"])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("segrocket: error: could not remove 1 of 1")
    assert "Permission denied" in err


def test_cli_prints_a_cache_warning_as_one_line_and_is_silent_with_q(folder, fresh):
    _path().write_bytes(b"\xff")
    derive_module._derive_cached.cache_clear()
    code, _, err = _run(["derive", "-N", str(N)])
    lines = [line for line in err.splitlines() if "warning" in line]
    assert code == 0 and len(lines) == 1
    assert lines[0].startswith("segrocket: warning: ignoring the corrupt model cache")
    _path().write_bytes(b"\xff")
    derive_module._derive_cached.cache_clear()
    code, _, err = _run(["derive", "-N", str(N), "-q"])
    assert code == 0 and err == ""


def test_cli_unlistable_cache_folder_is_one_line(folder, monkeypatch):
    def refuse(self, pattern):
        raise PermissionError(13, "Permission denied", str(self))
    monkeypatch.setattr(Path, "glob", refuse)
    code, _, err = _run(["cache"])
    assert code == 2 and err.count("\n") == 1 and "Permission denied" in err
