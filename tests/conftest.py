"""Shared test configuration: hypothesis profiles, the ``slow`` marker, MuJoCo's warnings kept out of the checkout.

Hypothesis runs a lighter profile by default (``dev``: 200 examples per property) and the full
count under CI (``ci``: 1,200, chosen when the environment has ``CI`` set, as the CI machine does);
``HYPOTHESIS_PROFILE=ci`` selects it by hand. Paths and the command-line helpers are in
``tests/helpers.py``.
"""

from __future__ import annotations

import os
import warnings

import mujoco
import pytest
from hypothesis import HealthCheck, settings

_COMMON = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.data_too_large])
settings.register_profile("dev", max_examples=200, **_COMMON)
settings.register_profile("ci", max_examples=1200, **_COMMON)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


@pytest.fixture(autouse=True, scope="session")
def _mujoco_warnings_stay_out_of_the_checkout():
    """MuJoCo's default warning handler appends to ``MUJOCO_LOG.TXT`` in the working directory; the tests that
    drive a run unstable on purpose would leave one in the checkout. Their warnings become Python warnings."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: warnings.warn(f"MuJoCo: {text}", RuntimeWarning, stacklevel=1))
    yield
    mujoco.set_mju_user_warning(previous)
