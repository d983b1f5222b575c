"""Path metrics of DeepLabCut flight tracks, compared between two treatments.

SOURCE is either a folder or a manifest CSV:

* a folder with one subfolder per treatment holding DeepLabCut ``.h5`` or
  ``.csv`` files (a folder of files with no subfolders is one group);
* a CSV with columns ``file`` (relative to the CSV's folder) and
  ``treatment``, optionally ``fps`` and ``scale`` per track.

When a track exists as both ``NAME.h5`` and ``NAME.csv`` (DeepLabCut writes
both) only the ``.h5`` is read. Writes ``metrics.csv`` (one row per track),
``tests.csv`` (exact Wilcoxon rank-sum test per metric, two groups only),
``tracks.png`` and ``metrics.png`` to ``--out``.
"""

from __future__ import annotations

from pathlib import Path

from moth.io import atomic_output

__all__ = ["HELP", "METRICS", "NAME", "add_arguments", "find_tracks", "run"]

NAME = "tracks"
HELP = "path metrics of DeepLabCut tracks and a two-group Wilcoxon comparison"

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


def add_arguments(parser) -> None:
    parser.add_argument("source", help="folder (one subfolder per treatment) or manifest CSV")
    parser.add_argument("--out", default="tracks-out", help="output folder (default: tracks-out)")
    parser.add_argument("--bodypart", default="head", help="DeepLabCut body part (default: head)")
    parser.add_argument("--individual", default=None, help="individual, multi-animal files only")
    parser.add_argument("--likelihood", type=float, default=0.9,
                        help="points below this likelihood are missing (default: 0.9)")
    parser.add_argument("--fps", type=float, default=100.0, help="frames/s (default: 100)")
    parser.add_argument("--scale", type=float, default=None, help="length per pixel, e.g. mm/px")
    parser.add_argument("--window", type=int, default=40,
                        help="tortuosity/spectrum window, frames (default: 40)")


def _dlc_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in (".h5", ".csv"))
    stems_h5 = {p.stem for p in files if p.suffix.lower() == ".h5"}
    return [p for p in files if p.suffix.lower() == ".h5" or p.stem not in stems_h5]


def find_tracks(source) -> list[dict]:
    """List tracks as dicts with ``file`` (Path), ``treatment`` and overrides.

    Raises FileNotFoundError or ValueError (naming the source) when nothing
    usable is found.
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


def _compare(table, groups):
    import numpy as np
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
    import pandas as pd

    return pd.DataFrame(out)


def _figures(tracks, table, groups, out: Path) -> list[Path]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4 * len(groups), 4), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    for ax, g in zip(axes, groups):
        for tr, grp in tracks:
            if grp == g:
                ax.plot(tr.xy[:, 0], tr.xy[:, 1], lw=0.8)
        ax.set_title(g)
        ax.set_aspect("equal", adjustable="datalim")
        ax.invert_yaxis()  # image coordinates
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    paths = [out / "tracks.png"]
    with atomic_output(paths[0]) as tmp:
        fig.savefig(tmp, dpi=120)

    fig = Figure(figsize=(2.2 * len(METRICS), 3), layout="constrained")
    axes = fig.subplots(1, len(METRICS))
    for ax, m in zip(axes, METRICS):
        data = [table.loc[table["treatment"] == g, m].dropna().to_numpy(float) for g in groups]
        ax.boxplot(data, showfliers=False)
        for i, d in enumerate(data, start=1):
            ax.plot([i] * len(d), d, "k.", alpha=0.6)
        ax.set_xticks(range(1, len(groups) + 1), groups, rotation=30)
        ax.set_title(m.replace("_", " "), fontsize=9)
    paths.append(out / "metrics.png")
    with atomic_output(paths[1]) as tmp:
        fig.savefig(tmp, dpi=120)
    return paths


def run(args) -> int:
    import pandas as pd

    from moth.tracks import load_dlc

    entries = find_tracks(args.source)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, tracks = [], []
    for e in entries:
        fps, scale = e.get("fps"), e.get("scale")  # manifest columns override the flags
        fps = args.fps if fps is None or pd.isna(fps) else float(fps)
        scale = args.scale if scale is None or pd.isna(scale) else float(scale)
        tr = load_dlc(e["file"], bodypart=args.bodypart, likelihood=args.likelihood, fps=fps,
                      scale=scale, individual=args.individual)
        rows.append({"file": str(e["file"]), "treatment": e["treatment"], "fps": fps,
                     **tr.metrics(window=args.window)})
        tracks.append((tr, e["treatment"]))
    table = pd.DataFrame(rows)
    groups = sorted(table["treatment"].unique())
    with atomic_output(out / "metrics.csv") as tmp:
        table.to_csv(tmp, index=False)
    print(f"{len(table)} tracks in {len(groups)} group(s); metrics -> {out / 'metrics.csv'}")
    if len(groups) == 2:
        tests = _compare(table, groups)
        with atomic_output(out / "tests.csv") as tmp:
            tests.to_csv(tmp, index=False)
        print(f"exact Wilcoxon rank-sum, {groups[0]} vs {groups[1]}:")
        for r in tests.itertuples():
            print(f"  {r.metric:20s} n={r.n_a}/{r.n_b}  U={r.U:g}  P={r.p:.4g}")
    else:
        print(f"no group comparison: need exactly two treatments, found {len(groups)}")
    _figures(tracks, table, groups, out)
    return 0
