"""Real-data studies (problem files with ``kind: real_data``): calibrate measured data and judge
every model by cross-validated, held-out errors.

Problem file (YAML, safe loader; paths relative to the problem file; checked by
:func:`optcal.study.realdata_file.parse_real_study`)::

    name: ur10e-camera                  # optional, default the file stem
    kind: real_data                     # required
    description: free text              # optional
    robot: ../yaml_robots/ur10e.yaml    # nominal robot file (required): robot YAML or URDF
    chain: base_footprint:arm_7_link    # URDF robots: BASE_LINK:TIP_LINK (optional, default root to leaf)
    limit_margin: 0.001                 # optional: accept joint values this far beyond the limits
                                        #   (robot angle / length unit; default 0)
    data: data/real/ur10_camera/calibration.csv   # measurement CSV (required)
    mapping: {...}                      # column mapping of optcal.data.csv_io (optional:
                                        #   without it the CSV must use docs/spec.md section 3 columns)
    measures: [position, pose]          # fits to run (default [position])
    initial_frames: hand_eye            # hand_eye (closed form, per training set) | nominal
    rotation_scale: auto                # pose fits: 'auto' or a length (robot unit), below
    iterations: 50                      # solver iteration limit
    cross_validation: {loo: true, kfold: 5, seed: 0}   # at least one of loo / kfold (>= 2)
    models:                             # required, >= 1; labels unique
      - label: frames-only              # required
        parameters: frames              # frames (base+tool only) | offsets (+ joint offsets) | all,
                                        #   or groups and names as identify --params takes:
                                        #   offsets,compliance (URDF joint terms), ...
        fix: arm_7_joint.compliance     # optional: held at nominal (identify --fix)
        formulation: full               # full | reduced | constrained | regularized | bounded
        solver: gauss-newton            # default: gauss-newton (ipopt for bounded)
        lambda: 0.1                     # regularized/bounded: a number, or
                                        #   {grid: [..], folds: k} chosen by inner k-fold CV
                                        #   on each training set (nested: never sees held-out
                                        #   data), one-standard-error rule (cross_validated_lambda)
        prior: {length: 0.0005, angle: 0.003}   # regularized, instead of lambda: MAP estimate,
                                        #   Gaussian prior N(0, sigma^2) on each joint error
                                        #   (below)
        bounds: {length: 0.002, angle: 0.015}   # bounded: on the joint (DH) parameters only
        loss: huber                     # optional robust loss (huber | cauchy), with
        loss_scale: 0.005               #   its scale (robot length unit, whitened pose residual)
    keep: [d1, theta1]                  # optional: parameters kept first where redundant ones
                                        #   are chosen (default: the frames, then joints last
                                        #   to first; names of the 36-parameter layout)
    session: 2026-07-01                 # optional label of the session in `data` (default its stem)
    joint_side: motor                   # optional: its joint encoders, motor (default) | link
                                        #   (compliance acts on motor-side readings only)
    sessions:                           # optional other sessions (own base and tool frames):
      - {label: 2026-08-05, data: other.csv, mapping: map.yaml, joint_side: link}   # cross-session
                                        #   errors (optcal.study.realdata_sessions); mapping:
                                        #   default the study's; joint_side: default motor
    session_reference:                  # optional peers' re-registered figures (length unit) beside
      - {source: peer, model: joint-offsets, train: 2026-07-01, eval: 2026-08-05, value: 0.0129}
    gravity: [0, 0, -9.81]              # optional, compliance models: gravity (m/s^2, root frame)
    payload: [0.5, 0, 0, 0.05]          # optional, compliance models: kg[, x, y, z in the tip frame]
    reference: {name: value, ...}       # optional published figures (robot length unit), copied
                                        #   to the results; 'frames_only_loo' and 'peer_loo' are
                                        #   used by the checks

Every problem is ``T_meas(q) = Base * A_1 ... A_N * Tool`` with the base frame (measurement
frame -> robot base) and the tool frame (flange -> target) always calibrated. Regularization
(``1/2 lam ||S dp||^2``) and bounds act on the joint parameters only: the frames are unknown a
priori and are never pulled towards their starting values (their scaling entries are 0).

Prior (``regularized`` with ``prior``): the maximum a-posteriori estimate for a Gaussian prior
``dp_k ~ N(0, sigma_k^2)`` on the joint parameters (``sigma_k`` = ``prior.length`` or
``prior.angle``) and white noise of variance ``s^2`` on the whitened residual rows: objective
``1/2 ||r||^2 + 1/2 s^2 sum_k (dp_k / sigma_k)^2``, i.e. ``lam = s^2`` and scaling
``S_k = 1 / sigma_k`` (0 for the frames). ``s^2`` is estimated on the training data by the
frames-only fit (:func:`noise_variance`); nothing else is tuned on the data.

Initial frames (``hand_eye``): every fit starts from the closed-form base and tool frames of
:mod:`optcal.problem.frame_start` (robot-world/hand-eye ``AX = YB`` for pose fits, rigid
registration for position fits), computed by its :class:`~optcal.problem.CalibrationProblem` on
the data it is fitted to: in cross-validation on the training fold only, never on the held-out
measurements. ``nominal`` starts at the robot file's frames. The identified frame errors are
relative to the robot file's frames; ``initial_frames`` of the results is the start on all the data.

Rotation scale (``auto``): the rotation rows of pose fits are weighted by ``ell`` (an error of
``delta`` rad counts as ``ell * delta`` of length). ``auto`` sets ``ell = sigma_p / sigma_r``,
the ratio of the RMS position error norm to the RMS rotation angle of the frames-only pose fit
on the *training* data (two passes starting from ``ell = L``), i.e. both blocks weighted by
their own noise level (maximum likelihood for isotropic noise).

Results (``OUTDIR/results.json``, :class:`~optcal.results.real_data.RealDataResults`; robot
length unit and radians unless stated)::

    {"name", "kind": "real_data", "description", "robot", "data": {"file", "n"},
     "units": {"length", "angle"},
     "initial_frames": {"method", measure: {"method", "position_rms", "base": {"xyz", "rpy"},
                                            "tool": {...}}},   (start on all the data)
     "cross_validation": {"loo": bool, "kfold": k or null, "seed"},
     "identifiability": {measure: {"n_parameters", "rank", "kept", "dropped", "condition_number",
                                   "singular_values",
                                   "weakest_direction": {"singular_value_ratio",
                                                         "components": {name: weight}}}},
     "models": [{"label", "measure", "parameters", "formulation", "solver", "status", "n_x",
                 "rotation_scale", "lambda",
                 "in_sample": {"position": {"rms", "mean", "max"}, "rotation": {...} | null},
                 "loo": {"position": {"rms", "rms_se", "mean", "max"}, "rotation": {...} | null,
                         "n", "folds", "lambda": [per fold] | null,
                         "position_errors": [held-out error of each measurement]} | null,
                 "kfold": {... as loo ...} | null,
                 "estimates": {name: value}, "std": {name: std}   (identifiable combinations,
                                                                    robot file units),
                 "determined": [joint parameters with |value| > 2 std], "undetermined": [...],
                 "vs_frames_only": {"rms_a", "rms_b", "mean_sq_diff", "se"} | null}],
     "best": {"label", "measure", "loo_position_rms"} | null,
     "frames_only": {measure: {"loo_position_rms", "kfold_position_rms"}},
     "reference": {...},
     "checks": {"best_beats_peer_loo": bool | null, "best_not_worse_than_frames_only": bool | null},
     "calibrated": {"file": "calibrated.yaml", "label", "measure", "position_rms"},
     "sessions": {"sessions": [{"label", "file", "n", "orientation"}],      (with sessions: only)
                  "cross": [{"label", "measure", "train", "eval", "status",
                             "re_registered": {"rms", "mean", "median", "max"}, "transfer": {...},
                             "base_change": {"position", "rotation"}, "tool_change": {...}}],
                  "within": [{"label", "measure", "session", "n", "loo": {...}, "kfold": {...}}]}}

The wall time goes to ``OUTDIR/timings.json`` so that ``results.json`` is bit-identical across runs.

``best`` is the non-frames-only model with the lowest LOO position RMS (k-fold when LOO is
off). The chosen model (``best``, or the frames-only model when there is no other) fitted on all
the data is written as a robot file, ``OUTDIR/calibrated.yaml`` (the measurement frame as its
base); ``calibrated.position_rms`` is its in-sample position RMS. ``OUTDIR/report.md`` and
``OUTDIR/figures/heldout_position_error.png`` (:mod:`optcal.report.real_data`) show the same
tables in mm and degrees.
"""
from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..analysis.numeric import identifiability
from ..errors import OptcalError, ProblemError
from ..io_atomic import write_json_atomic
from ..kinematics import kinematics_for, scaled_jacobian
from ..measurement_types.registry import rotation_rows
from ..model import ParameterLayout, load_robot, save_robot
from ..problem.frame_start import problem_start
from ..problem.crossval import cross_validate, kfold_splits, loo_splits, paired_difference, pose_errors
from ..output_set import OutputSet
from ..results.real_data import (Choice, ErrorFigures, HeldOut, Identifiability, ModelResult, PairedDifference,
                           RealDataResults, UncertaintyMap)
