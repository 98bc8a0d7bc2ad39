"""Ctrl-C (SIGINT) ends any command with one line, exit status 130, and no partial output (issue 20)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from mjjoint.cli.app import main
from mjjoint.output.files import INTERRUPT, MANIFEST, staged_folder, write_files_atomic
from tests.helpers import ASSETS, CIRCLE, ROOT

#: The ``mjjoint`` command as a child process.
MJJOINT = [sys.executable, "-c", "import sys; from mjjoint.cli.app import main; sys.exit(main())"]


def _interrupt(argv: list[str], cwd, after: float) -> tuple[int, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([*MJJOINT, *map(str, argv)], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(after)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
@pytest.mark.parametrize("argv", [
    ["impact", ASSETS / "head_neck.xml", "--timestep", "1e-6", "--out", "out"],  # ≈ 15 s, past the 6 s wait
    ["run", CIRCLE, "--mode", "dynamic", "--timestep", "1e-6", "--out", "out"],  # ≈ 30 s
], ids=["impact", "run"])
@pytest.mark.slow
def test_ctrl_c_is_one_line_exit_130_and_no_output(tmp_path, argv):
    code, err = _interrupt(argv, tmp_path, after=6.0)
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1] == "mjjoint: interrupted: nothing partial was written"
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no out/, no temporary folder beside it


def test_a_staged_folder_interrupted_while_writing_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        with staged_folder(out) as stage:
            (stage / "impact.csv").write_text("t\n0\n")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_an_existing_folder_interrupted_keeps_what_it_had(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        (stage / "a.csv").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with staged_folder(out) as stage:
            (stage / "a.csv").write_text("new")
            raise KeyboardInterrupt
    assert (out / "a.csv").read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_reused_folder_loses_only_the_files_mjjoint_wrote_there_before(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        for name in ("engine.csv", "forces.png"):
            (stage / name).write_text("single joint")
    (out / "my_notes.txt").write_text("the user's")
    with staged_folder(out) as stage:
        for name in ("engine.csv", "rotation_levels.png"):
            (stage / name).write_text("chain")
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "engine.csv", "my_notes.txt",
                                                            "rotation_levels.png"])
    assert (out / "engine.csv").read_text() == "chain" and (out / "my_notes.txt").read_text() == "the user's"
    assert (out / MANIFEST).read_text().split() == ["engine.csv", "rotation_levels.png"]



def test_a_swallowed_interrupt_still_stops_the_publishing(tmp_path):
    """A Ctrl-C that Python reports as "Exception ignored" (it arrived inside a finalizer) and goes on from is still
    recorded: neither a staged folder nor a set of atomic files is renamed into place."""
    out = tmp_path / "out"
    INTERRUPT.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            with staged_folder(out) as stage:
                (stage / "impact.csv").write_text("t\n0\n")
        with pytest.raises(KeyboardInterrupt):
            write_files_atomic({tmp_path / "a.csv": lambda tmp: tmp.write_text("a")})
    finally:
        INTERRUPT.clear()
    assert list(tmp_path.iterdir()) == []


def test_the_command_line_clears_the_record_and_gives_back_the_handler(tmp_path):
    """Each command starts unrecorded, and the SIGINT handler before it is the handler after it."""
    INTERRUPT.set()
    before = signal.getsignal(signal.SIGINT)
    assert main([]) == 2  # no command: the list of commands
    assert not INTERRUPT.is_set() and signal.getsignal(signal.SIGINT) is before


@pytest.mark.skipif(os.name != "posix", reason="SIGINT")
def test_an_interrupt_python_can_only_ignore_is_raised_again_not_printed(monkeypatch):
    """A SIGINT that lands in a garbage collector's callback becomes an unraisable KeyboardInterrupt, which Python
    prints as "Exception ignored ... Traceback" and goes on: the run's hook raises the signal again instead (seen
    once as a flaky traceback in the `run` case above); any other unraisable goes to the previous hook."""
    from types import SimpleNamespace

    from mjjoint.cli.app import _unraisable

    passed, raised = [], []
    hook = _unraisable(passed.append)
    monkeypatch.setattr(signal, "raise_signal", raised.append)
    INTERRUPT.set()
    try:
        hook(SimpleNamespace(exc_value=KeyboardInterrupt()))
        assert raised == [signal.SIGINT] and passed == []
        other = SimpleNamespace(exc_value=ValueError("x"))
        hook(other)
        assert passed == [other] and raised == [signal.SIGINT]
    finally:
        INTERRUPT.clear()
    hook(SimpleNamespace(exc_value=KeyboardInterrupt()))  # not the run's interrupt: the previous hook's
    assert len(passed) == 2 and raised == [signal.SIGINT]
