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
``tests.csv``, ``skipped.csv`` (always; only its header when nothing was
skipped), ``settings.json``, ``tracks.png`` and ``metrics.png``.

A track that cannot be analysed (malformed file, missing body part, no frame
rate, too short, no NaN-free window) is skipped and reported with its file and
the reason; the others are analysed. A problem several tracks share (a frame
rate none of them has, say) is reported once with the number of tracks
(:func:`skip_summary`). ``strict=True`` makes a skip an error.
Metric columns carry their unit, e.g. ``rms_velocity [cm/s]`` with a scale
(cm per pixel) or ``[px/s]`` without.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from moth.experiment.path_metrics import TORTUOSITY_WINDOW
from moth.io import output_folder

__all__ = ["METRICS", "OUTPUT_FILES", "SKIPPED_COLUMNS", "TrackComparison", "compare_tracks",
           "figures", "find_tracks", "metric_column", "rank_sum_tests", "skip_summary",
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

#: Unit of each metric; ``L`` is the length unit (px, or cm with a scale).
UNITS = {"rms_velocity": "L/s", "rms_acceleration": "L/s^2", "tortuosity": "1",
         "tortuosity_median": "1", "box_dimension": "1", "box_r2": "1", "spectral_slope": "1",
         "spectral_intercept": "log10 L^2/Hz", "duration": "s"}


#: Every file :func:`write_outputs` may write (``moth tracks --out``).
OUTPUT_FILES = ("metrics.csv", "tests.csv", "skipped.csv", "settings.json", "tracks.png",
                "metrics.png")

#: Columns of ``skipped.csv`` (and of :attr:`TrackComparison.skipped`).
SKIPPED_COLUMNS = ("file", "treatment", "reason")


def skip_summary(skipped, total: int | None = None, names: int = 3) -> list[str]:
    """One line per problem of the skipped tracks: a problem shared by several is said once.

    Parameters
    ----------
    skipped : DataFrame
        Columns :data:`SKIPPED_COLUMNS`, one row per skipped track.
    total : int, optional
        Tracks found in all; a problem of every one of them says "all N tracks".
    names : int
        File names listed per shared problem at most (the rest are in ``skipped.csv``).

    Returns
    -------
    list of str
        ``"FILE: REASON"`` for a problem of one track, ``"3 tracks (a.csv, b.csv, c.csv):
        REASON"`` for a shared one, ``"all 8 tracks: REASON"`` for one of every track; in
        the order the problems first appear.

    >>> import pandas as pd
    >>> rows = [("a/x.csv", "a", "no frame rate"), ("b/y.csv", "b", "no frame rate")]
    >>> skip_summary(pd.DataFrame(rows, columns=SKIPPED_COLUMNS), total=2)
    ['all 2 tracks: no frame rate']
    """
    lines = []
    for reason, files in skipped.groupby("reason", sort=False)["file"]:
        files = list(files)
        if len(files) == 1:
            lines.append(f"{files[0]}: {reason}")
        elif total is not None and len(files) == total:
            lines.append(f"all {total} tracks: {reason}")
        else:
            shown = [Path(f).name for f in files[:names]]
            more = ", …" if len(files) > names else ""
            lines.append(f"{len(files)} tracks ({', '.join(shown)}{more}): {reason}")
    return lines


def metric_column(metric: str, unit: str) -> str:
    """Column name with unit, e.g. ``metric_column("rms_velocity", "cm") == "rms_velocity [cm/s]"``."""
    u = UNITS.get(metric)
    if u is None or u == "1":  # dimensionless: no unit in the name
        return metric
    return f"{metric} [{u.replace('L', unit)}]"


def _dlc_files(folder: Path) -> list[Path]:
    """The DeepLabCut files of a folder: .h5 and .csv, not hidden, not a moth output there."""
    from moth.io import listed_outputs

    ours = listed_outputs(folder)  # a rerun into this folder never reads its own metrics.csv
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in (".h5", ".csv")
                   and not p.name.startswith(".") and p.name not in ours)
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
    from moth import validate
    from moth.io import read_table

    source = validate.input_path("SOURCE", source, kind="folder or manifest CSV")
    if source.is_file():
        if source.suffix.lower() in (".h5", ".hdf5"):
            raise ValueError(f"{source}: a single track; expected a folder of tracks or a "
                             "manifest CSV (columns file, treatment)")
        man = read_table(source, "manifest CSV (columns file, treatment)")
        missing = {"file", "treatment"} - set(man.columns)
        if missing:
            raise ValueError(f"{source}: manifest lacks column(s) {sorted(missing)}")
        rows = _manifest_rows(source, man)
    else:
        subs = sorted(d for d in source.iterdir()
                      if d.is_dir() and not d.name.startswith(".") and _dlc_files(d))
        if subs:
            rows = [{"file": f, "treatment": d.name} for d in subs for f in _dlc_files(d)]
        else:
            rows = [{"file": f, "treatment": source.name} for f in _dlc_files(source)]
    if not rows:
        raise ValueError(f"{source}: no DeepLabCut .h5/.csv tracks found")
    return rows


