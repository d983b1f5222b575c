"""Small synthetic data sets in the formats the experimental analyses read.

For trying the analyses (the walkthrough notebook, ``moth synthetic``) without
recordings: DeepLabCut track files (:func:`write_dlc_tracks`) and a folder of
sinusoidal lever trials with a known κ and η (:func:`write_lever_trials`);
:func:`write_synthetic` writes both into a new folder as one set. Nothing here
is a measurement.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["lever_recording", "write_dlc_track", "write_dlc_tracks", "write_lever_trials",
           "write_synthetic"]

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
                     frames: int = 300, step=None, seed: int = 0) -> Path:
    """A folder with one subfolder per group of random-walk tracks (``moth tracks`` input).

    Group ``k`` takes steps of standard deviation ``step[k]`` px per frame (default
    2, 4, 6, ... px), so the groups differ in RMS velocity and acceleration. Each
    track is ``<group>/<group>-01.csv``, ... Returns ``folder``.
    """
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    if step is None:
        step = [2.0 * (k + 1) for k in range(len(groups))]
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


def write_synthetic(out, groups=("sham", "restricted"), per_group: int = 6, frames: int = 300,
                    seed: int = 0, kappa: float = 23000.0, specimens: int = 2) -> dict:
    """Write a made-up experiment into the new (or empty) folder ``out``, as one set.

    ``out/tracks/<group>/<group>-NN.csv``: DeepLabCut single-animal CSVs of the body part
    ``head``, random walks in px (:func:`write_dlc_tracks`; no frame rate is recorded:
    give ``moth tracks --fps 100``, the paper's camera). ``out/lever/``: ``trials.csv``
    and one sinusoidal trial per specimen and frequency (0.2, 1, 5, 10 and 20 Hz, 10 s
    at 500 samples/s) with a true κ of ``kappa`` (:func:`write_lever_trials`).

    Parameters
    ----------
    out : path
        A folder that does not exist or is empty (nothing is ever written over files).
    groups : sequence of str
        One to eight distinct group names (plain folder names).
    per_group : int
        Tracks per group, 1 to 1000.
    frames : int
        Frames per track, 50 to 100 000 (at 100 frames/s, 0.5 s to 1000 s).
    seed : int
        Seed of every random draw, in [0, 2^64).
    kappa : float
        True κ of the lever trials [dyn·cm/rad], in (0, 1e9].
    specimens : int
        Lever specimens, 1 to 100.

    Returns
    -------
    dict
        ``tracks`` and ``lever`` (the two folders), ``track_files`` and ``trial_files``
        (how many of each were written).

    Raises
    ------
    ValueError
        A bad argument (named), or an ``out`` that holds files.
    """
    import os
    import shutil
    import tempfile

    from moth import validate

    out = validate.output_dir("--out", out)
    if out.is_dir() and any(out.iterdir()):
        raise ValueError(f"--out: {out} is not empty; expected a new or empty folder (synthetic "
                         "data is never written over files)")
    groups = [str(g) for g in (groups if not isinstance(groups, str) else [groups])]
    if not 1 <= len(groups) <= 8:
        raise ValueError(f"groups: expected one to eight group names, got {len(groups)}")
    for g in groups:
        if g in ("", ".", "..") or g.startswith(".") or "/" in g or "\\" in g or "\0" in g:
            raise ValueError(f"groups: {g!r} is not a plain folder name; expected e.g. sham")
    if len(set(groups)) != len(groups):
        raise ValueError(f"groups: a name is given twice ({', '.join(groups)}); expected distinct "
                         "names")
    per_group = validate.integer("per_group", per_group, low=1, high=1000)
    frames = validate.integer("frames", frames, low=50, high=100_000)
    seed = validate.seed("seed", seed)
    kappa = validate.number("kappa", kappa, low=0, low_open=True, high=1e9, unit="dyn*cm/rad")
    specimens = validate.integer("specimens", specimens, low=1, high=100)
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.synthetic-", dir=parent))
    try:
        write_dlc_tracks(stage / "tracks", groups=groups, per_group=per_group, frames=frames,
                         seed=seed)
        write_lever_trials(stage / "lever", specimens=specimens, seed=seed, kappa=kappa)
        os.chmod(stage, 0o777 & ~_umask())
        os.replace(stage, out)  # an empty out is replaced; a set is never half-written
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return {"tracks": out / "tracks", "lever": out / "lever",
            "track_files": len(groups) * per_group,
            "trial_files": len(list((out / "lever").glob("m*_*hz.csv")))}


def _umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask
