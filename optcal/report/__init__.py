"""Study reports: every ``report.md`` and figure of every study kind is written here.

* simulation studies: :func:`write_report` (Markdown :mod:`.markdown`, tables :mod:`.tables`,
  figures :mod:`.figures`, best vs tie :mod:`.compare`, published figures :mod:`.reference`);
* real-data studies: :func:`optcal.report.real_data.write_real_data_report`;
* pose-selection studies: :func:`optcal.report.pose_selection.write_pose_selection_report`.

Study modules hand their typed results (``optcal.study.*_results``) to these functions; all files go through
:func:`optcal.report.output.write_outputs`.
"""
from __future__ import annotations

from .figures import FIGURES, write_figures
from .markdown import render_report
from .output import drawn, write_outputs


def write_report(results, outdir, timings=None, figures: bool = True) -> dict:
    """Write ``OUTDIR/report.md`` and (optionally) ``OUTDIR/figures/*.png`` of a simulation study.

    Returns
    -------
    dict
        ``{"report": path, "figures": [paths]}``.
    """
    pngs = {name: fn(results, timings) for name, fn in FIGURES.items()} if figures else {}
    return write_outputs(outdir, render_report(results, timings, drawn(pngs)), pngs)


__all__ = ["render_report", "write_figures", "write_outputs", "write_report"]
