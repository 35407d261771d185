"""Several measurement sessions in a real-data study (issue 20 item 4): one calibrated arm judged on
the sessions it was not fitted to.

A session is one data file with its own measurement (base) and tool frames: a motion-capture
frame moves between days, a marker is stuck on again. The problem file's ``data`` is the first
session (label ``session:``, default the file's stem); ``sessions:`` lists the others::

    session: 2026-07-01
    sessions:
      - {label: 2026-08-05, data: data/real/tiago_pro_mocap/calibration_samples_20260805_1246.csv,
         mapping: data/real/tiago_pro_mocap/mapping_pose.yaml}   # mapping: default the study's

For every model, measurement type and ordered pair of sessions (trained on A, judged on B) the
model is fitted on all of A and evaluated on B:

* **re-registered**: the calibrated arm (joint parameters of A) with only B's base and tool
  frames refitted on B (a frames-only fit, in-sample: FIGAROH's "re-registered" figure);
* **transfer**: the model of A as it is, frames included, on B (meaningful only when the
  measurement frame stayed put).

``base_change`` is the refitted base frame of B relative to A's (translation norm, rotation
angle). Every session other than the first also gets the LOO (and k-fold) held-out errors of
every model inside it, as the first session has in ``models``.

**Joint side** (``joint_side: motor | link`` per session, docs/spec.md "Joint side"): a model is
fitted to a ``link``-side session with its compliances held at 0 and evaluated on one with them
set to 0 (:func:`optcal.model.joint_terms.on_joint_side`): a link encoder already reads the
deflected angle. Between sessions of different sides the encoders differ, and so do their zeros:
such a pair also gets ``re_registered_offsets``, the judged session's frames *and joint offsets*
refitted (the trained geometry and compliances kept), which says what the rest of the model
carries over once the new encoder's zero is known.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import ProblemError
from ..kinematics import kinematics_for
from ..measurement_types.registry import rotation_rows
from ..transforms import frame_matrix, rotation_angle
from ..model import ParameterLayout
from ..model.joint_terms import on_joint_side
from ..problem.crossval import cross_validate, kfold_splits, loo_splits, pose_errors
from .realdata_file import KIND, ModelSpec, RealStudySpec
from .realdata_fit import START, fit_model, for_joint_side, model_robot, read_data

MIN_POSES = 4
"""Fewest measurements of a session: its base (6) and tool point (3) take 3 positions at least."""
FRAMES = ModelSpec("frames-only", "frames", "full", "gauss-newton")
"""The re-registration fit (the evaluated session's base and tool frames only)."""
OFFSETS = ModelSpec("offsets", "offsets", "reduced", "gauss-newton")
"""The re-registration of a session of the other joint side (its frames and joint offsets)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Session:
    """One session's measurements: ``label``, ``data`` (a MeasurementSet), ``path`` (its file),
    ``joint_side`` (its joint side, ``'motor'`` or ``'link'``)."""

    label: str
    data: object
    path: str
    joint_side: str = "motor"


def read_sessions(spec: RealStudySpec, robot, first_data) -> list[Session]:
    """The first session (``first_data``, already read) and the ``sessions:`` of the problem file.

    Raises
    ------
    ProblemError
        A session with too few measurements to find its frames (naming the field).
    DataError
        A session file's rows (csv_io's messages, naming the file).
    """
    out = [Session(spec.session, first_data, str(spec.data_path), spec.joint_side)]
    for k, s in enumerate(spec.sessions):
        mapping = s.mapping if s.mapping is not None else spec.mapping
        data = read_data(dataclasses.replace(spec, data_path=s.data_path, mapping=mapping), robot)
        if data.n_poses < MIN_POSES:
            raise ProblemError(f"{KIND} '{spec.path}', field 'sessions[{k}].data': {data.n_poses} measurements in "
                               f"'{s.data_path}' cannot determine the session's base and tool frames (at least "
                               f"{MIN_POSES})")
        out.append(Session(s.label, data, str(s.data_path), s.joint_side))
    return out


def _figures(e) -> dict:
    return {"rms": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)), "median": float(np.median(e)),
            "max": float(np.max(e))}


def _frame_change(a, b) -> dict:
    """Translation norm and rotation angle of frame ``b`` relative to frame ``a`` (Frame or None)."""
    A, B = (frame_matrix(f.xyz, f.rpy) if f is not None else np.eye(4) for f in (a, b))
    return {"position": float(np.linalg.norm(B[:3, 3] - A[:3, 3])), "rotation": float(rotation_angle(A[:3, :3], B[:3, :3]))}


def robot_poses(robot, Q) -> np.ndarray:
    """Measured poses ``(K, 4, 4)`` the robot file ``robot`` (its base and tool frames included)
    predicts at joint values ``Q`` ``(K, N)``."""
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    return kinematics_for(layout).fk(np.asarray(Q, dtype=float), layout.nominal_kinematic)


def _usable(session: Session, measure: str) -> bool:
    return not rotation_rows(measure) or session.data.rotations is not None


def cross_session(robot, model: ModelSpec, measure: str, sessions, spec: RealStudySpec, first_fit=None) -> list[dict]:
    """Re-registered and transfer errors of ``model`` for every ordered pair of usable sessions.

    ``first_fit`` is the model already fitted on the first session (reused). Robot length unit.
    """
    start = START[spec.initial_frames]
    usable = [s for s in sessions if _usable(s, measure)]
    with_terms = model_robot(robot, model, spec)
    rows = []
    for train in usable:
        if train is sessions[0] and first_fit is not None:
            fit = first_fit
        else:
            fit = fit_model(with_terms, for_joint_side(model, train.joint_side), measure,
                            train.data, spec.rotation_scale, spec.iterations, spec.seed, start)
        trained = fit.result.calibrated_robot()
        for judged in usable:
            if judged is train:
                continue
            arm = on_joint_side(trained, judged.joint_side)  # a link-side reading holds the deflection already
            transfer, _ = pose_errors(robot_poses(arm, judged.data.q), judged.data)

            def refit(how):
                f = fit_model(arm, how, measure, judged.data, spec.rotation_scale, spec.iterations, spec.seed, start)
                return f, pose_errors(f.predict(judged.data.q), judged.data)[0]

            frames, registered = refit(FRAMES)
            after = frames.result.calibrated_robot()
            rows.append({"label": model.label, "measure": measure, "train": train.label, "eval": judged.label,
                         "joint_side": f"{train.joint_side} -> {judged.joint_side}",
                         "status": fit.result.status.value, "re_registered": _figures(registered),
                         "re_registered_offsets": (None if train.joint_side == judged.joint_side
                                                   else _figures(refit(OFFSETS)[1])),
                         "transfer": _figures(transfer), "base_change": _frame_change(arm.base, after.base),
                         "tool_change": _frame_change(arm.tool, after.tool)})
    return rows


def within_session(robot, model: ModelSpec, measure: str, session: Session, spec: RealStudySpec) -> dict | None:
    """LOO (and k-fold) held-out position errors of ``model`` inside one session (None: unusable)."""
    if not _usable(session, measure):
        return None
    start = START[spec.initial_frames]
    robot = model_robot(robot, model, spec)
    model = for_joint_side(model, session.joint_side)

    def held(splits):
        h = cross_validate(lambda tr: fit_model(robot, model, measure, tr, spec.rotation_scale, spec.iterations,
                                                spec.seed, start),
                           lambda f, Q: f.predict(Q), session.data, splits)
        return h.summary(1.0, 1.0)["position"]

    n = session.data.n_poses
    return {"label": model.label, "measure": measure, "session": session.label, "n": n,
            "loo": held(loo_splits(n)) if spec.loo else None,
            "kfold": held(kfold_splits(n, spec.kfold, spec.seed)) if spec.kfold else None}


def sessions_block(robot, spec: RealStudySpec, sessions, fits) -> dict | None:
    """The ``sessions`` entry of ``results.json`` (None with one session).

    ``fits``: ``{(label, measure): Fit}`` of the models on the first session.
    """
    if len(sessions) < 2:
        return None
    cross, within = [], []
    for measure in spec.measures:
        for model in spec.models:
            cross += cross_session(robot, model, measure, sessions, spec, fits.get((model.label, measure)))
            for s in sessions[1:]:
                w = within_session(robot, model, measure, s, spec)
                if w is not None:
                    within.append(w)
    return {"sessions": [{"label": s.label, "file": s.path, "n": s.data.n_poses, "joint_side": s.joint_side,
                          "orientation": s.data.rotations is not None} for s in sessions],
            "cross": cross, "within": within, "reference": published_figures(spec, cross)}


def published_figures(spec: RealStudySpec, cross) -> list[dict]:
    """The problem file's ``session_reference`` figures with optcal's re-registered position RMS of the
    same model and pair of sessions (``optcal``; None when that pair is not judged)."""
    out = []
    for ref in spec.session_reference:
        row = next((c for c in cross if (c["label"], c["train"], c["eval"]) == (ref["model"], ref["train"], ref["eval"])
                    and c["measure"] == "position"), None)
        out.append({**ref, "optcal": None if row is None else row["re_registered"]["rms"]})
    return out
