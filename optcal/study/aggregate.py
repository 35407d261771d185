"""``results.json`` and ``timings.json`` of a simulation study from its trial records
(:func:`optcal.study.runner.run_trial`), sorted by case and trial (see :mod:`optcal.study.runner`)."""
from __future__ import annotations

import json
import platform
from importlib import metadata

from .. import __version__
from ..io_read import file_sha256
from .spec import STREAMS, StudySpec
from .stats import mean_curve, parameter_stats, summarize

DEPENDENCIES = ("numpy", "scipy", "casadi", "cvxpy", "clarabel", "matplotlib", "pyyaml", "tqdm", "dask",
                "distributed")
"""Packages whose versions ``results.json`` records (those installed)."""


def versions() -> dict:
    """optcal's, Python's and the dependencies' versions (those installed)."""
    out = {"optcal": __version__, "python": platform.python_version()}
    for name in DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def _problem_info(spec: StudySpec) -> dict:
    digest = file_sha256(spec.path)
    layout = spec.layout
    return {"name": spec.name, "description": spec.description, "file": spec.path, "sha256": digest,
            "robot": spec.robot.name, "robot_file": spec.robot.source, "measure": spec.measure,
            "base": spec.base, "tool": spec.tool, "backend": spec.backend, "iterations": spec.iterations,
            "calibration_poses": spec.calibration.count, "validation_poses": spec.validation.count,
            "sampler": spec.calibration.sampler, "parameters": list(layout.names),
            "units": {n: layout.unit_of(n) for n in layout.names},
            "length_unit": spec.robot.length_unit, "sweep": spec.sweep_key,
            "document": json.loads(spec.document)}


def _seeds(spec: StudySpec) -> dict:
    return {"seed": spec.seed, "trials": spec.trials,
            "streams": {s: spec.stream_seed(s) for s in STREAMS},
            "scheme": "numpy SeedSequence(entropy=streams[s], spawn_key=(trial,)) per stream and trial"}


def _entry_summary(spec, case_index, entry, records) -> dict:
    layout = spec.layout
    parts = [next(e for e in r["entries"] if e["label"] == entry.label) for r in records]
    good = [(r, p) for r, p in zip(records, parts) if p.get("after") is not None]
    statuses = {}
    for p in parts:
        statuses[p["status"]] = statuses.get(p["status"], 0) + 1
    before = {k: summarize([r["before"][k] for r in records]) for k in ("mean", "max", "rms")}
    after = {k: summarize([p["after"][k] for _, p in good]) for k in ("mean", "max", "rms")}
    first = parts[0]
    names_c = list(good[0][1].get("combinations", {})) if good else []
    out = {
        "label": entry.label, "case": spec.cases[case_index].label, "formulation": entry.formulation,
        "solver": entry.solver, "lambda": entry.lam, "loss": entry.loss,
        "bounds": None if entry.bounds is None else dict(entry.bounds),
        "before": {"mean": before["mean"]["mean"], "max": before["max"]["mean"], "rms": before["rms"]["mean"],
                   "stats": before},
        "after": {"mean": after["mean"]["mean"], "max": after["max"]["mean"], "rms": after["rms"]["mean"],
                  "stats": after},
        "status": dict(sorted(statuses.items())),
        "reason_trial0": first.get("reason"),
        "iterations": summarize([p.get("iterations") for p in parts]),
        "lambda_used": summarize([p.get("lambda") for p in parts]),
        "history": {"validation_mean": mean_curve([p.get("history", []) for p in parts]),
                    "trial0": first.get("history", []), "cost_trial0": first.get("cost", [])},
        "parameters": {"trial0": None if first.get("dp") is None else dict(zip(layout.names, first["dp"])),
                       **parameter_stats([p["dp"] for _, p in good], layout.names)},
        "combinations": {"trial0": first.get("combinations", {}),
                         **parameter_stats([[p["combinations"].get(k) for k in names_c] for _, p in good],
                                           names_c)},
        "per_trial": {"after_mean": [None if p.get("after") is None else p["after"]["mean"] for p in parts]},
        "rotation": _rotation_summary(records, parts),
    }
    return out


def _rotation_summary(records, parts):
    """Validation orientation error (rad) before / after over trials, pose studies only (else None):
    ``{"unit": "rad", "before": {mean, max, rms: summarize}, "after": {...}, "per_trial_after_mean"}``."""
    if not any("before_rotation" in r for r in records):
        return None
    after = [p["after_rotation"] for p in parts if p.get("after_rotation") is not None]
    return {"unit": "rad",
            "before": {k: summarize([r["before_rotation"][k] for r in records if "before_rotation" in r])
                       for k in ("mean", "max", "rms")},
            "after": {k: summarize([a[k] for a in after]) for k in ("mean", "max", "rms")},
            "per_trial_after_mean": [None if p.get("after_rotation") is None else p["after_rotation"]["mean"]
                                     for p in parts]}


def aggregate(spec: StudySpec, records) -> dict:
    """``results.json`` from the records of every (case, trial), sorted by case and trial."""
    layout = spec.layout
    cases = []
    entries = []
    for ci, case in enumerate(spec.cases):
        recs = sorted((r for r in records if r["case"] == ci), key=lambda r: r["trial"])
        detail = recs[0].get("detail", {})
        true0 = recs[0]["true_errors"]
        tc = [r["true_combinations"] for r in recs if r.get("true_combinations")]
        cases.append({
            "label": case.label, "noise_scale": case.noise_scale,
            "calibration_poses": case.calibration_poses or spec.calibration.count,
            "before": {k: summarize([r["before"][k] for r in recs]) for k in ("mean", "max", "rms")},
            "per_trial_before_mean": [r["before"]["mean"] for r in recs],
            "true_errors": {"trial0": None if true0 is None else dict(zip(layout.names, true0)),
                            **parameter_stats([r["true_errors"] for r in recs if r["true_errors"] is not None],
                                              layout.names)},
            "true_combinations": {"trial0": tc[0] if tc else None,
                                  **parameter_stats([[c[k] for k in tc[0]] for c in tc], list(tc[0]) if tc else [])},
            "trial0": detail,
        })
        entries.extend(_entry_summary(spec, ci, e, recs) for e in spec.grid)
    d0 = cases[0]["trial0"]
    return {
        "optcal_version": __version__, "versions": versions(), "problem": _problem_info(spec),
        "seeds": _seeds(spec), "trials": spec.trials, "robot": spec.robot.name, "measure": spec.measure,
        "parameters": list(layout.names), "length_unit": spec.robot.length_unit,
        "rank": d0.get("rank"), "identifiable": d0.get("kept"), "redundant": d0.get("dropped"),
        "combinations": d0.get("combinations", {}), "reference": dict(spec.reference),
        "cases": cases, "entries": entries,
    }


def timing_summary(spec, records, elapsed, executor, n_run) -> dict:
    """``timings.json``: wall time of this run, executor, solver times per entry."""
    per_entry = {}
    for r in records:
        for e in r["entries"]:
            if "time_s" in e:
                per_entry.setdefault(f"{spec.cases[r['case']].label} {e['label']}", []).append(e["time_s"])
    return {"elapsed_s": float(elapsed), "trials_run": int(n_run),
            "trials_per_s": float(n_run / elapsed) if elapsed > 0 and n_run else None,
            "executor": getattr(executor, "name", type(executor).__name__),
            "workers": int(getattr(executor, "workers", 1)),
            "solver_time_s": {k: summarize(v) for k, v in per_entry.items()}}