def _manifest_rows(source: Path, man) -> list[dict]:
    """The rows of a track manifest; refused (naming the row and the field): a blank ``file``
    or ``treatment``, a file listed twice (also under two treatments: a track is counted
    once), a per-track ``fps`` out of range."""
    from moth import validate
    from moth.experiment.tracks import FPS_RANGE

    rows, seen = [], {}
    for i, rec in enumerate(man.to_dict("records"), start=2):  # line 1 is the header
        where = f"{source}: row {i}"
        name, treatment = (_cell(rec.get(k)) for k in ("file", "treatment"))
        if not name:
            raise ValueError(f"{where}: blank file; expected a track path relative to the manifest")
        if not treatment:
            raise ValueError(f"{where}: blank treatment for {name}; expected one per track")
        path = source.parent / name
        key = str(path.resolve())
        if key in seen:
            first, other = seen[key]
            also = "" if other == treatment else f" (under {other!r} and {treatment!r})"
            raise ValueError(f"{where}: {name} is listed again{also}, first on row {first}; "
                             "expected each track once")
        seen[key] = (i, treatment)
        if _given(rec, "fps"):
            try:
                fps = float(rec["fps"])
            except (TypeError, ValueError):
                raise ValueError(f"{where}: fps: expected a number of frames/s, got "
                                 f"{rec['fps']!r}") from None
            validate.number(f"{where}: fps", fps, low=FPS_RANGE[0], high=FPS_RANGE[1],
                            unit="frames/s")
        rows.append({**rec, "file": path, "treatment": treatment})
    return rows


def _cell(value) -> str:
    """A manifest cell as stripped text; NaN and None (an empty cell) as ""."""
    import pandas as pd

    if value is None or (isinstance(value, float) and pd.isna(value)):
        return ""
    return str(value).strip()


def rank_sum_tests(table, groups):
    """Exact two-sided Wilcoxon rank-sum (Mann–Whitney U) test per metric.

    Parameters
    ----------
    table : DataFrame
        One row per track with a ``treatment`` column and the :data:`METRICS`
        (each named with its unit, :func:`metric_column`).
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
    for m in [c for c in table.columns if c.split(" [")[0] in METRICS]:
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
    table : DataFrame — one row per analysed track: file, treatment, fps, its source, and
        the path metrics with units in the column names.
    groups : list of str — the treatments, sorted.
    tests : DataFrame or None — :func:`rank_sum_tests` when there are exactly two groups.
    tracks : list of (Track, str) — each track with its treatment (for the figures).
    length_unit : str — unit of the positions: "px", or the unit of ``scale`` per pixel.
    skipped : DataFrame — file, treatment and reason of each track that was skipped.
    settings : dict — every option that shaped the numbers (recorded in settings.json).
    """

    table: object
    groups: list
    tests: object
    tracks: list
    length_unit: str = "px"
    skipped: object = None
    settings: dict = None


