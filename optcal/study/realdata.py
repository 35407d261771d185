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
                                        #   without it the CSV must use SPEC section 3 columns)
    measures: [position, pose]          # fits to run (default [position])
    initial_frames: hand_eye            # hand_eye (closed form, per training set) | nominal
    rotation_scale: auto                # pose fits: 'auto' or a length (robot unit), below
    iterations: 50                      # solver iteration limit
    cross_validation: {loo: true, kfold: 5, seed: 0}   # at least one of loo / kfold (>= 2)
    models:                             # required, >= 1; labels unique
      - label: frames-only              # required
        parameters: frames              # frames (base+tool only) | offsets (+ joint offsets) | all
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

Results (``OUTDIR/results.json``, robot length unit and radians unless stated)::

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
     "calibrated": {"file": "calibrated.yaml", "label", "measure", "position_rms"}}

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
import time
from pathlib import Path

import numpy as np

from ..errors import OptcalError, ProblemError
from ..io_atomic import write_json_atomic
from ..jsonable import to_jsonable
from ..kinematics import kinematics_for
from ..model import ParameterLayout, load_robot, save_robot
from ..model.layout import is_angle
from ..problem.frame_start import problem_start
from .crossval import cross_validate, kfold_splits, loo_splits, paired_difference, pose_errors
from .realdata_file import FRAME_NAMES, KIND, ModelSpec, RealStudySpec, parse_real_study  # noqa: F401 (API)

_START = {"hand_eye": "closed-form", "nominal": "nominal"}   # initial_frames -> CalibrationProblem start
CALIBRATED = "calibrated.yaml"
"""File name (under OUTDIR) of the chosen model's calibrated robot file."""


def with_limit_margin(robot, margin: float):
    """``robot`` with every joint range widened by ``margin`` (angle unit / length unit of the robot).

    For data recorded slightly beyond a description's (soft) limits, declared in the problem file
    (``limit_margin``) rather than dropping rows.
    """
    if margin == 0.0:
        return robot
    joints = []
    for i, j in enumerate(robot.joints):
        m = margin / robot.joint_factor(i)
        joints.append(dataclasses.replace(j, limits=(j.limits[0] - m, j.limits[1] + m)))
    return robot.replace(joints=tuple(joints))


def with_file_limits(robot, spec: RealStudySpec):
    """``robot`` with the joint limits of the robot file (undoing ``limit_margin``, which only
    widens them for reading the data), e.g. for the calibrated robot file."""
    if spec.limit_margin == 0.0:
        return robot
    original = load_robot(spec.robot_path, spec.chain)
    return robot.replace(joints=tuple(dataclasses.replace(j, limits=o.limits)
                                      for j, o in zip(robot.joints, original.joints)))


def read_data(spec: RealStudySpec, robot):
    """The measurements of the study, read through the column mapping (:mod:`optcal.data.csv_io`).

    ``mapping`` is an inline block (:meth:`ColumnMapping.from_dict`) or the path of a mapping
    YAML file (:func:`load_mapping`); without it the CSV must have the SPEC section 3 columns.

    Raises
    ------
    DataError
        Bad mapping, a column it names missing from the CSV, bad rows (csv_io's messages).
    """
    from ..data.csv_io import ColumnMapping, load_mapping, read_measurements_csv

    m = spec.mapping
    if isinstance(m, dict):
        m = ColumnMapping.from_dict(m, source=f"{spec.path}, field mapping")
    elif isinstance(m, str):
        m = load_mapping(spec.path.parent / m)
    return read_measurements_csv(spec.data_path, robot, mapping=m)


# ---- fitting one model ----------------------------------------------------------------------

def model_layout(robot, parameters: str) -> ParameterLayout:
    """Layout of a parameter set: ``frames`` (12), ``offsets`` (+ joint offsets) or ``all``
    (:meth:`ParameterLayout.select`, the selection ``identify --params`` uses)."""
    return ParameterLayout.for_robot(robot, base=True, tool=True).select(parameters, params_field="field 'parameters'")


