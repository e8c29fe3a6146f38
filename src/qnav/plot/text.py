"""Plain text in figures: user text (map and file names) drawn as it is, with no warning.

A character no font of a text has makes matplotlib warn on the terminal ("Glyph ... missing
from font(s) DejaVu Sans"), and a name holding two ``$`` is parsed as mathtext (a bad one
crashes the drawing). :func:`plain_texts` fixes both on a whole figure before it is laid out or
saved (:func:`qnav.plot.figure.finish` and :func:`~qnav.plot.figure.png_bytes` call it), so
no plotting function has to remember which of its strings came from the user.
"""

from __future__ import annotations

from functools import lru_cache

from matplotlib import font_manager
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.ft2font import FT2Font
from matplotlib.text import Text
from matplotlib.ticker import FixedFormatter, Formatter, FuncFormatter

__all__ = ["MISSING_GLYPH", "plain_texts", "with_glyphs"]

#: What a character no font of the text has is drawn as.
MISSING_GLYPH = "?"


@lru_cache(maxsize=64)
def _codepoints(path: str) -> frozenset[int]:
    """The characters the font file at ``path`` has a glyph for."""
    return frozenset(FT2Font(path).get_charmap())


def _font_codepoints(prop: FontProperties) -> frozenset[int]:
    """The characters any font matplotlib would draw ``prop`` with has (its fallbacks too)."""
    find = getattr(font_manager.fontManager, "_find_fonts_by_props", None)
    paths = find(prop) if find is not None else [font_manager.findfont(prop)]
    return frozenset().union(*(_codepoints(str(p)) for p in paths))


def with_glyphs(text: str, prop: FontProperties | None = None) -> str:
    """``text`` with every character the font of ``prop`` (default: the default font) lacks
    replaced by :data:`MISSING_GLYPH`; line breaks and tabs are kept."""
    have = _font_codepoints(prop if prop is not None else FontProperties())
    return "".join(c if c in "\n\t" or ord(c) in have else MISSING_GLYPH for c in text)


def plain_texts(fig: Figure) -> None:
    """Make every text of ``fig`` plain: no mathtext, only characters its font has, in titles,
    axis labels, legends and tick labels given as text alike. Idempotent;
    :func:`qnav.plot.figure.finish` and :func:`~qnav.plot.figure.png_bytes` call it."""
    # Tick labels are left to their formatter (below): a number formatter's are mathtext.
    ticks = {
        id(label)
        for ax in fig.axes
        for axis in (ax.xaxis, ax.yaxis)
        for tick in axis.get_major_ticks() + axis.get_minor_ticks()
        for label in (tick.label1, tick.label2)
    }
    for t in fig.findobj(Text):
        if id(t) not in ticks:
            t.set_parse_math(False)
        text = t.get_text()
        if text:
            shown = with_glyphs(text, t.get_fontproperties())
            if shown != text:
                t.set_text(shown)
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            # tick labels given as text (map names) are made again from the formatter while
            # drawing: wrap it. Number formatters are left alone (theirs is mathtext on purpose).
            fmt = axis.get_major_formatter()
            if isinstance(fmt, FixedFormatter | FuncFormatter):
                axis.set_major_formatter(_PlainLabels(fmt))


class _PlainLabels(Formatter):
    """A formatter whose labels are another's made plain: glyphs the font has, ``$`` literal."""

    def __init__(self, inner: Formatter) -> None:
        self.inner = inner

    def __call__(self, x: float, pos: int | None = None) -> str:
        return with_glyphs(str(self.inner(x, pos))).replace("$", r"\$")

    def set_locs(self, locs: object) -> None:
        self.inner.set_locs(locs)

    def get_offset(self) -> str:
        return self.inner.get_offset()
