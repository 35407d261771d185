"""One ``optcal identify`` fit from its options, on any measurement set (issue 22 items 6, 9, 10).

:func:`fit` turns the options into a formulation on the data it is given and solves it with the
defaults of :mod:`optcal.solvers.policy`:

* a robust loss without ``--loss-scale`` takes its scale from the data
  (:func:`optcal.problem.robust.data_loss_scale`, re-estimated from each robust fit);
* ``--lambda evidence`` (the default of ``regularized``, :data:`optcal.solvers.policy.DEFAULT_LAMBDA`)
  takes the lambda of maximum marginal likelihood of the model linearized at the closed-form start,
  the frames-only fit unless the likelihood ratio test of "no joint errors" rejects at 5 %
  (:mod:`optcal.problem.lambda_evidence`); ``--lambda cv`` chooses it by k-fold cross-validation
  on the data (the paired one-standard-error rule, the frames-only fit unless the chosen lambda
  beats it at the 5 % level) (:func:`optcal.problem.lambda_choice.cross_validated_lambda`);
  ``gcv`` / ``lcurve`` / a number as before;
* ``--prior length=S,angle=A`` is the MAP fit of stated tolerances: ``S = 1 / tolerance`` per
  joint parameter and ``lam = sigma^2``, the stated ``--sigma-position`` or the residual variance
  of a frames-only fit (the real-data study's ``prior`` model, :mod:`optcal.study.realdata_fit`);
* ``--bound-length`` / ``--bound-angle`` bound lengths and angles separately.

Because the whole choice is made on the data passed in, :func:`cross_validation` (``--cv loo|K``)
refits it on every training fold: the held-out error is that of the procedure, hyper-parameters
included.
"""
from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from ..checks import option, option_integer, option_number
from ..errors import ProblemError
from ..problem import CalibrationProblem, Formulation
from ..problem.diagnostics import check_units
from ..lazy import lazy_module
from ..solvers.policy import DEFAULT_LAMBDA, solve_with_defaults
from ..problem.robust import data_loss_scale

if TYPE_CHECKING:
    from ..problem import crossval, lambda_choice, lambda_evidence
else:  # a lambda chosen on the data, --cv: only then (start-up; lambda_evidence loads scipy.stats)
    crossval, lambda_choice = lazy_module("optcal.problem.crossval"), lazy_module("optcal.problem.lambda_choice")
    lambda_evidence = lazy_module("optcal.problem.lambda_evidence")

SCALE_ROUNDS = 5
"""Robust fits at most, re-estimating the loss scale from each one's residuals."""
LAMBDA_WORDS = ("gcv", "lcurve", "cv", "evidence")
EVIDENCE_PASSES = 3
"""Re-linearizations of the evidence at the regularized fit (:func:`_evidence`)."""
EVIDENCE_SETTLED = 1.1
"""Ratio of two passes' lambdas below which the choice has settled."""


@dataclasses.dataclass(frozen=True, eq=False)
class FitSettings:
    """What the options fix before any data is seen.

    Attributes
    ----------
    layout : ParameterLayout
    measure : {'position', 'pose'}
    formulation : Formulation
        With ``lam`` None when it is chosen on the data (``lam_spec``).
    lam_spec : None, float or {'gcv', 'lcurve', 'cv'}
    prior : tuple ``(length_tol, angle_tol)`` (robot length unit, radians) or None
    scale_from_data : bool
        Robust loss without ``--loss-scale``.
    noise : NoiseModel
    solver : str or None
    options : dict
        Solver options (``max_iter``, ``validation``).
    """

    layout: object
    measure: str
    formulation: Formulation
    lam_spec: object
    prior: tuple | None
    scale_from_data: bool
    noise: object
    solver: str | None
    options: dict


def _pairs(text: str, name: str, keys=("length", "angle")) -> dict:
    """``length=S,angle=A`` as ``{key: positive float}`` (ProblemError naming ``name``)."""
    out = {}
    for part in str(text).split(","):
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep or key not in keys or key in out:
            raise ProblemError(f"{option(name)}: expected {'=..,'.join(keys)}=.. (e.g. length=0.0005,angle=0.003), "
                               f"got {text!r}")
        out[key] = option_number(value.strip(), name, lo=0.0, lo_open=True)
    if set(out) != set(keys):
        raise ProblemError(f"{option(name)}: give both {' and '.join(keys)}, got {text!r}")
    return out