def compare_tracks(source, bodypart: str = "head", individual: str | None = None,
                   likelihood: float = 0.9, fps: float | None = None, scale: float | None = None,
                   window: int = TORTUOSITY_WINDOW, length_unit: str | None = None,
                   max_gap: int = 3, smooth: str = "none", smooth_window: int = 5,
                   polyorder: int = 2, strict: bool = False) -> TrackComparison:
    """Path metrics of every track of a folder or manifest, and the two-group tests.

    Parameters
    ----------
    source : path
        See :func:`find_tracks`.
    bodypart, individual : str
        DeepLabCut body part; individual for multi-animal files only.
    likelihood : float
        Points below this likelihood are missing, in [0, 1].
    fps : float, optional
        Frames per second [1/s] (a manifest's ``fps`` column overrides it per
        track); None reads each file's DeepLabCut metadata, and a track with
        neither is skipped.
    scale : float, optional
        Centimetres per pixel (a manifest's ``scale`` column overrides it);
        lengths are then in cm, else in px. All tracks must share one unit.
    window : int
        Tortuosity and spectrum window [frames], ≥ 2.
    length_unit : str, optional
        Unit of the scaled positions (default "cm" when a track has a scale,
        else "px"); it names the metric columns and the axes.
    max_gap, smooth, smooth_window, polyorder
        Gap filling and smoothing, :func:`moth.experiment.tracks.clean`
        (default: gaps of up to 3 frames filled, no smoothing).
    strict : bool
        Raise on the first track that cannot be analysed instead of skipping it.

    Returns
    -------
    TrackComparison

    Raises
    ------
    ValueError
        A bad option (named), a bad track when ``strict``, tracks in both px and
        cm, or no track left to analyse (every skip listed).
    """
    import pandas as pd

    from moth import validate
    from moth.experiment.tracks import FPS_RANGE, SMOOTHING, clean, load_dlc

    validate.number("likelihood", likelihood, low=0, high=1)
    if fps is not None:
        validate.number("fps", fps, low=FPS_RANGE[0], high=FPS_RANGE[1], unit="frames/s")
    if scale is not None:
        validate.number("scale", scale, low=0, low_open=True, unit="length per pixel")
    validate.integer("window", window, low=2, high=10**6)
    validate.integer("max_gap", max_gap, low=0)
    validate.choice("smooth", smooth, SMOOTHING)
    settings = {"bodypart": bodypart, "individual": individual, "likelihood": likelihood,
                "fps": fps, "scale_per_px": scale, "length_unit": length_unit, "window_frames": window,
                "max_gap_frames": max_gap, "smooth": smooth}
    if smooth != "none":
        settings["smooth_window_frames"] = smooth_window
        if smooth == "savgol":
            settings["polyorder"] = polyorder
            settings["savgol_edge_mode"] = "nearest"

    rows, tracks, skipped = [], [], []
    for e in find_tracks(source):
        try:
            f = _manifest_value(e, "fps", fps)  # manifest columns override the arguments
            s = _manifest_value(e, "scale", scale)
            tr = load_dlc(e["file"], bodypart=bodypart, likelihood=likelihood, fps=f, scale=s,
                          individual=individual)
            tr = clean(tr, max_gap=max_gap, smooth=smooth, window=smooth_window,
                       polyorder=polyorder)
            if s is not None:
                tr = replace(tr, unit=length_unit or "cm")
            m = tr.metrics(window=window)
        except (ValueError, TypeError, OSError) as exc:
            reason = " ".join(str(exc).split())
            if strict:
                raise ValueError(f"{reason} (--strict: a track that cannot be analysed is an "
                                 "error)") from None
            skipped.append({"file": str(e["file"]), "treatment": e["treatment"],
                            "reason": reason.removeprefix(f"{e['file']}: ")})
            continue
        rows.append({"file": str(e["file"]), "treatment": e["treatment"], "fps": tr.fps,
                     "fps_source": "manifest" if _given(e, "fps") else tr.fps_source,
                     "unit": tr.unit, **m})
        tracks.append((tr, e["treatment"]))
    skipped = pd.DataFrame(skipped, columns=list(SKIPPED_COLUMNS))
    if not rows:
        why = "; ".join(skip_summary(skipped, total=len(skipped)))
        raise ValueError(f"{source}: no track could be analysed: {why}")
    units = sorted({r["unit"] for r in rows})
    if len(units) > 1:
        raise ValueError(f"{source}: tracks in {' and '.join(units)}; expected one unit (give every "
                         "track a scale, or none)")
    unit = units[0]
    table = pd.DataFrame(rows).rename(columns={m: metric_column(m, unit) for m in UNITS})
    groups = sorted(table["treatment"].unique())
    tests = rank_sum_tests(table, groups) if len(groups) == 2 else None
    settings["unit"] = unit
    return TrackComparison(table=table, groups=groups, tests=tests, tracks=tracks,
                           length_unit=unit, skipped=skipped, settings=settings)


def metric_units(length_unit: str = "px") -> dict:
    """Axis label of each metric in :data:`METRICS`, with its unit from :data:`UNITS`.

    >>> metric_units("mm")["rms_velocity"], metric_units()["tortuosity"]
    ('RMS velocity [mm/s]', 'tortuosity (dimensionless)')
    """
    names = {"rms_velocity": "RMS velocity", "rms_acceleration": "RMS acceleration"}
    out = {}
    for m in METRICS:
        u = UNITS[m].replace("L", length_unit).replace("^2", "²")
        name = names.get(m, m.replace("_", " "))
        out[m] = f"{name} (dimensionless)" if u == "1" else f"{name} [{u}]"
    return out


