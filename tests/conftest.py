"""Shared fixtures: robot files, the paper robot, the shared real data folder."""
from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck

REPO = Path(__file__).resolve().parents[1]
ROBOTS = REPO / "yaml_robots"
SHARED_REAL = REPO / "problems" / "data" / "real"  # copied into the repository with LICENSE and SOURCE.txt
PROBLEMS = REPO / "problems"
BAD_INPUTS = REPO / "tests" / "bad_inputs"
GOOD = BAD_INPUTS / "good"  # valid inputs the bad-input cases start from


def robot_files():
    return sorted(ROBOTS.glob("*.yaml"))


@pytest.fixture(scope="session")
def paper_robot():
    from optcal.model import load_robot

    return load_robot(ROBOTS / "zhang2022_6r.yaml")


@pytest.fixture(scope="session")
def shared_real():
    return SHARED_REAL


FUZZ_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
"""Hypothesis settings shared by the fuzz tests (example counts are set per test)."""


def load_or_one_line_error(tmp_path_factory, name: str, text: str, load):
    """Write ``text`` to a fresh file ``name`` and return ``load(path)``, or None when it raises an
    OptcalError whose message is one line naming the file (any other outcome fails the test)."""
    from optcal.errors import OptcalError

    path = tmp_path_factory.mktemp("fuzz") / name
    path.write_text(text, encoding="utf-8")
    try:
        return load(path)
    except OptcalError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and name in msg, msg
        return None
