"""Shared fixtures: robot files, the paper robot, the shared real data folder."""
from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ROBOTS = REPO / "yaml_robots"
SHARED_REAL = REPO / "problems" / "data" / "real"  # copied into the repository with LICENSE and SOURCE.txt


def robot_files():
    return sorted(ROBOTS.glob("*.yaml"))


@pytest.fixture(scope="session")
def paper_robot():
    from optcal.model import load_robot

    return load_robot(ROBOTS / "zhang2022_6r.yaml")


@pytest.fixture(scope="session")
def shared_real():
    return SHARED_REAL
