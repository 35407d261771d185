"""The analysis on the blockwise triangular factor (large pose sets) gives the same answers as on
the stacked Jacobian, for every robot of the catalog, position and pose, with base/tool frames."""
from __future__ import annotations


import numpy as np
import pytest

import optcal.analysis.numeric as numeric
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot

from ..conftest import ROBOTS

CATALOG = sorted((ROBOTS).glob("*.yaml"))


def _same(a, b):
    assert a.rank == b.rank and a.qr_rank == b.qr_rank
    assert a.kept == b.kept and a.dropped == b.dropped and a.zero_columns == b.zero_columns
    np.testing.assert_allclose(a.combination, b.combination, atol=1e-7)
    np.testing.assert_allclose(a.singular_values[:a.rank], b.singular_values[:b.rank], rtol=1e-9)
    assert a.condition_number == pytest.approx(b.condition_number, rel=1e-6)


@pytest.mark.parametrize("path", CATALOG, ids=lambda p: p.stem)
@pytest.mark.parametrize("measure", ["position", "pose"])
def test_factor_path_matches_the_stacked_jacobian(path, measure, monkeypatch):
    robot = load_robot(path)
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    Q = uniform_poses(robot, 300, 7)
    direct = numeric.identifiability(layout, measure, Q=Q)
    monkeypatch.setattr(numeric, "FACTOR_ROWS", 0)
    monkeypatch.setattr(numeric, "FACTOR_CHUNK", 64)  # several blocks and a short last one
    blockwise = numeric.identifiability(layout, measure, Q=Q)
    _same(direct, blockwise)


def test_large_pose_sets_use_the_factor(monkeypatch):
    from optcal import blockqr

    robot = load_robot(CATALOG[-1])
    layout = ParameterLayout.for_robot(robot)
    Q = uniform_poses(robot, 7000, 1)  # 21,000 rows > FACTOR_ROWS
    seen = []

    class Spy(blockqr.BlockQR):
        def add(self, block):
            seen.append(block.shape)
            super().add(block)

    monkeypatch.setattr(numeric, "BlockQR", Spy)
    blockwise = numeric.identifiability(layout, "position", Q=Q)
    assert seen == [(21000, layout.n)]
    monkeypatch.setattr(numeric, "FACTOR_ROWS", 10 ** 9)
    _same(numeric.identifiability(layout, "position", Q=Q), blockwise)
