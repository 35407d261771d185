"""``optcal analyze ROBOT.yaml [DATA.csv [--mapping M]] [--measure position|pose] [--base] [--tool] [--params SET] [--fix NAMES] [--poses K] [--seed S] [--json]``:
redundant parameters, identifiable combinations, the paper's rules and model completeness.

Without data the analysis runs at random poses within the joint limits, linearized at the robot
file (nominal frames). With ``DATA.csv`` it runs where ``identify`` does (issue 22 item 8): at the
data's poses, linearized at the closed-form start of the calibrated frames
(:mod:`optcal.problem.frame_start`): a tool point 150 mm off the flange is then seen where it is,
not on the last joint's axis where the file's nominal tool sits, so ``analyze`` and ``identify``
report the same rank."""
from __future__ import annotations

import sys

from tqdm import tqdm

from ..analysis.redundancy import analyze
from ..checks import option_integer, option_number
from ..limits import MAX_POSES, MAX_SEED
from ..data import load_mapping, read_measurements_csv
from ..measures.campaign_path import data_is_campaign
from ..model import ParameterLayout
from ..model.kinematic_params import is_angle
from ..problem.frame_start import problem_start
from ..report.units import METRES, RADIANS, plain
from .common import format_table, load_robot_arg, print_json
from .campaign import run_analyze as run_campaign
from .identify import keep_from_args

DISPLAY = {"length": "mm", "angle": "deg"}
"""Units the combinations' coefficients are shown in (:mod:`optcal.report.units`)."""


def _to_display(unit: str) -> float:
    """Factor from the robot unit ``unit`` (m, mm, rad, deg) to :data:`DISPLAY` (mm or deg)."""
    return (METRES[unit] / METRES["mm"]) if unit in METRES else (RADIANS[unit] / RADIANS["deg"])


def _combination_text(name: str, terms: dict, units: dict) -> str:
    """``name~ = name + c other ...`` with each coefficient in display units (mm, deg):
    ``c`` is the kept parameter's unit per the term's, converted with both factors."""
    parts = [name]
    for other, c in terms.items():
        if other == name:
            continue
        c = c * _to_display(units[name]) / _to_display(units[other])
        text = plain(abs(c), 6)
        text = text.rstrip("0").rstrip(".") if "." in text else text
        parts.append(f"{'-' if c < 0 else '+'} {text} {other}")
    return f"{name}~ = " + " ".join(parts)


def _print_report(out: dict) -> None:
    u = out["units"]
    num, ana = out["numeric"], out["analytic"]
    agree = {True: "yes", False: "NO", None: "not compared (rules do not cover this set-up)"}[out["agree"]]
    poses = (f"the {num['n_poses']} poses of {out['data']} (frames at their closed-form start)" if "data" in out
             else f"{num['n_poses']} random poses (seed {num['seed']})")
    print(f"{out['robot']}: {out['measure']} measurement, {len(out['parameters'])} parameters, "
          f"{poses}, units {u['length']}/{u['angle']}")
    print(f"rank {out['rank']} of {len(out['parameters'])}   analytic rank "
          f"{ana['rank'] if ana['covered'] else '-'}   agree: {agree}")
    gap = out["gap"]
    print(f"tolerance {out['tolerance']['rtol']:g} x s_max = {out['tolerance']['absolute']:.3g}   "
          f"gap s[r-1]/s[r] = {'inf' if gap is None else f'{gap:.3g}'}   "
          f"condition number (kept, scaled) {num['condition_number']:.4g}")

    reasons = out["reasons"]
    print(f"\nredundant parameters ({len(out['redundant'])}); relations between Jacobian columns "
          f"in internal units (rad, {u['length']}):")
    if reasons:
        rows = [[n, r["rule"] or r["kind"], r["equation"].split()[0] if r["equation"] else "-", r["relation"]]
                for n, r in reasons.items()]
        print(format_table(["parameter", "rule", "eq.", "relation"], rows))
        seen = {}
        for r in reasons.values():
            seen.setdefault(r["reason"], r)
        print("why:")
        shown = set()
        for reason, r in seen.items():
            label = f"{r['rule']} (eq. {r['equation']})" if r["rule"] else r["kind"]
            print(f"  - {label}: {reason}")
            if r["meaning"] and r["meaning"] not in shown:
                shown.add(r["meaning"])
                print(f"      meaning: {r['meaning']}")
    else:
        print("  none: every parameter is identifiable")

    print(f"\nidentifiable combinations (coefficients in mm/deg; the JSON has them in {u['length']}/{u['angle']}):")
    if out["combinations"]:
        units = {n: (u["angle"] if is_angle(n) else u["length"]) for n in out["parameters"]}
        for name, terms in out["combinations"].items():
            print("  " + _combination_text(name, terms, units))
    else:
        print("  none")

    sv = ", ".join(f"{v:.4g}" for v in num["singular_values"])
    print(f"\nsingular values (scaled Jacobian, {u['length']}): {sv}")
    notes = list(ana["notes"]) + list(num["notes"])
    if notes:
        print("notes:")
        for note in notes:
            print(f"  - {note}")
    comp = out.get("completeness")
    if comp is not None:
        pairs = ", ".join(f"{p['joints'][0]}-{p['joints'][1]}" for p in comp["parallel_pairs"]) or "none"
        status = "complete" if comp["complete"] else f"short by {comp['shortfall']}"
        print(f"\ncompleteness (pose, base and tool free): rank {comp['rank']} of 4R+2P+6 = "
              f"{comp['expected']} ({status}); parallel axis pairs: {pairs}")
        if comp["beta_rank"] is not None:
            rows = ", ".join(str(r) for r in comp["beta_rows"])
            print(f"  with Hayati beta on row(s) {rows}: rank {comp['beta_rank']}"
                  f"{' (restored)' if comp['restored'] else ' (not restored)'}")
        for note in comp["notes"]:
            print(f"  - {note}")


def run(args) -> int:
    if data_is_campaign(getattr(args, "data", None)):  # optcal analyze ROBOT CAMPAIGN.yaml
        return run_campaign(args)
    n_poses = option_integer(args.poses, "--poses", lo=1, hi=MAX_POSES)
    seed = option_integer(args.seed, "--seed", lo=0, hi=MAX_SEED)
    rtol = None if args.rtol is None else option_number(args.rtol, "--rtol", lo=0.0, lo_open=True, hi=1.0)
    robot = load_robot_arg(args)
    layout = ParameterLayout.for_robot(robot, base=args.base, tool=args.tool).select(args.params, args.fix)
    Q = dp = start = None
    if args.data is not None:
        ms = read_measurements_csv(args.data, robot, load_mapping(args.mapping) if args.mapping else None)
        start = problem_start(layout, ms, args.measure, "closed-form")
        Q, dp = ms.q, start.dp
    with tqdm(total=3, desc="analyze", unit="stage", file=sys.stderr, leave=False,
              disable=True if args.json else None) as bar:   # None: shown only on a terminal
        report = analyze(layout, args.measure, n_poses=n_poses, seed=seed, rtol=rtol, Q=Q, dp=dp,
                         prefer=keep_from_args(args),
                         progress=lambda stage: (bar.set_postfix_str(stage), bar.update()))
    out = report.to_dict()
    if start is not None:
        out["data"], out["start"] = str(args.data), start.to_json(robot)
    if args.json:
        print_json(out)
    else:
        _print_report(out)
    return 0
