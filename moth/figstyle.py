"""Shared conventions of the project's figures.

Angles are drawn in degrees (axis labels say "[deg]"), lengths in cm, times in s;
dimensionless quantities are labelled "(dimensionless)". Tick labels are plain
numbers (no "2.4×10¹" on log axes), legends sit beside the axes rather than on
the curves, and no text is smaller than :data:`MIN_FONT_PT` at the saved size.
Every figure is written by :func:`save_figure`, through the one writer of every output
(:func:`moth.io.atomic_write`: whole or not at all); a PNG without the writer's
software tag (a URL).
"""

from __future__ import annotations

import io
import pathlib

from moth.io import atomic_write

__all__ = ["MIN_FONT_PT", "legend_beside", "plain_ticks", "save_figure"]

#: Smallest font size used in any figure [pt] (points do not depend on the dpi).
MIN_FONT_PT = 8


def _plain(value, _pos=None) -> str:
    if value == 0:
        return "0"
    a = abs(value)
    text = (f"{value:.3g}" if 1e-3 <= a < 1e3 else f"{value:,.0f}" if 1e3 <= a < 1e7
            else f"{value:.0e}".replace("e-0", "e-").replace("e+0", "e"))
    return text.replace("-", "\u2212")


def plain_ticks(ax, axis: str = "y") -> None:
    """Label the ticks of ``axis`` ("x", "y" or "both") as plain numbers (log axes included).

    Plain decimals from 0.001 to 1000, thousands separators up to 10⁷, otherwise
    "1e−4" (never "10⁻⁴" or "2.4×10¹").

    >>> [_plain(v) for v in (0.05, 24.0, 1e5, -1e5, 1e-4, 1e8)]
    ['0.05', '24', '100,000', '−100,000', '1e−4', '1e8']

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


def save_figure(fig, path, dpi: int, format: str | None = None) -> pathlib.Path:
    """Save ``fig`` to ``path`` atomically (:func:`moth.io.atomic_write`); a PNG without the
    software tag.

    The figure is rendered in memory and written as one file: a failed write (a full disk, a
    link or a device at ``path``) leaves no partial figure.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path
        A regular file or a new name.
    dpi : int
        Dots per inch.
    format : str, optional
        ``"png"``, ``"pdf"``, ``"svg"``, …; default from ``path``'s suffix, else PNG.

    Returns
    -------
    pathlib.Path
    """
    fmt = (format or pathlib.Path(path).suffix.lstrip(".") or "png").lower()
    tag = {"metadata": {"Software": None}} if fmt == "png" else {}
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format=fmt, **tag)
    return atomic_write(path, buf.getbuffer())
