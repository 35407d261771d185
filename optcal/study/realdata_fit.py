"""Fitting one model of a real-data study (:mod:`optcal.study.realdata`) to measured data:
its layout, formulation and hyper-parameters (rotation scale, lambda by inner cross-validation,
the noise level of a prior), all chosen on the data it is fitted to."""
from __future__ import annotations

import dataclasses

import numpy as np

from ..analysis.joint_terms import without_weak_terms
from ..data.csv_io import ColumnMapping, load_mapping, read_measurements_csv
from ..measurement_types.registry import rotation_rows
from ..model import ParameterLayout, load_robot
from ..model.joint_terms import wanted_terms, with_joint_terms
from ..model.layout import is_angle
from ..model.urdf_robot import has_joint_terms
from ..problem import CalibrationProblem, Formulation
from ..solvers import get_solver
from ..problem.crossval import cross_validate, kfold_splits, pose_errors
from .realdata_file import FRAME_NAMES, KIND, ModelSpec, RealStudySpec

START = {"hand_eye": "closed-form", "nominal": "nominal"}
"""``initial_frames`` of the problem file -> the start of :class:`~optcal.problem.CalibrationProblem`."""
CALIBRATED = "calibrated.yaml"
"""File name (under OUTDIR) of the chosen model's calibrated robot file."""


def with_limit_margin(robot, margin: float):
    """``robot`` with every joint range widened by ``margin`` (:meth:`optcal.model.robot.Robot.with_limit_margin`),
    for data recorded slightly beyond a description's (soft) limits, declared in the problem file
    (``limit_margin``) rather than dropping rows."""
    return robot.with_limit_margin(margin)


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
    YAML file (:func:`load_mapping`); without it the CSV must have the docs/spec.md section 3 columns.

    Raises
    ------
    DataError
        Bad mapping, a column it names missing from the CSV, bad rows (csv_io's messages).
    """
    m = spec.mapping
    if isinstance(m, dict):
        m = ColumnMapping.from_dict(m, source=f"{spec.path}, field mapping")
    elif isinstance(m, str):
        m = load_mapping(spec.path.parent / m)
    return read_measurements_csv(spec.data_path, robot, mapping=m)


# ---- fitting one model ----------------------------------------------------------------------

def model_layout(robot, parameters: str, fix: str | None = None) -> ParameterLayout:
    """Layout of a parameter set: ``frames`` (12), ``offsets`` (+ joint offsets), ``all``, or any
    selection ``identify --params`` takes, minus ``fix`` (:meth:`ParameterLayout.select`)."""
    return ParameterLayout.for_robot(robot, base=True, tool=True).select(
        parameters, fix, params_field="field 'parameters'", fix_field="field 'fix'")


def model_robot(robot, model: ModelSpec, spec: RealStudySpec):
    """``robot`` with the joint terms (compliance, scale) ``model.parameters`` asks for
    (:func:`optcal.model.joint_terms.with_joint_terms`, gravity and payload of the problem file)."""
    return with_joint_terms(robot, wanted_terms(model.parameters), gravity=spec.gravity, payload=spec.payload,
                            field=f"{KIND} '{spec.path}', field 'parameters' of model '{model.label}'")


def for_joint_side(model: ModelSpec, side: str) -> ModelSpec:
    """``model`` as fitted to readings of joint side ``side`` (:data:`optcal.model.joint_terms.JOINT_SIDES`):
    on the ``link`` side its compliances are held at 0 (``fix``), since a link encoder already reads
    the deflected angle; the ``motor`` side is ``model`` itself."""
    if side != "link" or "compliance" not in wanted_terms(model.parameters):
        return model
    return dataclasses.replace(model, fix="compliance" if model.fix is None else f"{model.fix},compliance")


def _formulation(model: ModelSpec, layout, lam):
    scaling = None  # default: the frames are not regularized (nuisance parameters)
    kind = {n: "term" if t else "angle" if is_angle(n, layout.robot) else "length"
            for n, t in zip(layout.names, layout.term_mask)}  # joint terms: neither prior nor bound
    if model.prior is not None:
        scaling = {n: 1.0 / model.prior[kind[n]] for n in layout.names if n not in FRAME_NAMES and kind[n] in model.prior}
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
    layout, _ = without_weak_terms(model_layout(robot, model.parameters, model.fix), data.q)  # named in the report
    backend = "casadi" if has_joint_terms(robot) else "numpy"  # joint terms: no numpy closed form
    problem = CalibrationProblem(layout, data, measure, _formulation(model, layout, lam), backend=backend,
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
    if rotation_rows(measure):
        ell = (auto_rotation_scale(robot, data, iterations, start) if rotation_scale == "auto"
               else float(rotation_scale))
    lam = model.lam
    if model.prior is not None:
        lam = noise_variance(robot, measure, data, ell, iterations, start)
    elif isinstance(lam, dict):
        lam = cross_validated_lambda(robot, model, measure, data, ell, lam["grid"], lam["folds"], iterations, seed,
                                     start)
    return _solve(robot, model, measure, data, ell, lam, iterations, start)
