"""Path metrics of free-flight tracks: kinematics, tortuosity, box dimension, spectrum.

The paper compared the two treatments by RMS velocity, RMS acceleration,
sliding-window tortuosity (eq. 7), box-counting dimension, the log-log slope
and intercept of the power spectrum, and flight duration ("Evaluation of moth
free flight performance"). This module computes each of them from an
``(N, 2)`` array of positions; :func:`moth.experiment.tracks.load_dlc` produces such an
array from a DeepLabCut file, and :mod:`moth.experiment.tracks` re-exports these names.

Positions may be in pixels or, with ``scale``, in millimetres; every length in
the results is in the track's unit. Missing points are NaN throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "TORTUOSITY_WINDOW",
    "SpectrumResult",
    "box_dimension",
    "duration",
    "metrics",
    "rms_acceleration",
    "rms_velocity",
    "spectrum",
    "tortuosity",
]

#: Sliding-window length of the paper's tortuosity and spectra, in frames
#: (40 frames at 100 frames/s = 0.4 s, about ten wing beats; docs/decisions.md §D12).
TORTUOSITY_WINDOW = 40


# --------------------------------------------------------------------------- checks


def _as_xy(xy, name: str = "xy", min_frames: int = 2) -> np.ndarray:
    a = np.asarray(xy, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {a.shape}")
    if not np.isfinite(a).any():
        raise ValueError(f"{name} is NaN in every frame (all-NaN track)")
    if len(a) < min_frames:
        raise ValueError(f"{name} has {len(a)} frames; at least {min_frames} are needed")
    return a


def _check_fps(fps) -> float:
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    return fps


def _check_window(n: int, window: int, name: str = "window") -> int:
    if int(window) != window or window < 2:
        raise ValueError(f"{name} must be an integer of at least 2 frames, got {window}")
    if n < window:
        raise ValueError(f"track too short for one window: {n} frames < {name} {int(window)}")
    return int(window)


# --------------------------------------------------------------------------- kinematics


def _rms_norm(v: np.ndarray) -> float:
    sq = np.sum(v**2, axis=1)
    sq = sq[np.isfinite(sq)]
    if sq.size == 0:
        raise ValueError("no finite derivative: no run of valid consecutive frames")
    return float(np.sqrt(np.mean(sq)))


_QUIET = []


def quiet_movement() -> None:
    """Stop movement's logger writing to the console (its log file stays).

    movement logs each error it raises to stderr as well; moth reports the
    error itself, naming the file, in one line.
    """
    if not _QUIET:
        from movement.utils.logging import logger

        logger.configure(console=False)
        _QUIET.append(True)


def _derivative(a: np.ndarray, fps: float, order: int) -> np.ndarray:
    """Velocity (order 1) or acceleration (2) by :mod:`movement.kinematics` [L/s^order].

    Only the frames where every difference is central are returned: movement
    (xarray's ``differentiate``) is one-sided and first-order at the ends, so
    the first and last ``order`` frames are left out.
    """
    import xarray as xr
    from movement.kinematics import compute_acceleration, compute_velocity

    quiet_movement()
    da = xr.DataArray(a, dims=("time", "space"),
                      coords={"time": np.arange(len(a)) / fps, "space": ["x", "y"]})
    return (compute_velocity if order == 1 else compute_acceleration)(da).values[order:-order]


def rms_velocity(xy, fps: float) -> float:
    """Root-mean-square speed of a track.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (length unit L, e.g. px or mm), one row per frame; NaN where
        missing.
    fps : float
        Frame rate, frames/s.

    Returns
    -------
    float
        ``sqrt(mean(|v|^2))`` in L/s, with ``v`` the velocity.

    Notes
    -----
    Velocity by :func:`movement.kinematics.compute_velocity` (xarray's
    ``differentiate``): central differences ``(x[k+1] - x[k-1]) / (2 dt)``
    inside, one-sided at the two ends. For uniform circular motion of radius
    R and angular rate w the interior estimate is ``wR sinc(w dt)``, i.e. low
    by about ``(w dt)^2 / 6``.

    A NaN position makes the velocity NaN at its neighbours; the mean is over
    finite frames only, leaving out the first and last frame (one-sided
    differences). Gaps are therefore skipped, not bridged (fill short gaps
    first: :func:`moth.experiment.tracks.clean`).

    Warnings
    --------
    Differencing amplifies tracking jitter: RMS velocity of raw DeepLabCut
    points at 100 frames/s includes the noise's contribution, which grows with
    frame rate. Compare tracks only at the same frame rate, scale and
    likelihood threshold.
    """
    a = _as_xy(xy, min_frames=3)
    return _rms_norm(_derivative(a, _check_fps(fps), 1))


def rms_acceleration(xy, fps: float) -> float:
    """Root-mean-square acceleration magnitude of a track.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (unit L), NaN where missing.
    fps : float
        Frame rate, frames/s.

    Returns
    -------
    float
        ``sqrt(mean(|a|^2))`` in L/s^2.

    Notes
    -----
    Acceleration by :func:`movement.kinematics.compute_acceleration` (xarray's
    ``differentiate`` applied twice: central differences of central
    differences, ``(x[k+2] - 2 x[k] + x[k-2]) / (4 dt^2)`` inside; one-sided at
    the ends). For uniform circular motion the
    interior estimate is ``w^2 R sinc(w dt)^2``, low by about ``(w dt)^2 / 3``.
    NaN spreads two frames either side of a missing point; the mean is over
    finite frames, leaving out the first and last two (one-sided differences).

    Warnings
    --------
    Second differences amplify position noise by about ``1/dt^2``; with raw
    tracks this metric can be dominated by jitter. Smooth consistently (or not
    at all) before comparing groups.
    """
    a = _as_xy(xy, min_frames=5)
    return _rms_norm(_derivative(a, _check_fps(fps), 2))


# --------------------------------------------------------------------------- tortuosity


def tortuosity(xy, window: int = TORTUOSITY_WINDOW, min_displacement: float | None = None):
    """Sliding-window tortuosity: path length over net displacement (eq. 7).

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (any length unit), NaN where missing.
    window : int
        Frames per window (the paper: 40 frames = 0.4 s at 100 frames/s).
        Window ``i`` holds frames ``i .. i + window - 1`` (``window - 1``
        steps).
    min_displacement : float, optional
        Windows whose net displacement is at most this (track units) are NaN.
        None (default) uses ``1e-9 * path length``: only numerically closed or
        stationary windows are dropped.

    Returns
    -------
    ndarray, shape (N - window + 1,)
        Tortuosity per window, >= 1 (dimensionless); its ``nanmean`` is the
        paper's per-track metric.

    Raises
    ------
    ValueError
        All-NaN track, or fewer than ``window`` frames.

    Notes
    -----
    The straightness index D/L of Benhamou (2004, J. Theor. Biol. 229:209)
    inverted, computed on overlapping windows because flower-tracking paths
    cross themselves; trajr's ``TrajStraightness`` (McLean & Skowron Volponi
    2018, Ethology 124:440) is the whole-path form. Eq. 7 prints the sum as
    ``k = i .. i + 40`` (41 steps); here a window is 40 frames. A window with
    any NaN frame is NaN.

    Warnings
    --------
    Tortuosity diverges as a window's ends approach each other (hovering at a
    flower), so the mean over windows is dominated by a few near-closed
    windows; report the tolerance used and consider the median. The value
    depends on the window length and on the frame rate (jitter adds path
    length), so compare only tracks analysed alike.
    """
    a = _as_xy(xy)
    w = _check_window(len(a), window)
    steps = np.hypot(*np.diff(a, axis=0).T)  # NaN where either end is missing
    csum = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(steps), steps, 0.0))])
    bad = np.concatenate([[0], np.cumsum(~np.isfinite(steps))])
    m = len(a) - w + 1
    idx = np.arange(m)
    length = csum[idx + w - 1] - csum[idx]
    has_gap = (bad[idx + w - 1] - bad[idx]) > 0
    disp = np.hypot(*(a[idx + w - 1] - a[idx]).T)
    tol = 1e-9 * length if min_displacement is None else float(min_displacement)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = length / disp
    out[has_gap | ~(disp > tol) | ~np.isfinite(disp)] = np.nan
    return out


# --------------------------------------------------------------------------- box dimension


def _rasterise(a: np.ndarray, step: float) -> np.ndarray:
    """Points along each valid segment of ``a`` no more than ``step`` apart."""
    p0, p1 = a[:-1], a[1:]
    ok = np.isfinite(p0).all(axis=1) & np.isfinite(p1).all(axis=1)
    p0, p1 = p0[ok], p1[ok]
    seg = np.hypot(*(p1 - p0).T)
    n = np.maximum(1, np.ceil(seg / step).astype(int))
    rep = np.repeat(np.arange(len(n)), n)
    frac = (np.arange(rep.size) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    pts = p0[rep] + frac[:, None] * (p1 - p0)[rep]
    return np.vstack([pts, a[np.isfinite(a).all(axis=1)]])  # plus every valid frame


def _count_boxes(pts: np.ndarray, extent: np.ndarray, size: float) -> int:
    """Boxes of edge ``size`` touched by ``pts`` (grid from the origin).

    The grid has ``ceil(extent / size)`` boxes per axis; points on the far
    edge of the bounding box fall in the last box rather than a new one.
    """
    last = np.maximum(np.ceil(extent / size).astype(np.int64) - 1, 0)
    idx = np.minimum(np.floor(pts / size).astype(np.int64), last)
    return int(np.unique(idx[:, 0] * (last[1] + 1) + idx[:, 1]).size)


def box_dimension(xy, sizes=None) -> tuple[float, float]:
    """Box-counting (Minkowski-Bouligand) dimension of a track's trace.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (any length unit), NaN where missing.
    sizes : array_like, optional
        Box edge lengths in track units, at least three distinct. Default:
        ten sizes log-spaced from ``E / 4`` down to the median step length
        clipped to ``[E / 512, E / 32]``, with ``E`` the larger side of the
        bounding box.

    Returns
    -------
    dimension : float
        Minus the slope of ``log N(s)`` against ``log s`` (least squares),
        where ``N(s)`` is the number of ``s``-sized grid boxes the trace
        touches. 1 for a line, 2 for a filled area.
    r2 : float
        Coefficient of determination of that fit.

    Notes
    -----
    As in the paper, the trace between consecutive frames is linearly
    interpolated (the paper drew each track as an image); here each segment is
    sampled at 1/8 of the smallest box, so no image resolution is involved.
    Segments touching a NaN frame are left out (gaps are not bridged). The
    grid is anchored at the lower-left corner of the bounding box. See
    Benhamou (2004) for the use, and limits, of fractal measures of paths.

    Warnings
    --------
    The estimate is only meaningful over the stated size range: below the
    step length every interpolated path looks like a line (dimension -> 1),
    above the path's extent everything is one box (-> 0). Report ``sizes`` and
    ``r2`` with the dimension and use the same range for tracks you compare.
    """
    a = _as_xy(xy)
    fin = a[np.isfinite(a).all(axis=1)]
    lo, hi = fin.min(axis=0), fin.max(axis=0)
    extent = float(np.max(hi - lo))
    if sizes is None:
        if not extent > 0:
            raise ValueError("xy has zero extent; the box dimension is undefined")
        steps = np.hypot(*np.diff(a, axis=0).T)
        steps = steps[np.isfinite(steps) & (steps > 0)]
        step = float(np.median(steps)) if steps.size else 0.0
        smallest = min(max(step, extent / 512), extent / 32)
        sizes = np.geomspace(extent / 4, smallest, 10)
    sizes = np.unique(np.asarray(sizes, dtype=float))
    if sizes.size < 3 or not np.all(np.isfinite(sizes) & (sizes > 0)):
        raise ValueError("sizes must hold at least three distinct positive box sizes")
    pts = _rasterise(a, sizes.min() / 8) - lo
    counts = np.array([_count_boxes(pts, hi - lo, s) for s in sizes])
    x, y = np.log(sizes), np.log(counts)
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss = np.sum((y - y.mean()) ** 2)
    r2 = 1.0 - np.sum(resid**2) / ss if ss > 0 else float("nan")
    return float(-slope), float(r2)


# --------------------------------------------------------------------------- spectrum


@dataclass(frozen=True)
class SpectrumResult:
    """Averaged power spectrum of a track and its log-log fit.

    Attributes
    ----------
    freq : ndarray, shape (M,)
        Frequencies, Hz (0 .. fps/2).
    power : ndarray, shape (M,)
        One-sided power spectral density of x plus that of y, L^2/Hz, averaged
        over segments.
    slope, intercept, r2 : float
        Least-squares fit ``log10 power = slope * log10 freq + intercept``
        over ``band``, and its coefficient of determination.
    band : tuple of float
        Frequencies (Hz) included in the fit, inclusive.
    window, overlap : int
        Segment length and overlap, frames.
    n_segments : int
        Segments averaged (those without NaN).
    detrend, taper : str
        Per-segment detrending ("linear") and taper ("hann").
    """

    freq: np.ndarray
    power: np.ndarray
    slope: float
    intercept: float
    r2: float
    band: tuple
    window: int
    overlap: int
    n_segments: int
    detrend: str = "linear"
    taper: str = "hann"


def spectrum(
    xy, fps: float, window: int = TORTUOSITY_WINDOW, overlap: int | None = None, band=None
) -> SpectrumResult:
    """Welch-style power spectrum of a track with a log-log power-law fit.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (unit L), NaN where missing.
    fps : float
        Frame rate, frames/s.
    window : int
        Segment length, frames (default 40, the paper's tortuosity window;
        resolution ``fps / window`` = 2.5 Hz at 100 frames/s).
    overlap : int, optional
        Overlap of consecutive segments, frames; default ``window // 2``.
    band : (float, float), optional
        Frequency range (Hz, inclusive) of the fit. Default: from the first
        non-zero frequency to the Nyquist frequency.

    Returns
    -------
    SpectrumResult

    Notes
    -----
    Each segment of x and of y is linearly detrended, multiplied by a Hann
    window and Fourier transformed; the one-sided density
    ``2 |X|^2 / (fps * sum(w^2))`` (DC and Nyquist not doubled) is averaged
    over segments, as :func:`scipy.signal.welch` does, and the x and y
    spectra are summed. Segments containing a NaN frame are skipped. The
    paper "used fast Fourier transform on each trajectory segment" and
    compared the slope and intercept of the log-log spectrum; its window,
    detrending and band are not stated, so those used here are recorded in
    the result.

    Warnings
    --------
    Slopes steeper than about -3 are not resolved (Hann leakage) and the
    lowest bins are distorted by detrending; the fitted slope is a summary of
    the chosen band, not evidence of a power law. Compare only spectra
    computed with the same window, band and frame rate.
    """
    from scipy.signal import detrend, get_window

    a = _as_xy(xy)
    fps = _check_fps(fps)
    w = _check_window(len(a), window)
    if w < 4:
        raise ValueError(f"window must be at least 4 frames for a spectrum, got {w}")
    ov = w // 2 if overlap is None else int(overlap)
    if not 0 <= ov < w:
        raise ValueError(f"overlap must be in [0, window), got {overlap}")
    starts = np.arange(0, len(a) - w + 1, w - ov)
    segs = np.stack([a[s : s + w] for s in starts])  # (S, w, 2)
    segs = segs[np.isfinite(segs).all(axis=(1, 2))]
    if len(segs) == 0:
        raise ValueError(f"no {w}-frame segment of the track is free of NaN")
    taper = get_window("hann", w)
    X = np.fft.rfft(detrend(segs, axis=1, type="linear") * taper[None, :, None], axis=1)
    dens = np.abs(X) ** 2 / (fps * np.sum(taper**2))
    dens[:, 1 : (w + 1) // 2] *= 2.0  # one-sided; DC and (even w) Nyquist once
    power = dens.mean(axis=0).sum(axis=1)
    freq = np.fft.rfftfreq(w, 1.0 / fps)
    lo, hi = (freq[1], freq[-1]) if band is None else (float(band[0]), float(band[1]))
    sel = (freq >= lo) & (freq <= hi) & (freq > 0) & (power > 0)
    if sel.sum() < 2:
        raise ValueError(f"band {lo}-{hi} Hz holds fewer than two non-zero frequencies")
    lx, ly = np.log10(freq[sel]), np.log10(power[sel])
    slope, intercept = np.polyfit(lx, ly, 1)
    ss = np.sum((ly - ly.mean()) ** 2)
    r2 = 1.0 - np.sum((ly - slope * lx - intercept) ** 2) / ss if ss > 0 else float("nan")
    return SpectrumResult(
        freq=freq,
        power=power,
        slope=float(slope),
        intercept=float(intercept),
        r2=float(r2),
        band=(float(lo), float(hi)),
        window=w,
        overlap=ov,
        n_segments=len(segs),
    )


# --------------------------------------------------------------------------- duration, all


def duration(xy, fps: float) -> float:
    """Flight duration: frames from the first to the last tracked frame.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions, NaN where missing.
    fps : float
        Frame rate, frames/s.

    Returns
    -------
    float
        ``(last - first + 1) / fps`` in s, with first and last the indices of
        the first and last finite frames (gaps inside count).

    Warnings
    --------
    This is the tracked bout, not necessarily the flight: leading or trailing
    frames lost by the tracker shorten it, and the clip's start and end are
    set by whoever cut the video.
    """
    a = _as_xy(xy, min_frames=1)
    ok = np.flatnonzero(np.isfinite(a).all(axis=1))
    if ok.size == 0:
        raise ValueError("xy has no frame with both x and y finite")
    return float((ok[-1] - ok[0] + 1) / _check_fps(fps))


def metrics(xy, fps: float, window: int = TORTUOSITY_WINDOW) -> dict:
    """All path metrics of one track, as the paper compared them.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Positions (unit L), NaN where missing.
    fps : float
        Frame rate, frames/s.
    window : int
        Tortuosity and spectrum window, frames.

    Returns
    -------
    dict
        ``rms_velocity`` (L/s), ``rms_acceleration`` (L/s^2),
        ``tortuosity`` (nanmean over windows), ``tortuosity_median``,
        ``box_dimension`` and ``box_r2`` (default sizes),
        ``spectral_slope``, ``spectral_intercept`` (log10 L^2/Hz at 1 Hz),
        ``duration`` (s) and ``n_frames``, ``n_missing``.

    Notes
    -----
    See the individual functions for definitions and NaN handling.
    """
    a = _as_xy(xy)
    fps = _check_fps(fps)
    _check_window(len(a), window)
    tort = tortuosity(a, window)
    dim, r2 = box_dimension(a)
    spec = spectrum(a, fps, window=window)
    with np.errstate(all="ignore"):
        t_mean = float(np.nanmean(tort)) if np.isfinite(tort).any() else float("nan")
        t_med = float(np.nanmedian(tort)) if np.isfinite(tort).any() else float("nan")
    return {
        "rms_velocity": rms_velocity(a, fps),
        "rms_acceleration": rms_acceleration(a, fps),
        "tortuosity": t_mean,
        "tortuosity_median": t_med,
        "box_dimension": dim,
        "box_r2": r2,
        "spectral_slope": spec.slope,
        "spectral_intercept": spec.intercept,
        "duration": duration(a, fps),
        "n_frames": len(a),
        "n_missing": int((~np.isfinite(a).all(axis=1)).sum()),
    }
