"""Leave-one-out of ``optcal identify`` on the shipped real data (issue 22 item 9): is the default of
``--formulation regularized`` no worse than frames only on every data set?

Runs the command line itself (``identify ... --cv loo --json``: the whole fit, lambda choice and
rotation weighting included, refitted on every training fold) for each data set and model, and
prints / writes the held-out position RMS (robot length unit, here metres) and its standard error.

Data sets (``problems/data/real``, read their SOURCE.txt and LICENSE): the UR10e camera set (23 poses,
DH robot ``yaml_robots/ur10e.yaml``, ``--base --tool``, position and pose fits), the TIAGo
motion-capture set (34 poses, URDF, position only) and the two TIAGo Pro motion-capture sessions
(44 and 48 poses, right arm URDF, position only; ``problems/tiago_pro_mocap.yaml``). Models: frames only
(``--params frames``), the regularized default (``--lambda evidence``), ``--lambda cv``, GCV, and the
MAP prior of the studies
(``problems/ur10e_camera.yaml``, ``problems/tiago_mocap.yaml``, ``problems/tiago_pro_mocap.yaml``; these tolerances come from the UR
factory calibrations, not from these files).

Usage::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/loo_cli_defaults.py \\
        [--out benchmarks/results/loo_cli_defaults.json] [--only ur10e-position,...] [--models frames,default]

Results already in ``--out`` are kept, the cases and models run replace theirs.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

import yaml

from optcal.cli import main
from optcal.io_atomic import write_json_atomic

REPO = Path(__file__).resolve().parents[1]
REAL = REPO / "problems" / "data" / "real"


def _mapping(problem: str, folder: Path) -> Path:
    doc = yaml.safe_load((REPO / "problems" / problem).read_text())
    path = folder / f"{problem}.mapping.yaml"
    path.write_text(yaml.safe_dump(doc["mapping"]))
    return path


def cases(folder: Path) -> dict:
    ur = ["yaml_robots/ur10e.yaml", str(REAL / "ur10_camera" / "calibration.csv"), "--mapping",
          str(_mapping("ur10e_camera.yaml", folder)), "--base", "--tool"]
    tiago = [str(REAL / "tiago_mocap" / "tiago_48_schunk.urdf"),
             str(REAL / "tiago_mocap" / "qualysis_base_hand_calibration.csv"), "--chain",
             "base_footprint:wrist_ft_tool_link", "--mapping", str(_mapping("tiago_mocap.yaml", folder)),
             "--limit-margin", "0.001", "--base", "--tool"]
    pro = REAL / "tiago_pro_mocap"
    pro_base = [str(pro / "tiago_pro_right_arm.urdf"), "--chain", "base_footprint:gripper_right_pal_atc_base_link",
                "--base", "--tool"]
    sessions = {f"tiago-pro-{day}": [pro_base[0], str(pro / f"calibration_samples_{stamp}.csv"), "--mapping",
                                     str(pro / f"mapping_{kind}.yaml"), *pro_base[1:]]
                for day, stamp, kind in (("0701", "20260701_0913", "position"), ("0805", "20260805_1246", "pose"))}
    models = {
        "frames-only": ["--params", "frames"],
        "regularized (default: --lambda evidence)": ["--formulation", "regularized"],
        "regularized --lambda cv": ["--formulation", "regularized", "--lambda", "cv"],
        "regularized --lambda gcv": ["--formulation", "regularized", "--lambda", "gcv"],
    }
    out = {}
    sets = [("ur10e", ur, ("position", "pose"), "length=0.0005,angle=0.003"),
            ("tiago", tiago, ("position",), "length=0.002,angle=0.01")]
    sets += [(name, argv, ("position",), "length=0.002,angle=0.01") for name, argv in sessions.items()]
    for name, base, measures, prior in sets:
        for measure in measures:
            runs = {label: base + ["--measure", measure] + extra for label, extra in models.items()}
            runs[f"regularized --prior {prior}"] = base + ["--measure", measure, "--formulation", "regularized",
                                                           "--prior", prior]
            out[f"{name}-{measure}"] = runs
    return out


def loo(argv, folder: Path) -> dict:
    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        code = main(["identify", *argv, "-o", str(folder / "cal.yaml"), "--cv", "loo", "--json", "--keep-best"])
    doc = json.loads(buf.getvalue())
    cv = doc["cross_validation"]
    return {"exit": code, "status": doc["status"], "in_sample_rms": doc["residual"]["rms"],
            "loo_rms": cv["position"]["rms"], "loo_rms_se": cv["position"]["rms_se"],
            "fold_status": cv["fold_status"], "lambda": doc.get("lambda"), "time_s": time.perf_counter() - t0}


def each_case(only=None):
    """``(folder, case, runs)`` of the :func:`cases` named in ``only`` (all when None), their
    mapping files in a temporary ``folder`` that lasts while the cases are iterated."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for case, runs in cases(folder).items():
            if not only or case in only:
                yield folder, case, runs


def run(only=None, models=None) -> dict:
    """``{case: {model label: loo result}}`` of the cases named in ``only`` and the models whose label
    contains one of ``models`` (all when None)."""
    results = {}
    for folder, case, runs in each_case(only):
        results[case] = {}
        for label, argv in runs.items():
            if models and not any(m in label for m in models):
                continue
            r = loo(argv, folder)
            results[case][label] = r
            print(f"{case:16s} {label:44s} LOO {r['loo_rms'] * 1e3:7.3f} +- {r['loo_rms_se'] * 1e3:5.3f} mm  "
                  f"in-sample {r['in_sample_rms'] * 1e3:6.3f} mm  ({r['time_s']:.0f} s)", flush=True)
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "loo_cli_defaults.json"))
    parser.add_argument("--only", default=None, help="comma-separated cases (ur10e-position, ur10e-pose, "
                                                       "tiago-position, tiago-pro-0701-position, "
                                                       "tiago-pro-0805-position)")
    parser.add_argument("--models", default=None, help="comma-separated parts of model labels (e.g. "
                                                         "'frames,evidence'); default all")
    args = parser.parse_args()
    res = run(None if args.only is None else args.only.split(","),
              None if args.models is None else args.models.split(","))
    old = json.loads(Path(args.out).read_text())["results"] if Path(args.out).is_file() else {}
    merged = {case: {**old.get(case, {}), **res.get(case, {})} for case in {**old, **res}}
    write_json_atomic(args.out, {"command": "python benchmarks/loo_cli_defaults.py", "results": merged})
    print(f"wrote {args.out}")
