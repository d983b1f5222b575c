"""Small synthetic data sets in the formats the experimental analyses read.

For trying the analyses (the walkthrough notebook, the demo) without
recordings: DeepLabCut track files (:func:`write_dlc_tracks`) and a folder of
sinusoidal lever trials with a known κ and η (:func:`write_lever_trials`).
Nothing here is a measurement.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["lever_recording", "write_dlc_track", "write_dlc_tracks", "write_lever_trials"]

_SCORER = "DLC_synthetic"


def write_dlc_track(path, xy, likelihood=None, bodypart: str = "head") -> Path:
    """Write one single-animal DeepLabCut CSV (three header rows) of ``xy`` [px].

    Parameters
    ----------
    path : path ending in ``.csv``
    xy : array, shape (N, 2)
        Positions per frame [px].
    likelihood : array, shape (N,), optional
        Default 1 everywhere.
    bodypart : str
    """
    import pandas as pd

    xy = np.asarray(xy, float)
    lik = np.ones(len(xy)) if likelihood is None else np.asarray(likelihood, float)
    cols = pd.MultiIndex.from_tuples([(_SCORER, bodypart, c) for c in ("x", "y", "likelihood")],
                                     names=["scorer", "bodyparts", "coords"])
    path = Path(path)
    pd.DataFrame(np.column_stack([xy, lik]), columns=cols).to_csv(path)
    return path


def write_dlc_tracks(folder, groups=("sham", "restricted"), per_group: int = 4,
                     frames: int = 300, step=(2.0, 4.0), seed: int = 0) -> Path:
    """A folder with one subfolder per group of random-walk tracks (``moth tracks`` input).

    Group ``k`` takes steps of standard deviation ``step[k]`` px per frame, so the
    groups differ in RMS velocity and acceleration. Returns ``folder``.
    """
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    for g, sd in zip(groups, step):
        (folder / g).mkdir(parents=True, exist_ok=True)
        for i in range(per_group):
            xy = 300.0 + np.cumsum(rng.normal(0.0, sd, (frames, 2)), axis=0)
            write_dlc_track(folder / g / f"{g}-{i + 1:02d}.csv", xy)
    return folder


def lever_recording(freq: float, kappa: float = 23000.0, eta: float = 14075.8,
                    inertia: float = 7.9588, duration: float = 10.0, fs: float = 500.0,
                    amplitude: float = math.radians(6.78), noise: float = 0.003, seed: int = 0):
    """A sinusoidal lever trial: θ = A sin ωt; τ = κ θ + η θ' + I θ'' plus noise.

    Parameters in CGS: κ [dyn·cm/rad], η [dyn·cm·s/rad], I [g·cm²]; ``freq`` and
    ``fs`` [Hz], ``duration`` [s], ``amplitude`` [rad]. Returns (time [s], angle
    [rad], torque [dyn·cm]).
    """
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration * fs)) / fs
    w = 2 * math.pi * freq
    s, c = np.sin(w * t), np.cos(w * t)
    tau = amplitude * ((kappa - inertia * w**2) * s + eta * w * c)
    tau = tau + rng.normal(0.0, noise * tau.std(), t.size)
    theta = amplitude * s + rng.normal(0.0, noise * amplitude, t.size)
    return t, theta, tau


def write_lever_trials(folder, freqs=(0.2, 1, 5, 10, 20), specimens: int = 2, seed: int = 0,
                       **recording) -> Path:
    """A ``moth stiffness`` folder: ``trials.csv`` and one CSV per (specimen, frequency).

    ``recording`` is passed to :func:`lever_recording` (e.g. ``kappa=``). Returns ``folder``.
    """
    import pandas as pd

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for m in range(specimens):
        for f in freqs:
            t, th, tau = lever_recording(f, seed=seed + 100 * m + len(rows), **recording)
            name = f"m{m + 1}_{f:g}hz.csv"
            pd.DataFrame({"time": t, "angle": th, "torque": tau}).to_csv(folder / name,
                                                                         index=False)
            rows.append({"file": name, "frequency_hz": f, "specimen": f"m{m + 1}"})
    pd.DataFrame(rows).to_csv(folder / "trials.csv", index=False)
    return folder
