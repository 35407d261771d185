"""Which entry of a study is best, and only when the data says so.

An entry is called **best** only when its mean beats every other entry's by more than
:data:`Z` standard errors of the difference, ``|m_a - m_b| > Z sqrt(se_a^2 + se_b^2)`` with
``se = s / sqrt(n)`` the standard error of a mean over ``n`` trials (``s`` the trial-to-trial
standard deviation) or a cross-validation RMS's own standard error. Entries within that band of
the lowest mean are a **tie**; with one trial there is no spread to judge against and the
lowest is only called *lowest*.
"""
from __future__ import annotations

import dataclasses
import math

Z = 2.0
"""Standard errors a difference must exceed (about 95 % for normal means)."""

CRITERION = (f"'best' when the difference of means exceeds {Z:g} standard errors of the difference "
             "(sqrt(se_a^2 + se_b^2), se = trial-to-trial std / sqrt(trials)); otherwise a tie")


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`judge`.

    Attributes
    ----------
    kind : {'best', 'tie', 'lowest', 'only'}
        ``best``: beyond the spread; ``tie``: ``tied`` entries are within it; ``lowest``: no
        spread to judge (one trial); ``only``: a single entry.
    label : str
        The entry with the lowest mean.
    mean : float
    tied : tuple of str
        Entries (lowest included) within ``Z`` standard errors of the lowest (kind ``tie``).
    runner_up : str or None
        The second-lowest entry.
    margin_se : float or None
        Difference to the runner-up in standard errors of the difference.
    """

    kind: str
    label: str
    mean: float
    tied: tuple = ()
    runner_up: str | None = None
    margin_se: float | None = None


def _se_diff(a, b):
    return math.sqrt(a[2] ** 2 + b[2] ** 2)


def judge(items, z: float = Z) -> Verdict | None:
    """Best or tie among ``items``.

    Parameters
    ----------
    items : sequence of (label, mean, se)
        ``se`` is the standard error of ``mean`` (None: unknown, e.g. one trial).
    z : float

    Returns
    -------
    Verdict or None
        None when no item has a finite mean.
    """
    good = sorted(((str(lab), float(m), None if s is None else float(s)) for lab, m, s in items
                   if m is not None and math.isfinite(m)), key=lambda t: t[1])
    if not good:
        return None
    low = good[0]
    if len(good) == 1:
        return Verdict("only", low[0], low[1])
    second = good[1]
    if any(t[2] is None or not math.isfinite(t[2]) for t in good):
        return Verdict("lowest", low[0], low[1], runner_up=second[0])
    tied = tuple(t[0] for t in good if t[1] - low[1] <= z * _se_diff(low, t))
    se = _se_diff(low, second)
    margin = (second[1] - low[1]) / se if se > 0 else math.inf
    if len(tied) > 1:
        return Verdict("tie", low[0], low[1], tied, second[0], margin)
    return Verdict("best", low[0], low[1], (low[0],), second[0], margin)


def trial_items(entries):
    """``(label, mean, se)`` of simulation entries: the mean over trials of the per-trial mean
    validation error after calibration and its standard error ``std / sqrt(n)``."""
    out = []
    for e in entries:
        st = e.after.mean
        se = st.std / math.sqrt(st.n) if st.n > 1 and st.std is not None else None
        out.append((e.label, st.mean, se))
    return out


def sentence(v: Verdict | None, fmt, unit: str, what: str = "mean error", criterion: bool = True) -> str:
    """One Markdown sentence for a :class:`Verdict` (``fmt`` formats numbers); ``criterion``:
    state :data:`CRITERION` in it (off when the report states it once)."""
    crit = f" ({CRITERION})" if criterion else ""
    if v is None:
        return ""
    if v.kind == "only":
        return f"One entry: **{v.label}**, {what} {fmt(v.mean)} {unit}."
    if v.kind == "lowest":
        return (f"Lowest: **{v.label}**, {what} {fmt(v.mean)} {unit} (one trial: no trial-to-trial "
                f"spread to call it best).")
    if v.kind == "best":
        margin = ("" if not math.isfinite(v.margin_se) else f"{v.margin_se:.1f} standard errors ")
        spread = " (no trial-to-trial spread)" if not margin else ""
        return (f"Best: **{v.label}**, {what} {fmt(v.mean)} {unit}, {margin}below the runner-up "
                f"{v.runner_up}{spread}{crit}.")
    others = len(v.tied) - 1
    rest = [t for t in v.tied if t != v.label]
    shown = ", ".join(rest[:6]) + (", ..." if len(rest) > 6 else "")
    return (f"Tie: **{v.label}** has the lowest {what} ({fmt(v.mean)} {unit}) but {others} other "
            f"entr{'y is' if others == 1 else 'ies are'} within the trial-to-trial spread ({shown}){crit}.")