def _formulation(model: ModelSpec, layout, lam):
    from ..problem import Formulation

    scaling = None  # default: the frames are not regularized (nuisance parameters)
    kind = {n: "angle" if is_angle(n, layout.robot) else "length" for n in layout.names}
    if model.prior is not None:
        scaling = {n: 1.0 / model.prior[kind[n]] for n in layout.names if n not in FRAME_NAMES}
    bounds = None
    if model.formulation == "bounded":
        bounds = {n: model.bounds[kind[n]] for n in layout.names if n not in FRAME_NAMES and kind[n] in model.bounds}
    keep = tuple(n for n in model.keep or () if n in layout.names) or None
    return Formulation(model.formulation, lam=lam, scaling=scaling, bounds=bounds, loss=model.loss,
                       loss_scale=model.loss_scale, keep=keep)


@dataclasses.dataclass(frozen=True, eq=False)
class Fit:
    """A fitted model: its problem, the solver result, and the hyper-parameters used."""

    problem: object
    result: object
    rotation_scale: float | None
    lam: float | None

    def predict(self, Q) -> np.ndarray:
        """Predicted measured poses ``(K, 4, 4)`` at joint values ``Q`` ``(K, N)``."""
        return self.problem.predict_poses(self.result.x, Q)


def _solve(robot, model: ModelSpec, measure, data, rotation_scale, lam, iterations, start="closed-form"):
    from ..problem import CalibrationProblem
    from ..solvers import get_solver

    layout = model_layout(robot, model.parameters)
    problem = CalibrationProblem(layout, data, measure, _formulation(model, layout, lam), backend="numpy",
                                 rotation_scale=rotation_scale, start=start)
    result = get_solver(model.solver).solve(problem, {"max_iter": iterations})
    return Fit(problem, result, rotation_scale, lam)


def noise_variance(robot, measure, data, rotation_scale, iterations: int, start="closed-form") -> float:
    """Variance of one whitened residual row, ``||r||^2 / (n_rows - 12)``, of the frames-only fit."""
    fit = _solve(robot, ModelSpec("frames", "frames", "full", "gauss-newton"), measure, data, rotation_scale,
                 None, iterations, start)
    r = fit.problem.data_residual(fit.result.x)
    return float(r @ r) / max(len(r) - fit.problem.n_x, 1)


def auto_rotation_scale(robot, data, iterations: int, start="closed-form") -> float:
    """``sigma_p / sigma_r`` of the frames-only pose fit on ``data`` (two passes, see module docstring)."""
    frames = ModelSpec("frames", "frames", "full", "gauss-newton")
    ell = robot.characteristic_length()
    for _ in range(2):
        fit = _solve(robot, frames, "pose", data, ell, None, iterations, start)
        e, a = pose_errors(fit.predict(data.q), data)
        ell = float(np.sqrt(np.mean(e ** 2)) / max(np.sqrt(np.mean(a ** 2)), 1e-300))
    return ell


def cross_validated_lambda(robot, model: ModelSpec, measure, data, ell, grid, folds, iterations, seed=0,
                           start="closed-form") -> float:
    """Tikhonov weight by inner k-fold CV on ``data`` with the one-standard-error rule.

    Every ``lam`` of ``grid`` is scored by the held-out position RMS of a k-fold CV on ``data``
    (same splits for all); the chosen value is the *largest* ``lam`` whose score is within one
    standard error (:meth:`HeldOut.summary` ``rms_se``) of the best score (Hastie, Tibshirani &
    Friedman, "The Elements of Statistical Learning", 2nd ed., section 7.10). With ~20
    measurements the plain minimum is noisy and now and then picks a tiny ``lam`` that
    extrapolates badly; the rule prefers the stronger prior unless the data clearly asks for less.
    """
    splits = kfold_splits(data.n_poses, min(int(folds), data.n_poses), seed)
    scores = []
    for value in grid:
        held = cross_validate(lambda tr, v=value: _solve(robot, model, measure, tr, ell, v, iterations, start),
                              lambda fit, Q: fit.predict(Q), data, splits)
        s = held.summary()["position"]
        scores.append((s["rms"], s["rms_se"]))
    best = int(np.argmin([r for r, _ in scores]))
    limit = scores[best][0] + scores[best][1]
    return float(max(v for v, (r, _) in zip(grid, scores) if r <= limit))


