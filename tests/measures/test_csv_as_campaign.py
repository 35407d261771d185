"""A CSV is a campaign of one position or pose block: the CSV problem and the campaign problem of
that one block (:func:`optcal.measurement_types.position.block_from_measurements`) are the same model."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from optcal.data import read_measurements_csv
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.measurement_types.position import block_from_measurements
from optcal.measurement_types.registry import measure_type, rotation_rows
from optcal.measures.campaign import Campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.model import load_robot
from optcal.model.joint_terms import with_joint_terms
from optcal.model.layout import ParameterLayout
from optcal.problem import CalibrationProblem, NoiseModel
from optcal.problem.formulation_terms import whitening
from optcal.problem.uncertainty import parameter_uncertainty
from tests.measures.test_joint_side import CHAIN, URDF


@pytest.mark.parametrize("measure", ["position", "pose"])
def test_csv_problem_is_the_campaign_of_its_block(paper_robot, tmp_path, measure):
    layout = ParameterLayout.for_robot(paper_robot, base=True)
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    Q = uniform_poses(paper_robot, 25, seed=3, margin=0.1)
    T = kinematics_for(layout).fk(Q, layout.expand(dp))
    f = np.array([paper_robot.joint_factor(i) for i in range(paper_robot.n_joints)])
    cols = [f"q{i}" for i in range(1, paper_robot.n_joints + 1)] + ["x", "y", "z", "rx", "ry", "rz"]
    rows = [[*q * f, *t[:3, 3], *Rotation.from_matrix(t[:3, :3]).as_rotvec()] for q, t in zip(Q, T)]
    path = tmp_path / "data.csv"
    path.write_text("\n".join([",".join(cols)] + [",".join(repr(float(v)) for v in r) for r in rows]) + "\n")
    ms = read_measurements_csv(path, paper_robot)
    csv = CalibrationProblem(layout, ms, measure, "full", backend="numpy")
    mt = measure_type(measure)
    assert csv.measure_type is mt and csv.rows_per_pose == mt.rows({}) and rotation_rows(measure) == mt.has_rotation
    block = block_from_measurements(mt, 0, path, ms, None, NoiseModel(), paper_robot)
    camp = CampaignProblem(layout, Campaign(str(path), [block], {}), "full")
    assert camp.n_data == csv.n_data and camp.names == tuple(layout.names)
    # the same whitening: the type's row scale (rotation rows: the characteristic length)
    W = whitening(ms, mt.rows({}), measure, paper_robot.characteristic_length())
    assert np.array_equal(np.einsum("mii->mi", W), block.weights)
    x = 0.3 * dp
    r1, J1 = csv.residual_and_jacobian(x)
    r2, J2 = camp.residual_and_jacobian(x)
    assert np.allclose(r1, r2, rtol=1e-10, atol=1e-9) and np.allclose(J1, J2, rtol=1e-9, atol=1e-8)


def test_joint_scale_columns_as_for_a_csv(tmp_path):
    """Joint scales (dimensionless, scaled like angles: 1/L) get the CSV problem's column scales in
    a campaign: the same data read either way report the same condition number."""
    robot = with_joint_terms(load_robot(URDF, CHAIN), {"scale"})
    layout = ParameterLayout.for_robot(robot, base=True)
    assert layout.term_mask.any()
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask | layout.term_mask, 1e-3, 3e-4)
    Q = uniform_poses(robot, 40, seed=3, margin=0.1)
    P = kinematics_for(layout).fk(Q, layout.expand(dp))[:, :3, 3] + 1e-5 * np.random.default_rng(4).normal(size=(40, 3))
    path = tmp_path / "data.csv"
    head = ",".join([f"q{i}" for i in range(1, robot.n_joints + 1)] + ["x", "y", "z"])
    path.write_text("\n".join([head] + [",".join(repr(float(v)) for v in np.r_[q, p]) for q, p in zip(Q, P)]) + "\n")
    ms = read_measurements_csv(path, robot)
    csv = CalibrationProblem(layout, ms, "position", "reduced")
    block = block_from_measurements(measure_type("position"), 0, path, ms, None, NoiseModel(), robot)
    camp = CampaignProblem(layout, Campaign(str(path), [block], {}), "reduced")
    res = fit_campaign(camp)
    assert res.converged and camp.variable_names == csv.variable_layout.names
    x = np.array([res.z[camp.names.index(n)] for n in csv.variable_layout.names])
    assert np.array_equal(camp.column_scales, csv.column_scales)
    assert res.uncertainty.condition_number == pytest.approx(parameter_uncertainty(csv, x).condition_number, rel=1e-8)
