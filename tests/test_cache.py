"""The disk cache of derived models: round trip, atomic files, corruption detected, re-derived."""

import json
import os
import subprocess
import sys
import warnings

import pytest

from segrocket import CacheWarning, derive
from segrocket.model import _cache as cache
from segrocket.symbolic import _derive as rocket_module


@pytest.fixture
def cache_folder(tmp_path, monkeypatch):
    """An empty cache folder and an empty memory cache (a 'new process')."""
    monkeypatch.setenv("SEGROCKET_CACHE_DIR", str(tmp_path / "cache"))
    rocket_module._derive_cached.cache_clear()
    yield tmp_path / "cache"
    rocket_module._derive_cached.cache_clear()


def _new_process():
    rocket_module._derive_cached.cache_clear()


def _identical(a, b):
    return all(getattr(a, x) == getattr(b, x) for x in "MKBC") and a.parameters == b.parameters


def _no_derivation(monkeypatch):
    def fail(*args):
        raise AssertionError("the model was derived although a valid cache file exists")
    monkeypatch.setattr(rocket_module, "_derive_uncached", fail)


@pytest.mark.parametrize("n, uniform", [(1, True), (3, True), (3, False), (6, True)])
def test_round_trip_gives_identical_model(cache_folder, monkeypatch, n, uniform):
    """A model loaded in a new process is identical (==, same printing) to a fresh derivation."""
    first = derive(n, uniform=uniform)
    assert first.loaded_from is None
    path = cache.cache_path(n, uniform, "kane")
    assert path.is_file() and path.parent == cache_folder
    _new_process()
    _no_derivation(monkeypatch)
    loaded = derive(n, uniform=uniform)
    assert loaded.loaded_from == path
    assert _identical(loaded, first)
    assert repr(loaded) == repr(first)
    assert loaded.numeric().M.tolist() == first.numeric().M.tolist()


def test_memory_cache_returns_the_same_object(cache_folder):
    assert derive(2) is derive(2)


def test_key_has_segments_kind_model_and_versions(cache_folder):
    """Each model has its own file: named by N, the kind, the method, the versions and the
    sources' fingerprint; uniform or not and with or without positions are other files."""
    import sympy

    import segrocket
    linear = rocket_module.CACHE_METHOD
    name = cache.cache_path(4, False, linear).name
    for part in ("N4", "nonuniform", linear, segrocket.__version__, sympy.__version__,
                 cache.source_fingerprint()):
        assert part in name
    assert cache.cache_path(4, True, linear) != cache.cache_path(4, False, linear)
    assert cache.cache_path(4, False, linear) != cache.cache_path(4, False, linear,
                                                                  positions=True)


def test_fingerprint_follows_the_derivation_sources(monkeypatch, tmp_path):
    """Changing a derivation module changes the key (no stale model after an edit)."""
    import shutil
    for name in cache._SOURCES:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        shutil.copy(cache._package_root() / name, tmp_path / name)
    monkeypatch.setattr(cache, "_package_root", lambda: tmp_path)
    cache.source_fingerprint.cache_clear()
    try:
        same = cache.source_fingerprint()
        kane = tmp_path / "symbolic" / "_kane.py"
        kane.write_text(kane.read_text() + "\n# edited\n")
        cache.source_fingerprint.cache_clear()
        edited = cache.source_fingerprint()
    finally:
        monkeypatch.undo()
        cache.source_fingerprint.cache_clear()
    assert same == cache.source_fingerprint() != edited


def _corrupt_and_reload(cache_folder, edit):
    derive(3)
    path = cache.cache_path(3, True, "kane")
    edit(path)
    _new_process()
    with pytest.warns(CacheWarning, match="corrupt model cache") as record:
        again = derive(3)
    assert again.loaded_from is None  # re-derived
    assert _identical(again, derive(3, cache=False))
    _new_process()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert derive(3).loaded_from == path  # the file was rewritten, valid
    return str(record[0].message)


