"""`segrocket derive` and `segrocket records` from the command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from segrocket import derive
from segrocket.app._cli import main


def test_derive_json_matches_python_api(capsys, vega):
    assert main(["derive", "--segments", "3", "--json"]) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    num = vega
    for name in "MKBC":
        np.testing.assert_allclose(data[name], getattr(num, name), rtol=1e-15)
    assert data["coordinates"] == ["theta", "phi1", "phi2"]
    assert data["inputs"] == ["delta", "f1", "f2", "f3"]
    assert data["outputs"] == ["alpha1", "alpha2", "alpha3"]
    assert err == ""  # JSON mode is silent on stderr


def test_derive_json_with_param_file(tmp_path, capsys):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"m": [4e4, 5e4, 6e4], "k": 5e7}))
    argv = ["derive", "-N", "3", "--nonuniform", "--params", str(path), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    expected = derive(3, uniform=False).numeric({"m": [4e4, 5e4, 6e4], "k": 5e7})
    np.testing.assert_allclose(data["M"], expected.M, rtol=1e-15)


def test_derive_text_and_latex(capsys):
    assert main(["derive", "-N", "2"]) == 0
    out, err = capsys.readouterr()
    assert "SymbolicRocket(N=2" in out and "NumericRocket(N=2" in out
    assert "deriving" in err
    assert main(["derive", "-N", "2", "--latex", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert r"\ddot{\theta}" in out and err == ""


@pytest.mark.parametrize("argv, message", [
    (["derive", "-N", "0"], "n_segments must be >= 1"),
    (["derive", "--params", "/nonexistent/p.json"], "cannot read parameter file"),
    (["derive", "--latex", "--json"], "--latex and --json exclude each other"),
    (["derive", "-N", "201", "--latex"], "--latex needs the symbolic model: derive(201)"),
])
def test_derive_errors_are_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("segrocket: error:") and message in err
    assert err.count("\n") == 1


def test_bad_json_and_bad_values(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["derive", "--params", str(bad)]) == 2
    assert "is not valid JSON" in capsys.readouterr().err
    neg = tmp_path / "neg.json"
    neg.write_text('{"k": -1}')
    assert main(["derive", "--params", str(neg)]) == 2
    assert "parameter 'k' must be positive" in capsys.readouterr().err
    arr = tmp_path / "arr.json"
    arr.write_text("[1, 2]")
    assert main(["derive", "--params", str(arr)]) == 2
    assert "must hold a JSON object" in capsys.readouterr().err


def test_records_command_writes_files(tmp_path, monkeypatch, capsys):
    import segrocket.symbolic._records as records
    monkeypatch.setattr(records, "RECORD_SET", ((2, True),))
    assert main(["records", "--out", str(tmp_path), "-q"]) == 0
    assert (tmp_path / "uniform_N2.md").read_text() == records.render_record(derive(2))


@pytest.mark.subprocess
def test_console_script_runs_as_module():
    cmd = [sys.executable, "-m", "segrocket", "derive", "-N", "1", "--json"]
    proc = subprocess.run(cmd,
                          capture_output=True, text=True, check=True)
    assert json.loads(proc.stdout)["M"] == [[5e5]]


def test_beyond_the_symbolic_limit_the_model_is_numeric(tmp_path, capsys, monkeypatch):
    """N = 201 > MAX_SEGMENTS: the numbers come from rocket_matrices (no derivation, which
    would take hours), announced on stderr; the same matrices as the API call."""
    from segrocket import rocket_matrices
    from segrocket.symbolic import _derive
    from segrocket.symbolic._limits import MAX_SEGMENTS

    def never(*args, **kwargs):
        raise AssertionError("the symbolic derivation was started")
    monkeypatch.setattr(_derive, "derive", never)
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"T": 1e3}))
    n = MAX_SEGMENTS + 1
    assert main(["derive", "-N", str(n), "--params", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = rocket_matrices(n, {"T": 1e3})
    for name in "MKBC":
        np.testing.assert_array_equal(data[name], getattr(expected, name))
    assert main(["derive", "-N", str(n)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(f"NumericRocket(N={n},") and "SymbolicRocket" not in out
    assert "beyond the symbolic derivation" in err and "segrocket.rocket_matrices" in err