def _bounds(args, layout):
    """``--bound`` (one number) or ``--bound-length`` / ``--bound-angle`` (``{name: bound}``, file units)."""
    bound = None if args.bound is None else option_number(args.bound, "--bound", lo=0.0, lo_open=True)
    by_kind = {kind: None if text is None else option_number(text, opt, lo=0.0, lo_open=True)
               for kind, text, opt in (("length", args.bound_length, "--bound-length"),
                                       ("angle", args.bound_angle, "--bound-angle"))}
    if by_kind["length"] is None and by_kind["angle"] is None:
        return bound
    if args.formulation != "bounded":
        given = "--bound-length" if by_kind["length"] is not None else "--bound-angle"
        raise ProblemError(f"{option(given)}: only with --formulation bounded")
    out = {}
    for k, name in enumerate(layout.names):
        if layout.frame_mask[k]:
            continue  # the frames stay free (nuisance parameters)
        b = by_kind["angle" if layout.angle_mask[k] else "length"]
        b = bound if b is None else b
        if b is not None:
            out[name] = b
    return out


def settings_from_args(args, layout, noise, solver, options, keep) -> FitSettings:
    """The :class:`FitSettings` of the parsed options (ProblemError for bad combinations)."""
    kind = args.formulation
    robot = layout.robot
    if kind == "bounded" and args.bound is None and args.bound_length is None and args.bound_angle is None:
        raise ProblemError(f"{option('--bound')}: required with --formulation bounded (one bound on every "
                           "joint error, or --bound-length / --bound-angle, robot file units)")
    prior = None
    if args.prior is not None:
        if kind != "regularized":
            raise ProblemError(f"{option('--prior')}: only with --formulation regularized")
        if args.lam is not None:
            raise ProblemError(f"{option('--prior')}: sets lambda itself (the noise variance); drop --lambda")
        tol = _pairs(args.prior, "--prior")
        prior = (tol["length"], tol["angle"] / robot.angle_factor)
    lam_spec = args.lam
    if lam_spec is not None and lam_spec not in LAMBDA_WORDS:
        lam_spec = option_number(lam_spec, "--lambda", lo=0.0)
    if lam_spec in ("cv", "evidence") and kind != "regularized":
        raise ProblemError(f"{option('--lambda')}: {lam_spec} chooses the weight of --formulation regularized only; "
                           f"give {kind} a number")
    if kind == "regularized" and lam_spec is None and prior is None:
        lam_spec = DEFAULT_LAMBDA
    if args.loss_scale is not None and args.loss == "linear":
        raise ProblemError(f"{option('--loss-scale')}: only meaningful with --loss huber or --loss cauchy")
    scale = 1.0 if args.loss_scale is None else option_number(args.loss_scale, "--loss-scale", lo=0.0, lo_open=True)
    lam = lam_spec if isinstance(lam_spec, float) or lam_spec in ("gcv", "lcurve") else None
    if kind == "regularized" and lam is None:
        lam = 0.0  # a placeholder: chosen on the data by fit()
    formulation = Formulation(kind, lam=lam, bounds=_bounds(args, layout), loss=args.loss, loss_scale=scale,
                              keep=keep)
    return FitSettings(layout, args.measure, formulation, lam_spec, prior,
                       formulation.is_robust and args.loss_scale is None, noise, solver, dict(options))


def _solve(settings, ms, formulation, options=None):
    problem = CalibrationProblem(settings.layout, ms, settings.measure, formulation, noise=settings.noise)
    check_units(problem)
    return solve_with_defaults(problem, settings.solver, settings.options if options is None else options)


def scale_from_fits(formulation, scale_of):
    """``(formulation with the loss scale from the data, the scale, fits)``: ``scale_of(f)`` fits
    ``f`` and returns the scale its residuals give; a least-squares fit first, whose residuals
    outliers inflate, then each robust fit's until the scale changes by less than 10 % (at most
    :data:`SCALE_ROUNDS` fits). Shared by CSV data and campaigns (:mod:`optcal.cli.campaign`)."""
    current = dataclasses.replace(formulation, loss="linear", loss_scale=1.0)
    scale = None
    for rounds in range(1, SCALE_ROUNDS + 1):
        new = scale_of(current)
        done = scale is not None and abs(new - scale) <= 0.1 * scale
        scale, current = new, dataclasses.replace(formulation, loss_scale=new)
        if done:
            break
    return current, scale, rounds


