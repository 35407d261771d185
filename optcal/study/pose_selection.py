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
    true_errors: {values: {...}}           # as in a simulation file (docs/problem_files.md)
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

from ..io_atomic import write_bytes_atomic, write_json_atomic, write_text_atomic
from ..model.layout import is_angle
from ..io_read import file_sha256
from ..limits import MAX_CANDIDATES, MAX_LIST, MAX_POSES
from .schema import _Ctx, parse_problem
from .stats import summarize

INDICES = ("O1", "O2", "O3", "O4", "O5")
PASSED = ("name", "description", "robot", "measure", "base", "tool", "true_errors", "validation", "noise",
          "grid", "iterations", "tolerance", "trials", "seed", "backend", "reference")
OWN = ("kind", "pose_counts", "methods", "candidates", "margin", "index_trials", "report")
SET_HERE = ("calibration", "sweep", "analysis")
DEFAULT_GRID = [{"formulation": "reduced", "solver": "gauss-newton"}]
FIGURE = "pose_selection.png"
MEASURES = ("position", "length", "angle")
"""Per-trial error measures: held-out mean position error, RMS length / angle combination error."""


# ---- the problem file ----------------------------------------------------------------------
def method_label(method: str) -> str:
    """``'random'``, ``'DETMAX-O1'`` or ``'exchange-O<k>'``."""
    if method == "random":
        return "random"
    return f"DETMAX-{method}" if method == "O1" else f"exchange-{method}"


def _methods(ctx: _Ctx, value) -> list:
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


def _pose_counts(ctx: _Ctx, value) -> list:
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
        :class:`~optcal.study.schema.StudySpec` per method, same order).

    Raises
    ------
    ProblemError
        One line naming the file and the field.
    """
    from ..analysis.observability import reduced_layout
    from ..kinematics import rows_per_pose

    ctx = _Ctx(path)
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
        see :data:`MEASURES`.
    """
    records = sorted(records, key=lambda r: r["trial"])
    pos = [None if r["entries"][0].get("after") is None else r["entries"][0]["after"]["mean"] for r in records]
    comb = [combination_errors(r) for r in records]
    return {"position": pos, "length": [c[0] for c in comb], "angle": [c[1] for c in comb]}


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


def all_set_indices(study: dict) -> dict:
    """:func:`set_indices` of every (method, pose count), ``{(method position, case): dict}``.

    Run before the trials: the designed sets computed here stay in
    :mod:`optcal.study.simulate`'s design cache, which forked worker processes inherit.
    """
    n = study["index_trials"]
    return {(m, ci): set_indices(spec, ci, n) if n else None
            for m, spec in enumerate(study["specs"]) for ci in range(len(spec.cases))}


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
        row["vs_random"] = {k: paired(measures[k], base_measures[ci][k]) for k in MEASURES}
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
    from .executors import make_executor
    from .output_set import OutputSet
    from .runner import study_inputs

    start = time.perf_counter()
    study = parse_pose_selection(doc, problem_path, trials)
    outdir = Path(outdir)
    outputs = OutputSet(outdir, [problem_path, *study_inputs(study["specs"][0])])
    own = executor is None
    if own:
        executor = make_executor(n_tasks=study["specs"][0].trials * len(study["counts"]))
    indices = all_set_indices(study)
    try:
        per_method = _method_results(study, executor, outdir, resume, progress)
    finally:
        if own:
            executor.close()
    results = combine(study, per_method, indices, problem_path)
    with outputs:
        stage = outputs.start()
        write_json_atomic(stage / "results.json", results)
        figures = []
        if study["figures"]:
            write_bytes_atomic(stage / "figures" / FIGURE, plot_pose_selection(results))
            figures.append(FIGURE)
        write_text_atomic(stage / "report.md", render_report(results, figures))
        write_json_atomic(stage / "timings.json", {"elapsed_s": time.perf_counter() - start,
                                                   "executor": getattr(executor, "name", "?"),
                                                   "workers": int(getattr(executor, "workers", 1))})
        outputs.commit()
    return results


# ---- report --------------------------------------------------------------------------------
def _band(ax, xs, stats, color, label):
    """Mean line and 5-95 % band of :func:`~optcal.study.stats.summarize` dicts versus ``xs``."""
    mean = [s["mean"] if s["mean"] is not None else np.nan for s in stats]
    lo = [s["p5"] if s["p5"] is not None else np.nan for s in stats]
    hi = [s["p95"] if s["p95"] is not None else np.nan for s in stats]
    ax.plot(xs, mean, "o-", ms=4, color=color, label=label)
    ax.fill_between(xs, lo, hi, color=color, alpha=0.18, linewidth=0)


