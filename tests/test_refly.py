"""A committed study flight re-flies bit for bit from its manifest (docs/results/)."""

import pathlib

import pandas as pd

from moth.controller.tracker import fly
from moth.study.design import flight_seed
from moth.study.records import manifest_design, read_manifest

RESULTS = pathlib.Path(__file__).parents[1] / "docs" / "results"


def test_a_committed_paper_flight_refies_bit_for_bit():
    """fa-regular run 0 of the committed paper-2022 study: the whole 10 s flight, flown again
    from the configuration its manifest records, gives the same per-flight means to the last
    bit (a mean over 2000 re-plans: any change of any re-plan would show)."""
    study = RESULTS / "paper-text-10x10s"
    design = manifest_design(read_manifest(study))
    cell = design.cell("fa-regular")
    row = pd.read_csv(study / "flights.csv").query("run == 0 and group == 'fa-regular'").iloc[0]
    assert int(row["seed"]) == flight_seed(design.seed, cell.name, 0)
    f = fly(cell.config, duration=design.duration, seed=int(row["seed"]))
    s = f.summary()
    for key in ("tracking_error_mean", "cost_of_transport_mean", "tracking_error_authors_mean"):
        assert s[key] == row[key], key
