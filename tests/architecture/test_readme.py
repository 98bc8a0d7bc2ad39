"""README is a guide: short, its set-up commands exactly those CI and users run, its headline counts what the
validation counts; no issue numbers in the user documents."""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
USER_DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_readme_is_at_most_160_lines():
    assert len(README.splitlines()) <= 160


def test_readme_lines_are_at_most_120_characters():
    long = [(k, len(line)) for k, line in enumerate(README.splitlines(), 1) if len(line) > 120]
    assert not long, long


def test_the_two_set_up_commands_are_there_exactly():
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    assert 'python3 -m venv .venv && .venv/bin/python -m pip install -e ".[test]" && .venv/bin/mjjoint run --out ' \
           "run_c7t1\n" in blocks
    assert ".venv/bin/python -m pytest -q -n auto\n" in blocks
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "\n.venv/bin/python -m pytest -q -n auto\n" in ci  # CI runs README's test command


def test_the_validation_headline_counts_what_validate_counts():
    """"54 of 54" names its parts; the shipped validation output (docs/validation/physiological, written by
    ``mjjoint validate mjjoint/data/c7t1_physiological.json --out ...``) has exactly those roles."""
    m = re.search(r"(\d+) of (\d+) comparisons inside: (\d+) predictions .*?, (\d+) engine–reference\s+cross-checks "
                  r"and (\d+) points the joint was fitted to", README, flags=re.S)
    assert m, "the headline of the validation task"
    inside, total, predictions, checks, fitted = map(int, m.groups())
    report = json.loads((ROOT / "docs" / "validation" / "physiological" / "validation.json").read_text())
    roles = [c["role"] for c in report["comparisons"]]
    assert total == len(roles) and inside == sum(c["result"] == "inside" for c in report["comparisons"])
    assert (predictions, checks, fitted) == (roles.count("prediction"), roles.count("cross-check"),
                                             roles.count("fitted"))


def test_no_issue_numbers_in_the_user_documents():
    found = [(p.name, k) for p in USER_DOCS for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if re.search(r"\bissues? #?\d+|\bthe issue's\b|\(issue\b", line, flags=re.I)]
    assert not found, found
