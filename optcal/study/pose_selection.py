"""Pose-selection studies (problem files with ``kind: pose_selection``): random versus selected
calibration pose sets, held-out position error and parameter error versus the pose count.

The study runs the ordinary study runner (:func:`optcal.study.runner.run_study`) once per
selection method on a document built from this file: ``calibration.sampler`` is ``uniform``
for the random baseline and ``design`` (:func:`optcal.analysis.design.design_poses`, DETMAX for
O1, exchange for O2..O5, from ``candidates`` random poses) otherwise, and
``sweep: {calibration_poses: pose_counts}``. Every method uses the same study seed, so trial
``k`` has the same true errors, joint and measurement noise streams and validation poses for
every method (common random numbers); its random pose set and its candidate set are fresh per
trial (the calibration stream of trial ``k``). Selection changes which poses are measured, nothing
else.

Problem file (YAML, safe loader; paths relative to the problem file)::

    kind: pose_selection                   # required
    name: pose-selection                   # optional, default the file stem
    robot: ../yaml_robots/zhang2022_6r.yaml
    measure: position
    true_errors: {values: {...}}           # as in a simulation file (README, "Problem file reference")
    noise: {joint: {...}, measurement: {...}}
    validation: {count: 60, seed: 2023}
    grid: [{formulation: reduced, solver: gauss-newton}]   # exactly one entry (the default)
    iterations: 10
    tolerance: 1.0e-6
    trials: 20
    seed: 2022
    pose_counts: [10, 15, 20, 30, 50, 100] # required: calibration pose counts
    methods: [random, O1, O5]              # 'random' (required, the baseline) and indices O1..O5
    candidates: 2000                       # random candidate poses per trial for the designs
    margin: 0.0                            # joint-range margin of random and candidate poses
    index_trials: 5                        # trials whose pose sets' indices are reported
    report: {figures: true}

``base``, ``tool``, ``backend``, ``description`` and ``reference`` are passed on as well;
``calibration``, ``sweep`` and ``analysis`` are set by the study.

Outputs (``OUTDIR``)
    ``runs/<method>/``: each method's runner output (``results.json``, journal);
    ``results.json``: per (pose count, method) Monte Carlo statistics
    (:func:`optcal.study.stats.summarize`) of the held-out mean position error, of the RMS
    error of the identifiable combinations (lengths and angles separately, robot file units)
    and of the observability indices of the pose sets, plus paired comparisons with the
    random baseline; no wall times (bit-identical across runs and worker counts);
    ``timings.json``; ``report.md``; ``figures/pose_selection.png``.

Parameter error
    For trial ``k`` the identified combinations ``c_hat`` and their true values ``c`` (paper
    eq. 42, the runner's ``combinations`` and ``true_combinations``) give
    ``e_len = sqrt(mean_{i in lengths} (c_hat_i - c_i)^2)`` and the same over the angles
    (Zhang, Guo & Li, IEEE Access 2022; the indices: Joubair & Bonev 2013, Sun & Hollerbach
    2008, see ``docs/observability.md``).
"""
from __future__ import annotations

import copy
import time
from pathlib import Path

import numpy as np

from ..io_atomic import write_json_atomic
from ..model.layout import is_angle
from ..io_read import file_sha256
from ..limits import MAX_CANDIDATES, MAX_LIST, MAX_POSES
from .schema import ProblemChecks, parse_problem
from .stats import summarize

INDICES = ("O1", "O2", "O3", "O4", "O5")
PASSED = ("name", "description", "robot", "measure", "base", "tool", "true_errors", "validation", "noise",
          "grid", "iterations", "tolerance", "trials", "seed", "backend", "reference")
OWN = ("kind", "pose_counts", "methods", "candidates", "margin", "index_trials", "report")
SET_HERE = ("calibration", "sweep", "analysis")
DEFAULT_GRID = [{"formulation": "reduced", "solver": "gauss-newton"}]
MEASURES = ("position", "length", "angle")
"""Per-trial error measures: held-out mean position error, RMS length / angle combination error;
pose measurements add ``rotation``, the held-out mean orientation error (rad)."""


