"""Figures of the study report: Fig. 3 boxplots with letters, every metric per cell, Fig. A2/A3.

Both functions write a PNG and return its path. They use matplotlib's object API
(:class:`matplotlib.figure.Figure`): no pyplot, no backend switch.
Conventions (:mod:`moth.figstyle`): angles in degrees, tracking error in body
lengths, cost of transport dimensionless, plain tick labels, a log axis where the
values spread over more than a decade, no empty panels.
"""

from __future__ import annotations

import pathlib

import numpy as np

from moth.figstyle import MIN_FONT_PT, plain_ticks, save_figure
from moth.model import ABDOMENS, GROUPS, TREATMENTS

#: A metric is drawn on a log axis when its largest positive value exceeds the smallest this much.
LOG_SPREAD = 10.0

__all__ = ["LOG_SPREAD", "fig3", "fig3_compare", "metric_boxes", "spread_needs_log", "timeseries"]


def spread_needs_log(values) -> bool:
    """True if the positive finite ``values`` spread over more than :data:`LOG_SPREAD` (a decade).

    >>> spread_needs_log([0.02, 0.05, 3.0]), spread_needs_log([1.0, 2.0, 9.0])
    (True, False)
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v) & (v > 0)]
    return bool(v.size) and float(v.max()) > LOG_SPREAD * float(v.min())


def _cells(df, cells=None) -> list:
    """The cells of a flight table with a row, in ``cells``' order (default the table's:
    the categories of a categorical ``cell`` column, else the order of appearance)."""
    col = df["cell"] if len(df) else []
    if cells is None:
        cells = list(col.cat.categories) if hasattr(col, "cat") else list(dict.fromkeys(col))
    return [c for c in cells if len(df) and (col == c).any()]


def _boxes(ax, df, value, letters, title, ylabel, cells=None):
    """One box per cell with its flights as dots and its letters above; the paper's layout
    (regular abdomen left, reduced right, the treatments as labels) when every cell is one
    of the paper's groups, else the cells in order with their names."""
    from matplotlib.transforms import blended_transform_factory

    log = spread_needs_log(df[value]) if len(df) else False
    present = _cells(df, cells)
    if present and set(present) <= set(GROUPS):
        blocks = [(ab, [g for g in GROUPS if g.endswith(ab) and g in present]) for ab in ABDOMENS]
        blocks = [(f"{ab} abdomen", b) for ab, b in blocks if b]
        short = True
    else:
        blocks, short = [("", present)], False
    xs, data, labels, groups, centres = [], [], [], [], []
    pos = 0
    for name, block in blocks:
        start = pos
        for g in block:
            x = np.asarray(df.loc[df["cell"] == g, value], float)
            xs.append(pos)
            data.append(x[np.isfinite(x) & ((x > 0) if log else True)])
            labels.append(g.split("-")[0] if short else g)
            groups.append(g)
            pos += 1
        centres.append((name, (start + pos - 1) / 2, start))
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
    for k, (name, centre, start) in enumerate(centres):
        if k:
            ax.axvline(start - 1, color="0.8", lw=0.8)
        if name:
            ax.text(centre, -0.13, name, transform=tr, ha="center", va="top")
    if xs:
        if short:
            ax.set_xticks(xs, labels)
        else:
            ax.set_xticks(xs, labels, rotation=30, ha="right", rotation_mode="anchor",
                          fontsize=MIN_FONT_PT)
        ax.set_xlim(min(xs) - 0.7, max(xs) + 0.7)
    ax.set_ylabel(ylabel)
    plain_ticks(ax, "y")
    ax.set_title(title, pad=16, loc="left")
    return log