def fit_model(robot, model: ModelSpec, measure: str, data, rotation_scale, iterations: int, seed: int = 0,
              start="closed-form") -> Fit:
    """Fit ``model`` to ``data``; hyper-parameters (``auto`` rotation scale, lambda grid, noise
    level of a prior) and the start frames (``start``: ``'closed-form'`` or ``'nominal'``,
    :class:`~optcal.problem.CalibrationProblem`) are chosen on ``data`` alone (inner k-fold CV
    for a lambda grid)."""
    ell = None
    if measure == "pose":
        ell = (auto_rotation_scale(robot, data, iterations, start) if rotation_scale == "auto"
               else float(rotation_scale))
    lam = model.lam
    if model.prior is not None:
        lam = noise_variance(robot, measure, data, ell, iterations, start)
    elif isinstance(lam, dict):
        lam = cross_validated_lambda(robot, model, measure, data, ell, lam["grid"], lam["folds"], iterations, seed,
                                     start)
    return _solve(robot, model, measure, data, ell, lam, iterations, start)


# ---- the study ----------------------------------------------------------------------------

def _identifiability(robot, measure, data, start, keep=None) -> dict:
    """Identifiability of all parameters on ``data``, linearized at the frame ``start``."""
    from ..analysis.numeric import identifiability

    from ..kinematics import scaled_jacobian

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
    return {"n_parameters": an.n, "rank": an.rank, "kept": list(an.kept), "dropped": list(an.dropped),
            "condition_number": an.condition_number, "singular_values": [float(s) for s in an.singular_values],
            "weakest_direction": {"singular_value_ratio": float(sv[-1] / sv[0]),
                                  "components": {kept.names[k]: float(weak[k]) for k in order}}}


def _stats(e, f=1.0):
    if e is None:
        return None
    return {"rms": float(np.sqrt(np.mean(e ** 2))) * f, "mean": float(np.mean(e)) * f, "max": float(np.max(e)) * f}


def evaluate_model(robot, model: ModelSpec, measure, data, spec: RealStudySpec, fits=None) -> dict:
    """In-sample fit and cross-validated held-out errors of one model (one results.json entry);
    the in-sample :class:`Fit` goes to ``fits[(label, measure)]`` when ``fits`` is given."""
    start = _START[spec.initial_frames]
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
        if measure == "position":  # positions do not see the tool orientation: no rotation figures
            out["rotation"] = None
        out["lambda"] = [m.lam for m in held.models] if isinstance(model.lam, dict) else None
        out["position_errors"] = [float(v) for v in held.position]
        return out

    loo = cv(loo_splits(data.n_poses)) if spec.loo else None
    kf = cv(kfold_splits(data.n_poses, spec.kfold, spec.seed)) if spec.kfold else None
    est = {k: float(v) for k, v in res.combinations.items()}
    std = {k: float(v) for k, v in res.std.items()}
    determined = [k for k in std if k not in FRAME_NAMES and abs(est.get(k, 0.0)) > 2 * std[k]]
    undetermined = [k for k in std if k not in FRAME_NAMES and k not in determined]
    return {"label": model.label, "measure": measure, "parameters": model.parameters,
            "formulation": _describe(model, fit), "solver": model.solver,
            "status": res.status.value, "n_x": int(fit.problem.n_x),
            "rotation_scale": fit.rotation_scale, "lambda": fit.lam,
            "in_sample": {"position": _stats(e), "rotation": _stats(a) if measure == "pose" else None},
            "loo": loo, "kfold": kf, "estimates": est, "std": std,
            "determined": determined, "undetermined": undetermined}


def _describe(model: ModelSpec, fit: Fit) -> str:
    """Short formulation label (the prior instead of a long lambda)."""
    if model.prior is not None:
        return (f"regularized(prior {model.prior['length']:g} / {model.prior['angle']:g}, "
                f"lam = s^2 = {fit.lam:.3g})")
    return fit.problem.formulation.describe()


def _headline(entry):
    cvres = entry["loo"] or entry["kfold"]
    return cvres["position"]["rms"]


def run_real_study(doc, problem_path, outdir, progress: bool = False) -> dict:
    """Run a ``kind: real_data`` problem file; write ``OUTDIR/results.json`` and ``OUTDIR/report.md``.

    Parameters
    ----------
    doc : dict
        The parsed problem file.
    problem_path : str or Path
        Its path (relative paths inside are resolved against its folder).
    outdir : str or Path
    progress : bool
        Show a tqdm bar on stderr, one step per (measure, model) fit with its cross-validation.

    Returns
    -------
    dict
        The results (schema in the module docstring).

    Raises
    ------
    ProblemError, DataError, ModelError, SolverError
    """
    return run_parsed_real_study(parse_real_study(doc, problem_path), problem_path, outdir, progress)


