"""Path metrics of many DeepLabCut tracks, compared between two treatments.

A source is either a folder or a manifest CSV:

* a folder with one subfolder per treatment holding DeepLabCut ``.h5`` or
  ``.csv`` files (a folder of files with no subfolders is one group);
* a CSV with columns ``file`` (relative to the CSV's folder) and
  ``treatment``, optionally ``fps`` and ``scale`` per track.

When a track exists as both ``NAME.h5`` and ``NAME.csv`` (DeepLabCut writes
both) only the ``.h5`` is read. :func:`compare_tracks` returns one row of
metrics per track and, for exactly two treatments, an exact Wilcoxon rank-sum
(Mann–Whitney U) test per metric; :func:`write_outputs` writes ``metrics.csv``,
``tests.csv``, ``tracks.png`` and ``metrics.png``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from moth.experiment.path_metrics import TORTUOSITY_WINDOW
from moth.io import atomic_output

__all__ = ["METRICS", "TrackComparison", "compare_tracks", "figures", "find_tracks", "rank_sum_tests",
           "write_outputs"]

#: Metrics compared between groups, in table order.
METRICS = (
    "rms_velocity",
    "rms_acceleration",
    "tortuosity",
    "box_dimension",
    "spectral_slope",
    "spectral_intercept",
    "duration",
)


def _dlc_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in (".h5", ".csv"))
    stems_h5 = {p.stem for p in files if p.suffix.lower() == ".h5"}
    return [p for p in files if p.suffix.lower() == ".h5" or p.stem not in stems_h5]


def find_tracks(source) -> list[dict]:
    """List the tracks of a folder or manifest.

    Parameters
    ----------
    source : path
        A folder (one subfolder per treatment, or one folder of files) or a manifest CSV.

    Returns
    -------
    list of dict
        ``file`` (Path), ``treatment`` (str) and, from a manifest, any ``fps`` / ``scale``.

    Raises
    ------
    FileNotFoundError
        If ``source`` does not exist.
    ValueError
        If a manifest lacks ``file`` or ``treatment``, or no track is found (naming the source).
    """
    import pandas as pd

    source = Path(source)
    if not source.exists():
        raise FileNotFoundError(f"{source}: no such folder or manifest")
    if source.is_file():
        man = pd.read_csv(source)
        missing = {"file", "treatment"} - set(man.columns)
        if missing:
            raise ValueError(f"{source}: manifest lacks column(s) {sorted(missing)}")
        rows = []
        for rec in man.to_dict("records"):
            rec["file"] = source.parent / str(rec["file"])
            rec["treatment"] = str(rec["treatment"])
            rows.append(rec)
    else:
        subs = sorted(d for d in source.iterdir() if d.is_dir() and _dlc_files(d))
        if subs:
            rows = [{"file": f, "treatment": d.name} for d in subs for f in _dlc_files(d)]
        else:
            rows = [{"file": f, "treatment": source.name} for f in _dlc_files(source)]
    if not rows:
        raise ValueError(f"{source}: no DeepLabCut .h5/.csv tracks found")
    return rows


def rank_sum_tests(table, groups):
    """Exact two-sided Wilcoxon rank-sum (Mann–Whitney U) test per metric.

    Parameters
    ----------
    table : DataFrame
        One row per track with a ``treatment`` column and the :data:`METRICS`.
    groups : (str, str)
        The two treatments.

    Returns
    -------
    DataFrame
        One row per metric: n, medians, U and P (NaN where a group has no value).
    """
    import pandas as pd
    from scipy.stats import mannwhitneyu

    a_name, b_name = groups
    out = []
    for m in METRICS:
        a = table.loc[table["treatment"] == a_name, m].dropna().to_numpy(float)
        b = table.loc[table["treatment"] == b_name, m].dropna().to_numpy(float)
        if len(a) and len(b):
            res = mannwhitneyu(a, b, alternative="two-sided", method="exact")
            u, p = float(res.statistic), float(res.pvalue)
        else:
            u = p = np.nan
        out.append({"metric": m, "group_a": a_name, "group_b": b_name, "n_a": len(a),
                    "n_b": len(b), "median_a": np.median(a) if len(a) else np.nan,
                    "median_b": np.median(b) if len(b) else np.nan, "U": u, "p": p})
    return pd.DataFrame(out)


@dataclass
class TrackComparison:
    """The result of :func:`compare_tracks`.

    Attributes
    ----------
    table : DataFrame — one row per track: file, treatment, fps and the path metrics.
    groups : list of str — the treatments, sorted.
    tests : DataFrame or None — :func:`rank_sum_tests` when there are exactly two groups.
    tracks : list of (Track, str) — each track with its treatment (for the figures).
    length_unit : str — unit of the positions: "px", or the unit of ``scale`` per pixel.
    """

    table: object
    groups: list
    tests: object
    tracks: list
    length_unit: str = "px"


def compare_tracks(source, bodypart: str = "head", individual: str | None = None,
                   likelihood: float = 0.9, fps: float = 100.0, scale: float | None = None,
                   window: int = TORTUOSITY_WINDOW, length_unit: str | None = None
                   ) -> TrackComparison:
    """Path metrics of every track of a folder or manifest, and the two-group tests.

    Parameters
    ----------
    source : path
        See :func:`find_tracks`.
    bodypart, individual : str
        DeepLabCut body part; individual for multi-animal files only.
    likelihood : float
        Points below this likelihood are missing.
    fps : float
        Frames per second [1/s] (a manifest's ``fps`` column overrides it per track).
    scale : float, optional
        Length per pixel, e.g. mm/px (a manifest's ``scale`` column overrides it).
    window : int
        Tortuosity and spectrum window [frames].
    length_unit : str, optional
        Unit of the scaled positions, for the figures (default "mm" when any
        track has a scale, else "px").

    Returns
    -------
    TrackComparison
    """
    import pandas as pd

    from moth.experiment.tracks import load_dlc

    rows, tracks, scales = [], [], []
    for e in find_tracks(source):
        f, s = e.get("fps"), e.get("scale")  # manifest columns override the arguments
        f = fps if f is None or pd.isna(f) else float(f)
        s = scale if s is None or pd.isna(s) else float(s)
        scales.append(s)
        tr = load_dlc(e["file"], bodypart=bodypart, likelihood=likelihood, fps=f, scale=s,
                      individual=individual)
        rows.append({"file": str(e["file"]), "treatment": e["treatment"], "fps": f,
                     **tr.metrics(window=window)})
        tracks.append((tr, e["treatment"]))
    table = pd.DataFrame(rows)
    groups = sorted(table["treatment"].unique())
    tests = rank_sum_tests(table, groups) if len(groups) == 2 else None
    if length_unit is None:
        length_unit = "mm" if any(sc is not None for sc in scales) else "px"
    return TrackComparison(table=table, groups=groups, tests=tests, tracks=tracks,
                           length_unit=length_unit)


def metric_units(length_unit: str = "px") -> dict:
    """Axis label of each metric in :data:`METRICS`, with its unit (``length_unit`` for lengths).

    >>> metric_units("mm")["rms_velocity"]
    'RMS velocity [mm/s]'
    """
    L = length_unit
    return {"rms_velocity": f"RMS velocity [{L}/s]",
            "rms_acceleration": f"RMS acceleration [{L}/s²]",
            "tortuosity": "tortuosity (dimensionless)",
            "box_dimension": "box dimension (dimensionless)",
            "spectral_slope": "spectral slope (dimensionless, log–log)",
            "spectral_intercept": f"spectral intercept [log10 {L}²/Hz]",
            "duration": "duration [s]"}


def figures(result: TrackComparison):
    """The tracks per group and the metric boxes per group.

    Positions are in :attr:`TrackComparison.length_unit` (image coordinates: y
    grows downwards); every metric panel says its unit. One legend entry per
    track (its file name) while a group has at most 12 tracks.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.figure.Figure)
        ``tracks`` and ``metrics``; object API only (no pyplot, no backend switch).
    """
    from matplotlib.figure import Figure

    from moth.figstyle import MIN_FONT_PT, legend_beside, plain_ticks

    groups, table, L = result.groups, result.table, result.length_unit
    fig_tracks = Figure(figsize=(5.2 * len(groups), 4), layout="constrained")
    axes = fig_tracks.subplots(1, len(groups), squeeze=False)[0]
    for ax, g in zip(axes, groups):
        mine = [tr for tr, grp in result.tracks if grp == g]
        for tr in mine:
            name = tr.source.stem if tr.source is not None else "track"
            ax.plot(tr.xy[:, 0], tr.xy[:, 1], lw=0.8, label=name)
        ax.set_title(f"{g} ({len(mine)} tracks, {mine[0].bodypart if mine else ''})",
                     fontsize=MIN_FONT_PT + 2)
        ax.set_aspect("equal", adjustable="datalim")
        ax.invert_yaxis()  # image coordinates
        ax.set_xlabel(f"x [{L}]")
        ax.set_ylabel(f"y [{L}] (image, downwards)")
        plain_ticks(ax, "both")
        if 0 < len(mine) <= 12:
            legend_beside(ax)

    labels = metric_units(L)
    ncol = min(4, len(METRICS))
    nrow = -(-len(METRICS) // ncol)
    fig_metrics = Figure(figsize=(3.0 * ncol, 3.0 * nrow), layout="constrained")
    axes = fig_metrics.subplots(nrow, ncol, squeeze=False).ravel()
    for ax, m in zip(axes, METRICS):
        data = [table.loc[table["treatment"] == g, m].dropna().to_numpy(float) for g in groups]
        ax.boxplot(data, showfliers=False)
        for i, d in enumerate(data, start=1):
            ax.plot([i] * len(d), d, "k.", alpha=0.6)
        ax.set_xticks(range(1, len(groups) + 1), groups, rotation=30)
        ax.set_ylabel(labels[m], fontsize=MIN_FONT_PT + 1)
        plain_ticks(ax, "y")
    for ax in axes[len(METRICS):]:
        ax.remove()  # no empty panels
    fig_metrics.suptitle("path metrics per track (box: quartiles; dots: tracks)",
                         fontsize=MIN_FONT_PT + 2)
    return fig_tracks, fig_metrics


def write_outputs(result: TrackComparison, out) -> list[Path]:
    """Write ``metrics.csv``, ``tests.csv`` (two groups only), ``tracks.png`` and ``metrics.png``.

    Every file is written atomically. Returns the paths written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "metrics.csv"]
    with atomic_output(paths[-1]) as tmp:
        result.table.to_csv(tmp, index=False)
    if result.tests is not None:
        paths.append(out / "tests.csv")
        with atomic_output(paths[-1]) as tmp:
            result.tests.to_csv(tmp, index=False)
    for name, fig in zip(("tracks.png", "metrics.png"), figures(result)):
        paths.append(out / name)
        with atomic_output(paths[-1]) as tmp:
            fig.savefig(tmp, dpi=120)
    return paths
