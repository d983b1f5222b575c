"""Write tests/data/refly.npz: the first re-plans of one flight of each committed study.

For each committed (not superseded) study under docs/results/, one flight is named
below by group and run; its seed is read from the study's flights.csv. The flight's
first ``--replans`` re-plans are flown with the code of this checkout (the first k
re-plans of a flight do not depend on its duration: re-plan k draws from
``SeedSequence(seed, spawn_key=(k,))``) and their controls, states, predicted end
states and losses are stored. ``tests/test_refly.py`` re-flies them and demands
the same bits.

Run this only in a change that is meant to change the flights (and then re-fly the
studies): ``python scripts/refly_reference.py [--replans 300]``.

``--platform NAME`` instead writes ``tests/data/refly-NAME.npz``: the flights of
``refly.npz`` (same keys, seeds and re-plan count) re-flown on this floating-point platform
from their studies' manifests, and the whole 10 s flight of ``paper-2022-40x10s``
fa-regular run 0's per-flight means (``full/...``), for a platform whose bits differ from
the one the studies were flown on (``tests/test_refly.py``'s docstring). Run it on such a
platform, at a commit whose flights are those of the studies there.

``--add STUDY/CELL/RUN=FLIGHT.nc`` (repeatable; with ``--platform NAME`` into that platform's
file: a study flown there) instead adds to the existing file the first
re-plans of a committed study's flight cut from the flight file its sweep wrote (the study's
own flight, not a re-flight), after checking that the file's seed is that run's seed in the
study's flights.csv.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import subprocess

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: (study folder, group, run) of the flight re-flown from each committed study.
FLIGHTS = (("paper-2022-40x10s", "fa-regular", 0), ("hybrid-2022-2019-40x10s", "fs-regular", 0))
#: The configuration each study flew (its manifest's base).
CONFIG = {"paper-2022-40x10s": "paper-2022", "hybrid-2022-2019-40x10s": "hybrid-2022-2019"}
OUT = ROOT / "tests" / "data" / "refly.npz"


def study_row(study: str, group: str, run: int) -> dict:
    """The row of ``group``, ``run`` in docs/results/STUDY/flights.csv."""
    path = ROOT / "docs" / "results" / study / "flights.csv"
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            if row.get("group", row.get("cell")) == group and int(row["run"]) == run:
                return row
    raise ValueError(f"{path}: no flight of group {group!r}, run {run}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--replans", type=int, default=300)
    ap.add_argument("--add", action="append", default=[], metavar="STUDY/CELL/RUN=FILE",
                    help="add one study flight cut from its flight file")
    ap.add_argument("--platform", metavar="NAME",
                    help="write tests/data/refly-NAME.npz for this floating-point platform")
    args = ap.parse_args(argv)
    if args.add:
        return add_from_files(args.add, OUT if args.platform is None
                              else OUT.with_name(f"refly-{args.platform}.npz"))
    if args.platform:
        return platform_reference(args.platform)

    from moth.configuration import configuration
    from moth.controller.tracker import fly
    from moth.io import atomic_write

    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    data = {"replans": np.int64(args.replans), "commit": np.str_(commit)}
    for study, group, run in FLIGHTS:
        row = study_row(study, group, run)
        treatment, abdomen = group.split("-")
        config = configuration(CONFIG[study], treatment=treatment, abdomen=abdomen)
        f = fly(config, duration=args.replans * 0.005, seed=int(row["seed"]))
        key = f"{study}/{group}/{run}"
        data[f"{key}/seed"] = np.uint64(int(row["seed"]))
        for name in ("controls", "states", "predicted", "loss"):
            data[f"{key}/{name}"] = getattr(f, name)
        print(f"{key}: {len(f.loss)} re-plans, seed {row['seed']}, box {row['box']}")
    atomic_write(OUT, lambda path: np.savez_compressed(path, **data))
    print(f"wrote {OUT} at commit {commit}")
    return 0


def platform_reference(name: str) -> int:
    """Write ``tests/data/refly-NAME.npz`` (module docstring)."""
    import re

    from moth.controller.tracker import fly
    from moth.io import atomic_write
    from moth.study.records import manifest_design, read_manifest

    if not re.fullmatch(r"[a-z0-9][a-z0-9-]{0,30}", name):
        raise SystemExit(f"--platform: expected a short lower-case name, got {name!r}")
    ref = dict(np.load(OUT))
    n = int(ref["replans"])
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    data = {"replans": np.int64(n), "commit": np.str_(commit)}
    results = ROOT / "docs" / "results"
    keys = sorted({k.rsplit("/", 1)[0] for k in ref if k.count("/") == 3})
    for key in keys:
        study, cell, _ = key.split("/")
        config = manifest_design(read_manifest(results / study)).cell(cell).config
        seed = int(ref[f"{key}/seed"])
        f = fly(config, duration=n * config.controller.interval, seed=seed)
        data[f"{key}/seed"] = np.uint64(seed)
        for field in ("controls", "states", "predicted", "loss"):
            data[f"{key}/{field}"] = getattr(f, field)
        print(f"{key}: {n} re-plans re-flown")
    study = "paper-2022-40x10s"
    design = manifest_design(read_manifest(results / study))
    row = study_row(study, "fa-regular", 0)
    f = fly(design.cell("fa-regular").config, duration=design.duration, seed=int(row["seed"]))
    s = f.summary()
    for k in ("tracking_error_mean", "cost_of_transport_mean", "tracking_error_authors_mean"):
        data[f"full/{study}/fa-regular/0/{k}"] = np.float64(s[k])
        print(f"full {k}: {s[k]!r} here, {row[k]} in the committed study")
    path = OUT.with_name(f"refly-{name}.npz")
    atomic_write(path, lambda p: np.savez_compressed(p, **data))
    print(f"wrote {path} at commit {commit}")
    return 0


def add_from_files(specs, into=OUT) -> int:
    """Add ``STUDY/CELL/RUN=FILE`` entries (the flight's first ``replans`` re-plans) to ``into``
    (``refly.npz``, or with ``--platform NAME`` that platform's file)."""
    from moth.flight import load_flight
    from moth.io import atomic_write

    data = dict(np.load(into))
    n = int(data["replans"])
    for spec in specs:
        key, _, path = spec.partition("=")
        study, cell, run = key.split("/")
        row = study_row(study, cell, int(run))
        f = load_flight(path)
        if int(f.seed) != int(row["seed"]):
            raise SystemExit(f"{path}: seed {f.seed} is not {key}'s seed {row['seed']}")
        if len(f.loss) < n:
            raise SystemExit(f"{path}: {len(f.loss)} re-plans, fewer than {n}")
        data[f"{key}/seed"] = np.uint64(int(row["seed"]))
        data[f"{key}/controls"] = f.controls[:n]
        data[f"{key}/states"] = f.states[:n + 1]
        data[f"{key}/predicted"] = f.predicted[:n]
        data[f"{key}/loss"] = f.loss[:n]
        print(f"{key}: the first {n} re-plans of {path}")
    atomic_write(into, lambda p: np.savez_compressed(p, **data))
    print(f"wrote {into}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
