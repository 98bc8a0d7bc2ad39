"""The command line's exit codes are chosen by the type of what went wrong (mjjoint.errors.ExitCode)."""

from __future__ import annotations

import argparse

import pytest

from mjjoint.cli import app as main_module
from mjjoint.errors import ConvergenceError, ExitCode, InputError, exit_code_of
from mjjoint_reference import ConvergenceError as ReferenceConvergenceError
from mjjoint_reference import InputError as ReferenceInputError


@pytest.mark.parametrize("error, code", [
    (ConvergenceError(4, "engine: step 4 did not converge"), ExitCode.NO_CONVERGENCE),
    (ReferenceConvergenceError(4, 0.008, "singular Jacobian"), ExitCode.NO_CONVERGENCE),
    (InputError("loads", "a CSV file"), ExitCode.INPUT),
    (ReferenceInputError("alpha_deg", "a facet angle between -90 and 90 degrees", 95.0), ExitCode.INPUT),
])
def test_exit_code_by_type(error, code):
    assert exit_code_of(error) is code


def _parser_raising(error: BaseException):
    def build(command: str | None = None) -> argparse.ArgumentParser:
        parser = argparse.ArgumentParser(prog="mjjoint")
        sub = parser.add_subparsers(dest="command", required=True)

        def fail(args):
            raise error

        sub.add_parser("probe").set_defaults(func=fail)
        return parser
    return build


@pytest.mark.parametrize("error, code, stderr", [
    (ReferenceConvergenceError(7, 0.014, "line search failed"), ExitCode.NO_CONVERGENCE, "mjjoint: "),
    (InputError("loads", "a CSV file", source="x.csv"), ExitCode.INPUT, "mjjoint: error: x.csv: field 'loads'"),
    (FileNotFoundError(2, "No such file or directory", "nope.json"), ExitCode.INPUT, "mjjoint: error: "),
])
def test_main_maps_errors_to_exit_codes(monkeypatch, capsys, error, code, stderr):
    monkeypatch.setattr(main_module, "build_parser", _parser_raising(error))
    assert main_module.main(["probe"]) == code
    assert capsys.readouterr().err.startswith(stderr)


def test_a_broken_pipe_is_not_a_mismatch(monkeypatch, capfd):
    """`mjjoint compare ... | head`: the reader went away; that is no failed bound (exit 0, quietly)."""
    monkeypatch.setattr(main_module, "build_parser", _parser_raising(BrokenPipeError()))
    assert main_module.main(["probe"]) == ExitCode.OK
    assert capfd.readouterr().err == ""
