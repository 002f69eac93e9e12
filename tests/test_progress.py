"""Progress: ``progress=`` accepts True/False/None/a callable; tqdm bars only on a
terminal (silent without tqdm or a terminal); step messages on the ``segrocket`` logger,
which the library never configures; the CLI's own handler lives for one command."""

import io
import logging
import sys

import pytest

import segrocket
from segrocket import _progress
from segrocket.app._cli import main


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal."""

    def isatty(self):
        return True


def _terminal(monkeypatch):
    """Make stderr a terminal (in the test's body: pytest's capture resets sys.stderr between
    the setup and the call)."""
    stream = _Terminal()
    monkeypatch.setattr(sys, "stderr", stream)
    return stream


def _logger_state():
    log = logging.getLogger("segrocket")
    return log.level, list(log.handlers), log.propagate, logging.getLogger().level


@pytest.mark.parametrize("bad", [1, "yes", 0.5, [print]])
def test_progress_argument_is_checked(bad):
    with pytest.raises(segrocket.ArgumentTypeError, match="progress must be True, False, None "
                                                          "or a callable"):
        segrocket.derive(2, progress=bad)


def test_callable_receives_each_step_of_a_sweep():
    messages = []
    segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0, 0.002],
                               stiffness_errors=[0.1], progress=messages.append)
    assert messages == ["sensor delay 0 s", "sensor delay 0.002 s", "stiffness error +10%"]


def test_callable_receives_the_stages_of_a_derivation():
    messages = []
    segrocket.derive(4, cache=False, progress=messages.append)
    assert messages == ["symbols of the N = 4 uniform model", "linearised kinematics and loads",
                        "Kane's equations (KanesMethod)", "first-order jets of the forcing",
                        "canonical form"]


def test_convergence_reports_each_model():
    messages = []
    segrocket.convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6, segments=[3, 6, 12],
                          settling=False, progress=messages.append)
    assert [m.split(":")[0] for m in messages] == ["N = 3", "N = 6", "N = 12",
                                                   "finite-element beam"]


def test_nonlinear_study_reports_each_run(vega):
    messages = []
    model, plant = vega, segrocket.derive_nonlinear(3).numeric()
    segrocket.nonlinear_study(model, plant,
                              pairs=[("delta", "alpha1")], steps=[0.1], t_end=1.0,
                              progress=messages.append)
    assert messages == ["(delta, alpha1) step 0.1 rad",
                        "(delta, alpha1) step 0.1 rad with limits"]


def test_messages_go_to_the_segrocket_logger(caplog):
    before = _logger_state()
    with caplog.at_level(logging.INFO, logger="segrocket"):
        segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0],
                                   stiffness_errors=[0.0])
    assert [r.getMessage() for r in caplog.records if r.name == "segrocket"] == [
        "sensor delay 0 s", "stiffness error +0%"]
    assert _logger_state() == before


def test_derivation_stages_are_debug_messages(caplog):
    with caplog.at_level(logging.DEBUG, logger="segrocket"):
        segrocket.derive(3, cache=False)
    stages = [(r.levelno, r.getMessage()) for r in caplog.records if r.name == "segrocket"]
    assert (logging.DEBUG, "Kane's equations (KanesMethod)") in stages
    assert all(level == logging.DEBUG for level, _ in stages)


def test_true_is_silent_when_stderr_is_not_a_terminal(capsys):
    segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0],
                               stiffness_errors=[0.0], progress=True)
    assert capsys.readouterr().err == ""


def test_true_draws_a_bar_on_a_terminal(monkeypatch):
    terminal = _terminal(monkeypatch)
    pytest.importorskip("tqdm")
    segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0, 0.001],
                               stiffness_errors=[0.0], progress=True)
    text = terminal.getvalue()
    assert "robustness study" in text and "3/3" in text


def test_false_draws_nothing_on_a_terminal(monkeypatch):
    terminal = _terminal(monkeypatch)
    segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0],
                               stiffness_errors=[0.0], progress=False)
    assert terminal.getvalue() == ""


def test_true_is_silent_without_tqdm(monkeypatch):
    terminal = _terminal(monkeypatch)
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm now fails
    segrocket.robustness_study(segrocket.derive(3), "delta", "alpha1", delays=[0.0],
                               stiffness_errors=[0.0], progress=True)
    assert terminal.getvalue() == ""


def test_a_short_derivation_draws_no_bar(monkeypatch):
    terminal = _terminal(monkeypatch)
    """The derivation's bar waits a second: N = 2 takes a fraction of it."""
    pytest.importorskip("tqdm")
    segrocket.derive(2, cache=False, progress=True)
    assert terminal.getvalue() == ""


def test_nested_tasks_share_the_outer_bar(monkeypatch):
    terminal = _terminal(monkeypatch)
    """A derivation inside a task with a bar shows its stages on that bar, not a bar of its
    own."""
    pytest.importorskip("tqdm")
    with _progress.track(True, "outer", 1) as bar:
        bar.step("deriving")
        segrocket.derive(3, cache=False)
    text = terminal.getvalue()
    assert "outer" in text and "derive N=" not in text


def test_records_cli_prints_messages_unless_quiet(tmp_path, capsys):
    before = _logger_state()
    assert main(["records", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert err.splitlines()[0] == "[segrocket] deriving N = 1 (uniform)"
    assert err.count("[segrocket] ") == 7
    assert main(["records", "--out", str(tmp_path / "b"), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert _logger_state() == before  # the CLI's handler and level are gone


def test_cli_on_a_terminal_draws_bars_and_keeps_the_messages(monkeypatch):
    terminal = _terminal(monkeypatch)
    pytest.importorskip("tqdm")
    assert main(["converge", "--segments", "3,6,12", "--no-settling", "--no-reference"]) == 0
    text = terminal.getvalue()
    assert "[segrocket] splitting the 30 m" in text and "convergence" in text and "3/3" in text
