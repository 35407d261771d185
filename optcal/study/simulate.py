"""Simulated calibration data of one trial (paper Figure 6).

For trial ``k`` of a study:

1. seed: every random stream ``s`` (:data:`optcal.study.spec.STREAMS`) gets its own
   generator ``default_rng(SeedSequence(entropy=[seed_s, stream_id], spawn_key=(k,)))``, the
   ``k``-th child of the stream's seed sequence (equal to ``SeedSequence(...).spawn(K)[k]`` for
   any ``K > k``): a trial's numbers depend on its index only, never on the number of trials,
   workers or the order trials run in;
2. true errors ``dp_true`` ``(n,)`` (fixed table or drawn per parameter kind);
3. commanded calibration joints ``Q_cmd`` ``(M, N)`` (uniform within the limits, a pose file
   or a designed set);
4. the robot really reaches ``Q_act = Q_cmd + e_q`` (joint noise) and the instrument reads
   ``y = f(Q_act, p0 + dp_true) + e_y`` (measurement noise, per axis; for pose data the
   orientation is also perturbed by a small end-frame rotation);
5. identification sees the nominal model, ``Q_cmd`` and ``y`` only;
6. validation: fresh poses ``Q_val`` ``(V, N)``, compared noise-free with the true robot
   ``f(Q_val, p0 + dp_true)``.

With measured data (``calibration.measurements``) a trial is a random split: a held-out
fraction of the measurements validates, the rest calibrates.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..analysis.design import design_poses
from ..data import MeasurementSet
from ..data.simulation import measure_robot
from ..errors import ProblemError
from ..kinematics.sampling import uniform_poses
from ..kinematics import kinematics_for
from ..measurement_types.registry import rotation_rows
from ..transforms import rotation_angle
from .spec import STREAMS, PoseSource, StudySpec


@dataclass(frozen=True, eq=False)
class TrialData:
    """The data of one trial (internal units).

    Attributes
    ----------
    trial : int
    dp_true : ndarray, shape ``(n,)`` or None (measured data)
    calibration : MeasurementSet
        Commanded joints ``(M, N)`` and measured poses.
    validation : MeasurementSet
        Validation joints ``(V, N)`` and the true robot's poses there (noise free), or the
        held-out measurements.
    """

    trial: int
    dp_true: np.ndarray | None
    calibration: MeasurementSet
    validation: MeasurementSet


def trial_rng(spec: StudySpec, stream: str, trial: int) -> np.random.Generator:
    """The generator of ``stream`` for trial ``trial`` (see the module docstring)."""
    if stream not in STREAMS:
        raise KeyError(stream)
    return np.random.default_rng(np.random.SeedSequence(spec.stream_seed(stream), spawn_key=(int(trial),)))


def fixed_rng(spec: StudySpec, stream: str) -> np.random.Generator:
    """The generator of ``stream`` shared by all trials (poses with ``vary: false``)."""
    return np.random.default_rng(np.random.SeedSequence(spec.stream_seed(stream)))


def sample_poses(spec: StudySpec, source: PoseSource, rng: np.random.Generator, count: int | None = None,
                 stream: str = "calibration") -> np.ndarray:
    """Joint vectors ``(count, N)`` (internal units) from ``source``.

    ``uniform``: within the limits (minus ``margin``); ``csv``: the first ``count`` rows of the
    pose file; ``design``: :func:`optcal.analysis.design.design_poses` on ``candidates`` random
    candidates, seeded from ``rng``.
    """
    count = source.count if count is None else int(count)
    robot = spec.robot
    if source.sampler == "uniform":
        return uniform_poses(robot, count, rng, source.margin)
    if source.sampler == "csv":
        Q = np.asarray(source.poses, dtype=float)
        if count > len(Q):
            raise ProblemError(f"problem file '{spec.path}', field '{stream}.count': {count} poses asked "
                               f"for, the pose file has {len(Q)}")
        return Q[:count]
    return _designed(spec, source, count, int(rng.integers(0, 2**63 - 1)))


@lru_cache(maxsize=64)
def _designed_cached(layout, measure, count, index, candidates, seed, margin) -> np.ndarray:
    sel = design_poses(layout, count, index=index, measure=measure, candidates=candidates, seed=seed,
                       margin=margin)
    Q = np.array(sel.Q, dtype=float)
    Q.setflags(write=False)
    return Q


def _designed(spec, source, count, seed) -> np.ndarray:
    return _designed_cached(spec.layout, spec.measure, count, source.index, source.candidates, seed,
                            source.margin)


def _poses_for(spec: StudySpec, source: PoseSource, stream: str, trial: int, count=None) -> np.ndarray:
    rng = trial_rng(spec, stream, trial) if source.vary else fixed_rng(spec, stream)
    return np.array(sample_poses(spec, source, rng, count, stream), dtype=float)


def calibration_joints(spec: StudySpec, trial: int, case=None) -> np.ndarray:
    """The commanded calibration joints ``(M, N)`` of trial ``trial`` (those of
    :func:`simulate_trial`'s calibration set), without simulating its measurements."""
    if spec.measured is not None:
        return _split_trial(spec, trial).calibration.q
    count = None if case is None else case.calibration_poses
    return _poses_for(spec, spec.calibration, "calibration", trial, count)


def simulate_trial(spec: StudySpec, trial: int, case=None) -> TrialData:
    """The data of trial ``trial`` (see the module docstring).

    Parameters
    ----------
    spec : StudySpec
    trial : int
        0-based trial index.
    case : Case, optional
        Sweep point (noise scale, calibration pose count); default the study's own settings.
    """
    if spec.measured is not None:
        return _split_trial(spec, trial)
    layout = spec.layout
    dp_true = spec.true_errors.draw(trial_rng(spec, "true_errors", trial))
    p_true = layout.expand(dp_true)
    noise = spec.noise if case is None or case.noise_scale == 1.0 else spec.noise.scaled(case.noise_scale)
    Q_cal = calibration_joints(spec, trial, case)
    cal = measure_robot(spec.robot, p_true, Q_cal, rotations=rotation_rows(spec.measure), joint_noise=noise.joint,
                        position_noise=noise.position, rotation_noise=noise.rotation, rng_joint=trial_rng(spec, "joint_noise", trial),
                        rng_meas=trial_rng(spec, "measurement_noise", trial))
    Q_val = _poses_for(spec, spec.validation, "validation", trial)
    val = measure_robot(spec.robot, p_true, Q_val, rotations=rotation_rows(spec.measure), source="validation")
    return TrialData(trial, dp_true, cal, val)


def _split_trial(spec: StudySpec, trial: int) -> TrialData:
    m = spec.measured
    q = np.asarray(m.q, dtype=float)
    pos = np.asarray(m.positions, dtype=float)
    rot = None if m.rotations is None else np.asarray(m.rotations, dtype=float).reshape(-1, 3, 3)
    perm = trial_rng(spec, "split", trial).permutation(len(q))
    n_val = spec.validation.count
    val_idx, cal_idx = np.sort(perm[:n_val]), np.sort(perm[n_val:])
    full = MeasurementSet(q, pos, rot, source=m.source)
    return TrialData(trial, None, full.subset(cal_idx), full.subset(val_idx))


def position_errors(spec: StudySpec, p, validation: MeasurementSet) -> np.ndarray:
    """Position error vectors ``f(Q_val, p) - y_val`` ``(V, 3)`` of the model ``p`` ``(n_kin,)``."""
    return _fk(spec, validation.q, p)[:, :3, 3] - validation.positions


def _fk(spec: StudySpec, Q, p) -> np.ndarray:
    """Tool poses ``(M, 4, 4)`` of the kinematic vector ``p`` (base and tool frames from ``p``),
    by the compiled CasADi kinematics (:func:`optcal.kinematics.kinematics_for`)."""
    return kinematics_for(spec.robot, base=True, tool=True).fk(Q, p)


def rotation_errors(spec: StudySpec, p, validation: MeasurementSet):
    """Orientation error angles ``(V,)`` (rad) of the model ``p`` ``(n_kin,)`` at the validation
    poses: the angle of ``R(Q_val, p)^T R_val``; None when the validation set has no orientations."""
    if validation.rotations is None:
        return None
    R = _fk(spec, validation.q, p)[:, :3, :3]
    return np.abs(rotation_angle(R, np.asarray(validation.rotations, dtype=float).reshape(-1, 3, 3)))
