"""docs/PYTHON.md and README's plain-Python example run as written (doctests of the pages): loads applied with
mj_applyFT between mj_step1 and mj_step2, and the same history from a load table the plugin interpolates, the same to
the bit."""

import doctest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "PYTHON.md"
README = ROOT / "README.md"


def test_the_python_page_runs_and_prints_what_it_says():
    result = doctest.testfile(str(PAGE), module_relative=False, optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.attempted > 10
    assert result.failed == 0


def test_the_readme_example_runs_and_prints_what_it_says():
    result = doctest.testfile(str(README), module_relative=False, verbose=False)
    assert result.attempted >= 6
    assert result.failed == 0
