"""The ``report.md`` and figures of a ``kind: campaign`` study, read from its typed results
(:class:`~optcal.results.campaign.CampaignResults`): the real-data fits (pivot consistency on the
test campaigns, nominal vs calibrated), the simulated designs (held-out error, gauges) and their
identifiability (:func:`optcal.study.campaign_identifiability.design_identifiability`):
``figures/campaign.png`` and ``figures/identifiability.png``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io_atomic import write_bytes_atomic, write_text_atomic
from ..results.campaign import CampaignResults
from .plotting import axes, color, png


def _model(fit, f=1.0, fu="") -> str:
    """A fit's parameters, prior tolerances and model choice, in words (lengths times ``f``, in ``fu``)."""
    prior = fit.get("prior") or {}
    words = ", ".join(f"{k} {v:g}" for k, v in prior.items())
    test = fit.get("candidate_test") or {}
    p = test.get("p")
    risk = test.get("workspace") or {}
    change = "" if risk.get("sd_big") is None else (f"; workspace change {risk['change'] * f:.2f} {fu}, "
                                                    f"sd {risk['sd_small'] * f:.2f} -> {risk['sd_big'] * f:.2f}")
    shown = "" if p is None else (f"; F test p {'< 0.0001' if p < 1e-4 else f'{p:.4f}'}{change}, "
                                  f"{'kept' if test['kept'] else 'not kept'}")
    return f"{fit.get('params', '-')}" + (f"; prior {words}" if words else "") + shown


def _fmt(v, f=1.0):
    return "-" if v is None else f"{v * f:.4g}"


def write_campaign_study_report(results, outdir) -> dict:
    """``report.md`` and ``figures/campaign.png`` of typed results (or a results.json document)."""
    results = results if isinstance(results, CampaignResults) else CampaignResults.from_json(results)
    outdir = Path(outdir)
    u = results.length_unit
    f, fu = (1e3, "mm") if u == "m" else (1.0, u)
    lines = [f"# {results.name}", "", f"Robot: {results.robot}. Lengths in {fu}.", ""]
    if results.fits:
        lines += ["## Real data: calibrated on one campaign, judged on the others", "",
                  "Pivot consistency = mean distance of each row's tool point to its socket's centroid; "
                  "socket distance error = distance of the socket centroids minus the known length.", "",
                  "| fit | model | status | unknowns | train consistency | test consistency nominal | "
                  "test consistency calibrated | test socket distance error nominal | calibrated |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for fit in results.fits:
            dn = ", ".join(f"{e * f:+.3f}" for e in fit["test_distance_error_nominal"])
            dc = ", ".join(f"{e * f:+.3f}" for e in fit["test_distance_error"])
            lines.append(f"| {fit['label']} | {_model(fit, f, fu)} | {fit['status']} | {fit['unknowns']} | "
                         f"{_fmt(fit['train_consistency'], f)} | "
                         f"{_fmt(fit['test_consistency_nominal'], f)} | {_fmt(fit['test_consistency'], f)} | {dn} | {dc} |")
        if results.published:
            p = results.published
            lines += ["", f"Published figure to compare: {_fmt(p.get('value'), f)} {fu} ({p.get('what', '')})."]
        lines += ["", "Gauges of the first fit: " + ("; ".join(results.fits[0]["gauges"]) or "none"), ""]
    if results.designs:
        lines += ["## Simulated designs", "",
                  "Held-out error = largest distance of the calibrated tool points to the true ones on new poses "
                  "after the best rigid (with a length-scale gauge: similarity) motion; median over trials.", "",
                  "| design | rows | rank | nominal | calibrated | gauges |", "|---|---|---|---|---|---|"]
        for d in results.designs:
            lines.append(f"| {d['label']} | {d['rows']} | {d['rank']} | {_fmt(d['max_error_nominal_median'], f)} | "
                         f"{_fmt(d['max_error_median'], f)} | {'; '.join(d['gauges']) or 'none'} |")
    lines += identifiability_lines(results.designs, f, fu)
    write_text_atomic(outdir / "report.md", "\n".join(lines) + "\n")
    fig, ax = axes()
    if results.fits:
        rows, keys, ylabel = results.fits, ("test_consistency_nominal", "test_consistency"), \
            f"test pivot consistency ({fu})"
    else:
        rows, keys, ylabel = results.designs, ("max_error_nominal_median", "max_error_median"), \
            f"held-out max error up to the gauges ({fu})"
    labels = [row["label"] for row in rows]
    x = np.arange(len(labels))
    for j, (key, offset, label) in enumerate(zip(keys, (-0.2, 0.2), ("nominal", "calibrated"))):
        ax.bar(x + offset, [row[key] * f for row in rows], 0.4, label=label, color=color(j, 2))
    if results.fits and results.published and results.published.get("value") is not None:
        ax.axhline(results.published["value"] * f, color="k", ls="--", lw=1, label="published")
    ax.set_ylabel(ylabel)
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=20)
    ax.legend()
    (outdir / "figures").mkdir(exist_ok=True)
    write_bytes_atomic(outdir / "figures" / "campaign.png", png(fig))
    if results.designs and "robot_rank" in results.designs[0]:
        write_identifiability_figure(results.designs, outdir / "figures" / "identifiability.png")
    return {"report": str(outdir / "report.md")}


def identifiability_lines(designs, f: float, fu: str) -> list[str]:
    """The report's identifiability table of the simulated designs (markdown lines)."""
    if not designs or "robot_rank" not in designs[0]:
        return []
    ref = next((d for d in designs if d["blocks"] and set(d["blocks"]) == {"position"}), None)
    lines = ["", "## Identifiability", "",
             "robot rank = identifiable combinations of the robot (and frame) errors (rank minus the rank of "
             "the nuisance: planes, points); gauge dimension = dimension of the named gauges; held-out error = largest tool-point error on new "
             "poses up to the gauges, smallest and largest over the trials.", "",
             "| design | unknowns | rank | robot rank | " + ("points minus robot rank | " if ref else "")
             + "gauge dimension | held-out error (trials) | robot redundancies |",
             "|---|---|---|---|" + ("---|" if ref else "") + "---|---|---|"]
    for d in designs:
        gap = f"{ref['robot_rank'] - d['robot_rank']} | " if ref else ""
        lines.append(f"| {d['label']} | {d['unknowns']} | {d['rank']} | {d['robot_rank']} | {gap}"
                     f"{d['gauge_dimension']} | {min(d['max_error']) * f:.3g} - {max(d['max_error']) * f:.3g} {fu} | "
                     f"{len(d['robot_redundancies'])} |")
    return lines


def write_identifiability_figure(designs, path) -> None:
    """``identifiability.png``: robot rank per design (bars), the point-measurement reference (line)."""
    fig, ax = axes()
    x = np.arange(len(designs))
    ax.bar(x, [d["robot_rank"] for d in designs], 0.6, color=color(0, 2), label="robot rank")
    ref = [d for d in designs if set(d["blocks"]) == {"position"}]
    if ref:
        ax.axhline(ref[0]["robot_rank"], color="k", ls="--", lw=1, label="points (position)")
    ax.set_ylabel("identifiable robot combinations")
    ax.set_xticks(x)
    ax.set_xticklabels([d["label"] for d in designs], rotation=20)
    ax.legend(loc="lower right")
    write_bytes_atomic(path, png(fig))