from .realdata_file import FRAME_NAMES, KIND, ModelSpec, RealStudySpec, parse_real_study
from .realdata_fit import (CALIBRATED, START, Fit, auto_rotation_scale, cross_validated_lambda, fit_model,
                           for_joint_side, model_layout, model_robot, noise_variance, read_data, with_file_limits,
                           with_limit_margin)
from .realdata_sessions import read_sessions, sessions_block
from ..results.codec import frozen
from ..results.values import frozen_map



def _identifiability(robot, measure, data, start, keep=None) -> Identifiability:
    """Identifiability of all parameters on ``data``, linearized at the frame ``start``."""
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp = layout.embedding(model_layout(robot, "frames")) @ start.dp
    an = identifiability(layout, measure, Q=data.q, dp=dp, prefer=keep)
    kept = an.reduced_layout
    dp_kept = dp[layout.indices(kept.names)]
    Js = scaled_jacobian(kinematics_for(kept).identification_jacobian(data.q, kept, measure, dp=dp_kept),
                         kept, measure)
    _, sv, Vt = np.linalg.svd(Js, full_matrices=False)
    weak = Vt[-1]
    order = np.argsort(-np.abs(weak))[:6]
    return Identifiability(int(an.n), int(an.rank), tuple(an.kept), tuple(an.dropped), float(an.condition_number),
                           np.asarray(an.singular_values, dtype=float), float(sv[-1] / sv[0]),
                           frozen_map({kept.names[k]: float(weak[k]) for k in order}))


