"""Control-box presets: names, bounds, overrides, recorded in the result file and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from flying import flown

from moth.controller.boxes import PRESETS, ControlBox, control_box
from moth.controller.random_sampling import draw_controls
from moth.flight import load_flight, save_flight
from moth.model import params


def test_presets_and_default():
    assert set(PRESETS) == {"paper-text", "authors-code"}
    pt, ac = PRESETS["paper-text"], PRESETS["authors-code"]
    assert pt.tau_abdo == pt.tau_wing == (-1e5, 1e5) and ac.tau_wing == (-1e5, 1e5)
    assert ac.tau_abdo == (-1e6, 1e6)
    for b in (pt, ac):
        assert b.F == (0.0, 44300.0) and b.alpha == (0.0, 2 * math.pi)
    assert (pt.name, ac.name) == ("paper-text", "authors-code")
    assert ControlBox().name == "paper-text" and control_box().name == "paper-text"
    assert control_box(None) == pt and control_box(ac) is ac


def test_overrides_and_custom():
    b = control_box("authors-code", tau_wing="-5e4,5e4")
    assert b.tau_wing == (-5e4, 5e4) and b.tau_abdo == (-1e6, 1e6) and b.name == "custom"
    assert control_box("paper-text", tau_abdo=(-1e6, 1e6)).name == "authors-code"  # the bounds decide
    assert control_box("paper-text", F=None) == PRESETS["paper-text"]
    d = b.as_dict()
    assert d["name"] == "custom" and control_box(json.loads(json.dumps(d))) == b
    assert "τ_wing [-50000, 50000]" in b.describe()


@pytest.mark.parametrize("spec, kw, match", [
    ("paper", {}, "unknown preset 'paper'"),
    (3, {}, "expected a preset name"),
    ("paper-text", {"tau": (0, 1)}, "unknown bounds"),
    ("paper-text", {"tau_abdo": "1,2,3"}, "box.tau_abdo: expected LO,HI"),
    ("paper-text", {"tau_abdo": "5,-5"}, "box.tau_abdo: empty range"),
    ("paper-text", {"F": (0, float("inf"))}, "box.F: expected finite"),
])
def test_bad_box(spec, kw, match):
    with pytest.raises(ValueError, match=match):
        control_box(spec, **kw)


def test_authors_code_draws_wider_abdominal_torques():
    rng = np.random.default_rng(0)
    u = draw_controls(rng, 400, control_box("authors-code"), True)
    assert np.abs(u[:, 2]).max() > 5e5 and np.abs(u[:, 2]).max() <= 1e6
    assert np.abs(u[:, 3]).max() <= 1e5


def test_fly_records_the_box(tmp_path):
    import xarray as xr

    f = flown(params("fa"), duration=0.005, samples=10, seed=0, box="authors-code", screen_steps=4)
    assert f.box.name == "authors-code" and f.settings["box"]["tau_abdo"] == [-1e6, 1e6]
    path = save_flight(f, tmp_path / "f.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["control_box"] == "authors-code"
        assert json.loads(ds.attrs["control_box_json"])["tau_abdo"] == [-1e6, 1e6]
        assert ds.attrs["tracking_error_definition"] == "horizon-end"
    assert load_flight(path).box == PRESETS["authors-code"]


def test_cli_fly_box_and_override(tmp_path, capsys):
    from moth.cli import main

    out = tmp_path / "f.nc"
    assert main(["fly", "--duration", "0.005", "--samples", "10", "--screen-steps", "4",
                 "--box", "authors-code", "--tau-wing=-5e4,5e4", "--out", str(out), "--json",
                 "--no-progress"]) == 0
    f = load_flight(out)
    assert f.box.name == "custom" and f.box.tau_wing == (-5e4, 5e4) and f.box.tau_abdo == (-1e6, 1e6)
    capsys.readouterr()
    assert main(["fly", "--duration", "0.005", "--box", "nope", "--no-progress"]) == 2
    assert "unknown preset 'nope'" in capsys.readouterr().err
