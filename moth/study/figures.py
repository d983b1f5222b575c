"""Figures of the study report: Fig. 3 boxplots with letters, Fig. A2/A3 time series.

Both functions write a PNG and return its path; they use matplotlib's Agg backend.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from moth.model import ABDOMENS, GROUPS, TREATMENTS

__all__ = ["fig3", "timeseries"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    _boxes(axes[0], df, te, letters_te, False, "(a) non-dimensional tracking error",
           "tracking error per flight (1)")
    _boxes(axes[1], df, cot, letters_cot, True, "(b) cost of transport",
           "cost of transport per flight (1)")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def timeseries(flights: dict, abdomen: str, path, title: str = "") -> pathlib.Path:
    """Fig. A2/A3-style panels: x, y with the goal, θ, φ and flexion φ − θ − π against time.

    Parameters
    ----------
    flights : dict treatment → moth.control.Flight (missing treatments are left blank).
    abdomen : "regular" or "reduced" (for the title).
    path : where to write the PNG.
    """
    from moth.goal import y_goal

    plt = _plt()
    rows = [("x [cm]", lambda s: s[:, 0]), ("y [cm]", lambda s: s[:, 1]),
            ("θ [deg]", lambda s: np.degrees(s[:, 2])), ("φ [deg]", lambda s: np.degrees(s[:, 3])),
            ("φ − θ − π [deg]", lambda s: np.degrees(s[:, 3] - s[:, 2] - math.pi))]
    fig, axes = plt.subplots(len(rows), len(TREATMENTS), figsize=(12, 9), sharex="col",
                             squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.92, wspace=0.35, hspace=0.15)
    for j, tr in enumerate(TREATMENTS):
        f = flights.get(tr)
        axes[0, j].set_title(f"{tr}-{abdomen}" + ("" if f is None else f"  (seed …{str(f.seed)[-4:]})"),
                             fontsize=10)
        for i, (label, get) in enumerate(rows):
            ax = axes[i, j]
            if j == 0:
                ax.set_ylabel(label)
            if f is None:
                ax.text(0.5, 0.5, "no flight", transform=ax.transAxes, ha="center", color="0.5")
                continue
            ax.plot(f.times, get(f.states), lw=0.9, color="k")
            if i == 1:
                t = np.linspace(f.times[0], f.times[-1], max(200, 20 * len(f.times)))
                ax.plot(t, y_goal(t), "--", color="r", lw=0.9, label="goal")
                if j == 0:
                    ax.legend(fontsize=8, loc="best")
        axes[-1, j].set_xlabel("time [s]")
    fig.suptitle(title or f"{abdomen} abdomen: the flight with the median tracking error per group")
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

