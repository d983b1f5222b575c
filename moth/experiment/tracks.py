"""Free-flight tracks: the :class:`Track` record and DeepLabCut loading.

The paper tracked the moth's head with DeepLabCut at 100 frames/s.
:func:`load_dlc` reads one body part from a DeepLabCut ``.h5`` or ``.csv`` file
(checking the CSV header first) into a :class:`Track`, an ``(N, 2)`` array of
positions with its frame rate. The path metrics computed from such an array
live in :mod:`moth.experiment.path_metrics`; they are re-exported here, where the public
API first promised them (``moth.experiment.tracks.metrics``, ``moth.experiment.tracks.rms_velocity``, ...).

Positions are in pixels or, with ``scale`` (cm per pixel), in centimetres;
every length in the results is in the track's unit (:attr:`Track.unit`).
Missing points are NaN throughout. :func:`clean` fills short gaps and smooths
with :mod:`movement.filtering`.
"""

from __future__ import annotations

import csv
import pickle
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

# The path metrics live in moth.experiment.path_metrics; re-exported for the public API.
from moth.experiment.path_metrics import (
    TORTUOSITY_WINDOW,
    SpectrumResult,
    box_dimension,
    duration,
    metrics,
    quiet_movement,
    rms_acceleration,
    rms_velocity,
    spectrum,
    tortuosity,
)

__all__ = [
    "SMOOTHING",
    "TORTUOSITY_WINDOW",
    "SpectrumResult",
    "Track",
    "box_dimension",
    "clean",
    "dlc_metadata_fps",
    "duration",
    "load_dlc",
    "metrics",
    "rms_acceleration",
    "rms_velocity",
    "spectrum",
    "tortuosity",
]


@dataclass(frozen=True)
class Track:
    """One tracked body part.

    Attributes
    ----------
    xy : ndarray, shape (N, 2)
        Positions per frame, in pixels or (when loaded with ``scale``) cm.
        NaN where the point was missing or under the likelihood threshold.
    fps : float
        Frame rate, frames/s.
    time : ndarray, shape (N,)
        Frame times in s, ``arange(N) / fps``.
    source : pathlib.Path or None
        The file the track came from.
    bodypart : str
        The DeepLabCut body part.
    individual : str or None
        The individual as movement names it (``"individual_0"`` for
        single-animal files).
    likelihood : float or None
        The likelihood threshold applied when loading.
    unit : str
        Length unit of ``xy``: ``"px"`` or ``"cm"``.
    fps_source : str
        Where ``fps`` came from: ``"given"`` or ``"metadata"`` (DeepLabCut's
        ``_meta.pickle``).
    processing : dict
        What :func:`clean` did (gap filling, smoothing), with its settings.
    """

    xy: np.ndarray
    fps: float
    time: np.ndarray
    source: Path | None = None
    bodypart: str = "head"
    individual: str | None = None
    likelihood: float | None = None
    unit: str = "px"
    fps_source: str = "given"
    processing: dict = field(default_factory=dict)

    def metrics(self, window: int = TORTUOSITY_WINDOW) -> dict:
        """:func:`metrics` of this track; errors name the source file."""
        try:
            return metrics(self.xy, self.fps, window=window)
        except ValueError as exc:
            raise ValueError(f"{self.source}: {exc}") from None


# --------------------------------------------------------------------------- loading

_HEADER_ROWS = {
    3: ("scorer", "bodyparts", "coords"),
    4: ("scorer", "individuals", "bodyparts", "coords"),
}


def _check_csv_header(path: Path) -> None:
    """Raise ValueError naming ``path`` unless it has a DeepLabCut header."""
    with open(path, newline="") as fh:
        rows = [row for _, row in zip(range(4), csv.reader(fh))]
    firsts = tuple(r[0].strip().lower() if r else "" for r in rows)
    if firsts[:1] != ("scorer",):
        raise ValueError(
            f"{path}: malformed DeepLabCut header: first cell is {firsts[:1] or '(empty file)'}, "
            "expected 'scorer'"
        )
    kind = 4 if len(firsts) > 1 and firsts[1] == "individuals" else 3
    expected = _HEADER_ROWS[kind]
    if firsts[:kind] != expected:
        raise ValueError(
            f"{path}: malformed DeepLabCut header: first column reads {list(firsts[:kind])}, "
            f"expected {list(expected)} (single-animal: 3 rows, multi-animal: 4 rows)"
        )
    coords = [c.strip() for c in rows[kind - 1][1:]]
    if len(coords) == 0 or len(coords) % 3 or any(
        tuple(coords[i : i + 3]) != ("x", "y", "likelihood") for i in range(0, len(coords), 3)
    ):
        raise ValueError(
            f"{path}: malformed DeepLabCut header: the 'coords' row must repeat "
            f"x, y, likelihood; found {coords[:6]}..."
        )


