"""What replaced a heavy import on the command's path gives what the import gave: the chi-square
quantile, the model-error root (bisection vs scipy's brentq), XML attribute quoting, the
structural rank on spread poses vs random ones, and rotation vectors / quaternions (numpy vs
scipy's Rotation)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
import scipy.stats
from xml.sax.saxutils import quoteattr

from optcal.analysis.numeric import identifiability, structural_identifiability
from optcal.data.urdf_patch import quoted_attribute
from optcal.kinematics.sampling import spread_poses
from optcal.model import ParameterLayout, load_robot
from optcal.problem import model_error
from optcal.problem.prediction import CHI2_3_95
from tests.conftest import ROBOTS


def test_the_chi_square_quantile_is_scipys():
    assert CHI2_3_95 == float(scipy.stats.chi2.ppf(0.95, 3))


@pytest.mark.parametrize("shift", [0.3, 2.0, 7.5])
def test_the_bisection_root_is_brentqs_within_its_tolerance(shift):
    f = lambda t: 3.0 / (1.0 + np.exp(t - shift)) - 1.0  # noqa: E731 - decreasing, root at shift + ln 2
    ours = model_error._decreasing_root(f, -60.0, 10.0)
    assert abs(ours - scipy.optimize.brentq(f, -60.0, 10.0, xtol=1e-6)) < 2e-6
    assert abs(ours - (shift + np.log(2.0))) < 1e-6
    assert model_error._decreasing_root(lambda t: 1.0, 0.0, 1.0) == 1.0  # no root: the upper end


@pytest.mark.parametrize("text", ["tool0", "a&b<c>d", "tab\there\nline", "it's"])
def test_quoted_attribute_is_quoteattr(text):
    assert quoted_attribute(text) == quoteattr(text)


@pytest.mark.parametrize("robot", ["zhang2022_6r.yaml", "fanuc_lrmate200id.yaml", "kuka_lwr4.yaml"])
def test_spread_poses_give_the_rank_of_random_ones(robot):
    r = load_robot(ROBOTS / robot)
    Q = spread_poses(r, 200)
    lim = r.joint_limits()
    assert Q.shape == (200, r.n_joints) and np.all((Q >= lim[:, 0]) & (Q <= lim[:, 1]))
    assert len(np.unique(Q, axis=0)) == 200
    layout = ParameterLayout.for_robot(r, base=True, tool=True)
    for measure in ("position", "pose"):
        s = structural_identifiability(layout, measure)
        assert s.rank == identifiability(layout, measure).rank and s.kept == identifiability(layout, measure).kept


def test_rotation_vectors_and_quaternions_match_scipy():
    from scipy.spatial.transform import Rotation

    from optcal.transforms import quaternion_to_matrix, rotvec_to_matrix

    rng = np.random.default_rng(4)
    v = np.vstack([rng.normal(size=(50, 3)), [[0.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [0.0, 0.0, np.pi]]])
    v[:50] *= rng.uniform(0.0, np.pi, 50)[:, None] / np.linalg.norm(v[:50], axis=1)[:, None]
    assert np.allclose(rotvec_to_matrix(v), Rotation.from_rotvec(v).as_matrix(), rtol=0, atol=1e-14)
    wxyz = rng.normal(size=(50, 4))
    R = Rotation.from_quat(wxyz[:, [1, 2, 3, 0]]).as_matrix()  # scipy: (x, y, z, w)
    assert np.allclose(quaternion_to_matrix(wxyz), R, rtol=0, atol=1e-14)


def test_reading_pose_data_loads_no_scipy(tmp_path):
    """A measurement CSV with rotation vectors or quaternions is read without scipy (0.6 s of imports
    on a command that does not otherwise need it: ``identify`` with ``--measure position``)."""
    import subprocess
    import sys

    rot = tmp_path / "rot.csv"
    rot.write_text("q1,q2,q3,x,y,z,rx,ry,rz\n0,0,0,1,2,3,0.1,0.2,0.3\n")
    quat = tmp_path / "quat.csv"
    quat.write_text("q1,q2,q3,x,y,z,qw,qx,qy,qz\n0,0,0,1,2,3,1,0,0,0\n")
    code = ("import sys; from optcal.model import load_robot; from optcal.data.csv_io import read_measurements_csv;"
            f"r = load_robot({str(ROBOTS / 'planar_3r.yaml')!r});"
            f"ms = [read_measurements_csv(p, r) for p in ({str(rot)!r}, {str(quat)!r})];"
            "assert all(m.rotations is not None for m in ms);"
            "print(sorted(m for m in sys.modules if m.startswith('scipy')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