def _stats(e, f=1.0) -> ErrorFigures | None:
    if e is None:
        return None
    return ErrorFigures(float(np.sqrt(np.mean(e ** 2))) * f, float(np.mean(e)) * f, float(np.max(e)) * f)


def _held_out(summary: dict, lam, position_errors) -> HeldOut:
    """:class:`HeldOut` of a :meth:`~optcal.problem.crossval.HeldOut.summary` dict."""
    def figures(s):
        return None if s is None else ErrorFigures(s["rms"], s["mean"], s["max"], s["rms_se"])

    return HeldOut(figures(summary["position"]), figures(summary["rotation"]), summary["n"], summary["folds"],
                   lam, np.asarray(position_errors, dtype=float))


def evaluate_model(robot, model: ModelSpec, measure, data, spec: RealStudySpec, fits=None) -> ModelResult:
    """In-sample fit and cross-validated held-out errors of one model; the in-sample :class:`Fit`
    goes to ``fits[(label, measure)]`` when ``fits`` is given."""
    start = START[spec.initial_frames]
    robot = model_robot(robot, model, spec)  # with the joint terms the model asks for (compliance, scale)
    model = for_joint_side(model, spec.joint_side)  # link-side readings: no compliance (realdata_sessions)
    fit = fit_model(robot, model, measure, data, spec.rotation_scale, spec.iterations, spec.seed, start)
    if fits is not None:
        fits[(model.label, measure)] = fit
    res = fit.result
    e, a = pose_errors(fit.predict(data.q), data)

    def cv(splits):
        held = cross_validate(lambda tr: fit_model(robot, model, measure, tr, spec.rotation_scale,
                                                   spec.iterations, spec.seed, start),
                              lambda f, Q: f.predict(Q), data, splits)
        out = held.summary(1.0, 1.0)
        if not rotation_rows(measure):  # positions do not see the tool orientation: no rotation figures
            out["rotation"] = None
        lam = tuple(m.lam for m in held.models) if isinstance(model.lam, dict) else None
        return _held_out(out, lam, held.position)

    left_out = tuple(n for n in model_layout(robot, model.parameters, model.fix).names  # joint terms the poses
                     if n not in fit.problem.layout.names)                           # cannot determine
    est = {k: float(v) for k, v in res.combinations.items()}
    std = {k: float(v) for k, v in res.std.items()}
    determined = [k for k in std if k not in FRAME_NAMES and abs(est.get(k, 0.0)) > 2 * std[k]]
    return ModelResult(
        label=model.label, measure=measure, parameters=model.parameters, formulation=_describe(model, fit),
        solver=model.solver, status=res.status, n_x=int(fit.problem.n_x), rotation_scale=fit.rotation_scale,
        lam=fit.lam, in_sample_position=_stats(e), in_sample_rotation=_stats(a) if rotation_rows(measure) else None,
        loo=cv(loo_splits(data.n_poses)) if spec.loo else None,
        kfold=cv(kfold_splits(data.n_poses, spec.kfold, spec.seed)) if spec.kfold else None,
        estimates=frozen_map(est), std=frozen_map(std), determined=tuple(determined),
        undetermined=tuple(k for k in std if k not in FRAME_NAMES and k not in determined) + left_out)


