"""Fixed-size pose blocks and the blockwise reduction, checked against whole-array evaluation.

* block evaluation equals one map over all poses (CasADi VM, generated C, numpy closed form) for
  pose counts around the block sizes, and new pose counts build no new maps;
* the compressed pair ``[c; rho]``, ``[R; 0]`` has the norm, normal equations, gradient and
  least-squares step of the full ``(r, J)``, on both paths (normal equations and QR), with
  weights, covariances, robust weights, regularization and the rank-deficient ``full``;
* a large problem is solved without ever forming its Jacobian.
"""
from __future__ import annotations

import numpy as np
import pytest

import optcal.problem.reduction as reduction
from optcal.data import MeasurementSet, simulate_measurements
from optcal.kinematics import blockmap, kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot
from optcal.problem import CalibrationProblem, Formulation
from optcal.problem.backends import pose_residual_function
from optcal.solvers import get_solver


from ..conftest import ROBOTS

ROBOT = load_robot(ROBOTS / "zhang2022_6r.yaml")


def _data(m, layout, rotations=False, seed=0):
    Q = uniform_poses(ROBOT, m, seed)
    dp = np.random.default_rng(seed).normal(0, 1e-3, layout.n)
    ms = simulate_measurements(layout, Q, dp, rotations=rotations)
    pos = ms.positions + np.random.default_rng(seed + 1).normal(0, 0.01, ms.positions.shape)
    return MeasurementSet(ms.q, pos, ms.rotations, source="sim")


@pytest.mark.parametrize("m", [1, 63, 64, 65, 300, 1023, 1025, 1100])
@pytest.mark.parametrize("engine", ["vm", "c"])
def test_blocks_equal_one_map_over_all_poses(m, engine):
    layout = ParameterLayout.for_robot(ROBOT, base=True, tool=True)
    kin = kinematics_for(layout)
    Q = uniform_poses(ROBOT, m, 3)
    p = layout.expand(np.random.default_rng(1).normal(0, 1e-3, layout.n))
    whole = kin.call(kin._mapped(kin.jac_function, m), Q, p)[0]
    call = blockmap.BlockCall(kin.jac_function, shared=(1,), engine=engine)
    (blocks,) = call(m, Q, p)
    np.testing.assert_allclose(blocks, whole, rtol=1e-12, atol=1e-9)
    if engine == "vm":
        assert np.array_equal(blocks, whole)  # the same VM algorithm: bit for bit


def test_new_pose_counts_build_no_new_maps():
    layout = ParameterLayout.for_robot(ROBOT)
    kin = kinematics_for(layout)
    p = layout.nominal_kinematic
    kin.positions(uniform_poses(ROBOT, 70, 0), p)
    kin.positions(uniform_poses(ROBOT, 2400, 0), p)  # every block size
    before = blockmap.cache_size()
    for m in (5, 77, 130, 1500, 3333):
        kin.positions(uniform_poses(ROBOT, m, 0), p)
    assert blockmap.cache_size() == before <= blockmap.CACHE_SIZE
    assert {b for _, _, b in blockmap.plan(3333)} == set(blockmap.BLOCK_SIZES)


@pytest.mark.parametrize("m", [60, 1100, 20_000])  # one block, own buffers, shared buffers per size
def test_bound_blocks_rebound_on_new_data_give_that_data(m):
    """A BoundBlocks reuses the buffers of a dropped one of as many poses: its outputs are those of
    its own data (equal to a fresh unbound evaluation), never of the data the buffers served before."""
    layout = ParameterLayout.for_robot(ROBOT)
    fun = pose_residual_function(ROBOT, False, False, "position", tuple(range(len(layout.nominal_kinematic))))
    call = blockmap.BlockCall(fun, shared=(0,), engine="vm")
    x = np.random.default_rng(2).normal(0, 1e-3, len(layout.nominal_kinematic))
    old = call.bind(m, {1: uniform_poses(ROBOT, m, 1), 2: np.zeros((m, 3))})
    old({0: x})
    del old  # its buffers go to the call's idle set
    parts = call.idle_bound(m)
    assert parts is not None
    call.keep_bound(m, parts)
    Q, Y = uniform_poses(ROBOT, m, 7), np.random.default_rng(3).normal(0, 1.0, (m, 3))
    reused = call.bind(m, {1: Q, 2: Y})
    assert call.idle_bound(m) is None  # the new binding took them
    got = reused({0: x})
    want = call(m, x, Q, Y)
    assert len(got) == len(want) and all(np.array_equal(g, w) for g, w in zip(got, want))