# ---- the problem file ----------------------------------------------------------------------
def method_label(method: str) -> str:
    """``'random'``, ``'DETMAX-O1'`` or ``'exchange-O<k>'``."""
    if method == "random":
        return "random"
    return f"DETMAX-{method}" if method == "O1" else f"exchange-{method}"


def _methods(ctx: ProblemChecks, value) -> list:
    """``methods``: unique names of random and O1..O5, random first."""
    if not isinstance(value, list) or not value:
        ctx.fail("methods", f"expected a non-empty list of random, {', '.join(INDICES)}, got {value!r}")
    for k, m in enumerate(value):
        ctx.choice(m, f"methods[{k}]", ("random",) + INDICES)
    if len(set(value)) != len(value):
        ctx.fail("methods", "duplicate methods")
    if "random" not in value:
        ctx.fail("methods", "must include 'random' (the baseline the selected sets are compared with)")
    return ["random"] + [m for m in value if m != "random"]


def _pose_counts(ctx: ProblemChecks, value) -> list:
    """``pose_counts``: unique positive integers, ascending."""
    if not isinstance(value, list) or not value:
        ctx.fail("pose_counts", f"expected a non-empty list of pose counts, got {value!r}")
    if isinstance(value, list) and len(value) > MAX_LIST:
        ctx.fail("pose_counts", f"{len(value)} values, at most {MAX_LIST}")
    counts = [ctx.integer(v, f"pose_counts[{k}]", lo=1, hi=MAX_POSES) for k, v in enumerate(value)]
    if len(set(counts)) != len(counts):
        ctx.fail("pose_counts", "duplicate values")
    return sorted(counts)


def method_document(doc: dict, method: str, counts, candidates: int, margin: float) -> dict:
    """The simulation document of one method (see the module docstring).

    Parameters
    ----------
    doc : dict
        The pose-selection document; the keys of :data:`PASSED` are copied.
    method : str
        ``'random'`` (uniform sampler) or an index ``'O1'`` .. ``'O5'`` (design sampler).
    counts : sequence of int
        Pose counts, the ``calibration_poses`` sweep.
    candidates : int
        Random candidates per design.
    margin : float
        Joint-range margin of the random and candidate poses.

    Returns
    -------
    dict
        A document for :func:`optcal.study.schema.parse_problem`.
    """
    sim = {k: copy.deepcopy(v) for k, v in doc.items() if k in PASSED}
    sim.setdefault("grid", copy.deepcopy(DEFAULT_GRID))
    sim["name"] = f"{doc.get('name', 'pose-selection')}-{method_label(method)}"
    cal = {"count": max(counts), "margin": margin}
    if method == "random":
        cal["sampler"] = "uniform"
    else:
        cal.update(sampler="design", index=method, candidates=candidates)
    sim.update(calibration=cal, sweep={"calibration_poses": list(counts)}, analysis="study",
               report={"figures": False, "history_trials": 0})
    return sim


