"""Campaign reading: missing readings keep the rest of their row, column mappings, weights."""
from __future__ import annotations

import math

import numpy as np
import pytest

from optcal.errors import OptcalError
from optcal.measures.campaign import is_campaign_path, load_campaign

HEADER = "q1,q2,q3,q4,q5,q6"
ROWS = ["10,20,-30,40,-50,60", "-10,-20,30,-40,50,-60", "5,15,-25,35,-45,55"]


def write(folder, name, text):
    (folder / name).write_text(text)
    return folder / name


def test_missing_coordinate_keeps_the_other_two(tmp_path, paper_robot):
    write(tmp_path, "p.csv", f"{HEADER},x,y,z\n{ROWS[0]},1,2,3\n{ROWS[1]},4,,6\n{ROWS[2]},7,8,9\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: position, file: p.csv, missing: allowed, sigma: 0.5}\n")
    b = load_campaign(c, paper_robot).blocks[0]
    assert b.weights.shape == (3, 3)
    assert np.array_equal(b.weights == 0, [[False] * 3, [False, True, False], [False] * 3])
    assert np.allclose(b.weights[b.weights > 0], 2.0)          # 1 / sigma
    assert b.Y[1, 0] == 4 and b.Y[1, 2] == 6                   # the row keeps x and z
    assert np.allclose(b.Q[0], np.radians([10, 20, -30, 40, -50, 60]))  # robot file in degrees


def test_markers_missing_in_any_row(tmp_path, paper_robot):
    write(tmp_path, "m.csv", f"{HEADER},x_a,y_a,z_a,x_b,y_b,z_b\n{ROWS[0]},1,2,3,,,\n{ROWS[1]},,,,4,5,6\n"
                             f"{ROWS[2]},1,2,3,4,5,\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: markers, file: m.csv, markers: [a, b], missing: allowed}\n")
    camp = load_campaign(c, paper_robot)
    w = camp.blocks[0].weights > 0
    assert w.sum() == 3 + 3 + 5 and list(camp.entities) == [("marker", "a"), ("marker", "b")]
    assert w[2].tolist() == [True] * 5 + [False]


def test_pose_orientation_missing_drops_only_the_rotation_rows(tmp_path, paper_robot):
    write(tmp_path, "p.csv", f"{HEADER},x,y,z,rx,ry,rz\n{ROWS[0]},1,2,3,0.1,0.2,0.3\n{ROWS[1]},1,2,3,,,\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: pose, file: p.csv, missing: allowed}\n")
    w = load_campaign(c, paper_robot).blocks[0].weights
    L = paper_robot.characteristic_length()
    assert np.allclose(w[0], [1, 1, 1, L, L, L]) and np.allclose(w[1], [1, 1, 1, 0, 0, 0])


def test_mapping_reads_other_columns_and_units(tmp_path, paper_robot):
    write(tmp_path, "p.csv", "a,b,c,d,e,f,px,py,pz\n" + "\n".join(
        ",".join(str(math.radians(float(v))) for v in r.split(",")) + ",0.001,0.002,0.003" for r in ROWS) + "\n")
    write(tmp_path, "map.yaml", "joints: [a, b, c, d, e, f]\nposition: [px, py, pz]\nlength_unit: m\njoint_unit: rad\n")
    write(tmp_path, "q.csv", f"{HEADER},x,y,z\n" + "\n".join(f"{r},1,2,3" for r in ROWS) + "\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: position, file: p.csv, mapping: map.yaml}\n"
                                  "  - {type: position, file: q.csv}\n")
    assert is_campaign_path(c)
    a, b = load_campaign(c, paper_robot).blocks
    assert np.allclose(a.Q, b.Q) and np.allclose(a.Y, b.Y)


def test_known_plane_and_distance_units(tmp_path, paper_robot):
    write(tmp_path, "t.csv", f"{HEADER}\n" + "\n".join(ROWS) + "\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: pivot, file: t.csv, point: s0}\n"
                                  "  - {type: pivot, file: t.csv, point: s1}\n"
                                  "  - {type: distance, between: [s0, s1], length: 0.05, unit: m, sigma: 0.0001}\n"
                                  "  - {type: plane, file: t.csv, known: {normal: [2, 0, 0], offset: 300}}\n"
                                  "  - {type: plane, file: t.csv, known: {normal: [1, 1, 0], offset: 2}}\n")
    camp = load_campaign(c, paper_robot)
    d, plane, diagonal = camp.blocks[2], camp.blocks[3], camp.blocks[4]
    assert d.Y[0, 0] == pytest.approx(50.0) and d.weights[0, 0] == pytest.approx(10.0)   # robot in mm
    assert np.allclose(plane.Y[0], [1, 0, 0, 150])   # 2 x = 300: the plane x = 150 (n and d over |n|)
    assert np.allclose(diagonal.Y[0], [2 ** -0.5, 2 ** -0.5, 0, 2 ** 0.5])   # x + y = 2
    assert d.sigma == pytest.approx(0.1) and camp.blocks[0].sigma == pytest.approx(0.1)  # smallest stated


def test_block_errors_name_campaign_block_and_field(tmp_path, paper_robot):
    write(tmp_path, "t.csv", f"{HEADER}\n" + "\n".join(ROWS) + "\n")
    c = write(tmp_path, "c.yaml", "blocks:\n  - {type: plane, file: t.csv}\n")
    with pytest.raises(OptcalError, match=r"campaign file '.*c\.yaml', block 1 \(plane\), field 'plane'"):
        load_campaign(c, paper_robot)


def test_pivot_start_finds_the_tool_point(paper_robot, tmp_path):
    """With --tool, the start is the classical pivot calibration (linear least squares of the
    tool point and the centres): exact on noise-free pivots of a robot whose only error is a
    5 mm tool offset."""
    from optcal.measures.problem import CampaignProblem
    from optcal.measures.simulate import simulate_campaign
    from optcal.model.layout import ParameterLayout

    layout = ParameterLayout.for_robot(paper_robot, tool=True)
    dp = np.zeros(layout.n)
    dp[layout.index("tool_x")], dp[layout.index("tool_z")] = 5.0, -3.0
    path, truth = simulate_campaign(layout, dp, [{"type": "pivot", "point": "s0", "rows": 6},
                                                 {"type": "pivot", "point": "s1", "rows": 6}], tmp_path, seed=5)
    problem = CampaignProblem(layout, load_campaign(path, paper_robot))
    z = problem.z_start
    assert z[layout.index("tool_x")] == pytest.approx(5.0, abs=1e-6)
    assert z[layout.index("tool_z")] == pytest.approx(-3.0, abs=1e-6)
    c = problem.entity_columns[("point", "s1")]
    assert np.allclose(z[c], [truth[f"point_s1_{a}"] for a in "xyz"], atol=1e-6)
