"""CLI round trip: fly, read the result file back, plot it."""

import json

import numpy as np
import pytest
from flying import flown

from moth.cli import main
from moth.flight import load_flight, save_flight
from moth.io import ResultFileError


def test_fly_read_back_plot(tmp_path, capsys):
    out = tmp_path / "f.nc"
    rc = main(["fly", "--treatment", "fs", "--abdomen", "reduced", "--duration", "0.02",
               "--samples", "40", "--seed", "5", "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["group"] == "fs-reduced" and summary["replans"] == 4
    f = load_flight(out)
    # the file's own counts; certified: a few of 40 (all 40 would be the brute force)
    assert (summary["refined_min"], summary["refined_max"]) == (f.refined.min(), f.refined.max())
    assert summary["refined_max"] < 40 and len(f.refined) == 4
    assert f.params.group == "fs-reduced" and f.seed == 5
    assert summary["tracking_error_mean"] == pytest.approx(float(np.mean(f.tracking_error)))
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["x"].attrs["units"] == "cm" and ds["thetad"].attrs["units"] == "rad s-1"
        assert "generated_hash" in ds.attrs and "moth_version" in ds.attrs
        assert ds.attrs["param_treatment"] == "fs" and ds.attrs["setting_samples"] == 40
    assert main(["plot", str(out), "--out", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_corrupt_and_truncated_files_are_named(tmp_path):
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"not a netcdf file")
    with pytest.raises(ResultFileError, match="bad.nc"):
        load_flight(bad)
    
    from moth.model import params

    good = save_flight(flown(params(), duration=0.01, samples=10), tmp_path / "good.nc")
    data = good.read_bytes()
    trunc = tmp_path / "trunc.nc"
    trunc.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultFileError, match="trunc.nc"):
        load_flight(trunc)


@pytest.mark.parametrize("argv, match", [
    (["--samples", "0"], "samples"),
    (["--horizon", "0"], "horizon"),
    (["--execute", "2"], "execute"),
    (["--treatment", "xx"], "treatment"),
])
def test_fly_bad_options(argv, match, capsys):
    assert main(["fly", "--duration", "0.01", *argv]) == 2
    assert match in capsys.readouterr().err


def test_fly_saves_the_flight_so_far_when_every_sample_diverges(tmp_path, monkeypatch, capsys):
    """`moth fly` writes the partial flight (complete = False) and exits 1 on FlightError."""
    from moth.configuration import configuration
    from moth.controller import tracker as control
    from moth.model import params

    partial = control.fly(configuration(params=params(), samples=10), duration=0.01, seed=2)
    partial.complete = False

    def failing(*args, **kwargs):
        raise control.FlightError("re-plan 2: all 10 samples diverged", partial)

    monkeypatch.setattr(control, "fly", failing)
    out = tmp_path / "partial.nc"
    assert main(["fly", "--duration", "0.02", "--samples", "10", "--out", str(out)]) == 1
    assert "saving the flight so far" in capsys.readouterr().err
    back = load_flight(out)
    assert back.complete is False and len(back.loss) == len(partial.loss)


def test_fly_without_out_saves_to_a_named_file_and_says_so(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["fly", "--duration", "0.1", "--samples", "10", "--seed", "3",
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "wrote flight-fa-regular-seed3.nc" in out
    assert "body lengths" in out and "(dimensionless)" in out
    assert load_flight(tmp_path / "flight-fa-regular-seed3.nc").seed == 3


def test_very_short_duration_warns(tmp_path, capsys):
    out = tmp_path / "f.nc"
    assert main(["fly", "--duration", "0.006", "--samples", "10", "--out", str(out),
                 "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert ("duration 0.006 s is not a whole number of 5 ms re-plans; flying 2 re-plans = "
            "0.01 s") in err
    assert "too short to show tracking" in err
    assert len(load_flight(out).loss) == 2
    assert main(["fly", "--duration", "0.2", "--samples", "10", "--out", str(out),
                 "--no-progress"]) == 0
    assert "warning" not in capsys.readouterr().err  # 40 whole re-plans: no warning


def test_progress_off_a_terminal_is_plain_lines(tmp_path, capsys):
    assert main(["fly", "--duration", "0.1", "--samples", "10", "--out", str(tmp_path / "f.nc")]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err
    assert "fa-regular: 20/20 replans (100 %)" in err