def parse_pose_selection(doc, path, trials: int | None = None) -> dict:
    """Validate a ``kind: pose_selection`` document.

    Parameters
    ----------
    doc : dict
        The parsed problem file.
    path : str or Path
    trials : int, optional
        Overrides the file's ``trials`` (``optcal run --trials``).

    Returns
    -------
    dict
        ``name``, ``counts`` (ascending), ``methods`` (random first), ``candidates``,
        ``margin``, ``index_trials``, ``figures`` and ``specs`` (one
        :class:`~optcal.study.spec.StudySpec` per method, same order).

    Raises
    ------
    ProblemError
        One line naming the file and the field.
    """
    from ..analysis.observability import reduced_layout
    from ..kinematics import rows_per_pose

    ctx = ProblemChecks(path)
    if not isinstance(doc, dict):
        ctx.fail(None, f"expected a mapping at the top level, got {type(doc).__name__}")
    for key in SET_HERE:
        if key in doc:
            ctx.fail(key, "set by the pose-selection study (use pose_counts, methods, candidates, margin)")
    ctx.mapping(doc, None, PASSED + OWN, required=("robot", "pose_counts", "methods"))
    ctx.choice(doc.get("kind"), "kind", ("pose_selection",))
    counts = _pose_counts(ctx, doc["pose_counts"])
    methods = _methods(ctx, doc["methods"])
    candidates = ctx.integer(doc.get("candidates", 2000), "candidates", lo=max(counts), hi=MAX_CANDIDATES)
    margin = ctx.number(doc.get("margin", 0.0), "margin", lo=0.0, hi=0.49)
    report = ctx.mapping(doc.get("report", {}) or {}, "report", ("figures",))
    figures = ctx.boolean(report.get("figures", True), "report.figures")
    specs = [parse_problem(method_document(doc, m, counts, candidates, margin), path, check_pose_counts=False)
             for m in methods]  # pose counts are checked below, against the identifiable set
    if trials is not None:
        specs = [s.with_trials(trials) for s in specs]
    if len(specs[0].grid) != 1:
        ctx.fail("grid", f"expected exactly one formulation x solver entry, got {len(specs[0].grid)}")
    n_trials = specs[0].trials
    index_trials = ctx.integer(doc.get("index_trials", min(5, n_trials)), "index_trials", lo=0)
    n_id = reduced_layout(specs[0].layout, specs[0].measure).n
    rows = rows_per_pose(specs[0].measure)
    if counts[0] * rows < n_id:
        ctx.fail("pose_counts", f"{counts[0]} poses x {rows} rows < {n_id} identifiable parameters "
                                f"(use at least {-(-n_id // rows)} poses)")
    return {"name": ctx.string(doc.get("name", Path(str(path)).stem), "name"), "counts": counts,
            "methods": methods, "candidates": candidates, "margin": margin,
            "index_trials": min(index_trials, n_trials), "figures": figures, "specs": specs}


# ---- per-trial measures --------------------------------------------------------------------
def combination_errors(record: dict) -> tuple:
    """RMS error of the identifiable combinations of one trial's (only) grid entry.

    Parameters
    ----------
    record : dict
        A trial record of :func:`optcal.study.runner.run_trial`.

    Returns
    -------
    (float or None, float or None)
        Lengths (robot length unit) and angles (robot angle unit, file units); None when the
        identification failed or there is no combination of that kind.
    """
    entry = record["entries"][0]
    true = record.get("true_combinations") or {}
    found = entry.get("combinations") or {}
    if entry.get("after") is None or not true:
        return None, None
    out = []
    for angle in (False, True):
        e = [found[n] - v for n, v in true.items() if is_angle(n) == angle and found.get(n) is not None]
        out.append(float(np.sqrt(np.mean(np.square(e)))) if e else None)
    return tuple(out)


def trial_measures(records) -> dict:
    """Per-trial measures of one (method, pose count), trial order.

    Returns
    -------
    dict
        ``{"position": [...], "length": [...], "angle": [...]}`` (lists of float or None),
        see :data:`MEASURES`, and ``"rotation"`` (rad) for pose measurements.
    """
    records = sorted(records, key=lambda r: r["trial"])
    pos = [None if r["entries"][0].get("after") is None else r["entries"][0]["after"]["mean"] for r in records]
    comb = [combination_errors(r) for r in records]
    out = {"position": pos, "length": [c[0] for c in comb], "angle": [c[1] for c in comb]}
    if any("before_rotation" in r for r in records):  # pose measurements
        out["rotation"] = [None if r["entries"][0].get("after_rotation") is None
                           else r["entries"][0]["after_rotation"]["mean"] for r in records]
    return out


