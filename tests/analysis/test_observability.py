"""Observability indices: closed forms on small matrices, invariances, the eigenvalue route,
and the scaled reduced Jacobian of the paper robot (vectorized blocks vs CasADi AD)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from optcal.analysis.numeric import identifiability
from optcal.analysis.observability import (INDEX_NAMES, check_index_name, index_from_eigenvalues,
                                           indices_from_singular_values, observability_indices,
                                           pose_set_observability, reduced_layout, scaled_blocks)
from optcal.errors import ProblemError
from optcal.kinematics import kinematics_for, scaled_jacobian
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout


def _random_orthogonal(k, rng):
    q, r = np.linalg.qr(rng.normal(size=(k, k)))
    return q * np.sign(np.diag(r))


def test_diagonal_matrix_closed_form():
    # s = (4, 2, 1), m = 4 rows (one zero row): every index by hand
    J = np.zeros((4, 3))
    J[0, 0], J[1, 1], J[2, 2] = 4.0, 2.0, 1.0
    ind = observability_indices(J)
    assert ind.O1 == pytest.approx(8.0 ** (1 / 3) / 2.0)  # (4*2*1)^(1/3) / sqrt(4) = 1
    assert ind.O1 == pytest.approx(1.0)
    assert ind.O2 == pytest.approx(1 / 4)
    assert ind.O3 == pytest.approx(1.0)
    assert ind.O4 == pytest.approx(1 / 4)  # 1^2 / 4
    assert ind.O5 == pytest.approx(1 / (1 / 16 + 1 / 4 + 1))  # 16/21
    assert ind.condition_number == pytest.approx(4.0)
    assert ind.m == 4 and ind.n == 3
    np.testing.assert_allclose(ind.singular_values, [4, 2, 1])


def test_column_order_and_sign_do_not_matter():
    # a permuted, sign-flipped diagonal: s = (3, 0.5, 2) -> sorted (3, 2, 0.5), m = 3
    J = np.array([[0.0, 0.0, -3.0], [0.5, 0.0, 0.0], [0.0, 2.0, 0.0]])
    ind = observability_indices(J)
    assert ind.O1 == pytest.approx(3.0 ** (1 / 3) / math.sqrt(3))  # (3*2*0.5)^(1/3)/sqrt(3)
    assert ind.O2 == pytest.approx(0.5 / 3)
    assert ind.O3 == pytest.approx(0.5)
    assert ind.O4 == pytest.approx(0.25 / 3)
    assert ind.O5 == pytest.approx(1 / (1 / 9 + 1 / 4 + 4))
    assert ind.condition_number == pytest.approx(6.0)


def test_orthogonal_invariance_and_homogeneity():
    rng = np.random.default_rng(3)
    s = np.array([5.0, 3.0, 1.5, 0.2])
    J = _random_orthogonal(7, rng)[:, :4] @ np.diag(s) @ _random_orthogonal(4, rng).T
    ind = observability_indices(J)
    ref = indices_from_singular_values(s, 7)
    for k in INDEX_NAMES + ("condition_number",):
        assert ind.value(k) == pytest.approx(ref.value(k), rel=1e-12)
    # degrees of homogeneity in J: O1, O3, O4 -> 1; O2, cond -> 0; O5 -> 2
    c = 10.0
    big = observability_indices(c * J)
    assert big.O1 == pytest.approx(c * ind.O1)
    assert big.O3 == pytest.approx(c * ind.O3)
    assert big.O4 == pytest.approx(c * ind.O4)
    assert big.O2 == pytest.approx(ind.O2)
    assert big.O5 == pytest.approx(c * c * ind.O5)


def test_rank_deficient_is_zero():
    J = np.array([[1.0, 1.0], [2.0, 2.0], [0.0, 0.0]])
    ind = observability_indices(J)
    assert (ind.O1, ind.O2, ind.O3, ind.O4, ind.O5) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert ind.condition_number == math.inf


def test_o1_does_not_overflow():
    # 60 singular values of 1e10: the plain product overflows, the geometric mean does not
    ind = indices_from_singular_values(np.full(60, 1e10), 100)
    assert ind.O1 == pytest.approx(1e10 / 10)


def test_eigenvalue_route_matches_svd():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(3, 30, 5))  # a batch of three Jacobians
    lam = np.linalg.eigvalsh(np.einsum("bki,bkj->bij", J, J))
    for name in INDEX_NAMES:
        got = index_from_eigenvalues(name, lam, m=30)
        want = [observability_indices(Jb).value(name) for Jb in J]
        np.testing.assert_allclose(got, want, rtol=1e-10)
    assert index_from_eigenvalues("O3", [[0.0, 1.0]]) == 0.0
    assert index_from_eigenvalues("O3", [[1e-19, 1.0]]) == 0.0  # below rtol^2: rank deficient


def test_unknown_index_is_one_line():
    with pytest.raises(ProblemError) as exc:
        check_index_name("O7")
    assert str(exc.value) == ("observability index: expected one of O1, O2, O3, O4, O5, "
                              "condition_number, got 'O7'")


@pytest.mark.parametrize("measure", ["position", "pose"])
def test_blocks_match_casadi_scaled_jacobian(paper_robot, measure):
    layout = ParameterLayout.for_robot(paper_robot, base=True, tool=True)
    red = reduced_layout(layout, measure)
    Q = uniform_poses(paper_robot, 7, seed=5)
    blocks = scaled_blocks(red, Q, measure)
    rows = 3 if measure == "position" else 6
    assert blocks.shape == (7, rows, red.n)
    J = kinematics_for(red).identification_jacobian(Q, red, measure)
    np.testing.assert_allclose(blocks.reshape(-1, red.n), scaled_jacobian(J, red, measure),
                               rtol=1e-10, atol=1e-10)


def test_paper_robot_pose_set(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot)
    ident = identifiability(layout, "position")
    red = reduced_layout(layout, "position")
    assert red.names == ident.kept and red.n == ident.rank == 19  # paper: 5 of 24 redundant
    Q = uniform_poses(paper_robot, 30, seed=1)
    ind = pose_set_observability(layout, Q, "position")
    assert ind.m == 90 and ind.n == 19
    assert 0 < ind.O2 < 1 and ind.O4 < ind.O3 < ind.singular_values[0]
    # the full (redundant) set has zero observability
    full = pose_set_observability(layout, Q, "position", reduce=False)
    assert full.n == 24 and full.O1 == full.O3 == full.O5 == 0.0 and full.condition_number == math.inf


def test_too_few_poses(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot)
    with pytest.raises(ProblemError, match=r"6 poses x 3 position rows = 18 equations < 19"):
        pose_set_observability(layout, uniform_poses(paper_robot, 6, seed=0), "position")
