"""Free-flight tracks: the :class:`Track` record and DeepLabCut loading.

The paper tracked the moth's head with DeepLabCut at 100 frames/s.
:func:`load_dlc` reads one body part from a DeepLabCut ``.h5`` or ``.csv`` file
(checking the CSV header first) into a :class:`Track`, an ``(N, 2)`` array of
positions with its frame rate. The path metrics computed from such an array
live in :mod:`moth.experiment.path_metrics` (:meth:`Track.metrics` computes them all).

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

from moth.experiment.path_metrics import TORTUOSITY_WINDOW, metrics, quiet_movement

__all__ = [
    "FPS_RANGE",
    "MAX_FRAMES",
    "SMOOTHING",
    "Track",
    "check_h5",
    "clean",
    "dlc_metadata_fps",
    "load_dlc",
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


#: Frame rates accepted [frames/s], from a flag, a manifest or DeepLabCut's metadata: from a
#: frame a minute and a half (time lapse) to a million frames/s (the fastest cameras).
FPS_RANGE = (0.01, 1e6)
#: Most frames a track may span (its first to its last frame number): 10⁷ frames, 28 h at 100
#: frames/s; a larger span is a corrupt frame index, not a flight.
MAX_FRAMES = 10**7


def _check_csv_header(path: Path) -> int:
    """The number of header rows (3 or 4) of a DeepLabCut CSV; ValueError naming ``path`` else."""
    with open(path, newline="", encoding="utf-8-sig") as fh:  # -sig: a byte-order mark is dropped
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
    return kind


def _read_dlc(path: Path):
    """The DeepLabCut DataFrame of a ``.csv`` or ``.h5`` file, one row per frame in frame order.

    A CSV's header is checked first; an ``.h5`` is inspected (:func:`check_h5`) before
    pandas reads it. The row index is the frame number (:func:`_by_frame`).
    """
    import pandas as pd

    if path.suffix.lower() == ".csv":
        kind = _check_csv_header(path)
        # as movement reads it: the index is set after reading (a first row "0,,,," would
        # otherwise be taken for the index's name)
        df = pd.read_csv(path, header=list(range(kind)), encoding="utf-8-sig")
        df = df.set_index(df.columns[0])
        df.index.name = None
        df.columns = pd.MultiIndex.from_tuples(df.columns, names=list(_HEADER_ROWS[kind]))
    else:
        check_h5(path)
        df = pd.read_hdf(path, key="df_with_missing")
        if not isinstance(df, pd.DataFrame):
            raise ValueError(f"{path}: malformed DeepLabCut file: df_with_missing is not a table")
    return _by_frame(df, path)


def _by_frame(df, path: Path):
    """``df`` with its rows in frame order, one row per frame from the first to the last.

    The row index must hold frame numbers (integers ≥ 0), each once; rows out of order
    are put in order, and a frame missing between the first and the last becomes a row
    of NaN (a missing point), so that row k is always frame first + k.
    """
    import pandas as pd

    index = pd.Index(df.index)
    frames = pd.to_numeric(pd.Series(index, dtype=object), errors="coerce").to_numpy(float)
    bad = ~np.isfinite(frames) | (frames < 0) | (frames != np.round(frames))
    if bad.any():
        raise ValueError(f"{path}: frame index (first column) holds {index[int(np.argmax(bad))]!r} "
                         "at data row {}; expected frame numbers 0, 1, 2, ...".format(
                             int(np.argmax(bad)) + 1))
    frames = frames.astype(np.int64)
    dup = pd.Series(frames).duplicated()
    if dup.any():
        raise ValueError(f"{path}: frame {frames[int(np.argmax(dup))]} appears more than once; "
                         "expected each frame once")
    order = np.argsort(frames, kind="stable")
    df, frames = df.iloc[order], frames[order]
    if not len(frames):
        return df
    span = int(frames[-1] - frames[0]) + 1
    if span > MAX_FRAMES:
        raise ValueError(f"{path}: frames {frames[0]} to {frames[-1]} span {span} frames; expected "
                         f"at most {MAX_FRAMES} (a corrupt frame index?)")
    full = np.arange(frames[0], frames[-1] + 1)
    return df.set_axis(frames, axis=0).reindex(full)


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
    if not np.isfinite(fps) or fps <= 0:
        return None
    if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
        raise ValueError(f"{meta}: fps {fps!r} is out of range; expected a frame rate in "
                         f"[{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}] frames/s (or give --fps)")
    return fps


class _Refused(ValueError):
    """A file refused before it is read (:func:`check_h5`)."""


#: The pickle opcodes that import or call something (a plain-data pickle has none of them).
_CODE_OPCODES = {"GLOBAL", "STACK_GLOBAL", "INST", "OBJ", "REDUCE", "NEWOBJ", "NEWOBJ_EX", "BUILD",
                 "EXT1", "EXT2", "EXT4", "PERSID", "BINPERSID"}


def _pickle_runs_code(data: bytes) -> bool:
    """Whether unpickling ``data`` would import or call anything (read, never unpickled)."""
    import pickletools

    try:
        for op, _, _ in pickletools.genops(data):
            if op.name in _CODE_OPCODES:
                return True
    except Exception:  # noqa: BLE001 - not a pickle past this point: unpickling stops there too
        return False
    return False


def check_h5(path) -> None:
    """Refuse an HDF5 file whose reading by pandas/PyTables would unpickle code.

    DeepLabCut ``.h5`` files are pandas HDFStores: PyTables unpickles every attribute
    that looks like a pickle and every object column (a ``VLArray`` of pickles) when
    pandas reads them. Before anything reads the file with pandas, it is inspected with
    h5py (which never unpickles): an object column, an attribute whose pickle imports
    or calls anything (a plain-data pickle of lists, dicts and strings, as pandas
    writes, is fine) or a link to another file is refused.

    Raises
    ------
    ValueError
        ``"{path}: refused: ... (unpickling it could run code); expected a DeepLabCut
        .h5 of numbers"``, naming the node.
    """
    import h5py

    def refuse(node, why):
        raise _Refused(f"{path}: refused: {node} {why} (reading it would unpickle it, which can "
                         "run code); expected a DeepLabCut .h5 of numbers")

    def attrs_of(name, obj):
        for key in obj.attrs:
            try:
                value = obj.attrs[key]
            except (OSError, TypeError, ValueError):
                continue  # h5py cannot read it: nor can PyTables unpickle it
            if isinstance(value, np.ndarray) and value.shape == ():
                value = value[()]
            if isinstance(value, str):
                value = value.encode("utf-8", "surrogateescape")
            if isinstance(value, (bytes, np.bytes_)) and bytes(value).endswith(b".") \
                    and _pickle_runs_code(bytes(value)):
                refuse(f"attribute {key!r} of /{name}", "holds a pickled object")
            if key == "PSEUDOATOM" and isinstance(value, (bytes, np.bytes_)) \
                    and bytes(value) == b"object":
                refuse(f"/{name}", "is a column of pickled objects")

    try:
        with h5py.File(path, "r") as fh:
            attrs_of("", fh)
            links = []
            fh.visititems_links(lambda name, link: links.append(name)
                                if isinstance(link, h5py.ExternalLink) else None)
            if links:
                refuse(f"/{links[0]}", "is a link to another file")
            fh.visititems(attrs_of)
    except _Refused:
        raise
    except Exception as exc:  # noqa: BLE001 - h5py raises many kinds for a damaged file
        raise ValueError(f"{path}: malformed DeepLabCut file ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())})") from None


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
    The file is read here (``_read_dlc``: a CSV's header is checked first, an
    ``.h5`` is inspected with h5py and refused if reading it would unpickle code,
    :func:`check_h5`), its rows put in frame order by the frame index (each frame
    once; a frame missing between the first and the last is a missing point), then
    converted by :func:`movement.io.load_poses.from_dlc_style_df` and masked by
    :func:`movement.filtering.filter_by_confidence`. Likelihoods outside [0, 1] are
    refused.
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
        fps = validate.number("fps", fps, low=FPS_RANGE[0], high=FPS_RANGE[1], unit="frames/s")
    from movement.filtering import filter_by_confidence
    from movement.io import load_poses

    quiet_movement()
    try:
        ds = load_poses.from_dlc_style_df(_read_dlc(path))
        numeric = all(np.issubdtype(ds[v].dtype, np.number) for v in ("position", "confidence"))
    except (FileNotFoundError, _Refused):
        raise
    except ValueError as exc:
        if str(exc).startswith(f"{path}: "):  # ours: already names the file and the field
            raise
        raise ValueError(f"{path}: malformed DeepLabCut file "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None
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
            # the same words for every file (moth tracks says a shared problem once)
            raise ValueError(f"{path}: no frame rate; expected --fps, a manifest fps column or "
                             "DeepLabCut's <name>_meta.pickle with fps beside the track")
    pos = ds["position"].sel(keypoints=bodypart, individuals=ind)
    conf = ds["confidence"].sel(keypoints=bodypart, individuals=ind)
    lk = np.asarray(conf.values, dtype=float)
    outside = np.isfinite(lk) & ((lk < 0) | (lk > 1)) | np.isinf(lk)
    if outside.any():
        k = int(np.argmax(outside))
        raise ValueError(f"{path}: likelihood of {bodypart!r} is {float(lk[k])!r} at frame "
                         f"{int(ds['time'].values[k])}; expected values in [0, 1]")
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
