"""Calibration of the predicted position uncertainty on measured data (issue 21 item 2; not a test).

For each real-data problem file (default: the shipped ``problems/ur10e_camera.yaml`` and
``problems/tiago_mocap.yaml``; more as arguments) and each of its least-squares models and
measures, leave-one-out and 5-fold cross-validation (:func:`optcal.study.coverage.coverage_rows`):
the fraction of held-out poses inside the predicted 95 % ellipsoid (calibrated: 0.95) and the mean
``e^T C^-1 e / 3`` (calibrated: 1), with the prediction

* ``estimated noise``: parameter covariance + the noise estimated from the fit's residuals;
* ``stated noise S`` (``--sigma S``, robot length unit): the same with the noise of a sensor's
  specification instead, which leaves the rigid model's own error unexplained;
* ``+ model error``: either, plus ``tau^2 I`` with ``tau`` from the fit's linearized leave-one-out
  residuals on its training poses (:mod:`optcal.problem.model_error`);
* ``+ model error, t tails``: the same covariance, inside the 95 % ellipsoid of the Student t whose
  degrees of freedom the fit estimates from the same leave-one-out residuals, with the scale the
  residuals estimate (``radius`` column: the median 95 % limit of ``e^T C^-1 e``, 7.815 for the
  Gaussian of a known scale);
* ``+ camera noise (LR test), t tails``: where a fold's likelihood-ratio test on its training
  leave-one-out errors selects it, the noise of a sensor at the frame's origin (depth and lateral
  standard deviations growing with the distance, :func:`optcal.problem.row_noise.fit_camera_noise`)
  instead of the isotropic noise and model error (``camera`` column: folds that selected it), for
  the data sets named by ``--camera`` (default ``ur10e-camera``; a motion-capture frame's origin is
  no sensor's position).

``binom p``: the exact two-sided binomial test of the rows inside against 0.95.

Every covariance is the estimator's mean squared error (a regularized fit's shrinkage bias
included) times ``d / (d - 2)`` for a scale estimated with ``d`` degrees of freedom
(docs/uncertainty.md, sections 1-2). Prints the table and writes it as JSON (docs/uncertainty.md
quotes it). The table of docs/uncertainty.md section 3:

    OMP_NUM_THREADS=1 python benchmarks/bench_coverage.py problems/ur10e_camera.yaml problems/tiago_mocap.yaml \
        benchmarks/coverage_problems/tiago_pro_0805.yaml benchmarks/coverage_problems/tiago_pro_0701.yaml

    python benchmarks/bench_coverage.py [PROBLEM.yaml ...] [--sigma 0.0005] [--models reduced,...]
                                        [--out benchmarks/results/coverage.json] [--rows MODEL]

``--rows MODEL`` prints instead, per held-out row of MODEL (LOO and 5-fold, each measure), its
error in the sensor's frame (distance, along the line of sight, lateral per axis), predicted
standard deviation and ``e^T C^-1 e`` (with model error), and the outlier test of the fit to all
poses (:func:`optcal.problem.model_error.loo_outlier_test`), the rows docs/uncertainty.md section 3a
diagnoses.
"""
from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np
import yaml

