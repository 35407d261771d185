"""Issue 19, a mixed campaign with missing readings: pose, markers and position blocks with empty
cells (``missing: allowed``) and a measurement frame and tool offset, through ``optcal identify
ROBOT CAMPAIGN.yaml --base --tool``: it converges and the calibrated robot and marker offsets
recover the simulated truth within the noise (a missing position cell once reached the residual
as NaN: ``non-finite residual or Jacobian at the start``)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.cli import main
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.measures.campaign import load_campaign
from optcal.measures.simulate import simulate_campaign
from optcal.model import load_robot
from optcal.model.layout import ParameterLayout
from tests.conftest import ROBOTS

NOISE = 1e-3  # per coordinate, the robot's length unit
MARKERS = {"m1": [0.0, 0.0, 60.0], "m2": [40.0, 0.0, 30.0], "m3": [0.0, 50.0, 20.0]}
RECIPES = [{"type": "pose", "rows": 15, "missing": 0.1},
           {"type": "markers", "rows": 20, "missing": 0.2, "markers": MARKERS},
           {"type": "position", "rows": 15, "missing": 0.2}]


@pytest.fixture(scope="module")
def mixed(paper_robot, tmp_path_factory):
    layout = ParameterLayout.for_robot(paper_robot, base=True, tool=True)
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    path, truth = simulate_campaign(layout, dp, RECIPES, tmp_path_factory.mktemp("mixed"), noise=NOISE, seed=4)
    return layout, dp, path, truth


def test_every_block_has_missing_cells(mixed, paper_robot):
    """The campaign is the case of the bug: every block has empty cells, the rest are read."""
    campaign = load_campaign(mixed[2], paper_robot)
    for b in campaign.blocks:
        assert 0 < np.count_nonzero(b.weights == 0) < b.weights.size
        assert np.all(np.isfinite(b.Y))


@pytest.mark.parametrize("formulation", ["reduced", "full"])
def test_identify_mixed_missing_base_tool(mixed, paper_robot, tmp_path, capsys, formulation):
    layout, dp, path, truth = mixed
    out = tmp_path / "cal.yaml"
    rc = main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "--base", "--tool",
               "--formulation", formulation, "-o", str(out), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["status"] == "converged", doc["message"]
    assert all(b["rms"] < 2 * NOISE * np.sqrt(3) for b in doc["blocks"])
    # the calibrated end frame (robot, base and tool) against the true one at fresh poses
    Q = uniform_poses(paper_robot, 50, seed=11, margin=0.1)
    T_true = kinematics_for(layout).fk(Q, layout.expand(dp))
    cal = ParameterLayout.for_robot(load_robot(out), base=True, tool=True)
    T_cal = kinematics_for(cal).fk(Q, cal.expand(np.zeros(cal.n)))
    T_nom = kinematics_for(layout).fk(Q, layout.expand(np.zeros(layout.n)))
    err = np.linalg.norm(T_cal[:, :3, 3] - T_true[:, :3, 3], axis=1)
    assert np.max(err) < 5 * NOISE < 0.01 * np.max(np.linalg.norm(T_nom[:, :3, 3] - T_true[:, :3, 3], axis=1))
    rot = np.linalg.norm(T_cal[:, :3, :3] - T_true[:, :3, :3], axis=(1, 2))
    assert np.max(rot) < 10 * NOISE / paper_robot.characteristic_length()  # radians, a lever of L
    for m, v in MARKERS.items():
        est = np.array([doc["nuisance"][f"marker_{m}_{a}"] for a in "xyz"])
        assert np.linalg.norm(est - np.array(v)) < 5 * NOISE, (m, est)