class _PlainUnpickler(pickle.Unpickler):
    """Unpickles plain data only (dicts, lists, numbers, strings): never imports or runs code."""

    def find_class(self, module, name):
        raise pickle.UnpicklingError(f"refusing {module}.{name} in a metadata file")


def dlc_metadata_fps(path) -> float | None:
    """The frame rate in DeepLabCut's ``<name>_meta.pickle`` beside ``path``, if there is one.

    DeepLabCut writes ``<video>DLC_<scorer>_meta.pickle`` next to the ``.h5``
    with ``{"data": {"fps": ...}}``; a ``_filtered`` file shares its
    unfiltered name's metadata. Only plain data is unpickled (no classes); a
    file that needs more, or holds no positive finite fps, counts as absent.

    Returns
    -------
    float or None
        Frames/s.
    """
    path = Path(path)
    stem = path.stem.removesuffix("_filtered")
    meta = path.with_name(f"{stem}_meta.pickle")
    if not meta.is_file():
        return None
    try:
        with open(meta, "rb") as fh:
            data = _PlainUnpickler(fh).load()
        fps = float(data["data"]["fps"])
    except (OSError, pickle.UnpicklingError, EOFError, KeyError, TypeError, ValueError,
            AttributeError, IndexError):
        return None
    return fps if np.isfinite(fps) and fps > 0 else None


