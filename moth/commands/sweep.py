"""Fly the paper's study: every group × run index, one NetCDF result file per flight.

Writes DIR/flights/<group>/run-<NNN>.nc and DIR/manifest.json. Flight seeds
come from one study seed by group and run index, so any flight or subset
reproduces bit for bit whatever the worker count or order. Running the same
command again resumes: finished flights are kept, corrupt or truncated files
are named and flown again. Paper scale: --runs 40 --duration 10 --samples 2500.
"""

from __future__ import annotations

from moth.commands import add_box_arguments, box_from_arguments

NAME = "sweep"
HELP = "fly the study (groups x runs) into a folder of result files; resumable"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="study folder (created)")
    parser.add_argument("--runs", type=int, default=40, help="flights per group (default 40)")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="flight time [s] (default 10)")
    parser.add_argument("--samples", type=int, default=2500,
                        help="controls drawn per re-plan (default 2500)")
    parser.add_argument("--groups", default=None,
                        help="comma-separated subset, e.g. fa-regular,ua-reduced (default all 8)")
    parser.add_argument("--workers", type=int, default=None,
                        help="flights at a time (default: number of cores)")
    parser.add_argument("--dask", default=None, metavar="local|ADDRESS",
                        help="run on a dask LocalCluster ('local') or a scheduler "
                             "(tcp://host:8786) instead of a local process pool")
    parser.add_argument("--seed", type=int, default=0, help="study seed (default 0)")
    parser.add_argument("--screen-steps", type=int, default=None,
                        help="screening steps per 20 ms horizon (default: the engine's)")
    add_box_arguments(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    import sys

    from moth.study.sweep import run_sweep

    res = run_sweep(args.out, runs=args.runs, duration=args.duration, samples=args.samples,
                    groups=args.groups, workers=args.workers, dask=args.dask, seed=args.seed,
                    screen_steps=args.screen_steps,
                    box=box_from_arguments(args), progress=not args.no_progress,
                    command=" ".join(["moth"] + sys.argv[1:]))
    print(f"{res.out}: {res.skipped + res.flown} of {res.total} flights present "
          f"({res.flown} flown now, {res.skipped} kept, {len(res.rerun)} re-flown after a bad "
          f"file, {res.failed} failed) in {res.wall_time:.1f} s")
    return 0
