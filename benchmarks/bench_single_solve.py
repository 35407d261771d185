"""Benchmark: the time of one single solve of the batch-capable solvers (``paper``, ``gauss-newton``).

Problem: the paper problem of :mod:`bench_identify` (the paper robot, Table 3 errors, 60 poses,
position data, generated-C evaluations), noise-free and with 0.05 length-unit noise, ``reduced``
(both solvers) and ``full`` (``paper``). Each case is warmed up, then solved ``--repeat`` times;
the figures are medians of ``Result.time_s`` (the solver's own iteration, what the batch-capable
iteration's stack of one costs) and of the whole ``solve`` (history and result statistics
included), BLAS on one thread.

Baseline, in the same run: the same solve written as a plain numpy loop over the same
evaluations (``problem.residual_and_jacobian``; Gauss-Newton steps by ``numpy.linalg.lstsq``,
stopped on the relative step below ``tol``), i.e. the evaluations and the linear algebra with no
run state, masks or history: its time is what the iteration cannot go below.

``--fingerprint PATH`` writes each case's ``x``, status, iterations and history costs, to compare
two versions of the solvers bit for bit (``--compare PATH`` checks against such a file).

``--against SRC`` (A/B on a loaded machine): runs this benchmark ``--rounds`` times on the
checkout ``SRC`` (another version's source directory, e.g. ``git worktree add`` of an older
commit) and on this one, alternately (the order reversed every round), each run a separate
process importing its own ``optcal``; prints and writes, per case, the median over the rounds of
each run's median solver and whole-solve times, the ratio this / ``SRC``, and whether every
case of every run is bit for bit the same as ``SRC``'s first run.

Prints a table and writes JSON (``benchmarks/results/single_solve.json``, ``--out`` to change).

Usage: ``python benchmarks/bench_single_solve.py [--repeat 200] [--out PATH] [--fingerprint PATH] [--compare PATH]
[--against SRC [--rounds 6]]``
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_identify import paper_problem_data  # noqa: E402

from optcal.data import simulate_measurements  # noqa: E402
from optcal.problem import CalibrationProblem, Formulation  # noqa: E402
from optcal.solvers import get_solver  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "benchmarks" / "results" / "single_solve.json"
CASES = (("paper", "reduced"), ("paper", "full"), ("gauss-newton", "reduced"))
NOISE = (0.0, 0.05)


def numpy_solve(problem, max_iter: int = 100, tol: float = 1e-10):
    """The plain loop: ``x <- x - lstsq(J, r)`` from ``problem.x0`` until the relative step is
    below ``tol``. Returns ``(x, iterations)``."""
    x = np.array(problem.x0, dtype=float)
    for it in range(1, max_iter + 1):
        r, J = problem.residual_and_jacobian(x)
        dx = np.linalg.lstsq(J, -r, rcond=1e-9)[0]  # the solvers' default truncation
        x = x + dx
        if np.linalg.norm(dx) <= tol * (np.linalg.norm(x) + tol):
            return x, it
    return x, max_iter


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def cases():
    """``(label, solver name, problem)`` of every case."""
    robot, layout, analysis, dp, data = paper_problem_data()
    out = []
    for noise in NOISE:
        ms = data if noise == 0 else simulate_measurements(layout, data.q, dp, rotations=False,
                                                           position_noise=noise, seed=7)
        for solver, kind in CASES:
            problem = CalibrationProblem(layout, ms, "position", kind, analysis=analysis)
            out.append((f"{solver} {kind} noise {noise:g}", solver, problem))
    return out


def checked_cases():
    """``(label, solver name, problem, options)`` solved once for the fingerprint only: the other
    paths of the one iteration (robust IRLS, ``jacobian: current``, constrained, regularized, full)."""
    robot, layout, analysis, dp, data = paper_problem_data()
    ms = simulate_measurements(layout, data.q, dp, rotations=False, position_noise=0.05, seed=7)
    huber = Formulation("reduced", loss="huber", loss_scale=0.1)
    out = [("paper jacobian current", "paper", CalibrationProblem(layout, ms, "position", "reduced", analysis=analysis),
            {"extra": {"jacobian": "current"}}),
           ("paper huber", "paper", CalibrationProblem(layout, ms, "position", huber, analysis=analysis), {}),
           ("gauss-newton huber", "gauss-newton", CalibrationProblem(layout, ms, "position", huber, analysis=analysis),
            {})]
    for kind in ("full", "constrained"):
        out.append((f"gauss-newton {kind}", "gauss-newton",
                    CalibrationProblem(layout, ms, "position", kind, analysis=analysis), {}))
    out.append(("gauss-newton regularized", "gauss-newton",
                CalibrationProblem(layout, ms, "position", Formulation("regularized", lam=1e-3), analysis=analysis), {}))
    return out


def fingerprint(result) -> dict:
    return {"x": [float(v).hex() for v in result.x], "status": result.status.value,
            "iterations": int(result.iterations), "history": [float(h.cost).hex() for h in result.history]}


def against(src: Path, rounds: int, repeat: int, out: Path) -> int:
    """The interleaved A/B of ``--against`` (see the module docstring)."""
    trees = {"against": src.resolve(), "this": REPO}
    runs = {name: [] for name in trees}
    loads = []
    with tempfile.TemporaryDirectory() as tmp:
        ref = Path(tmp) / "reference.json"
        for i in range(rounds):
            for name in (list(trees) if i % 2 == 0 else list(trees)[::-1]):
                path = Path(tmp) / f"{name}.json"
                cmd = [sys.executable, __file__, "--repeat", str(repeat), "--out", str(path),
                       "--compare" if ref.exists() else "--fingerprint", str(ref)]
                env = dict(os.environ, PYTHONPATH=str(trees[name]))
                subprocess.run(cmd, env=env, cwd=tmp, check=False, stdout=subprocess.DEVNULL)
                doc = json.loads(path.read_text())
                loads.append(doc["machine"]["load_1min"])
                runs[name].append(doc)
    same = all(d["bit_for_bit"] is None or all(d["bit_for_bit"].values()) for docs in runs.values() for d in docs)
    rows = []
    print(f"{rounds} rounds x {repeat} solves, load (1 min) {min(loads):.2f}-{max(loads):.2f}; "
          f"ms, median of the runs' medians, {src.name} -> this checkout")
    for j, row in enumerate(runs["this"][0]["rows"]):
        med = {name: {k: statistics.median(d["rows"][j][k] for d in docs) for k in ("solver_ms", "solve_ms")}
               for name, docs in runs.items()}
        ratio = med["this"]["solver_ms"] / med["against"]["solver_ms"]
        rows.append({"case": row["case"], **{f"{name}_{k}": v for name, m in med.items() for k, v in m.items()},
                     "solver_this_over_against": ratio})
        print(f"{row['case']:34s} solver {med['against']['solver_ms']:.3f} -> {med['this']['solver_ms']:.3f} "
              f"({ratio:.3f})  whole solve {med['against']['solve_ms']:.3f} -> {med['this']['solve_ms']:.3f}")
    print("bit for bit:", same)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "single_solve_ab", "against": str(src), "rounds": rounds,
                               "repeat": repeat, "rows": rows, "bit_for_bit": same, "load_1min": loads}, indent=1))
    print("wrote", out)
    return 0 if same else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--fingerprint", type=Path)
    ap.add_argument("--compare", type=Path)
    ap.add_argument("--against", type=Path, help="another checkout's source directory: interleaved A/B")
    ap.add_argument("--rounds", type=int, default=6, help="runs of each checkout with --against")
    args = ap.parse_args(argv)
    if args.against:
        return against(args.against, args.rounds, args.repeat, args.out)
    rows, prints = [], {}
    for label, name, problem in cases():
        solver = get_solver(name)
        result = solver.solve(problem)  # warm-up (kernels, analysis)
        _, base_it = numpy_solve(problem)  # warm-up; its iterations are those of every run
        prints[label] = fingerprint(result)
        own = []

        def whole():
            own.append(solver.solve(problem).time_s)

        whole_ms = _median_ms(whole, args.repeat)
        own_ms = 1e3 * statistics.median(own)
        base_ms = _median_ms(lambda: numpy_solve(problem), args.repeat)
        rows.append({"case": label, "solver": name, "iterations": int(result.iterations),
                     "status": result.status.value, "solver_ms": own_ms, "solve_ms": whole_ms,
                     "numpy_loop_ms": base_ms, "numpy_loop_iterations": base_it,
                     "solver_over_numpy": own_ms / base_ms})
        print(f"{label:34s} it {result.iterations:3d}  solver {own_ms:7.3f} ms  whole solve {whole_ms:7.3f} ms  "
              f"numpy loop {base_ms:7.3f} ms ({base_it} it)  ratio {own_ms / base_ms:5.2f}", flush=True)
    for label, name, problem, options in checked_cases():
        prints[label] = fingerprint(get_solver(name).solve(problem, options))
    same = None
    if args.compare:
        ref = json.loads(args.compare.read_text())
        same = {k: ref.get(k) == v for k, v in prints.items()}
        print("bit for bit against", args.compare.name, ":", "all equal" if all(same.values()) else same)
    if args.fingerprint:
        args.fingerprint.parent.mkdir(parents=True, exist_ok=True)
        args.fingerprint.write_text(json.dumps(prints, indent=1))
    doc = {"benchmark": "single_solve", "repeat": args.repeat, "rows": rows, "bit_for_bit": same,
           "machine": {"python": platform.python_version(), "cpu_count": os.cpu_count(),
                       "load_1min": os.getloadavg()[0]}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1))
    print("wrote", args.out)
    return 0 if same is None or all(same.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
