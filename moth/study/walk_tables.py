"""The flight tables of a walk folder, point by point.

A point's flights are read from one of three places (:func:`point_tables`):

- its flight files, ``points/<label>/flights`` (a walk being flown);
- its carried table, ``points/<label>/carried.csv``: the point's rows carried in from a
  committed table of the same walk (:func:`moth.study.walk.run_walk` ``carry``);
- the walk's ``flights.csv`` (a committed walk, which has no ``points`` folder).

Every table is checked against the point's design (:func:`moth.study.stats.read_flights_csv`
or :func:`moth.study.stats.flight_table`). This module reads tables only: the plan of a walk
is :mod:`moth.study.walk`'s, its report :mod:`moth.study.walk_report`'s.
"""

from __future__ import annotations

import pathlib
import tempfile

from moth.study import stats

__all__ = ["CARRIED", "expected_flights", "flight_counts", "no_flights", "point_designs",
           "point_tables"]

#: A point's flights carried in as a table from another folder of its walk.
CARRIED = "carried.csv"


def point_designs(record, plan) -> dict:
    """``{label: design}``: each point's study design (the paper's, at the walk's scale)."""
    from moth.study.design import paper_design

    sc = record["scale"]
    return {p.label: paper_design(p.config, runs=int(sc["runs"]), duration=float(sc["duration"]),
                                  seed=int(sc["seed"]), samples=int(sc["samples"]))
            for p in plan.points}


def point_tables(folder, plan, designs) -> tuple:
    """``({label: flight table}, read_table)`` of the points of ``plan`` in a walk folder.

    A walk being flown (it has a ``points`` folder) is read from its flight files
    (``points/<label>/flights``), or from a point's carried table
    (``points/<label>/carried.csv``, :func:`moth.study.walk.run_walk` ``carry``): a point
    with neither has no flight yet, whatever a ``flights.csv`` of an earlier report says. A
    committed walk (no ``points`` folder) is read from its ``flights.csv``, checked row by
    row against each point's design, as a study's; ``read_table`` says whether that file
    was read (it is then an input). A point holding both flight files and a carried table
    is refused."""
    import pandas as pd

    from moth.study.paths import study_path

    folder = pathlib.Path(folder)
    tables = {}
    combined, csv = folder / "flights.csv", None
    flights = {p.label: study_path(study_path(folder, *p.folder.split("/"), kind="folder",
                                              what="a walk's point"), "flights", kind="folder")
               for p in plan.points}
    # a walk being flown (it has its points' folders), not a committed one: its flight files
    # are its flights, and a point without them is not started (never read from a
    # flights.csv an earlier report of it wrote)
    flying = study_path(folder, "points", kind="folder").is_dir()
    for p in plan.points:
        carried = study_path(folder, *p.folder.split("/"), CARRIED, what="a point's carried table")
        if flights[p.label].is_dir():
            if carried.is_file():
                raise ValueError(f"{carried.parent}: point {p.label} holds flight files and a "
                                 f"carried table ({CARRIED}); expected one of them")
            tables[p.label] = stats.flight_table(flights[p.label].parent, designs[p.label])
            continue
        if carried.is_file():  # carried in from another folder of this walk (run_walk carry)
            tables[p.label] = stats.read_flights_csv(carried, designs[p.label])
            continue
        if flying:
            tables[p.label] = no_flights()
            continue
        if csv is None:
            combined = study_path(folder, "flights.csv", what="the walk's flight table")
            if not combined.is_file():
                raise FileNotFoundError(f"{flights[p.label]} does not exist and there is no "
                                        f"{combined}: no flights for point {p.label}")
            csv = pd.read_csv(combined, dtype={"seed": str, "cell": str, "point": str})
            if "point" not in csv.columns:
                raise ValueError(f"{combined}: no column 'point'; expected a walk's flights.csv")
        rows = csv[csv["point"] == p.label].drop(columns=["point"])
        if rows.empty:  # a walk in progress, reported before this point was flown
            tables[p.label] = no_flights()
            continue
        with tempfile.TemporaryDirectory() as tmp:
            path = pathlib.Path(tmp) / "flights.csv"
            rows.to_csv(path, index=False)
            try:
                tables[p.label] = stats.read_flights_csv(path, designs[p.label])
            except ValueError as exc:
                raise ValueError(f"{combined} (point {p.label}): "
                                 f"{str(exc).removeprefix(str(path) + ': ')}") from None
    return tables, csv is not None


def no_flights():
    """An empty flight table (a point not started)."""
    import pandas as pd

    return pd.DataFrame([], columns=stats.columns())


def expected_flights(design) -> int:
    """How many flights a point's design holds (cells × runs)."""
    return len(design.cells) * design.runs


def flight_counts(designs, tables) -> dict:
    """Per point label: ``(flights there, flights of its design)``; a point is flown, and
    analysed, when the two are equal."""
    return {label: (len(tables[label]), expected_flights(d)) for label, d in designs.items()}
