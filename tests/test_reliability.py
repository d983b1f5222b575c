"""Issue 10: silent wrong results and pipelines that gave up on real data."""

import json
import pickle

import numpy as np
import pandas as pd
import pytest
from flying import flown
from test_stiffness import ETA, KAPPA, recording, write_trials
from test_tracks import random_walk, write_dlc

from moth import cli
from moth.experiment.stiffness import SNR_MIN, TrialRefused, analyse_directory, estimate
from moth.model import params

# ----------------------------------------------------------------------------- fly from Python


@pytest.mark.parametrize("kwargs, message", [
    ({"seed": 1.5}, "seed: expected an integer in [0, 2^64), got 1.5"),
    ({"duration": "0.01"}, "duration: expected a number of seconds in (0, inf), got '0.01'"),
    ({"horizon": float("inf")}, "horizon: expected a number of seconds in (0, 1], got inf"),
    ({"horizon": 1e300}, "horizon: expected a number of seconds in (0, 1], got 1e+300"),
    ({"weights": {"x": -1.0}}, "weights['x']: expected a number in [0, inf), got -1.0"),
    ({"weights": {"y": float("nan")}}, "weights['y']: expected a number in [0, inf), got nan"),
    ({"samples": 10**9}, "samples: a flight of 2 re-plans × 1000000000 samples needs about"),
    ({"seed": 2**64}, "seed: expected an integer in [0, 2^64)"),
])
def test_fly_refuses_bad_arguments(kwargs, message):
    with pytest.raises(ValueError) as info:
        flown(params(), **{"duration": 0.01, "samples": 5, **kwargs})
    assert message in str(info.value)


@pytest.mark.parametrize("override, named", [({"kappa": 1e100}, "kappa = 1e+100"),
                                             ({"eta": 1e300}, "eta = 1e+300")])
def test_parameters_with_non_finite_dynamics_are_named(override, named):
    with pytest.raises(ValueError, match="dynamics are not finite at the initial state") as info:
        flown(params(**override), duration=0.01, samples=5)
    assert named in str(info.value)


def test_internal_error_is_one_line_exit_70(monkeypatch, capsys):
    import moth.commands.incidence as inc

    def broken(args):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(inc, "run", broken)
    monkeypatch.delenv("MOTH_DEBUG", raising=False)
    assert cli.main(["incidence", "1/2", "1/3"]) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: RuntimeError: boom second line" in err


# ----------------------------------------------------------------------------- stiffness


def _trial(kind, freq=5.0):
    t, th, tau = recording(freq, duration=2.0)
    rng = np.random.default_rng(3)
    if kind == "constant angle":
        th = np.full_like(th, 0.3)
    elif kind == "noise-only torque":
        tau = rng.normal(0, tau.std(), tau.size)
    elif kind == "clipped torque":  # a saturated sensor: nearly a square wave
        tau = np.clip(tau, -0.1 * np.abs(tau).max(), 0.1 * np.abs(tau).max())
    elif kind == "noisy angle":
        th = th + rng.normal(0, 0.05 * th.std(), th.size)
    return t, th, tau


@pytest.mark.parametrize("kind, message", [
    ("constant angle", "angle is constant (0.3): no component at 5 Hz"),
    ("noise-only torque", "torque has no clear component at 5 Hz: signal-to-noise"),
    ("clipped torque", "torque has no clear component at 5 Hz: signal-to-noise"),
])
def test_trials_without_a_clear_drive_component_are_refused(kind, message):
    with pytest.raises(TrialRefused) as info:
        estimate(*_trial(kind), 5.0)
    assert message in str(info.value) and (kind == "constant angle" or f"< {SNR_MIN:g}" in str(info.value))


def test_mild_noise_is_kept():
    kappa, eta = estimate(*_trial("noisy angle"), 5.0)
    assert kappa == pytest.approx(KAPPA, rel=0.02) and eta == pytest.approx(ETA, rel=0.05)


