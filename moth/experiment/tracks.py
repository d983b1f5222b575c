"""Free-flight tracks: the :class:`Track` record and DeepLabCut loading.

The paper tracked the moth's head with DeepLabCut at 100 frames/s.
:func:`load_dlc` reads one body part from a DeepLabCut ``.h5`` or ``.csv`` file
(checking the CSV header first) into a :class:`Track`, an ``(N, 2)`` array of
positions with its frame rate. The path metrics computed from such an array
live in :mod:`moth.experiment.path_metrics`; they are re-exported here, where the public
API first promised them (``moth.experiment.tracks.metrics``, ``moth.experiment.tracks.rms_velocity``, ...).

Positions may be in pixels or, with ``scale``, in millimetres; every length in
the results is in the track's unit. Missing points are NaN throughout.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The path metrics live in moth.experiment.path_metrics; re-exported for the public API.
from moth.experiment.path_metrics import (
    TORTUOSITY_WINDOW,
    SpectrumResult,
    box_dimension,
    duration,
    metrics,
    rms_acceleration,
    rms_velocity,
    spectrum,
    tortuosity,
)

__all__ = [
    "TORTUOSITY_WINDOW",
    "SpectrumResult",
    "Track",
    "box_dimension",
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
        Positions per frame, in pixels or (when loaded with ``scale``) mm.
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
    """

    xy: np.ndarray
    fps: float
    time: np.ndarray
    source: Path | None = None
    bodypart: str = "head"
    individual: str | None = None
    likelihood: float | None = None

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


def load_dlc(
    path,
    bodypart: str = "head",
    likelihood: float = 0.9,
    fps: float = 100.0,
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
        Points with likelihood below this become NaN (``>=`` is kept).
    fps : float
        Frame rate in frames/s (the paper's camera: 100).
    scale : float, optional
        Length per pixel (e.g. mm/px); positions are multiplied by it.
        None keeps pixels.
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
        Naming the file: unknown suffix, malformed header, missing body part
        or individual (the available ones are listed), or a track with no
        point above the threshold.

    Notes
    -----
    Parsing is delegated to :func:`movement.io.load_poses.from_dlc_file` and
    masking to :func:`movement.filtering.filter_by_confidence`; the CSV header
    is checked here first so that a malformed file gets a message naming it.
    A point is missing (NaN in both x and y) when either coordinate or its
    likelihood is NaN or the likelihood is below the threshold.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such DeepLabCut file")
    suffix = path.suffix.lower()
    if suffix not in (".h5", ".csv"):
        raise ValueError(f"{path}: not a DeepLabCut output file (expected .h5 or .csv)")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    if suffix == ".csv":
        _check_csv_header(path)

    from movement.filtering import filter_by_confidence
    from movement.io import load_poses

    try:
        ds = load_poses.from_dlc_file(path, fps=fps)
    except FileNotFoundError:
        raise
    except (KeyError, ValueError, TypeError, IndexError, OSError) as exc:  # movement's errors
        raise ValueError(f"{path}: malformed DeepLabCut file: {exc}") from None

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

    pos = ds["position"].sel(keypoints=bodypart, individuals=ind)
    conf = ds["confidence"].sel(keypoints=bodypart, individuals=ind)
    pos = filter_by_confidence(pos, conf, threshold=likelihood)
    xy = np.asarray(pos.transpose("time", "space").sel(space=["x", "y"]).values, dtype=float)
    xy[~np.isfinite(xy).all(axis=1)] = np.nan
    if scale is not None:
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a positive number, got {scale}")
        xy = xy * float(scale)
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
    )
