"""Figures of the study report: Fig. 3 boxplots with letters, Fig. A2/A3 time series.

Both functions write a PNG and return its path. They use matplotlib's object API
(:class:`matplotlib.figure.Figure`): no pyplot, no backend switch.
Conventions (:mod:`moth.figstyle`): angles in degrees, tracking error in body
lengths, cost of transport dimensionless, plain tick labels, a log axis where the
values spread over more than a decade, no empty panels.
"""

from __future__ import annotations

import pathlib

import numpy as np

from moth.figstyle import MIN_FONT_PT, plain_ticks
from moth.model import ABDOMENS, GROUPS, TREATMENTS

#: A metric is drawn on a log axis when its largest positive value exceeds the smallest this much.
LOG_SPREAD = 10.0

__all__ = ["LOG_SPREAD", "fig3", "fig3_compare", "spread_needs_log", "timeseries"]


def spread_needs_log(values) -> bool:
    """True if the positive finite ``values`` spread over more than :data:`LOG_SPREAD` (a decade).

    >>> spread_needs_log([0.02, 0.05, 3.0]), spread_needs_log([1.0, 2.0, 9.0])
    (True, False)
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v) & (v > 0)]
    return bool(v.size) and float(v.max()) > LOG_SPREAD * float(v.min())


def _boxes(ax, df, value, letters, title, ylabel):
    from matplotlib.transforms import blended_transform_factory

    log = spread_needs_log(df[value]) if len(df) else False
    # only the groups of the study (no empty slots), the abdomen sizes side by side with a gap
    blocks = [[g for g in GROUPS if g.endswith(ab) and (df["group"] == g).any()]
              for ab in ABDOMENS]
    blocks = [(ab, b) for ab, b in zip(ABDOMENS, blocks) if b]
    xs, data, labels, groups, centres = [], [], [], [], []
    pos = 0
    for ab, block in blocks:
        start = pos
        for g in block:
            x = np.asarray(df.loc[df["group"] == g, value], float)
            xs.append(pos)
            data.append(x[np.isfinite(x) & ((x > 0) if log else True)])
            labels.append(g.split("-")[0])
            groups.append(g)
            pos += 1
        centres.append((ab, (start + pos - 1) / 2, start))
        pos += 1
    nonempty = [k for k, d in enumerate(data) if d.size]
    if nonempty:
        ax.boxplot([data[k] for k in nonempty], positions=[xs[k] for k in nonempty], widths=0.6,
                   showfliers=False, medianprops={"color": "k"})
    rng = np.random.default_rng(0)
    for x0, d in zip(xs, data):
        ax.plot(x0 + rng.uniform(-0.15, 0.15, d.size), d, ".", color="C0", alpha=0.6, ms=4)
    if log:
        ax.set_yscale("log")
        ylabel = f"{ylabel}, log scale" if ylabel else "log scale"
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    for x0, g, d in zip(xs, groups, data):
        ax.text(x0, 1.01, letters.get(g, "") if d.size else "n/a", transform=tr, ha="center",
                va="bottom", fontsize=MIN_FONT_PT + 1)
    for k, (ab, centre, start) in enumerate(centres):
        if k:
            ax.axvline(start - 1, color="0.8", lw=0.8)
        ax.text(centre, -0.13, f"{ab} abdomen", transform=tr, ha="center", va="top")
    if xs:
        ax.set_xticks(xs, labels)
        ax.set_xlim(min(xs) - 0.7, max(xs) + 0.7)
    ax.set_ylabel(ylabel)
    plain_ticks(ax, "y")
    ax.set_title(title, pad=16, loc="left")
    return log


def fig3(df, letters_te: dict, letters_cot: dict, path,
         te="tracking_error_mean", cot="cost_of_transport_mean") -> pathlib.Path:
    """Fig. 3: (a) tracking error, (b) cost of transport, one box per group with letters.

    Each panel is on a log axis when its values spread over more than a decade
    (:func:`spread_needs_log`); tick labels are plain numbers.

    Parameters
    ----------
    df : DataFrame from :func:`moth.study.stats.flight_table` (one row per flight).
    letters_te, letters_cot : dict group → letters (:func:`moth.study.stats.letters`).
    path : where to write the PNG.
    te, cot : the columns to plot (per-flight means by default).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    which = "mean" if te.endswith("_mean") else "median" if te.endswith("_median") else te
    _boxes(axes[0], df, te, letters_te, f"(a) tracking error ({which} per flight)",
           "tracking error [body lengths]")
    which = "mean" if cot.endswith("_mean") else "median" if cot.endswith("_median") else cot
    _boxes(axes[1], df, cot, letters_cot, f"(b) cost of transport ({which} per flight)",
           "cost of transport (dimensionless)")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=120)
    return path


def timeseries(flights: dict, abdomen: str, path, title: str = "") -> pathlib.Path | None:
    """Fig. A2/A3-style panels (:func:`moth.plots.draw_panels`), one column per treatment flown.

    Only treatments with a flight get a column (no empty panels); angles in
    degrees, lengths in cm, the goals drawn over the flown times and in the legend
    beside the last column.

    Parameters
    ----------
    flights : dict treatment → moth.flight.Flight (treatments without a flight get no column).
    abdomen : "regular" or "reduced" (for the title).
    path : where to write the PNG.

    Returns
    -------
    pathlib.Path or None
        None, and no file (a stale one is removed), when ``flights`` is empty.
    """
    from matplotlib.figure import Figure

    from moth.plots import PANELS, draw_panels

    path = pathlib.Path(path)
    present = [tr for tr in TREATMENTS if flights.get(tr) is not None]
    if not present:
        path.unlink(missing_ok=True)
        return None
    ncol = len(present)
    width = 2.6 * ncol + 2.6
    fig = Figure(figsize=(width, 9))
    axes = fig.subplots(len(PANELS), ncol, sharex="col", squeeze=False)
    fig.subplots_adjust(left=0.9 / width, right=1 - 1.9 / width, bottom=0.06, top=0.92,
                        wspace=0.45, hspace=0.15)
    for j, tr in enumerate(present):
        f = flights[tr]
        axes[0, j].set_title(f"{tr}-{abdomen}  (seed …{str(f.seed)[-4:]})",
                             fontsize=MIN_FONT_PT + 2)
        draw_panels(axes[:, j], f, ylabels=j == 0, legend=j == ncol - 1)
    fig.suptitle(title or f"{abdomen} abdomen: the flight with the median tracking error per group")
    fig.savefig(path, dpi=110)
    return path


def fig3_compare(studies, path, te="tracking_error_mean",
                 cot="cost_of_transport_mean") -> pathlib.Path:
    """Fig. 3 of several studies side by side: one column per study, (a) tracking error and
    (b) cost of transport in rows; each panel has its own y axis (log when spread, as Fig. 3).

    Parameters
    ----------
    studies : sequence of (label, df, letters_te, letters_cot)
        Per study: its name, its flight table (complete flights) and letters as in :func:`fig3`.
    path : where to write the PNG.
    te, cot : the columns to plot (per-flight means by default).
    """
    from matplotlib.figure import Figure

    n = len(studies)
    fig = Figure(figsize=(5.5 * n, 8), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False)
    for j, (label, df, let_te, let_cot) in enumerate(studies):
        _boxes(axes[0, j], df, te, let_te, f"(a) tracking error — {label}",
               "tracking error [body lengths]")
        _boxes(axes[1, j], df, cot, let_cot, f"(b) cost of transport — {label}",
               "cost of transport (dimensionless)")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    return path
