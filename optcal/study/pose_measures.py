"""Per-trial measures of a pose-selection study (:mod:`optcal.study.pose_selection`) from the
runner's trial records: held-out position (and orientation) error, RMS error of the identifiable
combinations, observability indices of the pose sets, paired comparison with random poses."""
from __future__ import annotations

import sys

import numpy as np
from tqdm import tqdm

from ..analysis.observability import pose_set_observability
from ..model.layout import is_angle
from .pose_selection_file import INDICES
from .simulate import calibration_joints
from .stats import summarize

def combination_errors(record: dict) -> tuple:
    """RMS error of the identifiable combinations of one trial's (only) grid entry.

    Parameters
    ----------
    record : dict
        A trial record of :func:`optcal.study.runner.run_trial`.

    Returns
    -------
    (float or None, float or None)
        Lengths (robot length unit) and angles (robot angle unit, file units); None when the
        identification failed or there is no combination of that kind.
    """
    entry = record["entries"][0]
    true = record.get("true_combinations") or {}
    found = entry.get("combinations") or {}
    if entry.get("after") is None or not true:
        return None, None
    out = []
    for angle in (False, True):
        e = [found[n] - v for n, v in true.items() if is_angle(n) == angle and found.get(n) is not None]
        out.append(float(np.sqrt(np.mean(np.square(e)))) if e else None)
    return tuple(out)


def trial_measures(records) -> dict:
    """Per-trial measures of one (method, pose count), trial order.

    Returns
    -------
    dict
        ``{"position": [...], "length": [...], "angle": [...]}`` (lists of float or None),
        see :data:`MEASURES`, and ``"rotation"`` (rad) for pose measurements.
    """
    records = sorted(records, key=lambda r: r["trial"])
    pos = [None if r["entries"][0].get("after") is None else r["entries"][0]["after"]["mean"] for r in records]
    comb = [combination_errors(r) for r in records]
    out = {"position": pos, "length": [c[0] for c in comb], "angle": [c[1] for c in comb]}
    if any("before_rotation" in r for r in records):  # pose measurements
        out["rotation"] = [None if r["entries"][0].get("after_rotation") is None
                           else r["entries"][0]["after_rotation"]["mean"] for r in records]
    return out


def set_indices(spec, case_index: int, trials: int) -> dict:
    """Observability indices of the calibration pose sets of the first ``trials`` trials.

    The poses are those the runner's trials use (:func:`optcal.study.simulate.calibration_joints`,
    no measurements simulated);
    the indices are of the scaled, reduced Jacobian
    (:func:`optcal.analysis.observability.pose_set_observability`).

    Returns
    -------
    dict
        ``{index name: summarize(...)}`` for O1..O5 and ``condition_number``.
    """
    case = spec.cases[case_index]
    sets = [pose_set_observability(spec.layout, calibration_joints(spec, t, case), spec.measure)
            for t in range(trials)]
    return {k: summarize([s.as_dict()[k] for s in sets]) for k in INDICES + ("condition_number",)}


def paired(method: list, baseline: list) -> dict:
    """Paired comparison of per-trial values with the baseline's (same trials, same noise).

    Returns
    -------
    dict
        ``ratio``: mean over trials of the method / mean of the baseline; ``wins``: fraction of
        trials where the method's value is below the baseline's; ``n``: trials compared.
    """
    pairs = [(a, b) for a, b in zip(method, baseline) if a is not None and b is not None]
    if not pairs:
        return {"ratio": None, "wins": None, "n": 0}
    a, b = np.array(pairs, dtype=float).T
    return {"ratio": float(a.mean() / b.mean()), "wins": float(np.mean(a < b)), "n": len(pairs)}



def all_set_indices(study: dict, progress: bool = False) -> dict:
    """:func:`set_indices` of every (method, pose count), ``{(method position, case): dict}``.

    Run before the trials: the designed sets computed here stay in
    :mod:`optcal.study.simulate`'s design cache, which forked worker processes inherit.
    ``progress``: a tqdm bar on stderr (pose designs take seconds each).
    """
    n = study["index_trials"]
    tasks = [(m, ci) for m, spec in enumerate(study["specs"]) for ci in range(len(spec.cases))]
    out = {}
    with tqdm(total=len(tasks), desc="pose sets (indices)", unit="set", file=sys.stderr,
              disable=not progress or not n) as bar:
        for m, ci in tasks:
            out[(m, ci)] = set_indices(study["specs"][m], ci, n) if n else None
            bar.update()
    return out
