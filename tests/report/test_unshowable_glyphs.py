"""Figures with names the font cannot draw (a socket named ``ソケット``): no "Glyph ... missing from
font" warning leaks; the characters the font lacks are shown in their escaped form."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from optcal.cli import main
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from optcal.report.figures_uncertainty import plot_parameters
from optcal.report.plotting import _showable, axes, escape_text, png
from tests.conftest import ROBOTS

NAME = "point_ソケット_x"


def test_escape_text_keeps_what_the_font_draws():
    chars = frozenset(map(ord, "point_xsökel"))
    assert escape_text("point_sökel_x", chars) == "point_sökel_x"
    assert escape_text(NAME, chars) == "point_\\u30bd\\u30b1\\u30c3\\u30c8_x"
    assert escape_text("a\nb", frozenset(map(ord, "ab"))) == "a\nb"


def test_figures_with_unshowable_names_draw_without_warnings():
    """Tick labels (re-formatted when drawn), titles and legends alike; the label drawn is the
    name where the font has its glyphs, else the escaped name."""
    rows = [(NAME, 1.0, 0.1, "mm"), ("point_sökel_x", 2.0, 0.1, "mm")]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning (matplotlib's glyph warning is a UserWarning) fails
        assert plot_parameters(rows)
        fig, ax = axes()
        ax.bar([0, 1], [1.0, 2.0], label=NAME)
        ax.set_xticks([0, 1], [NAME, "d1"])
        ax.set_title(f"socket {NAME}")
        ax.legend()
        assert png(fig)
    label = ax.xaxis.get_ticklabels()[0]
    chars = _showable(label.get_fontproperties())
    assert label.get_text() == escape_text(NAME, chars) and ax.get_title() == escape_text(f"socket {NAME}", chars)
    if ord("ソ") not in chars:  # DejaVu Sans, matplotlib's default, has no katakana
        assert label.get_text() == "point_\\u30bd\\u30b1\\u30c3\\u30c8_x"


@pytest.mark.slow  # draws the campaign report's figures (matplotlib: seconds)
def test_campaign_report_with_non_latin_names_leaves_stderr_clean(paper_robot, tmp_path, capsys):
    layout = ParameterLayout.for_robot(paper_robot)
    dp = np.random.default_rng(7).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    path, _ = simulate_campaign(layout, dp, [{"type": "pivot", "point": "sökel", "rows": 8},
                                             {"type": "pivot", "point": "ソケット", "rows": 8},
                                             {"type": "distance", "between": ["sökel", "ソケット"]}], tmp_path, seed=3)
    code = main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(tmp_path / "cal.yaml"),
                 "--report", str(tmp_path / "rep")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "Glyph" not in err and "missing from font" not in err and "matplotlib" not in err, err
    assert (tmp_path / "rep" / "figures" / "parameters.png").stat().st_size > 2000