def test_a_constant_trial_is_named_and_left_out(tmp_path, monkeypatch, capsys):
    """Was: kappa = -7.4e19 with exit 0."""
    freqs = [0.2, 1, 5, 10, 20, 1, 5, 10]
    write_trials(tmp_path / "lever", freqs, duration=5.0)
    bad = tmp_path / "lever" / "trial_03.csv"
    data = pd.read_csv(bad)
    data["angle"] = 0.1
    data.to_csv(bad, index=False)
    table, fit = analyse_directory(tmp_path / "lever")
    assert fit.kappa == pytest.approx(KAPPA, rel=0.01) and fit.n == 7
    assert table["used"].tolist() == [i != 3 for i in range(8)]
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.stiffness"])
    out = tmp_path / "out"
    assert cli.main(["stiffness", str(tmp_path / "lever"), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "7 trials used, 1 refused" in text and "refused trial_03.csv: angle is constant" in text
    fitj = json.loads((out / "fit.json").read_text())
    assert fitj["trials_refused"] == 1 and fitj["refused"][0]["file"] == "trial_03.csv"
    assert len(pd.read_csv(out / "trials.csv")) == 8


def test_every_trial_constant_is_an_error(tmp_path):
    """Was: kappa = 47 with a zero-width interval."""
    write_trials(tmp_path / "flat", [1, 5, 10, 20], duration=2.0)
    for p in (tmp_path / "flat").glob("trial_*.csv"):
        d = pd.read_csv(p)
        d["angle"] = 0.0
        d.to_csv(p, index=False)
    with pytest.raises(ValueError, match=r"0 used, 4 refused: trial_00\.csv: angle is constant"):
        analyse_directory(tmp_path / "flat")


# ----------------------------------------------------------------------------- tracks


def _gappy_set(root, n=300):
    """A DeepLabCut-like set: jittered flights with every 17th frame below threshold.

    Group "sham" in .h5 with DeepLabCut's _meta.pickle (fps 100), group
    "restricted" in .csv; plus a track too short to analyse and one with a
    non-numeric likelihood cell.
    """
    rng = np.random.default_rng(0)
    for g, k in (("sham", 0), ("restricted", 1)):
        (root / g).mkdir(parents=True)
        for i in range(3):
            t = np.arange(n) / 100
            xy = np.column_stack([300 + 80 * np.cos((1 + k) * t + i), 200 + 60 * np.sin(2 * t)])
            xy += rng.normal(0, 0.8, xy.shape)  # tracker jitter [px]
            lik = rng.uniform(0.95, 1.0, n)
            lik[::17] = 0.2  # every 17th frame lost
            stem = f"moth{i}DLC_resnet50_mothMay1shuffle1_100000"
            if g == "sham":
                write_dlc(root / g / f"{stem}.h5", {"head": (xy, lik)})
                meta = {"data": {"fps": 100.0, "nframes": n, "frame_dimensions": (480, 640)}}
                (root / g / f"{stem}_meta.pickle").write_bytes(pickle.dumps(meta))
            else:
                write_dlc(root / g / f"{stem}.csv", {"head": (xy, lik)})
    write_dlc(root / "restricted" / "short.csv", {"head": (random_walk(12, 1), np.ones(12))})
    bad = write_dlc(root / "sham" / "bad.csv", {"head": (random_walk(n, 2), np.ones(n))})
    lines = bad.read_text().splitlines()
    lines[50] = ",".join(lines[50].split(",")[:3] + ["high"])
    bad.write_text("\n".join(lines) + "\n")


def test_gappy_dlc_set_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.tracks"])
    _gappy_set(tmp_path / "set")
    out = tmp_path / "out"
    argv = ["tracks", str(tmp_path / "set"), "--out", str(out), "--scale", "0.01",
            "--max-gap", "2", "--smooth", "savgol", "--smooth-window", "7"]
    # the CSV group has no metadata: without --fps those tracks are skipped, the .h5 ones read 100
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "3 tracks analysed, 5 skipped" in text and "no frame rate" in text
    assert cli.main([*argv, "--fps", "100"]) == 0
    text = capsys.readouterr().out
    assert "6 tracks analysed, 2 skipped" in text
    assert "skipped" in text and "short.csv" in text and "bad.csv" in text
    table = pd.read_csv(out / "metrics.csv")
    assert len(table) == 6 and set(table["treatment"]) == {"sham", "restricted"}
    assert {"rms_velocity [cm/s]", "rms_acceleration [cm/s^2]", "duration [s]",
            "spectral_intercept [log10 cm^2/Hz]"} <= set(table.columns)
    assert table["rms_velocity [cm/s]"].notna().all() and table["spectral_slope"].notna().all()
    assert set(table["fps_source"]) == {"given"} and (table["fps"] == 100).all()
    skipped = pd.read_csv(out / "skipped.csv")
    reasons = dict(zip(skipped["file"].map(lambda f: f.rsplit("/", 1)[1]), skipped["reason"]))
    assert "non-numeric" in reasons["bad.csv"] and "too short" in reasons["short.csv"]
    settings = json.loads((out / "settings.json").read_text())
    assert settings["max_gap_frames"] == 2 and settings["smooth"] == "savgol"
    assert settings["smooth_window_frames"] == 7 and settings["polyorder"] == 2
    assert settings["unit"] == "cm" and settings["tracks_skipped"] == 2
    assert len(pd.read_csv(out / "tests.csv")) == 7
    # without gap filling the every-17th-frame gaps leave no 40-frame window: skipped, not aborted
    assert cli.main([*argv[:4], "--fps", "100", "--max-gap", "0", "--strict"]) == 2
    assert "no 40-frame segment" in capsys.readouterr().err


def test_metadata_fps_and_strict(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.tracks"])
    _gappy_set(tmp_path / "set")
    assert cli.main(["tracks", str(tmp_path / "set" / "sham"), "--out", str(tmp_path / "o"),
                     "--strict"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.csv" in err and "--strict" in err
    (tmp_path / "set" / "sham" / "bad.csv").unlink()
    assert cli.main(["tracks", str(tmp_path / "set" / "sham"), "--out", str(tmp_path / "o")]) == 0
    table = pd.read_csv(tmp_path / "o" / "metrics.csv")
    assert set(table["fps_source"]) == {"metadata"} and "rms_velocity [px/s]" in table.columns


def test_rerun_leaves_no_stale_file(tmp_path, monkeypatch, capsys):
    """Was: a rerun with one group kept the earlier tests.csv beside the new metrics."""
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.tracks"])
    _gappy_set(tmp_path / "set")
    out = tmp_path / "out"
    (out).mkdir()
    (out / "mine.txt").write_text("the user's own file")
    assert cli.main(["tracks", str(tmp_path / "set"), "--out", str(out), "--fps", "100"]) == 0
    assert (out / "tests.csv").exists() and (out / "skipped.csv").exists()
    (tmp_path / "set" / "sham" / "bad.csv").unlink()
    (tmp_path / "set" / "restricted" / "short.csv").unlink()
    assert cli.main(["tracks", str(tmp_path / "set" / "restricted"), "--out", str(out),
                     "--fps", "100"]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in out.iterdir())
    assert names == [".moth-outputs.json", "metrics.csv", "metrics.png", "mine.txt",
                     "settings.json", "skipped.csv", "tracks.png"]  # no stale tests.csv
    assert len(pd.read_csv(out / "metrics.csv")) == 3
    assert pd.read_csv(out / "skipped.csv").empty  # written, empty: nothing skipped this time
