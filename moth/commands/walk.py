"""Walk from configuration A to configuration B one difference at a time.

The fields in which A and B differ are grouped into named steps (the torque box; the
pose and goal angle; the geometry; the executed fraction and the goal's clock; the
initial velocities; the spring; the densities; any other field alone), listed with the
fields each changes. The walk flies the paper's eight groups at A, at A with each step
alone, and along the cumulative path A → B, every point with the same seeds, so its
endpoints are the studies of A and of B flown directly, flight for flight. Writes
OUT/walk.json and one study folder per point (OUT/points/<label>/); running the same
command again resumes; --carry DIR starts from a committed walk's table, flying only
the points it does not hold whole. `moth report OUT` then gives every claim's verdict per
step and a figure of each claim's statistic along the walk (moth.study.walk_report).
--list prints the steps and the points without flying.
"""

from __future__ import annotations

NAME = "walk"
HELP = "fly the paper's groups from configuration A to B one difference at a time; resumable"


def add_arguments(parser) -> None:
    parser.add_argument("a", metavar="A", help="the start: a configuration name or TOML file")
    parser.add_argument("b", metavar="B", help="the end: a configuration name or TOML file")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="walk folder (created; required unless --list)")
    parser.add_argument("--runs", type=int, default=10,
                        help="flights per group at every point (default 10)")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="flight time [s] (default 10)")
    parser.add_argument("--samples", type=int, default=None,
                        help="controls per re-plan (default: the configurations')")
    parser.add_argument("--seed", type=int, default=0, help="study seed (default 0)")
    parser.add_argument("--order", default=None, metavar="STEP,STEP,…",
                        help="the order of the cumulative path, by step name (default: the "
                             "order --list shows)")
    parser.add_argument("--reuse", action="append", default=None, metavar="DIR",
                        help="a study or walk folder whose identical flights are copied in "
                             "rather than flown again (checked as on a resume). Repeatable")
    parser.add_argument("--carry", default=None, metavar="DIR",
                        help="a folder of this same walk, e.g. its committed table (walk.json, "
                             "flights.csv): each point it holds whole and this walk has not "
                             "started is carried in as points/<label>/carried.csv and not "
                             "flown again")
    parser.add_argument("--workers", type=int, default=None,
                        help="flights at a time (default: number of cores)")
    parser.add_argument("--list", action="store_true",
                        help="print the steps, their fields and the points; fly nothing")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    import shlex
    import sys

    from moth.study.walk import plan_walk, run_walk

    if not args.list and args.out is None:
        raise ValueError("--out: expected the walk folder (or --list to fly nothing)")
    plan = plan_walk(args.a, args.b, args.order)
    print(f"walk {plan.a.name} → {plan.b.name}: {len(plan.steps)} steps, "
          f"{len(plan.points)} points")
    for i, s in enumerate(plan.steps, 1):
        print(f"  step {i}: {s.name}: {s.describe()}")
    for p in plan.points:
        print(f"  point {p.label} ({p.kind}): {', '.join(p.steps) or 'none'}")
    if args.list:
        return 0
    run_walk(args.out, plan.a, plan.b, runs=args.runs, duration=args.duration,
             samples=args.samples, seed=args.seed, order=args.order, reuse=args.reuse or (),
             carry=args.carry, workers=args.workers, progress=not args.no_progress,
             command=shlex.join(["moth"] + sys.argv[1:]))  # quoted: a path may hold spaces
    print(f"{args.out}: {len(plan.points)} points flown; `moth report {args.out}` writes the "
          "walk's report")
    return 0