def set_indices(spec, case_index: int, trials: int) -> dict:
    """Observability indices of the calibration pose sets of the first ``trials`` trials.

    The poses are those the runner's trials use (:func:`optcal.study.simulate.simulate_trial`);
    the indices are of the scaled, reduced Jacobian
    (:func:`optcal.analysis.observability.pose_set_observability`).

    Returns
    -------
    dict
        ``{index name: summarize(...)}`` for O1..O5 and ``condition_number``.
    """
    from ..analysis.observability import pose_set_observability
    from .simulate import simulate_trial

    case = spec.cases[case_index]
    sets = [pose_set_observability(spec.layout, simulate_trial(spec, t, case).calibration.q, spec.measure)
            for t in range(trials)]
    return {k: summarize([s.as_dict()[k] for s in sets]) for k in INDICES + ("condition_number",)}


def paired(method: list, baseline: list) -> dict:
    """Paired comparison of per-trial values with the baseline's (same trials, same noise).

    Returns
    -------
    dict
        ``ratio``: mean over trials of the method / mean of the baseline; ``wins``: fraction of
        trials where the method's value is below the baseline's; ``n``: trials compared.
    """
    pairs = [(a, b) for a, b in zip(method, baseline) if a is not None and b is not None]
    if not pairs:
        return {"ratio": None, "wins": None, "n": 0}
    a, b = np.array(pairs, dtype=float).T
    return {"ratio": float(a.mean() / b.mean()), "wins": float(np.mean(a < b)), "n": len(pairs)}


# ---- running -------------------------------------------------------------------------------
def _method_results(study: dict, executor, outdir: Path, resume: bool, progress: bool) -> list:
    """Run every method's spec; per method ``(results.json dict, {case: [records]})``."""
    from .runner import Journal, run_study

    out = []
    for method, spec in zip(study["methods"], study["specs"]):
        rundir = outdir / "runs" / method_label(method)
        results, _ = run_study(spec, rundir, executor=executor, resume=resume, progress=progress)
        records = Journal(rundir, spec).load()
        by_case = {c: [records[(c, t)] for t in range(spec.trials)] for c in range(len(spec.cases))}
        out.append((results, by_case))
    return out


def all_set_indices(study: dict, progress: bool = False) -> dict:
    """:func:`set_indices` of every (method, pose count), ``{(method position, case): dict}``.

    Run before the trials: the designed sets computed here stay in
    :mod:`optcal.study.simulate`'s design cache, which forked worker processes inherit.
    ``progress``: a tqdm bar on stderr (pose designs take seconds each).
    """
    import sys

    from tqdm import tqdm

    n = study["index_trials"]
    tasks = [(m, ci) for m, spec in enumerate(study["specs"]) for ci in range(len(spec.cases))]
    out = {}
    with tqdm(total=len(tasks), desc="pose sets (indices)", unit="set", file=sys.stderr,
              disable=not progress or not n) as bar:
        for m, ci in tasks:
            out[(m, ci)] = set_indices(study["specs"][m], ci, n) if n else None
            bar.update()
    return out


def _row(study, m, ci, results, by_case, base_measures, indices) -> dict:
    """The ``results.json`` row of method ``m`` at pose count ``ci`` (statistics, paired comparison)."""
    spec = study["specs"][m]
    measures = trial_measures(by_case[ci])
    entry = [e for e in results["entries"] if e["case"] == spec.cases[ci].label][0]
    row = {"method": method_label(study["methods"][m]), "count": study["counts"][ci],
           "status": entry["status"], "per_trial": measures,
           **{k: summarize(v) for k, v in measures.items()},
           "position_max": entry["after"]["stats"]["max"],
           "indices": indices[(m, ci)]}
    if m > 0:
        row["vs_random"] = {k: paired(measures[k], base_measures[ci][k]) for k in measures}
    return row


def _consistent(per_method, rtol: float = 1e-9) -> bool:
    """Every method's runner chose the same identifiable combinations, with the same true values
    up to round-off (trial 0; each worker runs its own redundancy analysis)."""
    first = [r[1][0][0].get("true_combinations") or {} for r in per_method]
    ref = first[0]
    return bool(ref) and all(f.keys() == ref.keys() and
                             all(abs(f[k] - v) <= rtol * max(1.0, abs(v)) for k, v in ref.items())
                             for f in first)


