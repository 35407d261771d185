"""Rules for choosing lambda by cross-validation, compared by nested leave-one-out on the shipped real
data (issue 22 item 9; not a test).

For each data set of :mod:`loo_cli_defaults` (the same ``optcal identify`` options, ``--formulation
regularized``) and every outer leave-one-out fold: the inner 5-fold held-out errors of every weight of
:data:`optcal.problem.lambda_choice.CV_GRID` on the training poses (what a rule sees), and the
held-out error of every weight fitted on the training poses at the left-out pose (what the choice
then costs). A rule maps the inner errors to a weight; its leave-one-out RMS is that of the outer
errors at its choices, fold by fold. The ``--lambda cv`` rule (``one_se_choice``: paired 1-SE rule,
then a 5 % paired test against frames only) is printed with the alternatives below and the fixed
weights.

``--evidence`` prints instead, per data set, what the default rule (``--lambda evidence``,
:mod:`optcal.problem.lambda_evidence`) sees on each leave-one-out training set: the likelihood
ratio statistic against frames only (its range, and how many folds stay below the 5 % critical
value 2.71, i.e. fit frames only) and the range of the chosen lambda (seconds, no solve).

Usage::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/lambda_rules.py \\
        [--only ur10e-position,...] [--out benchmarks/results/lambda_rules.json] [--evidence]
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import sys
from pathlib import Path

import numpy as np

from optcal.cli import build_parser
from optcal.cli import identify_fit as F
from optcal.cli.identify import identify
from optcal.io_atomic import write_json_atomic
from optcal.problem.lambda_choice import CV_FOLDS, CV_GRID, one_se_choice
from optcal.problem.lambda_evidence import RLRT_CRITICAL
from optcal.problem.crossval import cross_validate, kfold_splits, loo_splits, paired_difference

sys.path.insert(0, str(Path(__file__).resolve().parent))
from loo_cli_defaults import REPO, each_case  # noqa: E402


def _z(a, b) -> float:
    d = paired_difference(a, b)
    return d["mean_sq_diff"] / d["se"] if d["se"] > 0 else 0.0


def _minimum(inner) -> int:
    return int(np.argmin(np.mean(np.asarray(inner) ** 2, axis=1)))


def _unpaired_one_se(inner) -> int:
    """The 1-SE rule with the RMS's own standard error (``HeldOut.summary`` ``rms_se``)."""
    rms = np.sqrt(np.mean(np.asarray(inner) ** 2, axis=1))
    se = np.std(np.asarray(inner) ** 2, axis=1, ddof=1) / (2 * rms * np.sqrt(np.shape(inner)[1]))
    b = int(np.argmin(rms))
    return max(k for k in range(len(rms)) if rms[k] <= rms[b] + se[b])


def _step1(inner) -> int:
    """Step 1 of the default alone: the paired 1-SE rule."""
    b = _minimum(inner)
    d = [paired_difference(e, inner[b]) for e in inner]
    return max(k for k in range(b, len(inner)) if d[k]["mean_sq_diff"] <= d[k]["se"])


def _bonferroni(inner, z=2.81) -> int:
    """The rule before: the largest weight beating frames only by ``z`` paired se (2.81: 5 %, 11 tests)."""
    ok = [k for k in range(len(inner) - 1) if _z(inner[k], inner[-1]) < -z]
    return ok[-1] if ok else len(inner) - 1


RULES = {
    "default: paired 1-SE, then 5 % test vs frames": lambda inner: one_se_choice(inner)[0],
    "paired 1-SE (no test)": _step1,
    "1-SE, unpaired": _unpaired_one_se,
    "cross-validation minimum": _minimum,
    "before: largest beating frames by 2.81 se": _bonferroni,
}


def settings_of(argv, folder: Path):
    """``(FitSettings, MeasurementSet)`` of ``optcal identify ARGV --formulation regularized``."""
    args = build_parser().parse_args(["identify", *argv, "--formulation", "regularized", "--lambda", "1",
                                      "-o", str(folder / "cal.yaml")])
    with contextlib.redirect_stderr(io.StringIO()):
        _, _, _, extras = identify(args)
    return extras["settings"], extras["ms"]


