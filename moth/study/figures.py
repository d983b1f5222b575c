"""Figures of the study report: Fig. 3 boxplots with letters, Fig. A2/A3 time series.

Both functions write a PNG and return its path. They use matplotlib's object API
(:class:`matplotlib.figure.Figure`): no pyplot, no backend switch.
"""

from __future__ import annotations

import pathlib

import numpy as np

from moth.model import ABDOMENS, GROUPS, TREATMENTS

__all__ = ["fig3", "timeseries"]


def _boxes(ax, df, value, letters, log, title, ylabel):
    from matplotlib.transforms import blended_transform_factory

    xs, data, labels = [], [], []
    for i, g in enumerate(GROUPS):
        x = np.asarray(df.loc[df["group"] == g, value], float)
        x = x[np.isfinite(x) & ((x > 0) if log else True)]
        pos = i + (1 if i >= len(TREATMENTS) else 0)  # a gap between the abdomen sizes
        xs.append(pos)
        data.append(x)
        labels.append(g.split("-")[0])
    nonempty = [k for k, d in enumerate(data) if d.size]
    if nonempty:
        ax.boxplot([data[k] for k in nonempty], positions=[xs[k] for k in nonempty], widths=0.6,
                   showfliers=False, medianprops={"color": "k"})
    rng = np.random.default_rng(0)
    for pos, d in zip(xs, data):
        ax.plot(pos + rng.uniform(-0.15, 0.15, d.size), d, ".", color="C0", alpha=0.6, ms=4)
    if log:
        ax.set_yscale("log")
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    for pos, g, d in zip(xs, GROUPS, data):
        ax.text(pos, 1.01, letters.get(g, "") if d.size else "n/a", transform=tr, ha="center",
                va="bottom", fontsize=9)
    half = len(TREATMENTS)
    ax.axvline(half, color="0.8", lw=0.8)
    for j, ab in enumerate(ABDOMENS):
        ax.text(np.mean(xs[j * half:(j + 1) * half]), -0.13, f"{ab} abdomen", transform=tr,
                ha="center", va="top")
    ax.set_xticks(xs, labels)
    ax.set_xlim(min(xs) - 0.7, max(xs) + 0.7)
    ax.set_ylabel(ylabel)
    ax.set_title(title, pad=16, loc="left")


def fig3(df, letters_te: dict, letters_cot: dict, path,
         te="tracking_error_mean", cot="cost_of_transport_mean") -> pathlib.Path:
    """Fig. 3: (a) tracking error, (b) cost of transport, one box per group with letters.

    Parameters
    ----------
    df : DataFrame from :func:`moth.study.flight_table` (one row per flight).
    letters_te, letters_cot : dict group → letters (:func:`moth.study.letters`).
    path : where to write the PNG.
    te, cot : the columns to plot (per-flight means by default).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    _boxes(axes[0], df, te, letters_te, False, "(a) non-dimensional tracking error",
           "tracking error per flight (1)")
    _boxes(axes[1], df, cot, letters_cot, True, "(b) cost of transport",
           "cost of transport per flight (1)")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=120)
    return path


def timeseries(flights: dict, abdomen: str, path, title: str = "") -> pathlib.Path:
    """Fig. A2/A3-style panels (:func:`moth.plots.draw_panels`), one column per treatment.

    Parameters
    ----------
    flights : dict treatment → moth.flight.Flight (missing treatments are left blank).
    abdomen : "regular" or "reduced" (for the title).
    path : where to write the PNG.
    """
    from matplotlib.figure import Figure

    from moth.plots import PANELS, draw_panels

    fig = Figure(figsize=(12, 9))
    axes = fig.subplots(len(PANELS), len(TREATMENTS), sharex="col", squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.92, wspace=0.35, hspace=0.15)
    for j, tr in enumerate(TREATMENTS):
        f = flights.get(tr)
        axes[0, j].set_title(f"{tr}-{abdomen}" + ("" if f is None else f"  (seed …{str(f.seed)[-4:]})"),
                             fontsize=10)
        if f is None:
            for i, (label, _, _) in enumerate(PANELS):
                axes[i, j].text(0.5, 0.5, "no flight", transform=axes[i, j].transAxes,
                                ha="center", color="0.5")
                if j == 0:
                    axes[i, j].set_ylabel(label)
            axes[-1, j].set_xlabel("time [s]")
            continue
        draw_panels(axes[:, j], f, ylabels=j == 0, legend=j == 0)
    fig.suptitle(title or f"{abdomen} abdomen: the flight with the median tracking error per group")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    return path
