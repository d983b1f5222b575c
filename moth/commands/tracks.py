"""Path metrics of DeepLabCut flight tracks, compared between two treatments.

SOURCE is either a folder or a manifest CSV:

* a folder with one subfolder per treatment holding DeepLabCut ``.h5`` or
  ``.csv`` files (a folder of files with no subfolders is one group);
* a CSV with columns ``file`` (relative to the CSV's folder) and
  ``treatment``, optionally ``fps`` and ``scale`` per track.

When a track exists as both ``NAME.h5`` and ``NAME.csv`` (DeepLabCut writes
both) only the ``.h5`` is read. The frame rate is --fps, a manifest's fps, or
DeepLabCut's ``_meta.pickle`` beside the file; a track with none is skipped.
Gaps of up to --max-gap frames are filled by linear interpolation and the
track optionally smoothed (movement.filtering). A track that cannot be
analysed is skipped and reported (--strict: an error); a problem several
tracks share is said once. Writes ``metrics.csv`` (one row per track, units in
the column names), ``tests.csv`` (exact Wilcoxon rank-sum test per metric, two
groups only), ``skipped.csv`` (always; only its header if none was skipped),
``settings.json``, ``tracks.png`` (both groups on one axis range) and
``metrics.png`` to ``--out``; a rerun removes what it no longer writes.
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
                        help="points below this likelihood (0..1) are missing (default: 0.9)")
    parser.add_argument("--fps", type=float, default=None,
                        help="frames/s (default: from each file's DeepLabCut metadata; required "
                             "without it)")
    parser.add_argument("--scale", type=float, default=None,
                        help="length per pixel, in --length-unit (default: lengths in px)")
    parser.add_argument("--length-unit", default=None,
                        help="unit of --scale's length, in the column names and on the axes "
                             "(default cm with --scale, else px)")
    parser.add_argument("--window", type=int, default=40,
                        help="tortuosity/spectrum window, frames (default: 40; "
                             "docs/decisions.md §D12)")
    parser.add_argument("--max-gap", type=int, default=3,
                        help="fill gaps of up to this many missing frames by linear "
                             "interpolation; 0: none (default: 3)")
    parser.add_argument("--smooth", choices=("none", "savgol", "median"), default="none",
                        help="smoothing after gap filling (default: none)")
    parser.add_argument("--smooth-window", type=int, default=5,
                        help="smoothing window, odd number of frames (default: 5)")
    parser.add_argument("--polyorder", type=int, default=2,
                        help="Savitzky-Golay polynomial order (default: 2)")
    parser.add_argument("--strict", action="store_true",
                        help="a track that cannot be analysed is an error (default: skipped)")


def run(args) -> int:
    from moth import validate
    from moth.experiment.compare import OUTPUT_FILES, compare_tracks, skip_summary, write_outputs
    from moth.io import refuse_overwriting_inputs

    out = validate.output_dir("--out", args.out)
    res = compare_tracks(args.source, bodypart=args.bodypart, individual=args.individual,
                         likelihood=args.likelihood, fps=args.fps, scale=args.scale,
                         window=args.window, length_unit=args.length_unit,
                         max_gap=args.max_gap, smooth=args.smooth,
                         smooth_window=args.smooth_window, polyorder=args.polyorder,
                         strict=args.strict)
    inputs = [args.source, *res.table["file"], *res.skipped["file"]]
    refuse_overwriting_inputs([out / n for n in OUTPUT_FILES], inputs)
    write_outputs(res, out)
    print(f"{len(res.table)} tracks analysed, {len(res.skipped)} skipped, in {len(res.groups)} "
          f"group(s); metrics -> {out / 'metrics.csv'}")
    for line in skip_summary(res.skipped):
        print(f"  skipped {line}")
    if res.tests is not None:
        print(f"exact Wilcoxon rank-sum, {res.groups[0]} vs {res.groups[1]}:")
        for r in res.tests.itertuples():
            print(f"  {r.metric:34s} n={r.n_a}/{r.n_b}  U={r.U:g}  P={r.p:.4g}")
    else:
        print(f"no group comparison: need exactly two treatments, found {len(res.groups)}")
    return 0