def _scale(settings, ms, formulation, notes):
    """``formulation`` with the robust-loss scale from the data (:func:`scale_from_fits`)."""
    options = {**settings.options, "validation": None}
    sigmas = []

    def scale_of(current):
        result, problem, _ = _solve(settings, ms, current, options)
        new, sigma = data_loss_scale(problem.pose_norms(problem.data_residual(result.x)), problem.rows_per_pose)
        sigmas.append(sigma)
        return new

    current, scale, rounds = scale_from_fits(formulation, scale_of)
    sigma = sigmas[-1]
    if notes is not None:
        unit = settings.layout.robot.length_unit
        notes["notes"].append(f"--loss {formulation.loss}: scale {scale:.4g} {unit} from the data (95 % of inlier "
                              f"poses below it; sigma {sigma:.4g} {unit} = median pose residual / chi median, "
                              f"{rounds} fits); --loss-scale sets it")
        notes["json"]["loss_scale"] = {"value": scale, "source": "data", "sigma": sigma, "unit": unit,
                                       "fits": rounds}
    return current


def _predict(fitted, Q):
    result, problem, _ = fitted
    return problem.predict_poses(result.x, Q)


def _lambda(settings, ms, formulation, notes):
    """``formulation`` with lambda chosen on ``ms`` (``evidence``, ``cv``) or the MAP prior (``--prior``)."""
    options = {**settings.options, "validation": None}
    if settings.prior is not None:
        scaling = lambda_choice.prior_scaling(settings.layout, *settings.prior)
        sigma = settings.noise.position
        if sigma is None:
            frames = settings.layout.select("frames") if settings.layout.calibrates_base or \
                settings.layout.calibrates_tool else None
            if frames is None:
                raise ProblemError(f"{option('--prior')}: needs --sigma-position, or a calibrated frame (--base / "
                                   f"--tool) whose frames-only fit gives the noise")
            plain = Formulation("full")
            fr = CalibrationProblem(frames, ms, settings.measure, plain, noise=settings.noise)
            result, fr, _ = solve_with_defaults(fr, None, options)
            lam, source = lambda_choice.residual_variance(fr, result.x), "residual variance of the frames-only fit"
        else:
            lam, source = sigma * sigma, "stated --sigma-position squared"
        if notes is not None:
            notes["json"]["prior"] = {"length": settings.prior[0], "angle": settings.prior[1], "lambda": lam,
                                      "lambda_source": source}
        return dataclasses.replace(formulation, lam=lam, scaling=scaling)
    if settings.lam_spec == "evidence":
        return _evidence(settings, ms, formulation, notes)
    if settings.lam_spec != "cv":
        return formulation
    frames = _frames_only(settings)

    def fit_lam(train, v):
        if v == lambda_choice.CV_GRID[-1] and frames is not None:  # the strongest prior: the frames-only fit itself
            return _solve(frames, train, frames.formulation, options)
        return _solve(settings, train, dataclasses.replace(formulation, lam=v), options)

    lam, scores = lambda_choice.cross_validated_lambda(fit_lam, _predict, ms)
    edge = "lower" if lam == scores[0]["lambda"] else None  # the top is frames only, lam -> infinity
    if notes is not None:
        notes["json"]["lambda_cv"] = {"lambda": lam, "folds": min(lambda_choice.CV_FOLDS, ms.n_poses),
                                      "rule": lambda_choice.CV_RULE, "edge": edge,
                                      "scores": scores}
        notes["notes"] += [lambda_choice.edge_warning("cv", lam, edge)] if edge else []
    return dataclasses.replace(formulation, lam=lam)


