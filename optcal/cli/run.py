"""``optcal run PROBLEM.yaml -o OUTDIR [--workers N] [--dask ADDR|local] [--trials K] [--resume]
[--json] [--quiet]``: run a study file (SPEC section 4).

Writes ``OUTDIR/results.json`` (bit-identical across runs and worker counts),
``OUTDIR/timings.json``, ``OUTDIR/report.md`` and ``OUTDIR/figures/*.png``; finished trials are
journaled under ``OUTDIR/journal/`` so Ctrl-C keeps them and ``--resume`` continues. Exit status:
0 done, 2 bad input or options (``--workers 0``, ``--dask garbage``), 130 interrupted,
1 when a Dask cluster lost every worker or its scheduler (finished trials kept; ``--resume``). Problem
files with ``kind: real_data`` are run by :func:`optcal.study.realdata.run_real_study`.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import ProblemError
from .common import format_table, print_json

CLUSTER_LOST = 1
"""Exit status when the Dask cluster lost every worker (or its scheduler) mid-run."""
HELP = "run a study file from problems/: simulate, identify, report (results.json, report.md, figures)"


def add_arguments(parser) -> None:
    parser.set_defaults(_inputs=("problem",))  # the files the output must not be (io_atomic)
    parser.add_argument("problem", help="problem (study) file (YAML)")
    parser.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    parser.add_argument("--workers", type=_workers, default=None, metavar="N",
                        help="local worker processes (default: os.cpu_count(), capped by the number "
                             "of trials; 1 runs in this process)")
    parser.add_argument("--dask", type=_dask_address, default=None, metavar="ADDR",
                        help="run on a Dask cluster: scheduler address (tcp://HOST:PORT), or 'local' for "
                             "a LocalCluster (with --workers workers); a run that loses every worker "
                             "ends with exit status 1, its finished trials journaled (--resume continues)")
    parser.add_argument("--trials", type=int, default=None, metavar="K", help="override the file's trials")
    parser.add_argument("--resume", action="store_true",
                        help="keep the finished trials journaled in OUTDIR and run the missing ones")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _workers(text) -> int:
    """argparse type of ``--workers`` (a usage error, exit 2, for anything but 1..MAX_WORKERS)."""
    import argparse

    from ..study.executors import check_workers

    try:
        return check_workers(int(text))
    except (ValueError, ProblemError):
        from ..study.executors import MAX_WORKERS

        raise argparse.ArgumentTypeError(f"expected an integer between 1 and {MAX_WORKERS}, got {text!r}") from None


def _dask_address(text) -> str:
    """argparse type of ``--dask`` (usage error for anything but 'local' or HOST:PORT)."""
    import argparse

    from ..study.dask_executor import check_address

    try:
        return check_address(text)
    except ProblemError as exc:
        raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None


def _outdir(path) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ProblemError(f"output folder '{path}': exists and is not a folder")
    return out


def summary(results, outdir, written, timings) -> dict:
    """The ``--json`` object."""
    return {
        "problem": results["problem"]["name"], "output": str(outdir),
        "results": str(Path(outdir) / "results.json"), "report": written["report"],
        "figures": written["figures"], "trials": results["trials"],
        "entries": [{"case": e["case"], "label": e["label"], "formulation": e["formulation"],
                     "solver": e["solver"], "before": {k: e["before"][k] for k in ("mean", "max", "rms")},
                     "after": {k: e["after"][k] for k in ("mean", "max", "rms")},
                     "after_std": e["after"]["stats"]["mean"]["std"], "status": e["status"]}
                    for e in results["entries"]],
        "elapsed_s": timings["elapsed_s"],
    }


def _run_real(doc, args, outdir) -> int:
    from ..study.realdata import run_real_study

    out = run_real_study(doc, args.problem, outdir, progress=_progress(args))
    if args.json:
        print_json(out)
        return 0
    best = out.get("best") or {}
    print(f"{out.get('name')}: real data, {out.get('data', {}).get('n')} measurements, "
          f"{len(out.get('models', []))} model(s)")
    if best:
        print(f"best: {best.get('label')} ({best.get('measure')}), held-out position RMS "
              f"{best.get('loo_position_rms')} {out.get('units', {}).get('length', '')}")
    print(f"report: {Path(outdir) / 'report.md'}  results: {Path(outdir) / 'results.json'}")
    return 0


def _progress(args) -> bool:
    return not (args.quiet or args.json) and sys.stderr.isatty()


def _interruptible(executor, work):
    """``work()``, or None after Ctrl-C (finished trials stay in the journal); closes ``executor``."""
    from ..study import StudyInterrupted

    from ..study.dask_executor import ClusterLost

    try:
        return work()
    except StudyInterrupted as exc:
        executor.close()  # quiet first: nothing but this line on stderr
        print(f"optcal: interrupted: {exc.done} of {exc.total} trials kept in {exc.journal}; "
              f"run the same command with --resume to continue", file=sys.stderr)
        return None
    except ClusterLost as exc:
        executor.close()
        print(f"optcal: error: {exc}; the finished trials are kept in the journal, run the same "
              f"command with --resume once workers are back", file=sys.stderr)
        return CLUSTER_LOST
    finally:
        executor.close()


def _run_pose_selection(doc, args, outdir) -> int:
    """A ``kind: pose_selection`` file (:mod:`optcal.study.pose_selection`)."""
    from ..study import make_executor
    from ..report.pose_selection import main_table
    from ..study.pose_selection import run_pose_selection_study

    executor = make_executor(args.workers, args.dask)
    results = _interruptible(executor, lambda: run_pose_selection_study(
        doc, args.problem, outdir, executor=executor, trials=args.trials, resume=args.resume,
        progress=_progress(args)))
    if results is None or isinstance(results, int):
        return 130 if results is None else results
    if args.json:
        print_json({"problem": results["problem"]["name"], "output": str(outdir),
                    "results": str(Path(outdir) / "results.json"), "report": str(Path(outdir) / "report.md"),
                    "trials": results["trials"]})
        return 0
    print(f"{results['problem']['name']}: {results['trials']} trial(s), methods {', '.join(results['methods'])}")
    print(main_table(results))
    print(f"\nreport: {Path(outdir) / 'report.md'}  results: {Path(outdir) / 'results.json'}")
    return 0


def run(args) -> int:
    from ..io_yaml import safe_load_yaml
    from ..report import write_report
    from ..study import make_executor, parse_problem, run_study
    from ..study.output_set import OutputSet
    from ..study.runner import study_inputs

    outdir = _outdir(args.output)
    doc = safe_load_yaml(args.problem, "problem file")
    if isinstance(doc, dict) and doc.get("kind") == "real_data":
        return _run_real(doc, args, outdir)
    if isinstance(doc, dict) and doc.get("kind") == "pose_selection":
        return _run_pose_selection(doc, args, outdir)
    spec = parse_problem(doc, args.problem)
    if args.trials is not None:
        spec = spec.with_trials(args.trials)
    with OutputSet(outdir, study_inputs(spec)) as outputs:  # the previous set stays until the end
        executor = make_executor(args.workers, args.dask, n_tasks=spec.trials * len(spec.cases))
        done = _interruptible(executor, lambda: run_study(spec, outdir, executor=executor, resume=args.resume,
                                                           progress=_progress(args), outputs=outputs))
        if done is None or isinstance(done, int):
            return 130 if done is None else done
        results, timings = done
        staged = write_report(results, outputs.start(), timings, figures=spec.figures)
        outputs.commit()
    written = {"report": outputs.final(staged["report"]), "figures": [outputs.final(f) for f in staged["figures"]]}
    if args.json:
        print_json(summary(results, outdir, written, timings))
        return 0
    unit = results["length_unit"]
    rows = [[e["case"], e["label"], e["before"]["mean"], e["after"]["mean"], e["after"]["max"],
             e["after"]["rms"], ", ".join(f"{k} {v}" for k, v in e["status"].items())]
            for e in results["entries"]]
    many = len(results["cases"]) > 1
    headers = ["case"] * many + ["formulation/solver", f"before mean ({unit})", f"after mean ({unit})",
                                 f"after max ({unit})", f"after RMS ({unit})", "status"]
    print(f"{results['problem']['name']}: {results['trials']} trial(s), "
          f"{timings['elapsed_s']:.2f} s ({timings['executor']}, {timings['workers']} worker(s))")
    print(format_table(headers, [r[0:] if many else r[1:] for r in rows], floatfmt="{:.4g}"))
    print(f"\nreport: {written['report']}  results: {outdir / 'results.json'}  "
          f"figures: {len(written['figures'])} in {outdir / 'figures'}")
    return 0