@pytest.mark.parametrize("backend", ["casadi", "casadi-c", "numpy"])
@pytest.mark.parametrize("measure", ["position", "pose"])
def test_back_ends_agree_across_blocks(backend, measure):
    layout = ParameterLayout.for_robot(ROBOT, tool=True)
    data = _data(1100, layout, rotations=measure == "pose")
    ref = CalibrationProblem(layout, data, measure, "full", backend="casadi")
    pb = ref.with_backend(backend)
    x = np.random.default_rng(5).normal(0, 1e-3, pb.n_x)
    r0, J0 = ref.residual_and_jacobian(x)
    r1, J1 = pb.residual_and_jacobian(x)
    np.testing.assert_allclose(r1, r0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(J1, J0, rtol=1e-9, atol=1e-9)
    blocks = list(pb.data_blocks(x))
    assert blocks[-1][1] == 1100 and (backend == "numpy" or blocks[0][:2] == (0, 1024))
    np.testing.assert_allclose(np.concatenate([b[2] for b in blocks]), r1[: pb.n_data], rtol=0, atol=0)


def _check_compressed(problem, x, rw=None):
    r, J = problem.residual_and_jacobian(x, rw)
    rc, Jc = problem.reduced_residual_and_jacobian(x, rw)
    assert len(rc) == problem.n_x + 1 + (problem.n_x if problem.lam > 0 else 0)
    assert float(rc @ rc) == pytest.approx(float(r @ r), rel=1e-12)
    scale = np.abs(J.T @ J).max()
    np.testing.assert_allclose(Jc.T @ Jc, J.T @ J, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(Jc.T @ rc, J.T @ r, rtol=0, atol=1e-8 * np.abs(J.T @ r).max() + 1e-12)
    step = np.linalg.lstsq(J, -r, rcond=1e-10)[0]
    step_c = np.linalg.lstsq(Jc, -rc, rcond=1e-10)[0]
    np.testing.assert_allclose(step_c, step, rtol=1e-6, atol=1e-9 * max(1.0, np.abs(step).max()))


@pytest.mark.parametrize("path", ["gram", "qr"])
@pytest.mark.parametrize("case", ["reduced", "weights", "covariances", "robust", "regularized", "full", "pose"])
def test_compressed_pair_matches_the_full_rows(path, case, monkeypatch):
    if path == "qr":
        monkeypatch.setattr(reduction, "GRAM_RCOND", np.inf)
    layout = ParameterLayout.for_robot(ROBOT)
    measure = "pose" if case == "pose" else "position"
    data = _data(1500, layout, rotations=measure == "pose")
    rng = np.random.default_rng(9)
    if case == "weights":
        data = MeasurementSet(data.q, data.positions, weights=rng.uniform(0.5, 2.0, data.n_poses), source="w")
    if case == "covariances":
        A = rng.normal(0, 0.1, (data.n_poses, 3, 3))
        cov = A @ A.transpose(0, 2, 1) + 0.01 * np.eye(3)
        data = MeasurementSet(data.q, data.positions, covariances=cov, source="c")
    kind = {"regularized": Formulation("regularized", lam=1e-3), "full": "full"}.get(case, "reduced")
    problem = CalibrationProblem(layout, data, measure, kind)
    x = rng.normal(0, 1e-3, problem.n_x)
    _check_compressed(problem, x, rng.uniform(0.1, 1.0, data.n_poses) if case == "robust" else None)


def test_rank_deficient_full_takes_the_qr_path(monkeypatch):
    layout = ParameterLayout.for_robot(ROBOT)
    problem = CalibrationProblem(layout, _data(200, layout), "position", "full")
    used = []
    real = reduction.BlockQR

    class Spy(real):
        def add(self, block):
            used.append(block.shape)
            super().add(block)

    monkeypatch.setattr(reduction, "BlockQR", Spy)
    reduction.reduce(problem, problem.x0)
    assert used  # J^T J of full is singular: the QR factor decides the rank
    used.clear()
    reduction.reduce(CalibrationProblem(layout, _data(200, layout), "position", "reduced"),
                     np.zeros(problem.analysis.rank))
    assert not used


def test_large_problem_is_solved_without_forming_its_jacobian(monkeypatch):
    layout = ParameterLayout.for_robot(ROBOT)
    data = _data(20_000, layout)
    problem = CalibrationProblem(layout, data, "position", "reduced")

    def refuse(*a, **k):
        raise AssertionError("the whole Jacobian was formed")

    for name in ("residual_and_jacobian", "data_residual_and_jacobian"):
        monkeypatch.setattr(CalibrationProblem, name, refuse)
    res = get_solver("gauss-newton").solve(problem)
    assert res.converged and res.residual.n == 20_000
    assert res.residual.rms == pytest.approx(0.01 * np.sqrt(3), rel=0.05)  # the simulated noise
    assert len(res.std) == problem.analysis.rank


def test_pose_function_is_built_once_per_structure():
    layout = ParameterLayout.for_robot(ROBOT)
    cols = tuple(layout.columns)
    assert pose_residual_function(ROBOT, False, False, "position", cols) is \
        pose_residual_function(ROBOT, False, False, "position", cols)


@pytest.mark.parametrize("measure", ["position", "pose"])
def test_blockwise_variance_components_match_the_dense_hat_matrix(measure):
    from optcal.problem.variance_components import group_variances

    layout = ParameterLayout.for_robot(ROBOT, tool=True)
    data = _data(700, layout, rotations=measure == "pose")  # 2 blocks of 256, 3 of 64, the last short
    if measure == "pose":  # rotation noise, so that both groups have residuals
        from scipy.spatial.transform import Rotation

        noise = Rotation.from_rotvec(np.random.default_rng(4).normal(0, 1e-4, (700, 3))).as_matrix()
        data = MeasurementSet(data.q, data.positions, data.rotations @ noise, source="sim")
    problem = CalibrationProblem(layout, data, measure, "reduced", backend="casadi")
    x = get_solver("gauss-newton").solve(problem).x
    r, J = problem.data_residual_and_jacobian(x)
    Qa, _ = np.linalg.qr(J[:, problem.kept_variable_indices])
    red = (1.0 - np.sum(Qa * Qa, axis=1)).reshape(problem.n_poses, -1)
    v2 = (r * r).reshape(problem.n_poses, -1)
    s_p2, s_r2, R_p, R_r = group_variances(problem, x)
    assert R_p == pytest.approx(red[:, :3].sum(), rel=1e-9)
    assert s_p2 == pytest.approx(v2[:, :3].sum() / red[:, :3].sum(), rel=1e-9)
    if measure == "pose":
        assert R_r == pytest.approx(red[:, 3:].sum(), rel=1e-9)
        assert s_r2 == pytest.approx(v2[:, 3:].sum() / red[:, 3:].sum(), rel=1e-9)
    else:
        assert s_r2 is None and R_r is None


def test_auto_back_end_is_the_fastest_available(monkeypatch):
    import dataclasses

    from optcal.kinematics import blockmap as bm
    from optcal.problem import backends

    monkeypatch.setattr(backends, "default_engine", lambda: "c")
    assert backends.resolve_backend("auto", ROBOT) == "casadi-c"
    monkeypatch.setattr(backends, "default_engine", lambda: "vm")  # no working compiler
    assert backends.resolve_backend("auto", ROBOT) == "numpy"
    other = dataclasses.replace(ROBOT, convention="screw-axes")  # a convention without a closed form
    assert backends.resolve_backend("auto", other) == "casadi"
    assert backends.resolve_backend("numpy", ROBOT) == "numpy"
    layout = ParameterLayout.for_robot(ROBOT)
    assert CalibrationProblem(layout, _data(70, layout), "position").backend_name == "numpy"
    assert bm.default_engine() in bm.ENGINES
