"""Torsional spring constant of the thorax-abdomen joint from lever recordings.

The paper drove the abdomen of dead moths sinusoidally with a muscle lever
(15 s at 0.2, 1, 5, 10 or 20 Hz, sampled at 1 kHz), recorded angle and torque,
and modelled the joint as (eq. A.29)

    tau = kappa * theta + eta * dtheta/dt + I * d2theta/dt2,

so that at the driving frequency w the complex amplitudes obey
``T / Theta = kappa + i eta w - I w^2`` (A.31). Per trial
``kappa = Re(T / Theta) + I w^2`` (eq. 8); the trials' kappas were fitted by a
second-degree polynomial in driving frequency and its value at zero frequency
is the joint's kappa ("Torsional spring constant measurements").

Units are CGS throughout: s, rad, dyn*cm, g*cm^2; kappa in dyn*cm/rad,
eta in dyn*cm*s/rad (= g*cm^2/s).

Directory form read by :func:`load_directory`::

    DIR/trials.csv     one row per trial: file, frequency_hz
                       [, sampling_hz, amplitude, specimen, group, ...any other columns]
    DIR/<file>         one CSV per trial with columns time (s),
                       angle (rad), torque (dyn*cm)

Each trial file is listed once; with a ``specimen`` column every trial names its
specimen. A recording whose units are not these is refused, naming the file
(:func:`check_units`): time in ms shows as a sampling rate that is not the declared
``sampling_hz`` (when given), as fewer than :data:`SAMPLES_PER_CYCLE_MIN` samples per
driving cycle, or as a recording longer than :data:`RECORDING_MAX`; an angle in
degrees shows as a sweep wider than :data:`SWEEP_MAX` (peak to peak).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from moth.model import spheroid_inertia, spheroid_mass

__all__ = [
    "ABDOMEN_INERTIA",
    "PAPER_FREQUENCIES",
    "RECORDING_MAX",
    "SAMPLES_PER_CYCLE_MIN",
    "SNR_MIN",
    "SWEEP_MAX",
    "KappaFit",
    "TrialRefused",
    "abdomen_inertia",
    "analyse_directory",
    "check_units",
    "estimate",
    "fit_kappa",
    "fit_per_specimen",
    "load_directory",
    "plot_fit",
    "summarise",
]

#: Driving frequencies of the paper's lever trials, Hz.
PAPER_FREQUENCIES = (0.2, 1.0, 5.0, 10.0, 20.0)

#: A trial is used only if, in both its angle and its torque, the sinusoid fitted at the
#: driving frequency carries at least SNR_MIN times the power of the rest of the signal
#: (noise, harmonics, drift): 10, i.e. 10 dB.
SNR_MIN = 10.0


#: Fewest samples per driving cycle of a trial: 4 (twice Nyquist's 2; the paper's fastest
#: trials, 20 Hz at 1 kHz, have 50).
SAMPLES_PER_CYCLE_MIN = 4
#: Longest trial recording [s]: an hour (the paper's last 15 s).
RECORDING_MAX = 3600.0
#: Widest angle sweep, peak to peak [rad]: π (half a turn; the paper's widest is 24.41°, 0.43 rad).
SWEEP_MAX = math.pi
#: How far the sampling rate of the time column may be from a declared ``sampling_hz``.
SAMPLING_TOLERANCE = 0.01


class TrialRefused(ValueError):
    """A trial whose angle or torque has no clear component at the driving frequency."""


def abdomen_inertia(
    a: float = 1.9, b: float = 0.75, density: float = 0.4, about: str = "joint"
) -> float:
    """Abdomen moment of inertia for the lever analysis, g*cm^2.

    Parameters
    ----------
    a, b : float
        Semi-axes of the prolate spheroid, cm (Table A2: 1.9 and 0.75).
    density : float
        g/cm^3 (Table A2: 0.4).
    about : {"joint", "centre"}
        Axis: through the thorax-abdomen joint (default) or the centroid,
        both perpendicular to the long axis.

    Returns
    -------
    float
        ``M (a^2 + b^2) / 5`` about the centre, plus ``M a^2`` about the joint,
        with ``M = density * 4/3 pi a b^2`` (eq. A.26). About 7.96 g*cm^2 at
        the defaults.

    Notes
    -----
    The lever rotates the abdomen about the joint, at the spheroid's end
    (Table A2 puts the abdomen's centre L2 = a = 1.9 cm from the joint), so
    the inertia that enters eq. A.29 is the one about the joint; the parallel
    axis term dominates. The centroidal form ``(a^2 + b^2) / 5`` is the
    physically correct one (docs/decisions.md §D2: A.27 as printed is not). The paper does
    not say which inertia it used; the lever arm's own inertia is ignored.
    """
    if about not in ("joint", "centre"):
        raise ValueError(f"about: expected 'joint' or 'centre', got {about!r}")
    mass = spheroid_mass(density, a, b)
    inertia = spheroid_inertia(mass, a, b)
    return inertia + (mass * a * a if about == "joint" else 0.0)


#: Default abdomen inertia about the joint from Table A2, g*cm^2.
ABDOMEN_INERTIA = abdomen_inertia()


def _amplitude(t: np.ndarray, x: np.ndarray, omega: float) -> complex:
    """Complex amplitude X with ``x ~ c + Re(X exp(i w t))`` (least squares)."""
    return _component(t, x, omega)[0]


def _component(t: np.ndarray, x: np.ndarray, omega: float) -> tuple[complex, float]:
    """Complex amplitude X at ``omega`` and the signal-to-noise ratio of the fit.

    The SNR is the power of the fitted sinusoid, ``|X|^2 / 2``, over the mean
    square of the residual (everything but the offset and that sinusoid); inf
    for an exact sinusoid, 0 for a constant.
    """
    design = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    coef, *_ = np.linalg.lstsq(design, x, rcond=None)
    amp = complex(coef[1], -coef[2])
    if np.ptp(x) == 0:
        return amp, 0.0
    rest = float(np.mean((x - design @ coef) ** 2))
    power = abs(amp) ** 2 / 2
    # an exact sinusoid leaves only rounding: treat residuals below 1e-24 of the power as none
    return amp, float("inf") if rest <= 1e-24 * power else power / rest


def _check_component(name: str, x: np.ndarray, snr: float, frequency: float) -> None:
    if np.ptp(x) == 0:
        raise TrialRefused(f"{name} is constant ({x[0]:g}): no component at {frequency:g} Hz")
    if not snr >= SNR_MIN:
        raise TrialRefused(f"{name} has no clear component at {frequency:g} Hz: signal-to-noise "
                           f"{snr:.3g} < {SNR_MIN:g} (power of the {frequency:g} Hz sinusoid over "
                           "the rest of the signal)")


def estimate(t, angle, torque, frequency: float, inertia: float = ABDOMEN_INERTIA):
    """Spring constant and damping of one sinusoidal lever trial.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, strictly increasing.
    angle : array_like, shape (n,)
        Abdomen angle, rad.
    torque : array_like, shape (n,)
        Torque applied to the abdomen, dyn*cm.
    frequency : float
        Driving frequency, Hz.
    inertia : float
        Abdomen moment of inertia about the joint, g*cm^2.

    Returns
    -------
    kappa : float
        ``Re(T / Theta) + I w^2``, dyn*cm/rad (eq. 8).
    eta : float
        ``Im(T / Theta) / w``, dyn*cm*s/rad. The paper did not estimate eta
        (it took Dyhr et al. 2013's value); it is reported as a by-product.

    Raises
    ------
    TrialRefused
        If the angle or the torque is constant or has a signal-to-noise ratio
        below :data:`SNR_MIN` at the driving frequency (the sinusoid's power
        over that of the rest of the signal: noise, harmonics such as from
        clipping, drift).
    ValueError
        Mismatched or non-finite inputs, non-increasing time, a
        non-positive frequency, or a recording shorter than one whole cycle.

    Notes
    -----
    The recording is trimmed to the largest whole number of cycles from its
    first sample (samples with ``t - t[0] < k / f``), then each signal is fit
    by least squares to ``c + a cos(wt) + b sin(wt)``; the complex amplitude is
    ``a - ib`` (an offset, e.g. a rest angle, is absorbed by ``c``). This is
    the Fourier coefficient at the driving frequency, without leakage when
    the window holds whole cycles. Harmonics and noise at other frequencies
    are ignored; noise at the driving frequency is not.

    Warnings
    --------
    Eq. A.29 is linear. If the torque is strongly non-sinusoidal (slack
    thread, large sweeps), the first-harmonic ratio is an equivalent linear
    stiffness, not a material constant. ``inertia`` must be the inertia about
    the lever's axis; its error enters kappa as ``dI * w^2`` and dominates at
    20 Hz.
    """
    t = np.asarray(t, dtype=float)
    angle = np.asarray(angle, dtype=float)
    torque = np.asarray(torque, dtype=float)
    if not (t.ndim == 1 and t.shape == angle.shape == torque.shape):
        raise ValueError(
            f"time, angle and torque must be 1-D of one length, got {t.shape}, "
            f"{angle.shape}, {torque.shape}"
        )
    for name, v in (("time", t), ("angle", angle), ("torque", torque)):
        if not np.isfinite(v).all():
            raise ValueError(f"{name} holds NaN or infinite values")
    if not (np.isfinite(frequency) and frequency > 0):
        raise ValueError(f"frequency must be positive, got {frequency}")
    if not (np.isfinite(inertia) and inertia >= 0):
        raise ValueError(f"inertia must be non-negative, got {inertia}")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("time must be strictly increasing with at least two samples")
    dt = float(np.median(np.diff(t)))
    period = 1.0 / frequency
    span = t[-1] - t[0] + dt  # each sample stands for one interval
    cycles = math.floor(span / period + 1e-9)
    if cycles < 1:
        raise ValueError(
            f"recording of {span:.4g} s holds less than one whole cycle at {frequency:g} Hz "
            f"({period:.4g} s)"
        )
    keep = (t - t[0]) < cycles * period - 0.5 * dt
    omega = 2.0 * math.pi * frequency
    tt = t[keep] - t[0]
    theta, snr_angle = _component(tt, angle[keep], omega)
    _check_component("angle", angle[keep], snr_angle, frequency)
    tau, snr_torque = _component(tt, torque[keep], omega)
    _check_component("torque", torque[keep], snr_torque, frequency)
    ratio = tau / theta
    return float(ratio.real + inertia * omega**2), float(ratio.imag / omega)


@dataclass(frozen=True)
class KappaFit:
    """Polynomial fit of per-trial kappa against driving frequency.

    Attributes
    ----------
    kappa : float
        Fitted value at zero frequency, dyn*cm/rad.
    stderr : float
        Its standard error.
    ci : (float, float)
        Confidence interval for ``kappa``.
    confidence : float
        Level of ``ci``, e.g. 0.95.
    coefficients : ndarray, shape (degree + 1,)
        Polynomial coefficients, constant first (``kappa = coefficients[0]``);
        units dyn*cm/rad/Hz^k.
    cov : ndarray, shape (degree + 1, degree + 1)
        Their covariance, ``s^2 (X^T X)^-1``.
    dof : int
        Residual degrees of freedom, ``n - degree - 1``.
    degree : int
    n : int
        Trials fitted.
    """

    kappa: float
    stderr: float
    ci: tuple
    confidence: float
    coefficients: np.ndarray
    cov: np.ndarray
    dof: int
    degree: int
    n: int

    def __call__(self, frequency):
        """Fitted kappa at ``frequency`` (Hz)."""
        return np.polynomial.polynomial.polyval(np.asarray(frequency, float), self.coefficients)

    def as_dict(self) -> dict:
        return {
            "kappa": self.kappa,
            "stderr": self.stderr,
            "ci_low": self.ci[0],
            "ci_high": self.ci[1],
            "confidence": self.confidence,
            "coefficients": [float(c) for c in self.coefficients],
            "dof": self.dof,
            "degree": self.degree,
            "n": self.n,
        }


def fit_kappa(frequencies, kappas, degree: int = 2, confidence: float = 0.95) -> KappaFit:
    """Fit kappa(f) by a polynomial and take its value at f = 0.

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        Driving frequency per trial, Hz.
    kappas : array_like, shape (n,)
        Per-trial kappa from :func:`estimate`, dyn*cm/rad.
    degree : int
        Polynomial degree (the paper: 2).
    confidence : float
        Level of the confidence interval.

    Returns
    -------
    KappaFit

    Raises
    ------
    ValueError
        Mismatched or non-finite inputs, fewer than ``degree + 1`` distinct
        frequencies, or no residual degree of freedom.

    Notes
    -----
    Ordinary least squares on ``[1, f, f^2, ...]``; the covariance is
    ``s^2 (X^T X)^-1`` with ``s^2 = RSS / (n - degree - 1)`` and the interval
    is ``kappa +- t_{(1+confidence)/2, n-degree-1} * stderr``. The paper calls
    the zero-frequency value the "x-intercept".

    Warnings
    --------
    The interval treats trials as independent with equal variance; repeated
    trials of one moth are not independent, so for a population value fit
    each moth and summarise across moths. The value at 0 Hz is an
    extrapolation below the lowest driving frequency (0.2 Hz).
    """
    from scipy.stats import t as student_t

    f = np.asarray(frequencies, dtype=float)
    k = np.asarray(kappas, dtype=float)
    if f.ndim != 1 or f.shape != k.shape:
        raise ValueError(f"frequencies and kappas must be 1-D of one length, got {f.shape}, {k.shape}")
    if not (np.isfinite(f).all() and np.isfinite(k).all()):
        raise ValueError("frequencies and kappas must be finite")
    if int(degree) != degree or degree < 0:
        raise ValueError(f"degree must be a non-negative integer, got {degree}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    degree = int(degree)
    p = degree + 1
    if np.unique(f).size < p:
        raise ValueError(f"a degree-{degree} fit needs at least {p} distinct frequencies")
    dof = f.size - p
    if dof < 1:
        raise ValueError(f"a degree-{degree} fit needs more than {p} trials, got {f.size}")
    X = np.vander(f, p, increasing=True)
    coef, *_ = np.linalg.lstsq(X, k, rcond=None)
    rss = float(np.sum((k - X @ coef) ** 2))
    cov = rss / dof * np.linalg.inv(X.T @ X)
    se = float(math.sqrt(cov[0, 0]))
    half = float(student_t.ppf(0.5 + confidence / 2, dof)) * se
    return KappaFit(
        kappa=float(coef[0]),
        stderr=se,
        ci=(float(coef[0] - half), float(coef[0] + half)),
        confidence=float(confidence),
        coefficients=coef,
        cov=cov,
        dof=int(dof),
        degree=degree,
        n=int(f.size),
    )


def load_directory(directory):
    """Read a directory of lever trials (form in the module docstring).

    Parameters
    ----------
    directory : str or Path

    Returns
    -------
    list of (dict, pandas.DataFrame)
        Per trial: its ``trials.csv`` row (``path`` added) and its recording
        (columns ``time``, ``angle``, ``torque``).

    Raises
    ------
    FileNotFoundError
        No ``trials.csv``, or a trial file it lists is missing.
    ValueError
        Missing columns (naming the file), or an empty listing.
    """
    directory = Path(directory)
    listing = directory / "trials.csv"
    if not listing.is_file():
        raise FileNotFoundError(
            f"{listing}: not found; a stiffness directory needs trials.csv with columns "
            "file, frequency_hz"
        )
    from moth.io import read_table

    meta = read_table(listing, "trials.csv listing (columns file, frequency_hz)")
    missing = {"file", "frequency_hz"} - set(meta.columns)
    if missing:
        raise ValueError(f"{listing}: missing column(s) {sorted(missing)}")
    if meta.empty:
        raise ValueError(f"{listing}: lists no trials")
    trials, seen = [], {}
    for line, row in enumerate(meta.to_dict("records"), start=2):
        name = "" if _blank(row["file"]) else str(row["file"]).strip()
        if not name:
            raise ValueError(f"{listing}: row {line}: blank file; expected a trial CSV name")
        path = directory / name
        if "specimen" in row and _blank(row["specimen"]):
            raise ValueError(f"{listing}: row {line}: blank specimen for {name}; expected every "
                             "trial's specimen (or no specimen column)")
        if str(path.resolve()) in seen:
            raise ValueError(f"{listing}: row {line}: {name} is listed again (first on row "
                             f"{seen[str(path.resolve())]}); expected each trial once")
        seen[str(path.resolve())] = line
        if "sampling_hz" in row:
            try:
                row["sampling_hz"] = float(row["sampling_hz"])
            except (TypeError, ValueError):
                row["sampling_hz"] = math.nan
            if not (math.isfinite(row["sampling_hz"]) and row["sampling_hz"] > 0):
                raise ValueError(f"{listing}: row {line}: sampling_hz of {name}: expected a "
                                 f"positive number of Hz, got {row['sampling_hz']!r}")
        if not path.is_file():
            raise FileNotFoundError(f"{path}: listed in {listing} but not found")
        data = read_table(path, "trial CSV (columns time, angle, torque)")
        lacking = {"time", "angle", "torque"} - set(data.columns)
        if lacking:
            raise ValueError(f"{path}: missing column(s) {sorted(lacking)} (need time, angle, torque)")
        try:
            row["frequency_hz"] = float(row["frequency_hz"])
        except (TypeError, ValueError):
            raise ValueError(f"{listing}: frequency_hz of {row['file']} is not a number") from None
        trials.append((dict(row, path=path), data))
    return trials


def check_units(t, angle, frequency: float, sampling_hz: float | None = None) -> None:
    """Refuse a recording whose time is not in s or whose angle is not in rad.

    Parameters
    ----------
    t : array (n,)
        Sample times, strictly increasing.
    angle : array (n,)
        Abdomen angle.
    frequency : float
        Driving frequency [Hz].
    sampling_hz : float, optional
        The declared sampling rate [Hz] (``trials.csv`` column ``sampling_hz``).

    Raises
    ------
    ValueError
        Naming the column: ``"time: ... expected time in seconds (not ms)"`` or
        ``"angle: ... expected radians (not degrees)"``.
    """
    t, angle = np.asarray(t, float), np.asarray(angle, float)
    if t.size < 2 or not np.all(np.diff(t) > 0):
        return  # estimate() names it
    rate = 1.0 / float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    if sampling_hz is not None and abs(rate / sampling_hz - 1) > SAMPLING_TOLERANCE:
        raise ValueError(f"time: {rate:.6g} samples per unit of time, but sampling_hz is "
                         f"{sampling_hz:g}; expected time in seconds (not ms)")
    if rate < SAMPLES_PER_CYCLE_MIN * frequency:
        raise ValueError(f"time: {rate:.6g} samples per unit of time is fewer than "
                         f"{SAMPLES_PER_CYCLE_MIN} per cycle at {frequency:g} Hz; expected time in "
                         "seconds (not ms)")
    if span > RECORDING_MAX:
        raise ValueError(f"time: the recording spans {span:.6g} units of time, more than "
                         f"{RECORDING_MAX:g} s; expected time in seconds (not ms)")
    sweep = float(np.ptp(angle))
    if sweep > SWEEP_MAX:
        raise ValueError(f"angle: sweeps {sweep:.6g} peak to peak, more than π rad (half a turn); "
                         "expected radians (not degrees)")


def analyse_directory(directory, inertia: float = ABDOMEN_INERTIA, degree: int = 2):
    """Per-trial kappa and eta for a directory, and the pooled fit.

    Parameters
    ----------
    directory : str or Path
        See :func:`load_directory`.
    inertia : float
        Abdomen moment of inertia about the joint, g*cm^2.
    degree : int
        Degree of the kappa(f) polynomial.

    Returns
    -------
    table : pandas.DataFrame
        The ``trials.csv`` columns plus ``kappa`` (dyn*cm/rad), ``eta``
        (dyn*cm*s/rad), ``used`` (bool) and ``refused`` (the reason, "" when
        used) per trial. A refused trial (:class:`TrialRefused`) has NaN kappa
        and eta and is left out of the fit.
    fit : KappaFit
        Fit over the used trials, pooled as the paper pooled them.

    Raises
    ------
    ValueError
        As :func:`estimate` (other than a refusal) and :func:`fit_kappa`,
        prefixed by the trial file; a fit with too few used trials lists the
        refused ones.
    """
    import pandas as pd

    rows = []
    for meta, data in load_directory(directory):
        row = {k: v for k, v in meta.items() if k != "path"}
        try:
            t, angle = _column(data, "time", meta["path"]), _column(data, "angle", meta["path"])
            check_units(t, angle, meta["frequency_hz"], meta.get("sampling_hz"))
            kappa, eta = estimate(t, angle, _column(data, "torque", meta["path"]),
                                  meta["frequency_hz"], inertia)
        except TrialRefused as exc:
            rows.append(dict(row, kappa=np.nan, eta=np.nan, used=False, refused=str(exc)))
            continue
        except ValueError as exc:
            raise ValueError(f"{meta['path']}: {exc}") from None
        rows.append(dict(row, kappa=kappa, eta=eta, used=True, refused=""))
    table = pd.DataFrame(rows)
    used = table[table["used"]]
    try:
        fit = fit_kappa(used["frequency_hz"], used["kappa"], degree=degree)
    except ValueError as exc:
        refused = table.loc[~table["used"], ["file", "refused"]]
        why = "; ".join(f"{r.file}: {r.refused}" for r in refused.itertuples())
        note = f" ({len(used)} used, {len(refused)} refused: {why})" if len(refused) else ""
        raise ValueError(f"{Path(directory) / 'trials.csv'}: {exc}{note}") from None
    return table, fit


def _blank(value) -> bool:
    """A listing cell that is empty (NaN as pandas reads it) or only spaces."""
    return value is None or (isinstance(value, float) and math.isnan(value)) or not str(value).strip()


def _column(data, name: str, path) -> np.ndarray:
    try:
        return data[name].to_numpy(float)
    except (TypeError, ValueError):
        raise ValueError(f"column {name!r} holds non-numeric values; expected numbers") from None


def fit_per_specimen(table, degree: int = 2) -> dict | None:
    """Fit κ(f) for each specimen on its own.

    Parameters
    ----------
    table : pandas.DataFrame
        Per-trial ``frequency_hz``, ``kappa`` [dyn*cm/rad] and ``specimen`` (as from
        :func:`analyse_directory`).
    degree : int
        Degree of the κ(f) polynomial.

    Returns
    -------
    dict or None
        ``kappa`` (specimen → κ(0 Hz) [dyn*cm/rad]), their ``mean``, ``sd`` (ddof 1) and
        ``n``; None without a ``specimen`` column. A specimen with too few trials or
        frequencies for the fit is left out.
    """
    if "specimen" not in table.columns:
        return None
    if "used" in table.columns:
        table = table[table["used"]]
    fits = {}
    for spec, sub in table.groupby("specimen"):
        try:
            fits[str(spec)] = fit_kappa(sub["frequency_hz"], sub["kappa"], degree=degree).kappa
        except ValueError:
            continue  # too few trials or frequencies for this specimen
    vals = np.array(list(fits.values()))
    return {
        "kappa": fits,
        "mean": float(vals.mean()) if vals.size else None,
        "sd": float(vals.std(ddof=1)) if vals.size > 1 else None,
        "n": int(vals.size),
    }


def summarise(table, fit: KappaFit, inertia: float, degree: int = 2) -> dict:
    """The JSON-ready result of a lever analysis (what ``moth stiffness`` writes to fit.json).

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`analyse_directory`.
    fit : KappaFit
        The pooled fit.
    inertia : float
        The abdomen inertia used [g*cm^2].
    degree : int
        Degree of the per-specimen fits.

    Returns
    -------
    dict
        ``inertia``, ``units``, ``trials`` (used), ``trials_refused``,
        ``refused`` (file and reason of each), ``snr_min`` (the threshold),
        ``fit``, ``per_specimen`` (:func:`fit_per_specimen`) and ``eta_mean``
        [dyn*cm*s/rad] over the used trials.
    """
    used = table[table["used"]] if "used" in table.columns else table
    refused = table[~table["used"]] if "used" in table.columns else table.iloc[:0]
    return {"inertia": inertia, "units": "CGS: dyn*cm/rad, dyn*cm*s/rad",
            "trials": len(used), "trials_refused": len(refused),
            "refused": [{"file": str(r.file), "reason": r.refused} for r in refused.itertuples()],
            "snr_min": SNR_MIN, "fit": fit.as_dict(),
            "per_specimen": fit_per_specimen(table, degree),
            "eta_mean": float(used["eta"].mean())}


def plot_fit(table, fit: KappaFit, ax=None):
    """Per-trial kappa against driving frequency, with the polynomial fit.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``frequency_hz`` and ``kappa`` (as from
        :func:`analyse_directory`).
    fit : KappaFit
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        from matplotlib.figure import Figure  # no pyplot: no backend or global state

        fig = Figure(figsize=(7.5, 3.5), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    if "used" in table.columns:
        table = table[table["used"]]
    f = np.asarray(table["frequency_hz"], float)
    ax.plot(f, table["kappa"], "o", ms=4, alpha=0.6, label="trials")
    grid = np.linspace(0.0, f.max() * 1.05, 200)
    ax.plot(grid, fit(grid), "-", label=f"degree-{fit.degree} fit")
    lo, hi = fit.ci
    ax.errorbar([0.0], [fit.kappa], yerr=[[fit.kappa - lo], [hi - fit.kappa]], fmt="s", color="k",
                capsize=3, label=f"κ(0 Hz) = {fit.kappa:.0f} dyn·cm/rad\n(bar: {fit.confidence:.0%} CI)")
    ax.set_xlabel("driving frequency [Hz]")
    ax.set_ylabel("κ [dyn·cm/rad]")
    from moth.figstyle import legend_beside, plain_ticks

    plain_ticks(ax, "both")
    ax.set_title("κ = Re(T/Θ) + I ω² per trial, extrapolated to 0 Hz", fontsize=9)
    legend_beside(ax)
    return fig
