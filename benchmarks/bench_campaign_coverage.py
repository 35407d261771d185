"""Coverage of the predicted tool-point covariance of campaign calibrations on held-out MUKCa
placements (issue 21 item 2; not a test).

For each campaign study (default: the shipped ``problems/mukca_panda_pivot.yaml`` and
``problems/mukca_iiwa_pivot.yaml``) and each of its fits (``--fits`` labels; default the one- and
two-placement fits of the study's own model: no ``params``/``prior`` of their own, not in
sample), :func:`optcal.study.campaign_coverage.study_coverage`: each held-out row's
tool-point deviation from its socket's centroid against its predicted covariance, the fraction
inside the 95 % ellipsoid and the mean ``e^T C^-1 e / 3``, without and with the model-error terms
(training rows left out; training placements, or sockets, left out: a uniform ``tau``, and one
growing with the joint-space distance from the training rows, ``tau`` in mm per radian; and a
Gaussian process in the joint angles fitted to the training residuals by REML,
:mod:`optcal.study.campaign_gp`).
Prints the table and writes it as JSON (docs/uncertainty.md quotes it).

    python benchmarks/bench_campaign_coverage.py [STUDY.yaml ...] [--fits front,right]
                                                 [--out benchmarks/results/campaign_coverage.json]
"""
from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import yaml

from optcal import __version__
from optcal.io_atomic import write_json_atomic
from optcal.study.campaign_coverage import study_coverage
from optcal.study.campaign_file import parse_campaign_study
from optcal.threads import limit_threads

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = (ROOT / "problems" / "mukca_panda_pivot.yaml", ROOT / "problems" / "mukca_iiwa_pivot.yaml")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="*", type=Path, default=list(DEFAULT))
    ap.add_argument("--fits", default=None, help="fit labels, comma-separated (default: the plain held-out fits)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "campaign_coverage.json")
    args = ap.parse_args()
    limit_threads(1)
    rows, t0 = [], time.perf_counter()
    for path in args.studies:
        spec = parse_campaign_study(yaml.safe_load(path.read_text()), path)
        labels = (args.fits.split(",") if args.fits else
                  [f["label"] for f in spec.fits if not (f["params"] or f["prior"] or "in-sample" in f["label"])])
        rows += study_coverage(spec, labels)
    print(f"{'data':18s} {'fit':24s} {'prediction':37s} {'n':>4s} {'coverage':>8s} {'NEES/3':>7s} "
          f"{'RMS mm':>7s} {'pred mm':>7s} {'sigma mm':>8s} {'tau':>7s}")
    for r in rows:
        unit = "mm/rad" if r["error_form"] == "distance" else "mm"
        print(f"{r['data']:18s} {r['fit']:24s} {r['prediction']:37s} {r['n']:4d} {r['coverage']:8.3f} "
              f"{r['nees']:7.3f} {r['rms'] * 1e3:7.3f} {r['predicted_rms'] * 1e3:7.3f} "
              f"{r['sigma'] * 1e3:8.3f} {r['model_error'] * 1e3:7.3f} {unit}")
    print(f"{time.perf_counter() - t0:.1f} s")
    write_json_atomic(args.out, {"optcal": __version__, "python": platform.python_version(),
                                 "studies": [str(p) for p in args.studies], "rows": rows})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