def run_parsed_real_study(spec: RealStudySpec, problem_path, outdir, progress: bool = False) -> dict:
    """:func:`run_real_study` of a parsed problem file (:func:`parse_real_study`)."""
    from .output_set import OutputSet

    start = time.perf_counter()
    outputs = OutputSet(outdir, [problem_path, spec.robot_path, spec.data_path])
    nominal = with_limit_margin(load_robot(spec.robot_path, spec.chain), spec.limit_margin)
    data = read_data(spec, nominal)
    robot = nominal
    starts = {m: problem_start(model_layout(robot, "frames"), data, m, _START[spec.initial_frames])
              for m in spec.measures}
    models, fits = [], {}
    if "pose" in spec.measures and data.rotations is None:
        raise ProblemError(f"{KIND} '{problem_path}', field 'measures': pose fits need orientations in "
                           f"the data ('{spec.data_path}')")
    import sys

    from tqdm import tqdm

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
    frames_only = {}
    for entry in models:
        if entry["parameters"] == "frames" and entry["measure"] not in frames_only:
            frames_only[entry["measure"]] = {
                "loo_position_rms": entry["loo"]["position"]["rms"] if entry["loo"] else None,
                "kfold_position_rms": entry["kfold"]["position"]["rms"] if entry["kfold"] else None}
    for entry in models:
        ref = next((m for m in models if m["parameters"] == "frames" and m["measure"] == entry["measure"]), None)
        entry["vs_frames_only"] = None
        if ref is not None and entry is not ref and entry["loo"] and ref["loo"]:
            entry["vs_frames_only"] = paired_difference(entry["loo"]["position_errors"],
                                                        ref["loo"]["position_errors"])
    candidates = [m for m in models if m["parameters"] != "frames"]
    best = min(candidates, key=_headline) if candidates else None
    chosen = best if best is not None else min(models, key=_headline)
    chosen_fit = fits[(chosen["label"], chosen["measure"])]
    checks = {"best_beats_peer_loo": None, "best_not_worse_than_frames_only": None}
    if best is not None:
        if "peer_loo" in spec.reference:
            checks["best_beats_peer_loo"] = bool(_headline(best) < spec.reference["peer_loo"])
        fo = [_headline(m) for m in models if m["parameters"] == "frames"]
        if fo:
            checks["best_not_worse_than_frames_only"] = bool(_headline(best) <= min(fo))
    results = {
        "name": spec.name, "kind": "real_data", "description": spec.description, "robot": nominal.name,
        "data": {"file": str(spec.data_path), "n": data.n_poses},
        "units": {"length": nominal.length_unit, "angle": "rad"},
        "initial_frames": {"method": spec.initial_frames,
                           **{m: st.to_json(nominal) for m, st in starts.items()}},
        "cross_validation": {"loo": spec.loo, "kfold": spec.kfold, "seed": spec.seed},
        "identifiability": {m: _identifiability(robot, m, data, starts[m], spec.keep) for m in spec.measures},
        "models": models,
        "best": None if best is None else {"label": best["label"], "measure": best["measure"],
                                           "loo_position_rms": _headline(best)},
        "frames_only": frames_only, "reference": dict(spec.reference), "checks": checks,
        "calibrated": {"file": CALIBRATED, "label": chosen["label"], "measure": chosen["measure"],
                       "position_rms": chosen["in_sample"]["position"]["rms"]},
    }
    from ..report.real_data import write_real_data_report

    results = to_jsonable(results)
    with outputs:
        stage = outputs.start()
        write_json_atomic(stage / "results.json", results)  # no wall time inside: bit-identical reruns
        write_json_atomic(stage / "timings.json", {"time_s": time.perf_counter() - start})
        save_robot(with_file_limits(chosen_fit.result.calibrated_robot(), spec), stage / CALIBRATED,
                   header=f"calibrated by optcal run {Path(problem_path).name}: model {chosen['label']} "
                          f"({chosen['measure']}), all {data.n_poses} measurements of {spec.data_path.name}, "
                          f"status {chosen['status']}")
        write_real_data_report(results, stage, CALIBRATED)
        outputs.commit()
    return results