def nested(settings, ms):
    """``(inner (folds, K, n-1), outer (folds, K))`` held-out position errors (module docstring)."""
    opts = {**settings.options, "validation": None}
    frames = F._frames_only(settings)
    form = dataclasses.replace(settings.formulation, lam=0.0)

    def fit(train, lam):
        if lam == CV_GRID[-1]:
            return F._solve(frames, train, frames.formulation, opts)
        return F._solve(settings, train, dataclasses.replace(form, lam=lam), opts)

    inner, outer = [], []
    for s in loo_splits(ms.n_poses):
        train, test = ms.subset(s.train), ms.subset(s.test)
        splits = kfold_splits(train.n_poses, CV_FOLDS, 0)
        inner.append([cross_validate(lambda t, v=v: fit(t, v), F._predict, train, splits).position for v in CV_GRID])
        outer.append([float(np.linalg.norm(F._predict(fit(train, v), np.asarray(test.q))[0, :3, 3]
                                           - np.asarray(test.positions)[0])) for v in CV_GRID])
    return np.asarray(inner), np.asarray(outer)


def evidence_folds(only=None) -> dict:
    """``{case: {rlrt, lam (per fold; None: frames only), frames_only_folds}}`` of the default rule on
    every leave-one-out training set (module docstring)."""
    out = {}
    for folder, case, runs in each_case(only):
        argv = [a for a in runs["frames-only"] if a not in ("--params", "frames")]
        settings, ms = settings_of(argv, folder)
        rlrt, lam = [], []
        for s in loo_splits(ms.n_poses):
            notes = {"notes": [], "json": {}}
            F._evidence(settings, ms.subset(s.train), settings.formulation, notes)
            c = notes["json"]["lambda_evidence"]
            rlrt.append(c["rlrt"])
            lam.append(c["lam"])
        chosen = [v for v in lam if v is not None]
        out[case] = {"rlrt": rlrt, "lam": lam, "frames_only_folds": len(lam) - len(chosen)}
        print(f"{case}: {len(lam)} folds; likelihood ratio vs frames only {min(rlrt):.3g} .. {max(rlrt):.3g} "
              f"(median {np.median(rlrt):.3g}; critical {RLRT_CRITICAL:.3g}); {len(lam) - len(chosen)} folds "
              f"frames only" + (f"; lambda {min(chosen):.3g} .. {max(chosen):.3g}" if chosen else ""), flush=True)
    return out


def run(only=None) -> dict:
    out = {}
    for folder, case, runs in each_case(only):
        argv = [a for a in runs["frames-only"] if a not in ("--params", "frames")]
        settings, ms = settings_of(argv, folder)
        inner, outer = nested(settings, ms)
        rms = lambda e: float(np.sqrt(np.mean(np.asarray(e) ** 2)))  # noqa: E731
        res = {"fixed": {f"{v:g}": rms(outer[:, k]) for k, v in enumerate(CV_GRID)}, "rules": {}}
        print(f"{case}: {len(outer)} folds; fixed lambda LOO (mm): "
              + " ".join(f"{v:g}:{rms(outer[:, k]) * 1e3:.3f}" for k, v in enumerate(CV_GRID)), flush=True)
        for name, rule in RULES.items():
            chosen = np.array([rule(f) for f in inner])
            e = outer[np.arange(len(outer)), chosen]
            res["rules"][name] = {"loo_rms": rms(e), "frames_only": rms(outer[:, -1]),
                                  "folds_not_frames": int(np.sum(chosen != len(CV_GRID) - 1))}
            print(f"  {name:48s} LOO {rms(e) * 1e3:6.3f} mm (frames only {rms(outer[:, -1]) * 1e3:6.3f}); "
                  f"{res['rules'][name]['folds_not_frames']} folds not frames only", flush=True)
        out[case] = res
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="default benchmarks/results/lambda_rules.json (--evidence: "
                                                    "lambda_evidence_folds.json)")
    parser.add_argument("--only", default="ur10e-position,ur10e-pose,tiago-position",
                        help="comma-separated cases of loo_cli_defaults.py")
    parser.add_argument("--evidence", action="store_true", help="the default rule's statistic per fold instead")
    args = parser.parse_args()
    result = (evidence_folds if args.evidence else run)(args.only.split(","))
    if args.out is None:
        args.out = str(REPO / "benchmarks" / "results" / ("lambda_evidence_folds.json" if args.evidence
                                                          else "lambda_rules.json"))
    write_json_atomic(args.out, {"command": "python benchmarks/lambda_rules.py", "results": result})
    print(f"wrote {args.out}")