def load_dlc(
    path,
    bodypart: str = "head",
    likelihood: float = 0.9,
    fps: float | None = None,
    scale: float | None = None,
    individual: str | None = None,
) -> Track:
    """Load one body part's track from a DeepLabCut ``.h5`` or ``.csv`` file.

    Parameters
    ----------
    path : str or Path
        DeepLabCut output. ``.csv`` with 3 header rows (scorer / bodyparts /
        coords, single animal) or 4 (scorer / individuals / bodyparts /
        coords, multi-animal); ``.h5`` as DeepLabCut writes it (pandas
        HDFStore, key ``"df_with_missing"``).
    bodypart : str
        Body part to extract (the paper tracked the head).
    likelihood : float
        Points with likelihood below this become NaN (``>=`` is kept); in [0, 1].
    fps : float, optional
        Frame rate in frames/s (the paper's camera: 100). None reads it from
        DeepLabCut's metadata beside the file (:func:`dlc_metadata_fps`); with
        neither, the file is refused.
    scale : float, optional
        Centimetres per pixel; positions are multiplied by it and the unit is
        cm. None keeps pixels.
    individual : str, optional
        Individual in a multi-animal file. Needed only when the file holds
        more than one.

    Returns
    -------
    Track

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        Naming the file: unknown suffix, malformed header, non-numeric
        cells, missing body part or individual (the available ones are
        listed), no frame rate, or a track with no point above the threshold.

    Notes
    -----
    Parsing is delegated to :func:`movement.io.load_poses.from_dlc_file` and
    masking to :func:`movement.filtering.filter_by_confidence`; the CSV header
    is checked here first so that a malformed file gets a message naming it.
    A point is missing (NaN in both x and y) when either coordinate or its
    likelihood is NaN or the likelihood is below the threshold.
    """
    from moth import validate

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such DeepLabCut file")
    suffix = path.suffix.lower()
    if suffix not in (".h5", ".csv") or not path.is_file():
        raise ValueError(f"{path}: not a DeepLabCut output file (expected .h5 or .csv)")
    likelihood = validate.number("likelihood", likelihood, low=0, high=1)
    if scale is not None:
        scale = validate.number("scale", scale, low=0, low_open=True, unit="cm per pixel")
    if fps is not None:
        fps = validate.number("fps", fps, low=0, low_open=True, unit="frames/s")
    if suffix == ".csv":
        _check_csv_header(path)

    from movement.filtering import filter_by_confidence
    from movement.io import load_poses

    quiet_movement()
    try:
        ds = load_poses.from_dlc_file(path)
        numeric = all(np.issubdtype(ds[v].dtype, np.number) for v in ("position", "confidence"))
    except FileNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - movement, pandas and h5py raise many kinds
        raise ValueError(f"{path}: malformed DeepLabCut file "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None
    if not numeric:
        raise ValueError(f"{path}: malformed DeepLabCut file: non-numeric x, y or likelihood "
                         "cells; expected numbers")

    parts = [str(k) for k in ds.coords["keypoints"].values]
    if bodypart not in parts:
        raise ValueError(f"{path}: no bodypart {bodypart!r}; available: {', '.join(parts)}")
    inds = [str(k) for k in ds.coords["individuals"].values]
    if individual is None:
        if len(inds) > 1:
            raise ValueError(
                f"{path}: {len(inds)} individuals ({', '.join(inds)}); choose one with individual="
            )
        ind = inds[0]
    elif individual in inds:
        ind = individual
    else:
        raise ValueError(f"{path}: no individual {individual!r}; available: {', '.join(inds)}")

    fps_source = "given"
    if fps is None:
        fps, fps_source = dlc_metadata_fps(path), "metadata"
        if fps is None:
            raise ValueError(f"{path}: no frame rate; expected --fps (or a manifest fps column): "
                             f"there is no DeepLabCut {path.stem}_meta.pickle with fps beside it")
    pos = ds["position"].sel(keypoints=bodypart, individuals=ind)
    conf = ds["confidence"].sel(keypoints=bodypart, individuals=ind)
    pos = filter_by_confidence(pos, conf, threshold=likelihood)
    xy = np.asarray(pos.transpose("time", "space").sel(space=["x", "y"]).values, dtype=float)
    xy[~np.isfinite(xy).all(axis=1)] = np.nan
    if scale is not None:
        xy = xy * scale
    if not np.isfinite(xy).any():
        raise ValueError(
            f"{path}: bodypart {bodypart!r} is NaN in every frame "
            f"(likelihood threshold {likelihood})"
        )
    time = np.arange(len(xy)) / float(fps)
    return Track(
        xy=xy,
        fps=float(fps),
        time=time,
        source=path,
        bodypart=bodypart,
        individual=ind,
        likelihood=likelihood,
        unit="px" if scale is None else "cm",
        fps_source=fps_source,
    )


#: Smoothing filters of :func:`clean` (from :mod:`movement.filtering`).
SMOOTHING = ("none", "savgol", "median")


def clean(track: Track, max_gap: int = 0, smooth: str = "none", window: int = 5,
          polyorder: int = 2) -> Track:
    """Fill short gaps and smooth a track with :mod:`movement.filtering`.

    Parameters
    ----------
    track : Track
    max_gap : int
        Fill gaps of at most this many consecutive missing frames by linear
        interpolation over time (:func:`movement.filtering.interpolate_over_time`);
        0 fills nothing. Longer gaps stay NaN.
    smooth : {"none", "savgol", "median"}
        Savitzky–Golay (:func:`movement.filtering.savgol_filter`, edges in
        scipy's "nearest" mode) or rolling
        median (:func:`movement.filtering.rolling_filter`) over ``window``
        frames, after the gap filling.
    window : int
        Smoothing window [frames], odd, ≥ 3 (and > ``polyorder`` for savgol).
    polyorder : int
        Savitzky–Golay polynomial order, ≥ 0.

    Returns
    -------
    Track
        With the new positions and ``processing`` recording every setting.
    """
    from moth import validate

    max_gap = validate.integer("max_gap", max_gap, low=0, high=max(0, len(track.xy)))
    validate.choice("smooth", smooth, SMOOTHING)
    processing = {"max_gap_frames": max_gap, "smooth": smooth}
    if smooth != "none":
        window = validate.integer("smooth_window", window, low=3, high=max(3, len(track.xy)))
        if window % 2 == 0:
            raise ValueError(f"smooth_window: expected an odd number of frames, got {window}")
        processing["smooth_window_frames"] = window
        if smooth == "savgol":
            processing["polyorder"] = validate.integer("polyorder", polyorder, low=0,
                                                       high=window - 1)
            processing["savgol_edge_mode"] = "nearest"
    if max_gap == 0 and smooth == "none":
        return replace(track, processing=processing)

    import xarray as xr
    from movement import filtering

    quiet_movement()
    da = xr.DataArray(track.xy, dims=("time", "space"),
                      coords={"time": track.time, "space": ["x", "y"]})
    if max_gap:
        da = filtering.interpolate_over_time(da, method="linear", max_gap=max_gap)
    if smooth == "savgol":
        # scipy's default edge mode ("interp") refuses NaN near the ends (a lost first frame)
        da = filtering.savgol_filter(da, window, polyorder=polyorder, mode="nearest")
    elif smooth == "median":
        da = filtering.rolling_filter(da, window, statistic="median")
    xy = np.asarray(da.values, dtype=float)
    xy[~np.isfinite(xy).all(axis=1)] = np.nan
    return replace(track, xy=xy, processing=processing)