def uncertainty_map(model: ModelResult, fit: Fit, data) -> UncertaintyMap | None:
    """The chosen model's predicted position error RMS at the measured poses (fit on all the data)
    beside its held-out (leave-one-out, else k-fold) errors; None without a cross-validation."""
    held = model.loo or model.kfold
    if held is None:
        return None
    Q = np.asarray(data.q)
    C = fit.result.predicted_position_covariance(Q)
    return UncertaintyMap(model.label, model.measure, fit.problem.predict_positions(fit.result.x, Q),
                          np.sqrt(np.trace(C, axis1=1, axis2=2)), np.asarray(held.position_errors))


def _describe(model: ModelSpec, fit: Fit) -> str:
    """Short formulation label (the prior instead of a long lambda)."""
    if model.prior is not None:
        return (f"regularized(prior {model.prior['length']:g} / {model.prior['angle']:g}, "
                f"lam = s^2 = {fit.lam:.3g})")
    return fit.problem.formulation.describe()


def _headline(model: ModelResult) -> float:
    return model.held_out.position.rms


def _with_frames_only_comparison(models) -> list:
    """``models`` with ``vs_frames_only``: the paired LOO comparison with the frames-only model of
    the same measurement type."""
    out = []
    for m in models:
        ref = next((r for r in models if r.parameters == "frames" and r.measure == m.measure), None)
        vs = None
        if ref is not None and m is not ref and m.loo and ref.loo:
            vs = PairedDifference(**paired_difference(m.loo.position_errors, ref.loo.position_errors))
        out.append(dataclasses.replace(m, vs_frames_only=vs))
    return out


def _frames_only(models) -> dict:
    out = {}
    for m in models:
        if m.parameters == "frames" and m.measure not in out:
            out[m.measure] = {"loo_position_rms": m.loo.position.rms if m.loo else None,
                              "kfold_position_rms": m.kfold.position.rms if m.kfold else None}
    return out


def _checks(spec, models, best) -> dict:
    checks = {"best_beats_peer_loo": None, "best_not_worse_than_frames_only": None}
    if best is not None:
        if "peer_loo" in spec.reference:
            checks["best_beats_peer_loo"] = bool(_headline(best) < spec.reference["peer_loo"])
        fo = [_headline(m) for m in models if m.parameters == "frames"]
        if fo:
            checks["best_not_worse_than_frames_only"] = bool(_headline(best) <= min(fo))
    return checks


