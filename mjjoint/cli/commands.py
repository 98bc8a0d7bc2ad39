"""The ``mjjoint`` sub-commands: name → the module that adds and runs it, and its one-line summary.

:mod:`mjjoint.cli.app` imports only the module of the command given (its solvers, MuJoCo scenes and figures
come with it), so ``mjjoint --help`` and ``mjjoint --version`` start without them; each module's
``add_parser`` takes its summary from here (:func:`summary`).
"""

from __future__ import annotations

__all__ = ["COMMANDS", "summary"]

COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run", "the main job: engine run, reference run, comparison and figures"),
    "compare": ("compare", "run engine and reference on one scene and print the deviations"),
    "scene": ("scene", "build the MuJoCo scene of a joint JSON (eddy-c7t1-joint/1)"),
    "export-joint": ("export", "write the joint JSON of a scene (what the reference solves)"),
    "reference": ("reference", "solve a joint under a load history with the reference solver"),
    "paper-tables": ("paper_tables", "section 5.1 solution of the default joint vs Tables 5.1, 5.2"),
    "paper-study": ("paper_study", "Chapter V on the default joint: Figs 5.1-5.6 and the claims checked"),
    "ligament-test": ("ligament", "simulate Appendix C ligament tensile tests (Fig. 3.1, 4.1)"),
    "fit": ("fit", "fit the Eq 2.1 constants A1..A5 to ligament test data"),
    "chain": ("chain", "build the MuJoCo scene of a chain description (eddy-chain/1)"),
    "sweep": ("sweep", "run a parametric sweep (a TOML or JSON description) into a Parquet file"),
    "sweep-report": ("sweep", "response plots, sensitivities and distributions of a sweep"),
    "validate": ("validate", "compare a joint with published segment and ligament experiments"),
    "impact": ("impact", "run the head-neck scene with T1 driven by a crash pulse"),
    "segment-test": ("segment_test", "pure-moment segment test of a joint or of a chain's levels"),
    "view": ("view", "MuJoCo's viewer on a scene under a load history (or --video OUT.mp4)"),
    "doctor": ("doctor", "versions, the compiled library and the rendering backend of this installation"),
}
"""Sub-command → (module in ``mjjoint.cli``, summary shown by ``mjjoint --help``), in ``--help`` order."""


def summary(command: str) -> str:
    """The one-line summary of ``command`` (its ``help`` in ``mjjoint --help``)."""
    return COMMANDS[command][1]
