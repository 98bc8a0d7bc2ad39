"""The documentation points at what exists: every repository path that README.md and docs/*.md name in code
(backticks or a code block) exists, and every ``mjjoint COMMAND`` they show is a command of the command line.

A repository path is a code word that starts with one of the repository's top-level entries and a slash
(``tests/...``, ``mjjoint/...``, ``docs/...``, ``assets/...``, ``.ci/...``); ``*`` is a glob, ``::`` starts a
test's name, and words with placeholders (``<...>``, ``{...}``) are skipped.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mjjoint.cli.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TOP = sorted(p.name for p in ROOT.iterdir() if p.name == ".ci" or not p.name.startswith("."))
_CODE = re.compile(r"```.*?```|`[^`\n]+`", re.S)
_WORD = re.compile(r"[^\s`'\"(),;|]+")
#: ``mjjoint WORD`` where a command line starts: a line's start, a code span's, after a path (``.venv/bin/``),
#: ``&&``, ``;`` or a prompt (not "the mjjoint command line" in a diagram).
_COMMAND = re.compile(r"(?:^[ \t]*|`|/|&& |; |\$ )mjjoint ([a-z][a-z0-9-]*)", re.M)


def _code(path: Path) -> list[str]:
    return _CODE.findall(path.read_text(encoding="utf-8"))


def repository_paths(text: str) -> list[str]:
    """The repository paths named in ``text`` (code), as written (trailing punctuation and test names cut).

    Examples
    --------
    >>> repository_paths("see `tests/engine/test_plugin.py::test_a`, `docs/`, `mjjoint/data/*.csv`, `paper/`")
    ['tests/engine/test_plugin.py', 'docs/', 'mjjoint/data/*.csv']
    """
    found = []
    for word in _WORD.findall(text):
        word = word.strip("`").split("::")[0].rstrip(".,:;")
        if any(c in word for c in "<>{}$") or "/" not in word:
            continue
        if word.split("/")[0] in TOP and not word.startswith(("./", "../")):
            found.append(word)
    return found


def _exists(word: str) -> bool:
    return any(ROOT.glob(word)) if "*" in word else (ROOT / word).exists()


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: p.name)
def test_every_repository_path_named_exists(doc):
    missing = sorted({w for block in _code(doc) for w in repository_paths(block) if not _exists(w)})
    assert not missing, f"{doc.name} names paths that are not in the repository: {missing}"


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: p.name)
def test_every_command_shown_exists(doc):
    shown = {m for block in _code(doc) for m in _COMMAND.findall(block)}
    assert not shown - set(COMMANDS), f"{doc.name} shows commands the command line lacks: {shown - set(COMMANDS)}"


def test_the_check_finds_a_stale_path_and_a_stale_command():
    text = "`tests/test_reference_dynamic.py` and `mjjoint frobnicate --out x`"
    assert [w for w in repository_paths(text) if not _exists(w)] == ["tests/test_reference_dynamic.py"]
    assert set(_COMMAND.findall(text)) - set(COMMANDS) == {"frobnicate"}
