"""Whether ``optcal identify`` hands its calibration over (docs/spec.md "identify exit status", issue 22 item 1).

A calibrated robot file carries no status: once written, a calibration that did not converge,
or one that absorbed a misplaced measurement frame into the robot's joints
(``iiwa_joint_1.x = +2.36 m`` from a tracker 3 m away without ``--base``), looks like any other.
So ``identify`` exits 0 only when the fit is trustworthy:

* the status is ``converged`` (not ``max_iterations``, ``local_minimum``, ``diverged``, ...), and
* implausible joint errors (above 2 % of ``L`` or 2 deg) stay a warning
  (:mod:`optcal.problem.plausibility`): real robots carry joint offsets of a few degrees (TIAGo
  Pro's ``arm_right_2_joint`` -2.3 deg on its three days), which a fixed line cannot tell from a
  frame the joints absorbed; the far-off start below catches the absorbed frames;
* for a campaign, no block's residuals are far above its stated sigma (or above 1 % of ``L``
  without one; :mod:`optcal.cli.campaign_trust`), as the CSV path's status ``local_minimum``;
* the start is not far off: at the start (the nominal robot with the base/tool frames at their
  closed-form estimate, :mod:`optcal.problem.frame_start`) the median per-pose position error is
  below :data:`FAR_START_FRACTION` of the robot's characteristic length ``L``. Manufacturing
  errors of a serial arm move its tool by millimetres; a start a quarter of the arm away means a
  frame the model does not calibrate (a tracker or camera elsewhere: ``--base``; a tool or
  reflector on the flange: ``--tool``), another robot's file, or wrong units. A fit from there
  moves those metres into joint parameters, however well it converges.

Otherwise the command prints its result (``--json``: the whole document), says on stderr what
is wrong and what is the likely cause, writes the calibrated file(s) only with ``--keep-best``,
and exits with :data:`EXIT_UNTRUSTED`.
"""
from __future__ import annotations

from ..problem.noise import median, per_pose_errors

EXIT_UNTRUSTED = 3
FAR_START_FRACTION = 0.25
"""Median start position error, relative to ``L``, above which the set-up is called wrong."""


def start_error(problem) -> float:
    """Median per-pose position error (robot length unit) of ``problem`` at its start ``x0``."""
    pos, _ = per_pose_errors(problem, problem.x0)
    return median(pos)


def far_start_cause(problem, med: float | None = None) -> str | None:
    """One clause naming the likely cause when the start is far off (None when it is not);
    ``med`` the median start error when the caller has it (a campaign's:
    :func:`optcal.cli.campaign_trust.start_error`), else :func:`start_error`."""
    robot = problem.layout.robot
    L = robot.characteristic_length()
    med = start_error(problem) if med is None else med
    if not med > FAR_START_FRACTION * L:
        return None
    layout = problem.layout
    missing = [opt for opt, calibrated in (("--base", layout.calibrates_base), ("--tool", layout.calibrates_tool))
               if not calibrated]
    head = (f"the nominal robot is {med:.4g} {robot.length_unit} (median) from the measurements at the start "
            f"({100 * med / L:.0f} % of its length {L:.4g} {robot.length_unit})")
    if missing:
        what = {"--base": "the measurement frame (--base)", "--tool": "the tool (--tool)"}
        return f"{head}: calibrate {' and '.join(what[m] for m in missing)}"
    return f"{head} even with the frames calibrated: check the robot file, the units and the joint columns"


def verdict(problem, result, doubts=(), start: float | None = None) -> str | None:
    """None when the calibration can be handed over; else one line saying why not.

    Parameters
    ----------
    problem : CalibrationProblem or CampaignProblem
    result : Result or CampaignResult
        Its ``status`` and ``reason`` (a campaign's: ``message``).
    doubts : sequence of str or None
        Clauses that make a converged fit untrustworthy (implausible joint errors, a campaign's
        residuals far above the noise); None entries are ignored. The line names them only when
        the status and the start are fine (they follow from either; the warnings list them).
    start : float, optional
        The median start error (:func:`far_start_cause`).
    """
    cause = far_start_cause(problem, start)
    doubts = [d for d in doubts if d]
    if result.status.ok and cause is None and not doubts:
        return None
    if not result.status.ok:
        reason = getattr(result, "reason", None) or getattr(result, "message", "")
        head = f"status {result.status.value} ({reason.split('; ')[-1]})"
    else:
        head = "status converged, but the set-up is wrong" if cause else "status converged, but"
    # a far-off start explains what follows from it (a failed fit, runaway joint errors): named alone
    body = cause or ("; ".join(doubts) if result.status.ok else None)
    return head + (" " if head.endswith("but") else "; ") + body if body else head


def refusal(line: str, outputs, keep_best: bool) -> str:
    """The stderr line of an untrusted calibration: what is wrong and what was (not) written."""
    names = ", ".join(f"'{p}'" for p in outputs if p is not None)
    if keep_best:
        return f"optcal: identify: {line}; wrote the best iterate to {names} anyway (--keep-best)"
    return (f"optcal: identify: {line}; not written: {names} (add --keep-best to write the best iterate "
            f"anyway)")
