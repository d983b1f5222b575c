"""Shared conventions of the project's figures.

Angles are drawn in degrees (axis labels say "[deg]"), lengths in cm, times in s;
dimensionless quantities are labelled "(dimensionless)". Tick labels are plain
numbers (no "2.4×10¹" on log axes), legends sit beside the axes rather than on
the curves, and no text is smaller than :data:`MIN_FONT_PT` at the saved size.
"""

from __future__ import annotations

__all__ = ["MIN_FONT_PT", "legend_beside", "plain_ticks"]

#: Smallest font size used in any figure [pt] (points do not depend on the dpi).
MIN_FONT_PT = 8


def _plain(value, _pos=None) -> str:
    if value == 0:
        return "0"
    return f"{value:.3g}" if 1e-3 <= abs(value) < 1e5 else f"{value:.0e}"


def plain_ticks(ax, axis: str = "y") -> None:
    """Label the ticks of ``axis`` ("x", "y" or "both") as plain numbers (log axes included).

    On a log axis spanning less than about two decades the minor ticks at 2 and 5
    (and 3) times a power of ten are labelled too, so the axis has several labels.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for name in ("x", "y") if axis == "both" else (axis,):
        a = ax.xaxis if name == "x" else ax.yaxis
        a.set_major_formatter(FuncFormatter(_plain))
        if a.get_scale() == "log":
            lo, hi = sorted(ax.get_xlim() if name == "x" else ax.get_ylim())
            subs = None if lo <= 0 else (2, 3, 5) if hi / lo < 20 else (2, 5) if hi / lo < 200 else None
            if subs:
                a.set_minor_locator(LogLocator(subs=subs))
                a.set_minor_formatter(FuncFormatter(_plain))
            else:
                a.set_minor_formatter(NullFormatter())


def legend_beside(ax, **kw):
    """A legend to the right of ``ax``, outside the data area (never on the curves)."""
    kw.setdefault("fontsize", MIN_FONT_PT)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                     frameon=False, **kw)
