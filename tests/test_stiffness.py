"""Tests of moth.experiment.stiffness and `moth stiffness`: synthetic lever recordings."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from moth import cli
from moth.experiment.stiffness import (
    ABDOMEN_INERTIA,
    PAPER_FREQUENCIES,
    _amplitude,
    abdomen_inertia,
    analyse_directory,
    estimate,
    fit_kappa,
)

KAPPA, ETA = 23000.0, 14075.8  # dyn*cm/rad, dyn*cm*s/rad (Table A2)
FS, DURATION = 1000.0, 15.0  # Hz, s (the paper's recordings)
AMPLITUDE = np.deg2rad(13.56) / 2  # rad (the 5 V sweep)


def recording(freq, kappa=KAPPA, eta=ETA, inertia=ABDOMEN_INERTIA, duration=DURATION,
              noise=0.003, seed=0, amplitude=AMPLITUDE, phase=0.4, rest=0.05):
    """theta = rest + A sin(wt + phase); tau = kappa (theta - rest) + eta theta' + I theta''."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration * FS)) / FS
    w = 2 * np.pi * freq
    s, c = np.sin(w * t + phase), np.cos(w * t + phase)
    theta = rest + amplitude * s
    tau = kappa * amplitude * s + eta * amplitude * w * c - inertia * amplitude * w**2 * s
    tau = tau + 30.0 + rng.normal(0, noise * tau.std(), t.size)  # offset + noise
    theta = theta + rng.normal(0, noise * amplitude, t.size)
    return t, theta, tau


def test_default_inertia_from_table_a2():
    mass = 0.4 * 4 / 3 * math.pi * 1.9 * 0.75**2
    assert abdomen_inertia(about="centre") == pytest.approx(mass * (1.9**2 + 0.75**2) / 5)
    assert ABDOMEN_INERTIA == pytest.approx(mass * (1.9**2 + 0.75**2) / 5 + mass * 1.9**2)
    assert ABDOMEN_INERTIA == pytest.approx(7.9588, abs=1e-4)


@pytest.mark.parametrize("freq", PAPER_FREQUENCIES)
def test_recovers_kappa_and_eta_within_one_percent(freq):
    kappa, eta = estimate(*recording(freq, seed=int(freq * 10)), freq, ABDOMEN_INERTIA)
    assert kappa == pytest.approx(KAPPA, rel=0.01)
    assert eta == pytest.approx(ETA, rel=0.01)


def test_inertia_enters_as_i_omega_squared():
    t, th, tau = recording(5.0, noise=0.0)
    k0, _ = estimate(t, th, tau, 5.0, 0.0)
    k1, _ = estimate(t, th, tau, 5.0, ABDOMEN_INERTIA)
    assert k1 - k0 == pytest.approx(ABDOMEN_INERTIA * (2 * np.pi * 5.0) ** 2, rel=1e-9)
    assert k1 == pytest.approx(KAPPA, rel=1e-9)


def test_trims_to_whole_cycles():
    # 0.2 Hz for 14.3 s: 2 whole cycles (10 s) are used. A second harmonic in the torque is
    # orthogonal to the fundamental over whole cycles only, so without trimming it leaks in.
    t, th, tau = recording(0.2, duration=14.3, noise=0.0, kappa=5000.0, eta=300.0)
    tau = tau + 0.3 * tau.std() * np.sin(2 * np.pi * 0.4 * t + 1.0)
    kappa, eta = estimate(t, th, tau, 0.2, ABDOMEN_INERTIA)
    assert kappa == pytest.approx(5000.0, rel=1e-9) and eta == pytest.approx(300.0, rel=1e-9)
    kappa_one, _ = estimate(t[:5000], th[:5000], tau[:5000], 0.2, ABDOMEN_INERTIA)
    assert kappa_one == pytest.approx(5000.0, rel=1e-9)  # exactly one cycle
    w = 2 * np.pi * 0.2  # sanity: projecting over all 14.3 s would be biased
    ratio = _amplitude(t, tau, w) / _amplitude(t, th, w)
    assert abs(ratio.imag / w - 300.0) > 3.0 and abs(ratio.real + ABDOMEN_INERTIA * w**2 - 5000) > 5


def test_less_than_one_cycle_is_an_error():
    t, th, tau = recording(0.2, duration=4.0)
    with pytest.raises(ValueError, match="less than one whole cycle at 0.2 Hz"):
        estimate(t, th, tau, 0.2, ABDOMEN_INERTIA)


@pytest.mark.parametrize("bad, match", [
    ({"freq": -1.0}, "frequency must be positive"),
    ({"cut": 10}, "one length"),
    ({"nan": True}, "NaN"),
])
def test_estimate_input_errors(bad, match):
    t, th, tau = recording(1.0, duration=2.0)
    if bad.get("nan"):
        tau[3] = np.nan
    with pytest.raises(ValueError, match=match):
        estimate(t, th[bad.get("cut", 0):], tau, bad.get("freq", 1.0), ABDOMEN_INERTIA)