def _evidence(settings, ms, formulation, notes):
    """``formulation`` with the lambda of maximum marginal likelihood (``lam = inf``: frames only),
    :func:`optcal.problem.lambda_evidence.choose_lambda_evidence` at the closed-form start, then
    again at the fit of the lambda chosen (MacKay 1992's re-estimation; at most
    :data:`EVIDENCE_PASSES` times, until lambda moves by less than :data:`EVIDENCE_SETTLED`): far
    from the nominal robot (a measurement frame metres away, a tool the start only guesses) the
    start's linearization overstates the noise and so the lambda."""
    problem = CalibrationProblem(settings.layout, ms, settings.measure, dataclasses.replace(formulation, lam=0.0),
                                 noise=settings.noise)
    choice = lambda_evidence.choose_lambda_evidence(problem)
    for _ in range(EVIDENCE_PASSES):  # MacKay's re-estimation: linearized again at the fit of the lambda chosen
        if choice["frames_only"]:
            break
        x = _solve(settings, ms, dataclasses.replace(formulation, lam=choice["lam"]))[0].x
        again = lambda_evidence.choose_lambda_evidence(problem, x)
        settled = again["frames_only"] == choice["frames_only"] and (
            again["frames_only"] or abs(math.log(again["lam"] / choice["lam"])) < math.log(EVIDENCE_SETTLED))
        choice = again
        if settled:
            break
    # frames only: the strongest weight of the cv grid stands for lam = inf (fit() then fits the frames alone)
    lam = lambda_choice.CV_GRID[-1] if choice["frames_only"] else choice["lam"]
    if notes is not None:
        notes["json"]["lambda_evidence"] = {**{k: None if v == float("inf") else v for k, v in choice.items()},
                                            "rule": lambda_evidence.EVIDENCE_RULE}
        notes["notes"] += [lambda_choice.edge_warning("evidence", lam, choice["edge"])] if choice["edge"] else []
    return dataclasses.replace(formulation, lam=lam)


def _frames_only(settings):
    """The settings of the frames-only fit (``--params frames``, reduced), or None without frames."""
    layout = settings.layout
    if not (layout.calibrates_base or layout.calibrates_tool):
        return None
    f = settings.formulation
    return dataclasses.replace(settings, layout=layout.select("frames"), lam_spec=None,
                               formulation=Formulation("reduced", loss=f.loss, loss_scale=f.loss_scale))


def fit(settings: FitSettings, ms, notes: dict | None = None):
    """``(result, problem, VarianceComponents)`` of the options' fit on ``ms``; ``notes`` (a dict
    with a ``notes`` list of warnings and a ``json`` dict) collects what was chosen."""
    formulation = settings.formulation
    if settings.scale_from_data:
        formulation = _scale(settings, ms, formulation, notes)
    if formulation.kind == "regularized":
        formulation = _lambda(settings, ms, formulation, notes)
        frames = _frames_only(settings)
        if (settings.lam_spec in ("cv", "evidence") and formulation.lam == lambda_choice.CV_GRID[-1]
                and frames is not None):
            # the frames-only end chosen: the joint errors stay at the prior's mean (0), the fit is the
            # frames-only fit (the calibrated file holds the nominal joints)
            if notes is not None:
                why = ("no lambda beats the frames-only fit on held-out poses" if settings.lam_spec == "cv" else
                       "the likelihood ratio test does not reject 'no joint errors' at 5 %")
                notes["notes"].append(f"--lambda {settings.lam_spec}: {why}; the joint errors stay at 0 (the "
                                      f"frames-only fit)")
            return _solve(frames, ms, frames.formulation)
    solved = _solve(settings, ms, formulation)
    choice = getattr(solved[1], "lambda_choice", None)  # gcv / lcurve: chosen by the problem
    if notes is not None and getattr(choice, "edge", None):
        notes["notes"].append(lambda_choice.edge_warning(choice.method, choice.lam, choice.edge))
    return solved


def cv_splits(text: str, n: int):
    """``--cv loo`` (leave-one-out) or ``--cv K`` (K-fold, seed 0)."""
    if text == "loo":
        return "loo", crossval.loo_splits(n)
    k = option_integer(text, "--cv", lo=2, hi=max(n, 2))
    return f"{k}-fold", crossval.kfold_splits(n, k, 0)


def cross_validation(settings: FitSettings, ms, text: str) -> dict:
    """``--cv``: the held-out errors of the whole fit procedure refitted on every training fold
    (:func:`optcal.problem.crossval.cross_validate`), in robot units."""
    method, splits = cv_splits(text, ms.n_poses)
    quiet = dataclasses.replace(settings, options={**settings.options, "validation": None})
    held = crossval.cross_validate(lambda train: fit(quiet, train), _predict, ms, splits)
    robot = settings.layout.robot
    statuses = [m[0].status.value for m in held.models]
    return {"method": method, **held.summary(1.0, robot.angle_factor),
            "fold_status": {s: statuses.count(s) for s in sorted(set(statuses))},
            "units": {"length": robot.length_unit, "angle": robot.angle_unit}}