def metric_boxes(df, panels, path, cells=None, title: str = "") -> pathlib.Path | None:
    """Every metric in a panel of its own: one box per cell with letters (the report of any
    design).

    Parameters
    ----------
    df : DataFrame
        A flight table (complete flights) with a ``cell`` column.
    panels : sequence of (moth.metric_table.Metric, dict cell → letters)
        The metrics to draw, in order.
    path : where to write the PNG.
    cells : sequence of str, optional
        The cells' order (default the table's).
    title : str, optional
        The figure's title (the report names the configuration).

    Returns
    -------
    pathlib.Path or None
        None, and no file (a stale one is removed), when there is no panel.
    """
    from matplotlib.figure import Figure

    path = pathlib.Path(path)
    if not panels:
        path.unlink(missing_ok=True)
        return None
    present = _cells(df, cells)
    paper = bool(present) and set(present) <= set(GROUPS)
    ncol = min(3, len(panels))
    nrow = -(-len(panels) // ncol)
    width = max(4.2, 0.55 * len(present) + 1.6) if not paper else 4.6
    label_room = 0 if paper else min(2.5, 0.09 * max(len(c) for c in present)) if present else 0
    fig = Figure(figsize=(width * ncol, (3.4 + label_room) * nrow), layout="constrained")
    axes = fig.subplots(nrow, ncol, squeeze=False)
    for ax, (m, let) in zip(axes.flat, panels):
        _boxes(ax, df, m.name, let, m.name, m.axis, cells)
    for ax in list(axes.flat)[len(panels):]:
        ax.remove()
    if title:
        fig.suptitle(title, fontsize=11)
    save_figure(fig, path, 100)
    return path


def fig3(df, letters_te: dict, letters_cot: dict, path,
         te="tracking_error_mean", cot="cost_of_transport_mean", title: str = "") -> pathlib.Path:
    """Fig. 3: (a) tracking error, (b) cost of transport, one box per group with letters.

    Each panel is on a log axis when its values spread over more than a decade
    (:func:`spread_needs_log`); tick labels are plain numbers.

    Parameters
    ----------
    df : DataFrame from :func:`moth.study.stats.flight_table` (one row per flight; its ``cell``
        column places the boxes).
    letters_te, letters_cot : dict cell → letters (:func:`moth.study.stats.letters`).
    path : where to write the PNG.
    te, cot : the columns to plot (per-flight means by default).
    title : the figure's title, optional (the report names the configuration).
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
    if title:
        fig.suptitle(title, fontsize=11)
    path = pathlib.Path(path)
    save_figure(fig, path, 120)
    return path


def timeseries(flights: dict, abdomen: str, path, title: str = "") -> pathlib.Path | None:
    """Fig. A2/A3-style panels (:func:`moth.plots.draw_panels`), one column per treatment flown.

    Only treatments with a flight get a column (no empty panels); angles in
    degrees, lengths in cm, each flight's own goal (its configuration's) drawn over the
    flown times and in the legend beside the last column. The title names the
    configuration (:func:`moth.plots.configuration_label`), each column its cell, the
    flight's seed and its mean tracking error [body lengths].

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

    from moth.plots import PANELS, draw_panels, label_parts

    path = pathlib.Path(path)
    present = [tr for tr in TREATMENTS if flights.get(tr) is not None]
    if not present:
        path.unlink(missing_ok=True)
        return None
    ncol = len(present)
    width = 2.6 * ncol + 2.6
    fig = Figure(figsize=(width, 9))
    axes = fig.subplots(len(PANELS), ncol, sharex="col", squeeze=False)
    fig.subplots_adjust(left=0.9 / width, right=1 - 1.9 / width, bottom=0.06, top=0.9,
                        wspace=0.45, hspace=0.15)
    parts = {tr: label_parts(flights[tr].config) for tr in present}
    heads = {head for head, _ in parts.values()}
    for j, tr in enumerate(present):
        f = flights[tr]
        head, cell = parts[tr]
        column = cell if len(heads) == 1 else f"{head} · {cell}"
        te = float(np.mean(f.tracking_error)) if len(f.tracking_error) else float("nan")
        axes[0, j].set_title(f"{column}  (seed …{str(f.seed)[-4:]})\ntracking error {te:.3g} "
                             "(mean)", fontsize=MIN_FONT_PT + 2)
        draw_panels(axes[:, j], f, ylabels=j == 0, legend=j == ncol - 1)
    named = f"{heads.pop()} · " if len(heads) == 1 else ""
    fig.suptitle(title or f"{named}{abdomen} abdomen: the flight with the median tracking error "
                 "per group")
    save_figure(fig, path, 110)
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
    title : the figure's title, optional (the report names the configuration).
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
    save_figure(fig, path, 110)
    return path
