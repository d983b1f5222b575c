"""Fly a study: every cell × run of a design, one NetCDF result file per flight.

Without ``--design`` the study is the paper's: the eight groups (or ``--groups``) of one
configuration (``--config``, default ``paper-2022``, with the overrides of ``moth fly``:
``--set FIELD=VALUE`` for any field, ``--planner NAME``; a field the design's cells set
themselves, such as the groups' treatment and abdomen, is refused).
``--design FILE.toml`` flies any design: a configuration, runs, duration and crossed
``[factors]`` over any configuration field and/or listed ``[[cells]]``
(``moth.study.design``). Writes DIR/flights/<cell>/run-<NNN>.nc and DIR/manifest.json.
Flight seeds come from the study seed, the cell's name and the run index, so any flight
reproduces bit for bit whatever the worker count, the order or the other cells. Running
the same command again resumes: finished flights are kept, corrupt or truncated files are
named and flown again; a design that adds cells or levels flies only the new cells.
Paper scale: --runs 40 --duration 10 --samples 2500.
"""

from __future__ import annotations

from moth.commands import add_configuration_arguments, design_from_arguments

NAME = "sweep"
HELP = "fly a study (cells x runs of a design) into a folder of result files; resumable"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR", help="study folder (created)")
    parser.add_argument("--design", default=None, metavar="FILE",
                        help="a study design (TOML: configuration, runs, duration, [factors], "
                             "[[cells]]); without it, the paper's eight groups")
    parser.add_argument("--runs", type=int, default=None,
                        help="flights per cell (default 40, or the design's)")
    parser.add_argument("--duration", type=float, default=None,
                        help="flight time [s] (default 10, or the design's)")
    parser.add_argument("--groups", default=None,
                        help="comma-separated subset of the paper's groups, e.g. "
                             "fa-regular,ua-reduced (default all 8; not with --design)")
    parser.add_argument("--seed", type=int, default=None, help="study seed (default 0)")
    parser.add_argument("--workers", type=int, default=None,
                        help="flights at a time (default: number of cores)")
    parser.add_argument("--dask", default=None, metavar="local|ADDRESS",
                        help="run on a dask LocalCluster ('local') or a scheduler "
                             "(tcp://host:8786) instead of a local process pool")
    add_configuration_arguments(parser, groups=False)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    import sys

    from moth.study.sweep import run_sweep

    design = design_from_arguments(args)
    res = run_sweep(args.out, design, workers=args.workers, dask=args.dask,
                    progress=not args.no_progress, command=" ".join(["moth"] + sys.argv[1:]))
    print(f"{res.out}: {res.skipped + res.flown} of {res.total} flights present "
          f"({res.flown} flown now, {res.skipped} kept, {len(res.rerun)} re-flown after a bad "
          f"file, {res.failed} failed, {len(res.ignored)} other files ignored) in "
          f"{res.wall_time:.1f} s")
    report = res.out / "report.md"
    if res.flown and report.exists():
        print(f"moth sweep: {report} was written before these {res.flown} flights were added; "
              f"it is stale: run `moth report {res.out}` to bring it up to date", file=sys.stderr)
    return 0