def _given(entry: dict, name: str) -> bool:
    import pandas as pd

    v = entry.get(name)
    return v is not None and not (isinstance(v, float) and pd.isna(v)) and str(v).strip() != ""


def _manifest_value(entry: dict, name: str, default):
    """A manifest's per-track ``fps`` or ``scale`` (a positive number), else ``default``."""
    if not _given(entry, name):
        return default
    try:
        return float(entry[name])
    except (TypeError, ValueError):
        raise ValueError(f"manifest column {name}: expected a positive number, "
                         f"got {entry[name]!r}") from None


def figures(result: TrackComparison):
    """The tracks per group and the metric boxes per group.

    Positions are in :attr:`TrackComparison.length_unit` (image coordinates: y
    grows downwards); every group's panel has the same axis range (that of all the
    tracks), so the groups' paths compare at a glance; every metric panel says its
    unit. One legend entry per track (its file name) while a group has at most 12
    tracks.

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
    xlim, ylim = _common_range([tr.xy for tr, _ in result.tracks])
    for ax, g in zip(axes, groups):
        mine = [tr for tr, grp in result.tracks if grp == g]
        for tr in mine:
            name = tr.source.stem if tr.source is not None else "track"
            ax.plot(tr.xy[:, 0], tr.xy[:, 1], lw=0.8, label=name)
        ax.set_title(f"{g} ({len(mine)} tracks, {mine[0].bodypart if mine else ''})",
                     fontsize=MIN_FONT_PT + 2)
        ax.set_xlim(*xlim)
        ax.set_ylim(ylim[1], ylim[0])  # image coordinates: y grows downwards
        ax.set_aspect("equal", adjustable="box")  # the range stays; the box takes the shape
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
        col = metric_column(m, L)
        data = [table.loc[table["treatment"] == g, col].dropna().to_numpy(float) for g in groups]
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


def _common_range(xys, margin: float = 0.04) -> tuple[tuple, tuple]:
    """One (x, y) axis range holding every finite position of ``xys``, a square one.

    Both ranges have the larger side's length (so equal aspect needs no other range),
    centred on the positions, with ``margin`` of it on each side.
    """
    pts = np.vstack([np.asarray(xy, float).reshape(-1, 2) for xy in xys] or [np.zeros((0, 2))])
    pts = pts[np.isfinite(pts).all(axis=1)]
    if not len(pts):
        return (0.0, 1.0), (0.0, 1.0)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = max(float(np.max(hi - lo)), 1e-9) * (0.5 + margin)
    mid = (lo + hi) / 2
    return (mid[0] - half, mid[0] + half), (mid[1] - half, mid[1] + half)


def write_outputs(result: TrackComparison, out) -> list[Path]:
    """Write the result files into ``out`` as one set (:func:`moth.io.output_folder`).

    ``metrics.csv``, ``tests.csv`` (two groups only), ``skipped.csv`` (always:
    one row per skipped track, only the header :data:`SKIPPED_COLUMNS` when none
    was), ``settings.json`` (every option, the skips, the package version),
    ``tracks.png`` and ``metrics.png``. A file an earlier run
    wrote and this one does not (e.g. ``tests.csv`` when there is now one
    group) is removed. Returns the paths written.
    """
    import json

    import pandas as pd

    from moth import __version__
    from moth.figstyle import save_figure

    out = Path(out)
    names = []
    with output_folder(out, "tracks", OUTPUT_FILES) as stage:
        names.append("metrics.csv")
        result.table.to_csv(stage / names[-1], index=False)
        if result.tests is not None:
            names.append("tests.csv")
            result.tests.to_csv(stage / names[-1], index=False)
        skipped = result.skipped if result.skipped is not None else pd.DataFrame(
            columns=list(SKIPPED_COLUMNS))
        names.append("skipped.csv")  # always: a reader finds "none skipped", not a missing file
        skipped.to_csv(stage / names[-1], index=False)
        names.append("settings.json")
        record = {"moth_version": __version__, **(result.settings or {}),
                  "tracks_analysed": len(result.table), "tracks_skipped": len(skipped),
                  "skipped": [] if not len(skipped) else skipped.to_dict("records")}
        (stage / names[-1]).write_text(json.dumps(record, indent=2) + "\n")
        for name, fig in zip(("tracks.png", "metrics.png"), figures(result)):
            names.append(name)
            save_figure(fig, stage / name, 120)
    return [out / n for n in names]
