"""Markdown tables of a simulation study's typed results
(:class:`~optcal.study.simulation_results.SimulationResults`; plain strings, no I/O).

* :func:`error_table`: validation position error before / after per grid entry (mean, max,
  RMS; Monte Carlo mean +- std and percentiles over trials);
* :func:`parameter_table`: like the paper's Tables 4-5, true, identified and identifiable
  (combination) values per parameter and formulation x solver;
* :func:`combination_table`: the identifiable combinations (paper eq. 42) with their true values.
"""
from __future__ import annotations

import math

from ..study.result_values import Stats, status_text


def fmt(value, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant digits, ``-`` for None / non-finite."""
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    v = float(value)
    if not math.isfinite(v):
        return "-"
    if v == 0.0:
        return "0"
    if v.is_integer() and abs(v) < 1e6:
        return str(int(v))
    if 1e-3 <= abs(v) < 1e6:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(v)))))
        return f"{v:.{decimals}f}"
    return f"{v:.{digits - 1}e}"


def markdown_table(headers, rows, align=None) -> str:
    """A GitHub-flavoured Markdown table; ``align`` per column ``'l'``/``'r'`` (default numbers right)."""
    align = align or ["l"] + ["r"] * (len(headers) - 1)
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(str(h) for h in headers) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def plus_minus(value, spread, value_format=fmt, spread_format=lambda v: fmt(v, 2)) -> str:
    """``value ± spread``: the one way reports write an estimate with its spread.

    ``value_format`` / ``spread_format`` are a callable (default :func:`fmt`, 4 and 2 significant
    digits) or a format spec (``".3f"``).
    """
    def show(f, v):
        return f(v) if callable(f) else format(v, f)

    return f"{show(value_format, value)} ± {show(spread_format, spread)}"


def pm(stats) -> str:
    """``mean ± std`` of a :class:`~optcal.study.result_values.Stats` (the mean alone for one
    value, ``-`` for none)."""
    if stats is None or stats.mean is None:
        return "-"
    if stats.n > 1:
        return plus_minus(stats.mean, stats.std)
    return fmt(stats.mean)


def _entries(results, case):
    return [e for e in results.entries if case is None or e.case == case]


def error_table(results, case: str | None = None) -> str:
    """Validation position error (robot length unit) before and after, per entry of ``case``."""
    unit = results.length_unit
    rows = []
    for e in _entries(results, case):
        a, b = e.after, e.before
        rows.append([e.label, pm(b.mean), pm(a.mean), fmt(a.mean.p50), fmt(a.mean.p95), pm(a.max), pm(a.rms),
                     pm(e.iterations), status_text(e.status)])
    headers = ["formulation/solver", f"before mean ({unit})", f"after mean ({unit})", "after p50",
               "after p95", f"after max ({unit})", f"after RMS ({unit})", "iterations", "status"]
    return markdown_table(headers, rows, ["l"] + ["r"] * 7 + ["l"])


def parameter_table(results, case_index: int = 0, which: str = "trial0") -> str:
    """Paper Tables 4-5: true and identified errors per parameter (robot file units).

    Parameters
    ----------
    results : SimulationResults
    case_index : int
    which : {'trial0', 'mean'}
        Identified values of trial 0 or the mean over trials.
    """
    case = results.cases[case_index]
    units = results.problem.units
    entries = results.case_entries(case_index)
    true = case.true_errors.values(which) or case.true_errors.mean
    true_comb = case.true_combinations.values(which) or case.true_combinations.mean
    redundant = set(results.redundant or ())
    headers = ["parameter", "unit", "true", "true combination"] + [e.label for e in entries]
    rows = []
    for name in results.parameters:
        row = [name + (" (redundant)" if name in redundant else ""), units[name], fmt(true.get(name)),
               fmt(true_comb.get(name)) if name in results.combinations else ""]
        for e in entries:
            cell = fmt(e.parameters.values(which).get(name))
            if e.formulation == "reduced" and name in redundant:
                cell = "--"
            row.append(cell)
        rows.append(row)
    return markdown_table(headers, rows, ["l", "l"] + ["r"] * (len(headers) - 2))


def combination_table(results, case_index: int = 0) -> str:
    """The identifiable combinations (paper eq. 42), true value, and each entry's identified value."""
    combos = results.combinations
    if not combos:
        return ""
    case = results.cases[case_index]
    units = results.problem.units
    entries = results.case_entries(case_index)
    true_comb = case.true_combinations.values("trial0")
    headers = ["combination", "unit", "true"] + [e.label for e in entries]
    rows = []
    for kept in [n for n in results.parameters if n in combos]:
        terms = combos[kept]
        order = [kept] + [n for n in results.parameters if n in terms and n != kept]
        expr = ""
        for k, (n, c) in enumerate((n, terms[n]) for n in order):
            term = n if abs(c) == 1.0 else f"{fmt(abs(c), 6)}·{n}"
            expr += (term if c > 0 else f"-{term}") if k == 0 else (f" + {term}" if c > 0 else f" - {term}")
        row = [f"{kept}~ = {expr}", units[kept], fmt(true_comb.get(kept))]
        row += [fmt(e.combinations.values("trial0").get(kept)) for e in entries]
        rows.append(row)
    return markdown_table(headers, rows, ["l", "l"] + ["r"] * (len(headers) - 2))


def rotation_table(results, case: str | None = None) -> str:
    """Validation orientation error (deg) before and after per entry of ``case`` (pose studies);
    '' when no entry has one."""
    deg = 180.0 / math.pi

    def in_deg(stats):
        if stats is None or stats.mean is None:
            return "-"
        return pm(Stats(stats.n, stats.mean * deg, (stats.std or 0.0) * deg))

    rows = []
    for e in _entries(results, case):
        rot = e.rotation
        if rot is None:
            continue
        a, b = rot.after, rot.before
        p95 = a.mean.p95
        rows.append([e.label, in_deg(b.mean), in_deg(a.mean), fmt(None if p95 is None else p95 * deg),
                     in_deg(a.max), in_deg(a.rms)])
    if not rows:
        return ""
    return markdown_table(["formulation/solver", "before mean (deg)", "after mean (deg)", "after p95 (deg)",
                           "after max (deg)", "after RMS (deg)"], rows)
