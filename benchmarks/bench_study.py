"""Study throughput: the noisy paper study's 1000 trials per executor (issue 14 benchmark; not a test).

Runs ``problems/zhang2022_noise.yaml`` (every grid entry of the file, no report) in this process
with :func:`optcal.study.run_study`:

* per executor (serial, 2 worker processes, a Dask ``LocalCluster`` of 2 worker processes):
  the study's own wall time (``timings.json`` ``elapsed_s``: warm-up, pool, trials, journal) and
  the CPU time of this process plus its workers per trial (steadier than wall time on a shared
  machine), median of ``--repeat`` runs; ``results.json`` must be the same bytes for every run;
* the trial path alone, serial, CPU per trial: the batched chunks of :mod:`optcal.study.batch`
  (chunks of 50 trials) against the single-trial path (:func:`optcal.study.runner.run_trial`,
  what every trial did before batching) in the same run, and the ratio.

Target (issue 14): 1000 trials in <= 2 s wall with 2 workers on 2 idle cores.

    python benchmarks/bench_study.py [--trials 1000] [--repeat 3] [--executors serial,processes,dask]
                                     [--problem problems/zhang2022_noise.yaml]
                                     [--out benchmarks/results/study.json]
"""
from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import tempfile
import time
from pathlib import Path

from optcal import __version__
from optcal.io_atomic import write_json_atomic
from optcal.study import ProcessExecutor, SerialExecutor, load_problem, run_study
from optcal.study.batch import batched_entries
from optcal.study.runner import run_chunk, run_trial
from optcal.threads import limit_threads

ROOT = Path(__file__).resolve().parents[1]
TARGET = {"trials": 1000, "seconds": 2.0, "workers": 2}


def _cpu_seconds() -> float:
    """CPU time of this process plus its finished (waited-for) children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _executor(name: str):
    if name == "serial":
        return SerialExecutor()
    if name == "processes":
        return ProcessExecutor(TARGET["workers"])
    from optcal.study import DaskExecutor

    return DaskExecutor("local", workers=TARGET["workers"])


def timed_run(spec, name: str):
    """``elapsed_s``, CPU seconds and the results.json bytes of one run. The CPU time is this
    process's and its workers' from the start of the run until the executor is closed (a Dask
    LocalCluster's worker processes are counted once they exit: their start-up is included)."""
    with tempfile.TemporaryDirectory() as out:
        c0 = _cpu_seconds()
        executor = _executor(name)
        try:
            _, timings = run_study(spec, out, executor=executor)
        finally:
            executor.close()
        cpu = _cpu_seconds() - c0
        return timings["elapsed_s"], cpu, (Path(out) / "results.json").read_bytes()


def trial_path_cpu(spec, trials: int, repeat: int) -> dict:
    """CPU ms per trial, serial, of the batched chunks and of the single-trial path (same trials)."""
    run_chunk(spec, [(0, t) for t in range(2)])  # context and maps built
    run_trial(spec, 0, 1)
    batched, single = [], []
    tasks = [(0, t) for t in range(1, trials + 1)]
    for _ in range(repeat):
        t = time.process_time()
        for a in range(0, len(tasks), 50):
            run_chunk(spec, tasks[a:a + 50])
        batched.append(1e3 * (time.process_time() - t) / trials)
        t = time.process_time()
        for c, k in tasks:
            run_trial(spec, c, k)
        single.append(1e3 * (time.process_time() - t) / trials)
    b, s = statistics.median(batched), statistics.median(single)
    return {"trials": trials, "batched_cpu_ms_per_trial": b, "single_trial_cpu_ms_per_trial": s,
            "ratio_single_over_batched": s / b, "batched_runs": batched, "single_runs": single}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "zhang2022_noise.yaml"))
    ap.add_argument("--trials", type=int, default=TARGET["trials"])
    ap.add_argument("--repeat", type=int, default=3, help="runs per executor (median; the machine may be shared)")
    ap.add_argument("--executors", default="serial,processes,dask")
    ap.add_argument("--path-trials", type=int, default=200, help="trials of the batched / single-trial comparison")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "study.json"))
    args = ap.parse_args(argv)
    limit_threads()

    spec = load_problem(args.problem).with_trials(args.trials)
    grid = [e.label for e in spec.grid]
    print(f"{spec.name}: {args.trials} trials, grid {', '.join(grid)} (batched: {', '.join(batched_entries(spec))}), "
          f"backend {spec.backend}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    runs, reference, identical = [], None, True
    for name in args.executors.split(","):
        if name == "dask":
            try:
                import distributed  # noqa: F401
            except ImportError:
                print("  dask: distributed is not installed, skipped")
                continue
        got = [timed_run(spec, name) for _ in range(max(1, args.repeat))]
        reference = got[0][2] if reference is None else reference
        identical &= all(g[2] == reference for g in got)
        elapsed = statistics.median(g[0] for g in got)
        cpu_ms = 1e3 * statistics.median(g[1] for g in got) / args.trials
        runs.append({"executor": name, "workers": 1 if name == "serial" else TARGET["workers"],
                     "trials": args.trials, "elapsed_s": elapsed, "elapsed_runs": [g[0] for g in got],
                     "cpu_ms_per_trial": cpu_ms, "cpu_runs_s": [g[1] for g in got]})
        print(f"  {name:9s}: elapsed {elapsed:6.2f} s (runs {', '.join(f'{g[0]:.2f}' for g in got)}), "
              f"CPU {cpu_ms:5.2f} ms per trial (process and workers)", flush=True)
    print(f"  results.json identical across executors and runs: {identical}")
    path = trial_path_cpu(spec, args.path_trials, args.repeat)
    print(f"  trial path, serial, {path['trials']} trials: batched {path['batched_cpu_ms_per_trial']:.2f} ms, "
          f"single-trial {path['single_trial_cpu_ms_per_trial']:.2f} ms CPU per trial "
          f"({path['ratio_single_over_batched']:.2f}x)")
    parallel = [r for r in runs if r["executor"] != "serial"]
    met = bool(parallel) and min(r["elapsed_s"] for r in parallel) * 1000 / args.trials <= TARGET["seconds"]
    print(f"  target {TARGET['trials']} trials in <= {TARGET['seconds']:g} s with {TARGET['workers']} workers: "
          f"{'met' if met else 'not met'} (on this machine and load)")
    write_json_atomic(args.out, {
        "benchmark": "study", "problem": spec.name, "grid": grid, "batched": list(batched_entries(spec)),
        "backend": spec.backend, "runs": runs, "trial_path": path, "identical_results": identical,
        "target": TARGET, "target_met": met, "optcal": __version__, "python": platform.python_version(),
        "machine": platform.machine(), "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
