"""A campaign's rank counts residual rows: a position block of a few rows has the rank of its
CSV problem and of the SVD of its full Jacobian (a tracker reading moves along no gauge orbit, so
nothing is projected out of ``J``'s rows), and its named gauges lie in that Jacobian's null space."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.data import read_measurements_csv
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.measurement_types.position import block_from_measurements
from optcal.measurement_types.registry import measure_type
from optcal.measures.campaign import Campaign
from optcal.measures.problem import CampaignProblem
from optcal.model.layout import ParameterLayout
from optcal.problem import CalibrationProblem, NoiseModel


def _svd_rank(J, rtol=1e-9):
    sv = np.linalg.svd(J, compute_uv=False)
    return int(np.sum(sv > rtol * sv[0]))


@pytest.mark.parametrize("frames", [False, True])
@pytest.mark.parametrize("rows", [2, 3, 5])
def test_position_campaign_rank_is_the_jacobian_rank(paper_robot, tmp_path, rows, frames):
    layout = ParameterLayout.for_robot(paper_robot, base=frames, tool=frames)
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    Q = uniform_poses(paper_robot, rows, seed=3, margin=0.1)
    P = kinematics_for(layout).fk(Q, layout.expand(dp))[:, :3, 3]
    f = np.array([paper_robot.joint_factor(i) for i in range(paper_robot.n_joints)])
    cols = [f"q{i}" for i in range(1, paper_robot.n_joints + 1)] + ["x", "y", "z"]
    path = tmp_path / "data.csv"
    path.write_text("\n".join([",".join(cols)] + [",".join(repr(float(v)) for v in (*q * f, *p))
                                                   for q, p in zip(Q, P)]) + "\n")
    ms = read_measurements_csv(path, paper_robot)
    mt = measure_type("position")
    camp = CampaignProblem(layout, Campaign(str(path), [block_from_measurements(mt, 0, path, ms, None, NoiseModel(),
                                                                               paper_robot)], {}), "full")
    z = camp._z_analysis
    r, J = camp.full_residual_and_jacobian(z)
    assert np.linalg.norm(r) > 0  # away from a consistent model: the case an orbit projection spoils
    Js = J * camp.full_column_scales
    svd = _svd_rank(Js)
    csv = CalibrationProblem(layout, ms, "position", "full", backend="numpy")
    Jc = csv.residual_and_jacobian(z[: layout.n])[1] * camp.full_column_scales[: layout.n]
    assert camp.gauges.rank == svd == _svd_rank(Jc)
    assert camp.gauges.rank == len(camp.gauges.kept) and (frames is False or camp.gauges.rank == 3 * rows)
    norm = np.linalg.norm(Js, 2)
    for g in camp.gauges.named:  # every named gauge: a null direction of the full Jacobian
        V = g.vectors / camp.full_column_scales[:, None]
        assert np.all(np.linalg.norm(Js @ V, axis=0) <= 1e-6 * norm * np.linalg.norm(V, axis=0)), g.words
