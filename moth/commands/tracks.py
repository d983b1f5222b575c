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

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "tracks"
HELP = "path metrics of DeepLabCut tracks and a two-group Wilcoxon comparison"


def add_arguments(parser) -> None:
    parser.add_argument("source", help="folder (one subfolder per treatment) or manifest CSV")
    parser.add_argument("--out", default="tracks-out", help="output folder (default: tracks-out)")
    parser.add_argument("--bodypart", default="head", help="DeepLabCut body part (default: head)")
    parser.add_argument("--individual", default=None, help="individual, multi-animal files only")
    parser.add_argument("--likelihood", type=float, default=0.9,
                        help="points below this likelihood are missing (default: 0.9)")
    parser.add_argument("--fps", type=float, default=100.0, help="frames/s (default: 100)")
    parser.add_argument("--scale", type=float, default=None, help="length per pixel, e.g. mm/px")
    parser.add_argument("--length-unit", default=None,
                        help="unit of --scale's length, for the figures (default mm with --scale, "
                             "else px)")
    parser.add_argument("--window", type=int, default=40,
                        help="tortuosity/spectrum window, frames (default: 40; "
                             "docs/decisions.md §D12)")


def run(args) -> int:
    from pathlib import Path

    from moth.experiment.compare import compare_tracks, write_outputs

    res = compare_tracks(args.source, bodypart=args.bodypart, individual=args.individual,
                         likelihood=args.likelihood, fps=args.fps, scale=args.scale,
                         window=args.window, length_unit=args.length_unit)
    out = Path(args.out)
    write_outputs(res, out)
    print(f"{len(res.table)} tracks in {len(res.groups)} group(s); metrics -> {out / 'metrics.csv'}")
    if res.tests is not None:
        print(f"exact Wilcoxon rank-sum, {res.groups[0]} vs {res.groups[1]}:")
        for r in res.tests.itertuples():
            print(f"  {r.metric:20s} n={r.n_a}/{r.n_b}  U={r.U:g}  P={r.p:.4g}")
    else:
        print(f"no group comparison: need exactly two treatments, found {len(res.groups)}")
    return 0
