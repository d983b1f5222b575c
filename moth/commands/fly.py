"""Fly one flight of the sampling flower tracker and write a self-describing result file.

The result file (NetCDF-4, the flight's xarray Dataset) holds the executed
states, chosen controls, each re-plan's prediction and goal, the metrics (each
with its units), all parameters, the settings, the seed, the package version
and the generated-code hash. How the paper's open points are settled (units,
inertia, drag, controls, loss weights, metrics): docs/decisions.md §D1–§D9. If every sample of a
re-plan diverges, the flight so far is saved (marked incomplete) and the
command exits with status 1. Without ``--out`` the file is
``flight-<group>-seed<seed>.nc`` in the current folder; the command says where it
went. A flight of fewer than 20 re-plans (0.1 s), or not a whole number of them,
gets a warning.

The set-up is a configuration (``--config``: ``paper-2022``, the default,
``code-2019``, ``code-2020``, ``hybrid-2022-2019`` or a TOML file; ``moth configs`` lists
them, docs/configurations.md); ``--params``, ``--treatment``, ``--abdomen``, the
controller options, ``--planner``, ``--set FIELD=VALUE`` (any field: ``--set
kappa=46000 --set goal.task=hover``), ``--box`` and the per-bound box options override
it. Two options that set the same field are refused.
"""

from __future__ import annotations

import json
import pathlib
import sys

from moth.commands import add_configuration_arguments, configuration_from_arguments

NAME = "fly"
HELP = "fly the moth after the flower (the paper's sampling receding-horizon controller)"


def add_arguments(p):
    add_configuration_arguments(p)
    p.add_argument("--duration", type=float, default=10.0, help="flight time [s] (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the whole flight (default 0)")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default all cores)")
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="result file (.nc; default flight-<group>-seed<seed>.nc here)")
    p.add_argument("--json", action="store_true", help="print a one-line JSON summary")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    import numba

    from moth import validate
    from moth.controller.tracker import FlightError, fly
    from moth.engine import integrate
    from moth.flight import save_flight

    config = configuration_from_arguments(args)
    out = pathlib.Path(args.out or f"flight-{config.group}-seed{args.seed}.nc")
    validate.output_file("--out", out)
    if args.params is not None:
        from moth.io import refuse_overwriting_inputs

        refuse_overwriting_inputs([out], [args.params])
    if args.threads is not None:
        validate.integer("--threads", args.threads, low=1, high=numba.config.NUMBA_NUM_THREADS)
        integrate.set_threads(args.threads)
    s = config.controller
    status = 0
    try:
        flight = fly(config, duration=args.duration, seed=args.seed, progress=not args.no_progress)
    except FlightError as exc:
        print(f"moth fly: {exc}; saving the flight so far", file=sys.stderr)
        flight, status = exc.flight, 1
    save_flight(flight, out)
    from moth.units import duration_warnings  # after the flight: bad input stays one error line

    for msg in duration_warnings(args.duration, s.horizon, s.execute):
        print(f"moth fly: warning: {msg}", file=sys.stderr)
    summary = flight.summary()
    if args.json:
        print(json.dumps(summary, sort_keys=True))
        print(f"moth fly: wrote {out}", file=sys.stderr)
    else:
        from moth.plots import label_parts

        print(f"{summary['group']} seed {summary['seed']}: {summary['replans']} re-plans in "
              f"{summary['wall_time_s']:.1f} s, configuration {label_parts(config)[0]}, "
              f"box {config.control_box.describe()}")
        print(f"  tracking error    mean {summary['tracking_error_mean']:.4g}  "
              f"median {summary['tracking_error_median']:.4g} body lengths")
        print(f"  cost of transport mean {summary['cost_of_transport_mean']:.4g}  "
              f"median {summary['cost_of_transport_median']:.4g} (dimensionless)")
        if s.planner == "random-sampling":
            print(f"  refined samples per re-plan min {summary['refined_min']}  "
                  f"median {summary['refined_median']}  max {summary['refined_max']}")
        else:
            import numpy as np

            print(f"  planner {s.planner}: rollouts per re-plan max {int(flight.rollouts.max())}; "
                  f"its own loss estimate / the accurate loss, median "
                  f"{np.median(flight.planner_loss / flight.loss):.4g}")
        print(f"  wrote {out}")
    return status
