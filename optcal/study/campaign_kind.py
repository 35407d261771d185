"""``kind: campaign`` studies: campaigns of several measurement types, real or simulated.

* real data (``fits``): calibrate on one campaign, judge on others by their pivot consistency
  (MUKCa's figure, :mod:`optcal.measures.consistency`), nominal vs calibrated;
* simulation (``designs``): Monte Carlo trials of campaign designs (how many sockets, one plane
  vs three planes), each judged by the held-out tool-point error up to its gauges, with its
  rank and gauges.

Writes ``results.json`` (no wall time: bit-identical reruns), ``timings.json`` and the report that
its kind (:mod:`optcal.kinds.campaign`) passes in (:mod:`optcal.report.campaign_study`) as one
output set (:class:`~optcal.output_set.OutputSet`).
Problem file: :mod:`optcal.study.campaign_file`.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..io_atomic import write_json_atomic
from ..kinematics import kinematics_for
from ..kinematics.sampling import uniform_poses
from ..measures.campaign import load_campaign
from ..measures.consistency import aligned_error, pivot_consistency, removed_percent
from ..measures.fit import fit_campaign
from ..measures.prior import campaign_problem
from ..measures.problem import CampaignProblem
from ..measures.simulate import simulate_campaign
from ..model import ParameterLayout, load_robot
from ..model.joint_terms import wanted_terms, with_joint_terms
from ..output_set import OutputSet
from ..results.campaign import CampaignResults
from .campaign_identifiability import design_identifiability
from .campaign_select import choose_model


def _layout(spec, robot, params=None, field="field 'params'"):
    return ParameterLayout.for_robot(robot, base=spec.base, tool=spec.tool).select(params or spec.params, None,
                                                                                   params_field=field)


def fit_layout(spec, robot, layout, fit, index):
    """The layout of one fit: the study's, or the fit's own ``params`` (its joint terms added)."""
    if fit.get("params") is None:
        return layout
    return _layout(spec, with_joint_terms(robot, wanted_terms(fit["params"])), fit["params"],
                   f"field 'fits[{index}].params'")


def _real_fit(spec, robot, layout, fit, index=0) -> dict:
    base, layout = robot, fit_layout(spec, robot, layout, fit, index)
    robot = layout.robot
    train = load_campaign(fit["train"], robot)
    prior = fit.get("prior") or {}
    problem = campaign_problem(layout, train, prior)
    res = fit_campaign(problem, options={"max_iter": spec.iterations})
    test = None
    if fit.get("candidate"):  # the candidate model when the training data's F test keeps it
        alt = fit_layout(spec, base, layout, {"params": fit["candidate"]["params"]}, index)
        problem, res, test = choose_model(problem, res, alt, load_campaign(fit["train"], alt.robot), prior,
                                          fit["candidate"]["alpha"], spec.iterations)
        layout, robot = problem.layout, problem.layout.robot
        train = problem.campaign
    dp = res.z[: layout.n]
    tests = []
    for path in fit["test"]:
        camp = load_campaign(path, robot)
        nom, cal = pivot_consistency(layout, np.zeros(layout.n), camp), pivot_consistency(layout, dp, camp)
        tests.append({"campaign": Path(path).name, "nominal": nom, "calibrated": cal})
    own, own_nominal = pivot_consistency(layout, dp, train), pivot_consistency(layout, np.zeros(layout.n), train)
    mean = lambda key: float(np.mean([t[key]["mean"] for t in tests])) if tests else None  # noqa: E731
    return {"label": fit["label"], "train": Path(fit["train"]).name,
            "params": fit["candidate"]["params"] if test and test["kept"] else fit.get("params") or spec.params,
            "prior": dict(prior), "candidate_test": test, "status": res.status.value,
            "iterations": res.iterations, "unknowns": problem.n_x, "gauges": res.gauges,
            "train_consistency": own["mean"], "train_consistency_nominal": own_nominal["mean"], "test": tests,
            "test_consistency_nominal": mean("nominal"), "test_consistency": mean("calibrated"),
            # MUKCa's second figure: the mean over placements of the per-placement reduction
            "train_removed_percent": removed_percent([own_nominal["mean"]], [own["mean"]]),
            "test_removed_percent": removed_percent([t["nominal"]["mean"] for t in tests],
                                                    [t["calibrated"]["mean"] for t in tests]),
            "test_distance_error": [d["error"] for t in tests for d in t["calibrated"]["distances"]],
            "test_distance_error_nominal": [d["error"] for t in tests for d in t["nominal"]["distances"]]}


def _design_trials(spec, robot, layout, design, folder) -> dict:
    rng = np.random.default_rng(spec.seed)
    kin = kinematics_for(layout)
    Q = uniform_poses(robot, spec.validation_poses, seed=spec.seed + 1, margin=0.1)
    P_nom = kin.positions(Q, layout.expand(np.zeros(layout.n)))
    errs, noms, ranks, gauges, ident = [], [], [], None, None
    for t in range(spec.trials):
        dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, spec.true_errors["angle"],
                                                   spec.true_errors["length"])
        sub = Path(folder) / f"{design['label'].replace(' ', '_')}_{t}"
        sub.mkdir(parents=True)
        path, _ = simulate_campaign(layout, dp, design["blocks"], sub, noise=spec.noise, seed=spec.seed + 7 * t + 3)
        problem = CampaignProblem(layout, load_campaign(path, robot))
        res = fit_campaign(problem, options={"max_iter": spec.iterations})
        scale = any(w.startswith("length scale") for w in res.gauges)
        P_true, P_fit = (kin.positions(Q, layout.expand(v)) for v in (dp, res.z[: layout.n]))
        errs.append(float(np.max(aligned_error(P_fit, P_true, scale))))
        noms.append(float(np.max(aligned_error(P_nom, P_true, scale))))
        ranks.append(int(problem.gauges.rank))
        gauges = gauges if gauges is not None else res.gauges
        ident = ident if ident is not None else design_identifiability(problem)
    return {"label": design["label"], "blocks": [b["type"] for b in design["blocks"]],
            "rows": int(sum(b.get("rows", 1) for b in design["blocks"])), "trials": spec.trials,
            "gauges": gauges, "max_error_median": float(np.median(errs)),
            "max_error_nominal_median": float(np.median(noms)), "max_error": errs, **ident,
            "rank": int(np.median(ranks))}


def run_campaign_study(spec, problem_path, outdir, write_report):
    """Run a parsed campaign study; ``write_report(results, folder)`` writes its report into the
    staged output set. Returns ``(CampaignResults, timings)``."""
    outputs = OutputSet(outdir, [problem_path, *spec.inputs])
    start = time.perf_counter()
    robot = load_robot(spec.robot_path, spec.chain)
    layout = _layout(spec, robot)
    fits = [_real_fit(spec, robot, layout, f, i) for i, f in enumerate(spec.fits)]
    with tempfile.TemporaryDirectory() as folder:
        designs = [_design_trials(spec, robot, layout, d, folder) for d in spec.designs]
    results = CampaignResults(spec.name, robot.name, robot.length_unit, fits, designs, spec.published)
    timings = {"time_s": time.perf_counter() - start}
    with outputs:
        stage = outputs.start()
        write_json_atomic(stage / "results.json", results.to_json())
        write_json_atomic(stage / "timings.json", timings)
        write_report(results, stage)
        outputs.commit()
    return results, timings