def combine(study: dict, per_method, indices: dict, problem_path) -> dict:
    """``results.json`` of the study from each method's runner output (see the module docstring)."""
    base_results = per_method[0][0]
    base_measures = [trial_measures(per_method[0][1][ci]) for ci in range(len(study["counts"]))]
    rows = [_row(study, m, ci, res, by_case, base_measures, indices)
            for ci in range(len(study["counts"])) for m, (res, by_case) in enumerate(per_method)]
    spec = study["specs"][0]
    digest = file_sha256(problem_path)
    return {
        "optcal_version": base_results["optcal_version"], "versions": base_results["versions"],
        "problem": {"name": study["name"], "kind": "pose_selection", "file": str(problem_path), "sha256": digest,
                    "description": spec.description, "robot_file": spec.robot.source},
        "seeds": base_results["seeds"], "trials": spec.trials, "robot": spec.robot.name,
        "measure": spec.measure, "length_unit": spec.robot.length_unit,
        "angle_unit": spec.robot.angle_unit,
        "solver": spec.grid[0].label, "pose_counts": study["counts"],
        "methods": [method_label(m) for m in study["methods"]], "candidates": study["candidates"],
        "validation_poses": spec.validation.count, "index_trials": study["index_trials"],
        "identifiable": [n for n in spec.layout.names if n in base_results["cases"][0]["true_combinations"]["mean"]],
        "combinations_consistent": _consistent(per_method),
        "before": base_results["cases"][0]["before"]["mean"],
        "before_rotation": ((base_results["entries"][0].get("rotation") or {}).get("before") or {}).get("mean"),
        "measures": list(base_measures[0]),
        "rows": rows,
    }


def run_pose_selection_study(doc, problem_path, outdir, *, executor=None, trials=None, resume=False,
                             progress=False) -> dict:
    """Run a ``kind: pose_selection`` problem file; write the outputs of the module docstring.

    Parameters
    ----------
    doc : dict
        The parsed problem file.
    problem_path : str or Path
    outdir : str or Path
    executor : optional
        An executor of :mod:`optcal.study.executors` (default: :func:`make_executor` defaults);
        not closed here.
    trials : int, optional
        Overrides the file's trials.
    resume, progress : bool
        Passed to :func:`optcal.study.runner.run_study` for every method.

    Returns
    -------
    dict
        What ``results.json`` holds.
    """
    return run_parsed_pose_selection(parse_pose_selection(doc, problem_path, trials), problem_path, outdir,
                                     executor=executor, resume=resume, progress=progress)


def run_parsed_pose_selection(study: dict, problem_path, outdir, *, executor=None, resume=False,
                              progress=False) -> dict:
    """:func:`run_pose_selection_study` of a parsed problem file (:func:`parse_pose_selection`)."""
    from .executors import make_executor
    from .output_set import OutputSet
    from .runner import study_inputs

    start = time.perf_counter()
    outdir = Path(outdir)
    outputs = OutputSet(outdir, [problem_path, *study_inputs(study["specs"][0])])
    own = executor is None
    if own:
        executor = make_executor(n_tasks=study["specs"][0].trials * len(study["counts"]))
    indices = all_set_indices(study, progress)
    try:
        per_method = _method_results(study, executor, outdir, resume, progress)
    finally:
        if own:
            executor.close()
    results = combine(study, per_method, indices, problem_path)
    from ..report.pose_selection import write_pose_selection_report

    with outputs:
        stage = outputs.start()
        write_json_atomic(stage / "results.json", results)
        write_pose_selection_report(results, stage, study["figures"])
        write_json_atomic(stage / "timings.json", {"elapsed_s": time.perf_counter() - start,
                                                   "executor": getattr(executor, "name", "?"),
                                                   "workers": int(getattr(executor, "workers", 1))})
        outputs.commit()
    return results


__all__ = ["combine", "parse_pose_selection", "run_parsed_pose_selection", "run_pose_selection_study",
           "trial_measures"]