def plot_pose_selection(results: dict) -> bytes:
    """Held-out position error and combination errors versus pose count, per method.

    Log-log; lines are means over trials, bands the 5-95 % range over trials.

    Returns
    -------
    bytes
        PNG.
    """
    from ..report.figures import _color, _figure, _png

    fig = _figure((13, 4.2))
    axes = fig.subplots(1, 3, gridspec_kw={"wspace": 0.3})
    units = {"position": results["length_unit"], "length": results["length_unit"], "angle": results["angle_unit"]}
    titles = {"position": "held-out mean position error", "length": "length combinations, RMS error",
              "angle": "angle combinations, RMS error"}
    methods = results["methods"]
    for ax, key in zip(axes, MEASURES):
        for k, m in enumerate(methods):
            rows = [r for r in results["rows"] if r["method"] == m]
            _band(ax, [r["count"] for r in rows], [r[key] for r in rows], _color(k, len(methods)), m)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("calibration poses")
        ax.set_ylabel(units[key])
        ax.set_title(titles[key], fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{results['problem']['name']}: {results['trials']} trials, mean and 5-95 % band", fontsize=9)
    return _png(fig)


def _pm(stats) -> str:
    from ..report.tables import fmt

    if stats is None or stats.get("mean") is None:
        return "-"
    return f"{fmt(stats['mean'], 3)} ± {fmt(stats['std'], 2)}"


def _index_names(results) -> list:
    used = [m.split("-")[-1] for m in results["methods"] if m != "random"]
    return sorted(set(["O1"] + used)) + ["condition_number"]


def main_table(results) -> str:
    """Markdown table: pose count x method, errors (mean ± std, p95) and index means."""
    from ..report.tables import fmt, markdown_table

    lu, au = results["length_unit"], results["angle_unit"]
    names = _index_names(results)
    headers = ["poses", "method", f"position ({lu})", f"p95 ({lu})", f"length comb. RMS ({lu})",
               f"angle comb. RMS ({au})"] + [n.replace("condition_number", "cond") for n in names]
    rows = []
    for r in results["rows"]:
        idx = r["indices"] or {}
        rows.append([r["count"], r["method"], _pm(r["position"]), fmt(r["position"]["p95"], 3), _pm(r["length"]),
                     _pm(r["angle"])] + [fmt((idx.get(n) or {}).get("mean"), 3) for n in names])
    return markdown_table(headers, rows, ["r", "l"] + ["r"] * (len(headers) - 2))


def comparison_table(results) -> str:
    """Markdown table: paired ratios to random (mean / mean) and fractions of trials won."""
    from ..report.tables import fmt, markdown_table

    headers = ["poses", "method"] + [f"{k} ratio (wins)" for k in MEASURES]
    rows = []
    for r in results["rows"]:
        if "vs_random" in r:
            rows.append([r["count"], r["method"]] + [f"{fmt(r['vs_random'][k]['ratio'], 3)} "
                                                     f"({fmt(r['vs_random'][k]['wins'], 2)})" for k in MEASURES])
    return markdown_table(headers, rows, ["r", "l", "r", "r", "r"])


def render_report(results: dict, figures=()) -> str:
    """``report.md`` of a pose-selection study."""
    from ..report.markdown import report_header

    p = results["problem"]
    before = results["before"]
    lines = report_header("Pose-selection study", results)
    lines += [f"- robot: {results['robot']} (`{p.get('robot_file')}`), {results['measure']} measurements, "
              f"identification {results['solver']}",
              f"- {results['trials']} trials (common random numbers: the same true errors, noise streams and "
              f"{results['validation_poses']} validation poses in trial k for every method; fresh random "
              f"set / {results['candidates']} candidates per trial)",
              f"- held-out mean position error before calibration: {_pm(before)} {results['length_unit']}",
              f"- identifiable combinations ({len(results['identifiable'])}): {', '.join(results['identifiable'])}"
              + ("" if results["combinations_consistent"] else " (WARNING: differ between methods)"),
              f"- indices: means over the first {results['index_trials']} trials' pose sets (scaled, reduced "
              f"Jacobian; docs/observability.md)", "",
              "## Errors versus pose count", "",
              "Mean ± std over trials of each trial's held-out mean position error, its 95th percentile over "
              "trials, and the RMS error of the identifiable combinations (lengths, angles).", "",
              main_table(results), "",
              "## Paired comparison with random poses", "",
              "Ratio of the method's mean to random's mean (same trials, same noise), and in parentheses "
              "the fraction of trials where the method's error is below random's.", "",
              comparison_table(results), ""]
    for name in figures:
        lines += [f"![{name}](figures/{name})", ""]
    lines += [f"optcal {results['optcal_version']}, seed {results['seeds']['seed']}; per-method runner outputs "
              f"in `runs/`.", ""]
    return "\n".join(lines)


__all__ = ["combine", "parse_pose_selection", "plot_pose_selection", "render_report",
           "run_pose_selection_study", "trial_measures"]
