"""Shared matplotlib helpers of the report figures (Agg canvas, no pyplot global state).

Every figure module builds its figure with :func:`figure` / :func:`axes`, colours entries with
:func:`color` and returns :func:`png` bytes; the callers write them with ``io_atomic``.
"""
from __future__ import annotations

import functools
import io
import math

import numpy as np

MARKERS = {"full": "o", "reduced": "s", "constrained": "^", "regularized": "D", "bounded": "v"}
"""Marker per formulation (figures that mix formulations)."""

FILLED = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p", "h", "*")
"""Distinct markers, cycled for entries beyond the formulation markers."""


def figure(figsize=(7, 4.2), layout=None):
    """A figure on matplotlib's Agg canvas (no pyplot, no global back-end state); ``layout``
    as matplotlib's (``'constrained'`` makes room for every title, label and colour bar)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def axes(figsize=(7, 4.2)):
    """``(figure, one axes)``."""
    fig = figure(figsize)
    return fig, fig.subplots()


def png(fig) -> bytes:
    """The figure as PNG bytes (no timestamp metadata: identical reruns give identical files);
    characters its fonts cannot draw are shown escaped (:func:`escape_unshowable`)."""
    escape_unshowable(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


@functools.lru_cache(maxsize=None)
def _charmap(path: str) -> frozenset:
    """The code points the font file ``path`` has glyphs for."""
    from matplotlib.ft2font import FT2Font

    return frozenset(FT2Font(path).get_charmap())


def _showable(prop) -> frozenset:
    """The code points the fonts of the font properties ``prop`` draw (with matplotlib's fallback fonts)."""
    from matplotlib import font_manager

    find = getattr(font_manager.fontManager, "_find_fonts_by_props", None)  # the fallback list (matplotlib >= 3.6)
    paths = find(prop) if find is not None else [font_manager.findfont(prop)]
    return frozenset().union(*(_charmap(str(p)) for p in paths))


def escape_text(text: str, showable) -> str:
    """``text`` with every character outside the code points ``showable`` (and not a line break or
    tab) in its Python escaped form (``ソ`` -> ``\\u30bd``), which any font draws."""
    return "".join(c if ord(c) in showable or c in "\n\t" else c.encode("unicode_escape").decode("ascii")
                   for c in text)


def escape_unshowable(fig) -> None:
    """Show every character of ``fig``'s texts (titles, labels, legends, tick labels) that its font
    lacks escaped, so drawing leaks no "Glyph ... missing from font" warning (a point named
    ``ソケット`` in DejaVu Sans). Texts with ``$`` (mathtext) are left alone."""
    from matplotlib.text import Text
    from matplotlib.ticker import FuncFormatter

    for ax in fig.axes:  # tick labels are formatted again when drawn: escape in their formatter
        for axis in (ax.xaxis, ax.yaxis):
            labels = axis.get_ticklabels()
            if not labels:
                continue
            chars = _showable(labels[0].get_fontproperties())
            if any(escape_text(t.get_text(), chars) != t.get_text() for t in labels if "$" not in t.get_text()):
                inner = axis.get_major_formatter()
                axis.set_major_formatter(FuncFormatter(lambda x, pos, f=inner, c=chars: escape_text(f(x, pos), c)))
    for t in fig.findobj(Text):
        text = t.get_text()
        if text and "$" not in text and not text.isascii():
            t.set_text(escape_text(text, _showable(t.get_fontproperties())))


def color(k: int, n: int):
    """Colour ``k`` of ``n``: the default cycle up to 10 entries, tab20 beyond."""
    if n <= 10:
        return f"C{k}"
    import matplotlib

    return matplotlib.colormaps["tab20"](k % 20)


def marker(k: int) -> str:
    """Marker ``k`` of :data:`FILLED` (cycled)."""
    return FILLED[k % len(FILLED)]


LEGEND_WIDTH = 50
"""Characters per legend line: longer labels wrap (a long entry label never widens a figure)."""


def legend(ax, n: int, outside: bool = False, **kwargs) -> None:
    """Legend inside for a few entries, outside on the right for many (or when ``outside``);
    labels wrapped at :data:`LEGEND_WIDTH` characters."""
    import textwrap

    handles, labels = ax.get_legend_handles_labels()
    labels = [textwrap.fill(label, LEGEND_WIDTH) for label in labels]
    if n <= 6 and not outside:
        ax.legend(handles, labels, fontsize=8, **kwargs)
    else:
        ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  **kwargs)


def positive(values):
    """``values`` with None / non-positive entries as NaN (log axes)."""
    return [v if v is not None and v > 0 else np.nan for v in values]


def fmt_num(v) -> str:
    """Three significant digits, ``-`` for None / non-finite."""
    return "-" if v is None or not math.isfinite(v) else f"{v:.3g}"