def test_fit_recovers_zero_frequency_value():
    freqs = np.repeat(PAPER_FREQUENCIES, 3)
    kappas = [estimate(*recording(f, seed=i), f, ABDOMEN_INERTIA)[0] for i, f in enumerate(freqs)]
    fit = fit_kappa(freqs, kappas)
    assert fit.kappa == pytest.approx(KAPPA, rel=0.01)
    assert fit.ci[0] < KAPPA < fit.ci[1] and fit.dof == 12 and fit.degree == 2
    # a known quadratic trend in frequency is removed exactly
    trend = 23000 + 150 * freqs - 4 * freqs**2
    exact = fit_kappa(freqs, trend)
    assert exact.kappa == pytest.approx(23000, rel=1e-10)
    np.testing.assert_allclose(exact.coefficients, [23000, 150, -4], rtol=1e-8, atol=1e-8)
    assert exact(10.0) == pytest.approx(23000 + 1500 - 400)


def test_fit_confidence_interval_coverage():
    rng = np.random.default_rng(11)
    f = np.repeat(PAPER_FREQUENCIES, 3)
    truth = 23000 + 150 * f - 4 * f**2
    reps = 2000
    hits = sum(
        lo <= 23000 <= hi
        for lo, hi in (fit_kappa(f, truth + rng.normal(0, 800, f.size)).ci for _ in range(reps))
    )
    # t-based 95 % interval, dof 12: a z interval would cover ~92.8 %
    assert 0.935 < hits / reps < 0.965


def test_fit_input_errors():
    with pytest.raises(ValueError, match="3 distinct frequencies"):
        fit_kappa([1, 1, 5, 5], [1, 2, 3, 4])
    with pytest.raises(ValueError, match="more than 3 trials"):
        fit_kappa([1, 5, 10], [1, 2, 3])


def write_trials(folder, freqs, duration=DURATION):
    folder.mkdir()
    rows = []
    for i, f in enumerate(freqs):
        t, th, tau = recording(f, seed=100 + i, duration=duration)
        name = f"trial_{i:02d}.csv"
        pd.DataFrame({"time": t, "angle": th, "torque": tau}).to_csv(folder / name, index=False)
        rows.append({"file": name, "frequency_hz": f, "amplitude": 13.56, "specimen": f"m{i % 2}"})
    pd.DataFrame(rows).to_csv(folder / "trials.csv", index=False)


def test_directory_and_cli_round_trip(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.stiffness"])
    freqs = [0.2, 1, 5, 10, 20, 0.2, 1, 5, 10, 20]
    write_trials(tmp_path / "lever", freqs)
    table, fit = analyse_directory(tmp_path / "lever")
    assert len(table) == 10 and set(table.columns) >= {"file", "specimen", "kappa", "eta"}
    assert fit.kappa == pytest.approx(KAPPA, rel=0.01)
    out = tmp_path / "out"
    assert cli.main(["stiffness", str(tmp_path / "lever"), "--out", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["fit"]["kappa"] == pytest.approx(fit.kappa)
    assert res["trials"] == 10 and res["per_specimen"]["n"] == 2
    assert json.loads((out / "fit.json").read_text()) == res
    assert len(pd.read_csv(out / "trials.csv")) == 10 and (out / "kappa.png").stat().st_size > 0
    assert cli.main(["stiffness", str(tmp_path / "lever"), "--inertia", "0"]) == 0
    low = capsys.readouterr().out
    assert "kappa(0 Hz)" in low and "I = 0 g*cm^2" in low


def test_directory_errors_name_the_file(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.stiffness"])
    assert cli.main(["stiffness", str(tmp_path)]) == 2
    assert "trials.csv: not found" in capsys.readouterr().err
    write_trials(tmp_path / "short", [0.2, 1, 5, 10], duration=3.0)
    with pytest.raises(ValueError, match=r"trial_00\.csv: recording of 3 s holds less than one whole"):
        analyse_directory(tmp_path / "short")
    bad = tmp_path / "bad"
    write_trials(bad, [1, 5, 10, 20], duration=1.0)
    pd.DataFrame({"time": [0, 1], "angle": [0, 1]}).to_csv(bad / "trial_02.csv", index=False)
    with pytest.raises(ValueError, match=r"trial_02\.csv: missing column\(s\) \['torque'\]"):
        analyse_directory(bad)


def test_abdomen_inertia_is_the_models_spheroid():
    """One spheroid formula: the lever analysis uses moth.model's (docs/decisions.md §D2)."""
    from moth.model import params

    p = params()
    assert abdomen_inertia(about="centre") == p.I2
    assert abdomen_inertia() == p.I2 + p.m2 * p.L2**2
