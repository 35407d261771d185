"""Benchmark: DETMAX pose selection (O1, D-optimal) on the paper robot, position, reduced set.

Main figure: select 30 of 10,000 random candidate poses (target <= 5 s). Timed parts: candidate
sampling, the candidate Jacobian blocks (one vectorized numpy call,
:func:`optcal.kinematics.vectorized.fk_and_jacobian`), and the selection (greedy D-optimal start +
DETMAX with block determinant-lemma updates). The redundancy analysis that picks the identifiable
parameters is reported separately (it includes building the CasADi functions once).

Baseline: the selection a user would write without the determinant lemma, scoring every candidate
swap by ``np.linalg.slogdet`` of the updated ``n x n`` information matrix, run on a smaller
problem together with optcal's selection restricted to the same moves (excursion length 1), so
both visit the same designs; the ratio of their times is reported.

Usage::

    python benchmarks/bench_design.py [--out benchmarks/results/design.json] [--repeat 5]
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from optcal.analysis.design_search import START_RIDGE, select_from_blocks
from optcal.analysis.observability import observability_indices, reduced_layout, scaled_blocks
from optcal.io_atomic import write_json_atomic
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot

REPO = Path(__file__).resolve().parents[1]
ROBOT = REPO / "yaml_robots" / "zhang2022_6r.yaml"
TARGET_S = 5.0


def naive_detmax(blocks: np.ndarray, count: int) -> tuple[np.ndarray, int]:
    """Greedy D-optimal start, then one-point exchanges, every score by a full ``slogdet``.

    Same moves as optcal's DETMAX with ``max_excursion=1`` (add the best candidate, remove the
    design point whose removal loses least, keep it when the determinant grows).

    Returns
    -------
    design : ndarray of int, sorted
    exchanges : int
    """
    K, _, n = blocks.shape
    info = np.einsum("kri,krj->kij", blocks, blocks)  # per-candidate A^T A, (K, n, n)
    delta = START_RIDGE * float(np.trace(info.sum(axis=0))) / (K * n)
    M = delta * np.eye(n)
    design: list[int] = []
    for _ in range(count):
        scores = [np.linalg.slogdet(M + info[c])[1] if c not in design else -np.inf for c in range(K)]
        c = int(np.argmax(scores))
        design.append(c)
        M = M + info[c]
    M = info[design].sum(axis=0)
    best = np.linalg.slogdet(M)[1]
    exchanges = 0
    while True:
        scores = [np.linalg.slogdet(M + info[c])[1] if c not in design else -np.inf for c in range(K)]
        c = int(np.argmax(scores))
        trial = design + [c]
        M_add = M + info[c]
        rem = []
        for d in trial:
            s, ld = np.linalg.slogdet(M_add - info[d])
            rem.append(ld if s > 0 else -np.inf)
        j = int(np.argmax(rem))
        new = trial[:j] + trial[j + 1:]
        M_new = info[new].sum(axis=0)
        s, ld = np.linalg.slogdet(M_new)
        if not (s > 0 and ld > best + 1e-10 * max(abs(best), 1e-300)):
            break
        design, M, best = new, M_new, ld
        exchanges += 1
    return np.array(sorted(design)), exchanges


def _timed(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, float(np.median(times)), times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "benchmarks" / "results" / "design.json"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--count", type=int, default=30)
    ap.add_argument("--candidates", type=int, default=10000)
    ap.add_argument("--naive-candidates", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    robot = load_robot(ROBOT)
    layout = ParameterLayout.for_robot(robot)
    t = time.perf_counter()
    red = reduced_layout(layout, "position")
    t_reduce = time.perf_counter() - t

    Q, t_cand, _ = _timed(lambda: uniform_poses(robot, args.candidates, args.seed), args.repeat)
    blocks, t_jac, _ = _timed(lambda: scaled_blocks(red, Q, "position"), args.repeat)
    (design, traj, method), t_sel, sel_times = _timed(
        lambda: select_from_blocks(blocks, args.count, "O1", seed=args.seed), args.repeat)
    obs = observability_indices(blocks[design].reshape(-1, red.n))
    total = t_cand + t_jac + t_sel
    print(f"paper robot, position, {red.n} identifiable parameters: select {args.count} of "
          f"{args.candidates} candidates by {method}")
    print(f"  candidates {t_cand:.3f} s + Jacobian blocks {t_jac:.3f} s + selection {t_sel:.3f} s "
          f"= {total:.3f} s (median of {args.repeat}; target <= {TARGET_S:g} s: "
          f"{'met' if total <= TARGET_S else 'NOT met'})")
    print(f"  O1 {traj[0]:.6g} (greedy start) -> {obs.O1:.6g} after {len(traj) - 1} exchanges; "
          f"redundancy analysis (once) {t_reduce:.3f} s")

    # naive baseline on a smaller problem, same moves
    small = blocks[: args.naive_candidates]
    (fast_design, fast_traj, _), t_fast, _ = _timed(
        lambda: select_from_blocks(small, args.count, "O1", max_excursion=1), args.repeat)
    t = time.perf_counter()
    naive_design, naive_ex = naive_detmax(small, args.count)
    t_naive = time.perf_counter() - t
    same = bool(np.array_equal(naive_design, fast_design))
    ratio = t_naive / t_fast
    print(f"  naive slogdet baseline, {args.count} of {args.naive_candidates}: {t_naive:.3f} s vs "
          f"{t_fast:.4f} s with block updates (same moves): ratio {ratio:.0f}x; same design: {same} "
          f"({naive_ex} vs {len(fast_traj) - 1} exchanges)")

    result = {
        "benchmark": "design_detmax",
        "robot": robot.name, "measure": "position", "n_parameters": red.n,
        "parameters": list(red.names), "count": args.count, "n_candidates": args.candidates,
        "seed": args.seed, "repeat": args.repeat, "method": method,
        "time_s": {"candidates": t_cand, "jacobian_blocks": t_jac, "selection": t_sel,
                   "selection_runs": sel_times, "total": total, "redundancy_analysis_once": t_reduce},
        "target_s": TARGET_S, "meets_target": bool(total <= TARGET_S),
        "O1": {"start": float(traj[0]), "final": float(obs.O1), "exchanges": len(traj) - 1,
               "non_decreasing": bool(np.all(np.diff(traj) >= 0))},
        "selected_indices": obs.as_dict(),
        "naive_baseline": {"n_candidates": args.naive_candidates, "count": args.count,
                           "naive_s": t_naive, "block_update_s": t_fast, "ratio": ratio,
                           "same_design": same, "naive_exchanges": naive_ex,
                           "block_update_exchanges": len(fast_traj) - 1},
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "cpus": os.cpu_count(), "platform": platform.platform(),
                    "load_average_1min_at_end": os.getloadavg()[0]},
    }
    write_json_atomic(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