from optcal import __version__
from optcal.io_atomic import write_json_atomic
from optcal.model import load_robot
from optcal.problem.crossval import kfold_splits, loo_splits
from optcal.problem.model_error import estimate_model_error, loo_outlier_test, loo_position_errors
from optcal.problem.uncertainty import parameter_uncertainty
from optcal.study.coverage import camera_frame_rows, coverage_rows, held_out_predictions
from optcal.study.realdata_fit import START, fit_model, for_joint_side, model_robot, read_data, with_limit_margin
from optcal.study.realdata_file import parse_real_study
from optcal.threads import limit_threads

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = (ROOT / "problems" / "ur10e_camera.yaml", ROOT / "problems" / "tiago_mocap.yaml")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="*", type=Path, default=list(DEFAULT))
    ap.add_argument("--sigma", type=float, default=None,
                    help="also measure with this stated position noise (robot length unit)")
    ap.add_argument("--models", default=None, help="model labels, comma-separated (default: all least squares)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "coverage.json")
    ap.add_argument("--camera", default="ur10e-camera",
                    help="data set names (comma-separated) whose positions are in a camera's frame")
    ap.add_argument("--rows", default=None, metavar="MODEL", help="print the per-row diagnosis of MODEL instead")
    args = ap.parse_args()
    limit_threads(1)
    if args.rows:
        for path in args.problems:
            print_rows(parse_real_study(yaml.safe_load(path.read_text()), path), args.rows)
        return
    models = args.models.split(",") if args.models else None
    rows, t0 = [], time.perf_counter()
    for path in args.problems:
        spec = parse_real_study(yaml.safe_load(path.read_text()), path)
        rows += coverage_rows(spec, models, sigmas=(None,) + ((args.sigma,) if args.sigma is not None else ()),
                              camera=spec.name in args.camera.split(","))
    head = f"{'data':16s} {'model':14s} {'measure':8s} {'scheme':7s} {'prediction':52s} {'n':>4s} " \
           f"{'coverage':>8s} {'binom p':>7s} {'NEES/3':>7s} {'RMS mm':>7s} {'pred mm':>7s} {'tau mm':>7s} " \
           f"{'radius':>6s} " \
           f"{'camera':>6s}"
    print(head)
    for r in rows:
        print(f"{r.data:16s} {r.model:14s} {r.measure:8s} {r.scheme:7s} {r.prediction:52s} {r.n:4d} "
              f"{r.coverage:8.3f} {r.binomial_p:7.3f} {r.nees:7.3f} {r.rms * 1e3:7.3f} {r.predicted_rms * 1e3:7.3f} "
              f"{r.model_error * 1e3:7.3f} {r.radius:6.2f} {r.camera_folds:6d}")
    print(f"{time.perf_counter() - t0:.1f} s")
    write_json_atomic(args.out, {"optcal": __version__, "python": platform.python_version(),
                                 "problems": [str(p) for p in args.problems], "sigma": args.sigma,
                                 "rows": [r.to_dict() for r in rows]})
    print(f"wrote {args.out}")


def print_rows(spec, label: str) -> None:
    """The per-row diagnosis of model ``label`` of ``spec`` (``--rows``)."""
    robot = with_limit_margin(load_robot(spec.robot_path, spec.chain), spec.limit_margin)
    data = read_data(spec, robot)
    model = next(m for m in spec.models if m.label == label)
    for measure in spec.measures:
        fit = fit_model(model_robot(robot, model, spec), for_joint_side(model, spec.joint_side), measure, data,
                        spec.rotation_scale, spec.iterations, spec.seed, START[spec.initial_frames])
        unc = parameter_uncertainty(fit.problem, fit.result.x)
        loo = loo_position_errors(fit.problem, fit.result.x, unc)
        z, p, adj = loo_outlier_test(*loo, estimate_model_error(*loo))
        print(f"{spec.name} {label} {measure}, fit to all poses, outlier test (LOO z, chi2_3, Bonferroni): "
              + ", ".join(f"row {i + 1} z {z[i]:.1f} p {p[i]:.4f} adjusted {adj[i]:.2f}" for i in np.argsort(-z)[:3]))
        for scheme, splits in (("loo", loo_splits(data.n_poses)), ("5-fold", kfold_splits(data.n_poses, 5, spec.seed))):
            e, _, c1, _, _, _, radius = held_out_predictions(robot, model, measure, data, splits, spec)[None]
            print(f"{spec.name} {label} {measure} {scheme}: row, distance m, e_los mm, e_lateral mm/axis, "
                  f"predicted sd mm, nees, inside")
            for r in camera_frame_rows(e, c1, radius, data.positions):
                print(f"  {r['row']:3d} {r['distance']:6.3f} {r['e_los'] * 1e3:+7.2f} {r['e_lateral'] * 1e3:6.2f} "
                      f"{r['predicted_sd'] * 1e3:6.2f} {r['nees']:6.2f} {'in' if r['inside'] else 'OUT'}")


if __name__ == "__main__":
    main()