def run_parsed_real_study(spec: RealStudySpec, problem_path, outdir, progress: bool = False, write_report=None):
    """Run a parsed ``kind: real_data`` problem file (:func:`parse_real_study`); write
    ``OUTDIR/results.json``, ``timings.json`` and the calibrated robot file as one output set, with
    ``write_report(results, stage, calibrated_file)`` (the kind's report, :mod:`optcal.kinds.real_data`)
    writing ``report.md`` and figures into it.

    Returns
    -------
    results : RealDataResults
    timings : dict
        What ``timings.json`` holds.
    """
    start = time.perf_counter()
    outputs = OutputSet(outdir, [problem_path, spec.robot_path, spec.data_path] + [s.data_path for s in spec.sessions])
    nominal = with_limit_margin(load_robot(spec.robot_path, spec.chain), spec.limit_margin)
    data = read_data(spec, nominal)
    robot = nominal
    if any(rotation_rows(m) for m in spec.measures) and data.rotations is None:
        raise ProblemError(f"{KIND} '{problem_path}', field 'measures': pose fits need orientations in "
                           f"the data ('{spec.data_path}')")
    starts = {m: problem_start(model_layout(robot, "frames"), data, m, START[spec.initial_frames])
              for m in spec.measures}
    models, fits = [], {}
    with tqdm(total=len(spec.measures) * len(spec.models), desc=spec.name, unit="model", file=sys.stderr,
              disable=not progress) as bar:
        for measure in spec.measures:
            for model in spec.models:
                bar.set_postfix_str(f"{model.label} ({measure})")
                try:
                    models.append(evaluate_model(robot, model, measure, data, spec, fits))
                except OptcalError as exc:
                    raise type(exc)(f"{KIND} '{problem_path}', model '{model.label}' ({measure}): "
                                    f"{str(exc).splitlines()[0]}") from None
                bar.update()
    sessions = sessions_block(robot, spec, read_sessions(spec, nominal, data), fits)
    models = _with_frames_only_comparison(models)
    candidates = [m for m in models if m.parameters != "frames"]
    best = min(candidates, key=_headline) if candidates else None
    chosen = best if best is not None else min(models, key=_headline)
    chosen_fit = fits[(chosen.label, chosen.measure)]
    results = RealDataResults(
        name=spec.name, description=spec.description, robot=nominal.name, data_file=str(spec.data_path),
        n_measurements=data.n_poses, length_unit=nominal.length_unit, angle_unit="rad",
        initial_frames_method=spec.initial_frames,
        initial_frames=frozen({m: st.to_json(nominal) for m, st in starts.items()}),
        loo=spec.loo, kfold=spec.kfold, seed=spec.seed,
        identifiability=frozen_map({m: _identifiability(robot, m, data, starts[m], spec.keep) for m in spec.measures}),
        models=tuple(models),
        best=None if best is None else Choice(best.label, best.measure, _headline(best)),
        frames_only=frozen(_frames_only(models)), reference=frozen_map(spec.reference),
        checks=frozen_map(_checks(spec, models, best)),
        calibrated=Choice(chosen.label, chosen.measure, chosen.in_sample_position.rms, CALIBRATED),
        uncertainty_map=uncertainty_map(chosen, chosen_fit, data),
        sessions=None if sessions is None else frozen(sessions))
    timings = {"time_s": time.perf_counter() - start}
    with outputs:
        stage = outputs.start()
        write_json_atomic(stage / "results.json", results.to_json())  # no wall time inside: bit-identical reruns
        write_json_atomic(stage / "timings.json", timings)
        save_robot(with_file_limits(chosen_fit.result.calibrated_robot(), spec), stage / CALIBRATED,
                   header=f"calibrated by optcal run {Path(problem_path).name}: model {chosen.label} "
                          f"({chosen.measure}), all {data.n_poses} measurements of {spec.data_path.name}, "
                          f"status {chosen.status.value}")
        if write_report is not None:
            write_report(results, stage, CALIBRATED)
        outputs.commit()
    return results, timings


__all__ = ["CALIBRATED", "Fit", "ModelSpec", "RealStudySpec", "auto_rotation_scale", "cross_validated_lambda",
           "evaluate_model", "fit_model", "model_layout", "noise_variance", "parse_real_study", "read_data",
           "run_parsed_real_study", "with_file_limits", "with_limit_margin"]
