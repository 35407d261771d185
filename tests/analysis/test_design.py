"""Pose selection: block determinant-lemma / Woodbury updates against direct linear algebra,
DETMAX monotonicity, exactness of the branch and bound, selected sets against random ones,
determinism, candidate filters, the pose CSV round trip and validation, and ``optcal design``."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.analysis.design import (candidate_poses, compare_pose_sets, design_poses, filter_poses, median_indices,
                                    random_baseline)
from optcal.analysis.design_search import (_ACriterion, _BoundedCriterion, _Criterion, _State, exchange, greedy_start,
                                           information, logdet_change, select_from_blocks)
from optcal.analysis.observability import INDEX_NAMES, observability_indices, reduced_layout, scaled_blocks
from optcal.cli import main
from optcal.data.poses_csv import format_poses_csv, read_poses_csv, write_poses_csv
from optcal.errors import DataError, ProblemError
from optcal.kinematics.sampling import uniform_poses
from optcal.kinematics.vectorized import fk
from optcal.model import ParameterLayout, load_robot

from ..conftest import ROBOTS

PAPER = str(ROBOTS / "zhang2022_6r.yaml")


@pytest.fixture(scope="module")
def layout(paper_robot):
    return ParameterLayout.for_robot(paper_robot)


@pytest.fixture(scope="module")
def paper_blocks(paper_robot, layout):
    red = reduced_layout(layout, "position")
    return scaled_blocks(red, uniform_poses(paper_robot, 400, seed=11), "position")


def _random_blocks(K, r, n, seed):
    return np.random.default_rng(seed).normal(size=(K, r, n))


# ---- block updates against direct linear algebra ---------------------------------------------
@pytest.mark.parametrize("r", [3, 6])
def test_logdet_change_matches_slogdet(r):
    blocks = _random_blocks(40, r, 7, seed=r)
    design = np.arange(10)
    M = information(blocks, design)
    M_inv = np.linalg.inv(M)
    base = np.linalg.slogdet(M)[1]
    add = logdet_change(M_inv, blocks, +1)
    want_add = [np.linalg.slogdet(M + A.T @ A)[1] - base for A in blocks]
    np.testing.assert_allclose(add, want_add, rtol=1e-10, atol=1e-10)
    rem = logdet_change(M_inv, blocks[design], -1)
    want_rem = []
    for A in blocks[design]:
        s, ld = np.linalg.slogdet(M - A.T @ A)
        want_rem.append(ld - base if s > 0 else -np.inf)
    np.testing.assert_allclose(rem, want_rem, rtol=1e-9, atol=1e-9)


def test_removal_that_makes_M_singular_is_minus_inf():
    blocks = np.zeros((2, 3, 3))
    blocks[0] = np.eye(3)
    blocks[1] = 0.5 * np.eye(3)
    M_inv = np.linalg.inv(information(blocks, [0]))
    assert logdet_change(M_inv, blocks[:1], -1)[0] == -np.inf


def test_woodbury_update_matches_inverse():
    blocks = _random_blocks(20, 3, 6, seed=1)
    st = _State.exact(blocks, range(8))
    st.update(blocks[12], +1)
    st.update(blocks[3], -1)
    M = information(blocks, [0, 1, 2, 4, 5, 6, 7, 12])
    np.testing.assert_allclose(st.M, M, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(st.M_inv, np.linalg.inv(M), rtol=1e-9, atol=1e-12)
    assert _State.exact(blocks, [0]) is None  # 3 rows < 6 columns: singular


@pytest.mark.parametrize("sign", [+1, -1])
def test_trace_update_matches_inverse(sign):
    blocks = _random_blocks(30, 3, 5, seed=4)
    st = _State.exact(blocks, range(12))
    crit = _ACriterion("O5", 36)
    cand = blocks[:12] if sign < 0 else blocks[12:]
    got = crit.after(st, cand, sign)
    want = [1.0 / np.trace(np.linalg.inv(st.M + sign * A.T @ A)) for A in cand]
    np.testing.assert_allclose(got, want, rtol=1e-9)


@pytest.mark.parametrize("name", ["O2", "O3", "O4"])
@pytest.mark.parametrize("n_start", [10, 30])
def test_branch_and_bound_equals_full_scan(name, n_start, paper_blocks):
    st = _State.exact(paper_blocks, range(n_start))
    taken = np.zeros(len(paper_blocks), dtype=bool)
    taken[:n_start] = True
    m = 3 * (n_start + 1)
    c_bb, v_bb = _BoundedCriterion(name, m).best_add(st, paper_blocks, taken)
    c_full, v_full = _Criterion(name, m).best_add(st, paper_blocks, taken)
    assert c_bb == c_full and v_bb == pytest.approx(v_full, rel=1e-12)


# ---- DETMAX and exchange -------------------------------------------------------------------------
def test_detmax_never_decreases_O1(paper_blocks):
    rng = np.random.default_rng(2)
    start = rng.choice(len(paper_blocks), size=10, replace=False)
    design, traj = exchange(paper_blocks, start, "O1")
    assert len(traj) > 3  # a random start leaves room: several exchanges are recorded
    assert np.all(np.diff(traj) > 0)
    assert traj[0] == pytest.approx(observability_indices(paper_blocks[start].reshape(-1, 19)).O1)
    assert traj[-1] == pytest.approx(observability_indices(paper_blocks[design].reshape(-1, 19)).O1)
    assert len(set(design.tolist())) == 10


@pytest.mark.parametrize("name", ["O2", "O3", "O4", "O5"])
def test_exchange_never_decreases_its_index(name, paper_blocks):
    start = greedy_start(paper_blocks, 8)
    design, traj = exchange(paper_blocks, start, name)
    assert np.all(np.diff(traj) >= 0) and traj[-1] >= traj[0]
    assert traj[-1] == pytest.approx(observability_indices(paper_blocks[design].reshape(-1, 19)).value(name))


def test_greedy_start_is_the_sequential_D_optimum():
    blocks = _random_blocks(25, 3, 4, seed=9)
    order = greedy_start(blocks, 3)
    # the first pick maximises det(delta I + A^T A): the largest product of its singular values
    first = [np.prod(np.linalg.svd(A, compute_uv=False)) for A in blocks]
    assert order[0] == int(np.argmax(first)) and len(set(order.tolist())) == 3


@pytest.mark.parametrize("name", INDEX_NAMES)
def test_selected_beats_median_random(name, paper_robot, layout):
    sel = design_poses(layout, 8, index=name, candidates=300, seed=3)
    rand = random_baseline(sel, 15, seed=0)
    assert sel.value > median_indices(rand)[name]
    assert sel.method == ("detmax" if name == "O1" else "exchange")
    assert sel.Q.shape == (8, 6) and np.array_equal(sel.Q, sel.candidates[sel.indices])


def test_pose_measure_selection(layout):
    sel = design_poses(layout, 5, index="O1", measure="pose", candidates=200, seed=1)
    assert sel.layout.n == 23 and sel.observability.m == 30
    assert sel.value > median_indices(random_baseline(sel, 15, seed=1))["O1"]


def test_deterministic_for_a_seed(layout):
    a = design_poses(layout, 8, index="O1", candidates=300, seed=7, start="random")
    b = design_poses(layout, 8, index="O1", candidates=300, seed=7, start="random")
    c = design_poses(layout, 8, index="O1", candidates=300, seed=8, start="random")
    assert np.array_equal(a.indices, b.indices) and np.array_equal(a.Q, b.Q)
    assert np.array_equal(a.trajectory, b.trajectory)
    assert not np.array_equal(a.Q, c.Q)


def test_methods_greedy_and_random(paper_blocks):
    d_g, t_g, m_g = select_from_blocks(paper_blocks, 8, "O1", method="greedy")
    d_r, t_r, m_r = select_from_blocks(paper_blocks, 8, "O1", method="random", seed=0)
    d_x, t_x, m_x = select_from_blocks(paper_blocks, 8, "O1")
    assert (m_g, m_r, m_x) == ("greedy", "random", "detmax")
    assert len(t_g) == len(t_r) == 1
    assert t_x[0] == pytest.approx(t_g[0]) and t_x[-1] >= t_g[0] > t_r[0]
    with pytest.raises(ProblemError, match=r"^pose design, field 'method': expected one of auto, greedy, random, "
                                           r"got 'annealing'$"):
        select_from_blocks(paper_blocks, 8, "O1", method="annealing")
    with pytest.raises(ProblemError, match=r"^pose design, field 'count': expected an integer from 1 to \d+, got 0$"):
        select_from_blocks(paper_blocks, 0, "O1")


def test_count_checks(layout):
    with pytest.raises(ProblemError, match=r"^pose design, field 'count': expected an integer, got 2.5$"):
        design_poses(layout, 2.5, candidates=30)
    with pytest.raises(ProblemError, match=r"^pose design, field 'candidates': expected an integer >= 1, got 0$"):
        design_poses(layout, 8, candidates=0)
    with pytest.raises(ProblemError) as exc:
        design_poses(layout, 40, candidates=30)
    assert str(exc.value) == ("pose design, field 'count': 40 poses asked for but only 30 candidates "
                              "(raise the number of candidates)")
    with pytest.raises(ProblemError) as exc:
        design_poses(layout, 6, candidates=100)
    assert str(exc.value) == ("pose design, field 'count': too small for the rank: 6 poses x 3 position "
                              "rows = 18 equations < 19 identifiable parameters (use at least 7 poses)")
    with pytest.raises(ProblemError, match=r"^observability index: expected one of O1, O2, O3, O4, O5, got "):
        design_poses(layout, 8, index="O9", candidates=100)
    with pytest.raises(ProblemError, match=r"^pose design, field .count.: expected an integer, got 7.5$"):
        design_poses(layout, 7.5, candidates=100)


def test_degenerate_candidates_are_refused(paper_robot, layout):
    Q = np.repeat(uniform_poses(paper_robot, 1, seed=0), 20, axis=0)  # one pose twenty times
    with pytest.raises(ProblemError, match="do not determine the 19 identifiable parameters"):
        design_poses(layout, 10, candidates=Q)


def test_candidates_outside_the_limits_are_refused(paper_robot, layout):
    Q = uniform_poses(paper_robot, 20, seed=0)
    Q[4, 2] = 2.0  # q3 limit is 60 deg = 1.047 rad
    with pytest.raises(ProblemError, match=r"field 'candidates', row 5, joint 3: 2.0 "):
        design_poses(layout, 10, candidates=Q)


def test_compare_pose_sets(layout):
    out = compare_pose_sets(layout, "position", counts=(8, 12), n_candidates=300, index="O3", seed=0,
                            n_random=10)
    assert out["counts"] == [8, 12] and len(out["parameters"]) == 19
    for k in INDEX_NAMES + ("condition_number",):
        assert len(out["selected"][k]) == len(out["random_median"][k]) == 2
    assert all(s > r for s, r in zip(out["selected"]["O3"], out["random_median"]["O3"]))
    assert [q.shape for q in out["selected_poses"]] == [(8, 6), (12, 6)]
    assert all(0.5 < f <= 1.0 for f in out["random_fraction_beaten"])


# ---- candidates and filters ----------------------------------------------------------------------
def test_filters(paper_robot):
    Q = uniform_poses(paper_robot, 500, seed=0)
    lim = paper_robot.joint_limits()
    span = lim[:, 1] - lim[:, 0]
    m = filter_poses(paper_robot, Q, margin=0.1)
    inside = np.all((Q >= lim[:, 0] + 0.1 * span) & (Q <= lim[:, 1] - 0.1 * span), axis=1)
    assert np.array_equal(m, inside) and 0 < m.sum() < 500
    p = fk(paper_robot, Q, ParameterLayout.for_robot(paper_robot).nominal_kinematic)[:, :3, 3]
    dist = np.linalg.norm(p, axis=1)
    r = filter_poses(paper_robot, Q, reach=(800.0, 1400.0))
    assert np.array_equal(r, (dist >= 800) & (dist <= 1400)) and 0 < r.sum() < 500
    box = ([0.0, -2000.0, 0.0], [2000.0, 2000.0, 2000.0])
    b = filter_poses(paper_robot, Q, box=box)
    assert np.array_equal(b, np.all((p >= box[0]) & (p <= box[1]), axis=1)) and 0 < b.sum() < 500
    assert not np.array_equal(b, p[:, 0] >= 0)  # the z bound cuts too
    C = candidate_poses(paper_robot, 50, seed=1, margin=0.1, reach=(800.0, 1400.0), box=box)
    assert C.shape == (50, 6) and filter_poses(paper_robot, C, margin=0.1, reach=(800.0, 1400.0), box=box).all()
    with pytest.raises(ProblemError, match="field 'candidates': the reach/box filters accepted 0"):
        candidate_poses(paper_robot, 10, seed=0, reach=(1e6, 2e6), max_batches=3)
    with pytest.raises(ProblemError, match="field 'reach'"):
        filter_poses(paper_robot, Q, reach=(5.0, 1.0))


# ---- pose CSV ------------------------------------------------------------------------------------
@pytest.mark.parametrize("robot_file", ["zhang2022_6r.yaml", "ur5.yaml", "stanford_arm.yaml"])
def test_pose_csv_round_trip(tmp_path, robot_file):
    robot = load_robot(ROBOTS / robot_file)
    Q = uniform_poses(robot, 20, seed=3)
    Q[0] = robot.joint_limits()[:, 1]  # exactly on the upper limits
    path = tmp_path / "poses.csv"
    write_poses_csv(path, robot, Q)
    assert path.read_text().splitlines()[0] == ",".join(f"q{i}" for i in range(1, robot.n_joints + 1))
    np.testing.assert_allclose(read_poses_csv(path, robot), Q, rtol=1e-15, atol=1e-15)


def test_pose_csv_values_are_in_robot_units(paper_robot):
    text = format_poses_csv(paper_robot, np.array([[np.pi / 2, 0, 0, 0, 0, -np.pi / 4]]))
    assert text.splitlines()[1].split(",")[0] in ("90", "90.000000000000000")
    assert float(text.splitlines()[1].split(",")[5]) == pytest.approx(-45.0)


@pytest.mark.parametrize("body, message", [
    ("", "pose file '{p}', row 0: missing header row (expected columns q1, q2, q3, q4, q5, q6)"),
    ("q1,q2,q3,q4,q5\n0,0,0,0,0\n",
     "pose file '{p}', column 'q6': missing column (the robot has 6 joints; the header has 5 columns)"),
    ("q1,q2,q3,q4,q5,q6\n", "pose file '{p}': no data rows"),
    ("q1,q2,q3,q3,q4,q5,q6\n0,0,0,0,0,0,0\n", "pose file '{p}', column 'q3': duplicate column in the header"),
    ("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n0,0,0,0,0\n",
     "pose file '{p}', row 2: 5 fields, the header has 6"),
    ("q1,q2,q3,q4,q5,q6\n0,0,,0,0,0\n", "pose file '{p}', row 1, column 'q3': expected a finite number, got ''"),
    ("q1,q2,q3,q4,q5,q6\n0,0,0,inf,0,0\n", "pose file '{p}', row 1, column 'q4': expected a finite number, got 'inf'"),
    ("q1,q2,q3,q4,q5,q6\n0,0,0,0,abc,0\n", "pose file '{p}', row 1, column 'q5': expected a finite number, got 'abc'"),
    ("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n0,0,61,0,0,0\n",
     "pose file '{p}', row 2, column 'q3': joint 3 value 61 deg is outside the limits [-60, 60] deg"),
])
def test_pose_csv_errors(tmp_path, paper_robot, body, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(DataError) as exc:
        read_poses_csv(path, paper_robot)
    assert str(exc.value) == message.format(p=path)


def test_pose_csv_extra_columns_and_blank_lines(tmp_path, paper_robot):
    path = tmp_path / "extra.csv"
    path.write_text("note,q6,q5,q4,q3,q2,q1\nA,6,5,4,3,2,1\n\nB,-6,-5,-4,-3,-2,-1\n")
    Q = read_poses_csv(path, paper_robot)
    np.testing.assert_allclose(np.degrees(Q), [[1, 2, 3, 4, 5, 6], [-1, -2, -3, -4, -5, -6]])


# ---- command line --------------------------------------------------------------------------------
def test_cli_writes_a_pose_file(tmp_path, capsys, paper_robot):
    out = tmp_path / "poses.csv"
    rc = main(["design", PAPER, "--count", "8", "--candidates", "300", "--index", "O1", "--seed", "2",
               "--margin", "0.05", "--json", "-o", str(out)])
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    Q = read_poses_csv(out, paper_robot)
    assert Q.shape == (8, 6)
    assert report["count"] == 8 and report["n_candidates"] == 300 and report["n_parameters"] == 19
    assert report["selected"]["O1"] > report["random"]["median"]["O1"] and report["improvement"] > 1
    assert report["trajectory"] == sorted(report["trajectory"])
    # the file's poses have the reported index
    obs = observability_indices(scaled_blocks(reduced_layout(ParameterLayout.for_robot(paper_robot)),
                                              Q).reshape(-1, 19))
    assert obs.O1 == pytest.approx(report["selected"]["O1"], rel=1e-12)
    # the written file is a valid candidate set for a second design
    rc = main(["design", PAPER, "--count", "7", "--poses", str(out), "--index", "O3", "--json"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["n_candidates"] == 8


@pytest.mark.parametrize("argv, message", [
    (["--count", "40", "--candidates", "30"],
     "pose design, field 'count': 40 poses asked for but only 30 candidates (raise the number of candidates)"),
    (["--count", "5", "--candidates", "100"],
     "pose design, field 'count': too small for the rank: 5 poses x 3 position rows = 15 equations "
     "< 19 identifiable parameters (use at least 7 poses)"),
    (["--count", "8", "--index", "O6"], "option --index: expected one of O1, O2, O3, O4, O5, got 'O6'"),
    (["--count", "eight"], "option --count: expected an integer, got 'eight'"),
    ([], "option --count: required (number of poses to select)"),
    (["--count", "8", "--measure", "orientation"], "option --measure: expected one of position, pose, got 'orientation'"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    rc = main(["design", PAPER, *argv, "-o", str(tmp_path / "never.csv")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.splitlines() == [f"optcal: error: {message}"]
    assert not (tmp_path / "never.csv").exists()


def test_cli_bad_pose_file(tmp_path, capsys):
    bad = tmp_path / "cand.csv"
    bad.write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n0,200,0,0,0,0\n")
    rc = main(["design", PAPER, "--count", "1", "--poses", str(bad)])
    assert rc == 2
    assert capsys.readouterr().err.splitlines() == [
        f"optcal: error: pose file '{bad}', row 2, column 'q2': joint 2 value 200 deg is outside the limits [-100, 110] deg"]