def test_truncated_file_is_detected_and_rederived(cache_folder):
    def truncate(path):
        text = path.read_text()
        path.write_text(text[: len(text) // 2])
    assert "not valid JSON" in _corrupt_and_reload(cache_folder, truncate)


def test_edited_entry_is_detected_by_the_checksum(cache_folder):
    def edit(path):
        data = json.loads(path.read_text())
        data["payload"]["matrices"]["K"]["entries"][4] = ["Symbol", "k"]
        path.write_text(json.dumps(data))
    assert "checksum mismatch" in _corrupt_and_reload(cache_folder, edit)


def _resigned(mutate):
    """An edit that changes the payload and recomputes its checksum (a deliberate edit)."""
    def edit(path):
        data = json.loads(path.read_text())
        mutate(data["payload"])
        data["sha256"] = cache._digest(data["payload"])
        path.write_text(json.dumps(data))
    return edit


def _set_entry(name, index, value):
    def mutate(payload):
        payload["matrices"][name]["entries"][index] = value
    return mutate


@pytest.mark.parametrize("mutate, reason", [
    # only Add/Mul/Pow, integers, rationals and the model's symbols are accepted
    (_set_entry("M", 0, ["__import__", "os"]), "unexpected entry"),
    (_set_entry("M", 0, ["Symbol", "x"]), "unexpected entry"),
    (_set_entry("M", 0, ["Pow", ["Symbol", "m"], 0.5]), "unexpected power"),
    (lambda payload: payload["matrices"]["B"]["entries"].pop(), "matrix B must have 12 entries"),
    (lambda payload: payload.update(segrocket="0.0.1"), "segrocket is '0.0.1'"),
    (lambda payload: payload.update(n_segments=4), "n_segments is 4"),
], ids=["code", "foreign-symbol", "float-power", "shape", "version", "key"])
def test_consistently_edited_file_is_rejected(cache_folder, mutate, reason):
    """Even with a recomputed checksum, a file that is not exactly a valid model is rejected."""
    assert reason in _corrupt_and_reload(cache_folder, _resigned(mutate))


def test_cache_false_neither_reads_nor_writes(cache_folder):
    path = cache.cache_path(2, True, "kane")
    path.parent.mkdir(parents=True)
    path.write_text("garbage")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rocket = derive(2, cache=False)
    assert rocket.loaded_from is None
    assert path.read_text() == "garbage"
    assert derive(2, cache=False) is not derive(2, cache=False)


def test_unwritable_cache_folder_warns_and_still_derives(tmp_path, monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("SEGROCKET_CACHE_DIR", str(blocker / "cache"))
    _new_process()
    with pytest.warns(CacheWarning, match="could not write"):
        rocket = derive(2)
    assert rocket.M.shape == (2, 2)
    assert not list(tmp_path.glob("**/*.tmp"))
    _new_process()


def test_write_is_atomic_no_temporary_files_left(cache_folder):
    derive(2)
    derive(3, uniform=False)
    names = sorted(p.name for p in cache_folder.iterdir())
    assert len(names) == 2 and all(n.endswith(".json") for n in names)


def test_bad_cache_argument(cache_folder):
    with pytest.raises(TypeError, match="cache must be True or False"):
        derive(2, cache="yes")


def test_default_folder_follows_the_platform(monkeypatch, tmp_path):
    monkeypatch.delenv("SEGROCKET_CACHE_DIR", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / "segrocket"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / ".cache" / "segrocket"
    monkeypatch.setattr(sys, "platform", "darwin")
    assert cache.cache_dir() == tmp_path / "Library" / "Caches" / "segrocket"
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", str(tmp_path / "Local"))
    assert cache.cache_dir() == tmp_path / "Local" / "segrocket" / "Cache"


def test_clear_removes_the_cached_models(cache_folder):
    derive(2)
    assert len(cache.clear()) == 1
    assert not list(cache_folder.glob("*.json"))


@pytest.mark.subprocess
def test_cli_second_run_loads_from_the_cache(tmp_path):
    """`segrocket derive --segments 10` twice in new processes: the second reads the cache
    (its timing is measured by bench/derive.py, not asserted here)."""
    env = {**os.environ, "SEGROCKET_CACHE_DIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "segrocket", "derive", "--segments", "10"]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    second = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    assert "derived in" in first.stderr
    assert "loaded from the cache" in second.stderr
    assert first.stdout == second.stdout
    info = subprocess.run([sys.executable, "-m", "segrocket", "cache"], capture_output=True,
                          text=True, env=env, check=True)
    assert "rocket-N10-uniform-kane" in info.stdout
    cleared = subprocess.run([sys.executable, "-m", "segrocket", "cache", "--clear"],
                             capture_output=True, text=True, env=env, check=True)
    assert "removed 1 cached model" in cleared.stdout


@pytest.mark.subprocess
def test_cache_hit_needs_no_sympy(tmp_path):
    """A new process that finds the model in the cache evaluates and prints it without
    importing SymPy (and SymPy, once asked for, gives the identical matrices)."""
    env = {**os.environ, "SEGROCKET_CACHE_DIR": str(tmp_path)}
    code = ("import sys, segrocket; r = segrocket.derive(4); text = repr(r); "
            "K = r.numeric().K.tolist(); "
            "print(r.loaded_from is not None, 'sympy' in sys.modules); "
            "import json; print(json.dumps([text, K]))")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                         text=True).stdout.splitlines()
    assert out[0] == "True False"
    text, K = json.loads(out[1])
    fresh = derive(4, cache=False)
    assert text == repr(fresh)
    assert fresh.numeric().K.tolist() == K
