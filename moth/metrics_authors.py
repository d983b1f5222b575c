"""The authors' Paper II metrics, as their scripts compute them (docs/decisions.md §D15).

Pure functions of one flight's re-plan instants, its executed states at those
instants and its controls, with the definitions of the first author's
``MATLAB_code/work_12h_compSize_vert.m`` and ``curateTheData_12h_fa_LSF_1.m``
(JorgeBJr/multibodyDynamicsModel, :data:`SOURCE`):

- **segments** are the executed stretches between consecutive re-plan instants
  (theirs every 25 odeint points, 5.05 ms); Δx, Δy, Δθ and Δβ (β = φ − θ − π)
  are differences of the states at those instants, |Δr| = √(Δx² + Δy²) is the
  displacement of the thorax–abdomen joint (:func:`segments`);
- **work** of segment j with the control u_j of re-plan j (held over it):
  |τ_wing Δθ| (fa, fs) + |τ_abdo Δβ| + F |Δr| (+ |(L3 − L1) F sin α Δθ| for fs,
  us: the moment of the force about the head-thorax centre, from the script's
  comments; Paper II flew fa only) (:func:`work_segments`);
- **cost of transport** of a segment: work / ((m1 / 2) g |Δr|), infinite where
  |Δr| = 0 and the work is positive, NaN where both are zero
  (:func:`cost_segments`);
- **tracking error** at the re-plan instants: √((x − x_g)² + (y − y_g)²) over the
  body length 2 (a1 + a2) + L_pet, L_pet = e · 2 (a1 + a2) (:func:`authors_body_length`,
  :func:`tracking_error_instants`);
- **per flight**: MATLAB's ``nanmean`` (NaN dropped, ±inf kept, :func:`nanmean`)
  of the segment work and cost over all segments, and of the tracking error
  over the instants after the start (:func:`flight_metrics`).

Before any of this the curation turns every state component that is exactly
0 into NaN, except at the start (``zeros_as_missing``), to drop the columns a
failed flight never filled.

Units are CGS (cm, g, s, dyn, dyn·cm, rad, erg); their scripts work in SI and
export the work in mJ (1 mJ = 10⁴ erg); cost and tracking error are
dimensionless either way.
"""

from __future__ import annotations

import math

import numpy as np

from moth import validate

__all__ = [
    "DEFINITIONS",
    "SOURCE",
    "authors_body_length",
    "cost_segments",
    "flight_metrics",
    "nanmean",
    "segments",
    "tracking_error_instants",
    "work_segments",
]

#: Where the definitions are: repository, commit, paths.
SOURCE = {
    "repository": "JorgeBJr/multibodyDynamicsModel",
    "commit": "7891f76f69bebed18aea4b90f686dbc5bcf01bf6",
    "paths": ("MATLAB_code/work_12h_compSize_vert.m", "MATLAB_code/curateTheData_12h_fa_LSF_1.m"),
}

#: The authors' per-flight metrics by name (the columns of their dataFolder_GLM CSVs).
DEFINITIONS = {
    "ndTE": "tracking error at the re-plan instants after the start, sqrt((x - x_g)^2 + "
            "(y - y_g)^2) over 2 (a1 + a2) + L_pet; nanmean per flight "
            "(work_12h_compSize_vert.m:973, :1168; curateTheData_12h_fa_LSF_1.m:717-734)",
    "cost": "per segment between re-plan instants, work / ((m1/2) g |dr|); nanmean over the "
            "segments (work_12h_compSize_vert.m:851-855, :1167)",
    "work": "per segment |tau_wing dtheta| + |tau_abdo dbeta| + F |dr| (fa); nanmean over the "
            "segments, in erg here, in mJ in their CSVs (work_12h_compSize_vert.m:700-703, "
            ":1166, :1321)",
}


def _array(name, value, shape_tail, ndim) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of numbers") from None
    if a.ndim != ndim or (shape_tail is not None and a.shape[1:] != shape_tail):
        want = "(n,)" if ndim == 1 else f"(n, {shape_tail[0]})"
        raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite numbers")
    return a


def _positive(name, value) -> float:
    return validate.number(name, value, low=0.0, low_open=True)


def _nonnegative(name, value) -> float:
    return validate.number(name, value, low=0.0)


def nanmean(values) -> float:
    """MATLAB's ``nanmean``: the mean of the non-NaN values; ±inf are kept; all NaN gives NaN.

    >>> nanmean([1.0, float("nan"), 3.0]), nanmean([1.0, float("inf")])
    (2.0, inf)
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[~np.isnan(v)]
    if not v.size:
        return math.nan
    with np.errstate(invalid="ignore"):
        return float(np.mean(v))


def _missing_zeros(states: np.ndarray) -> np.ndarray:
    """The curation's zeros → NaN, every component of every instant but the start."""
    out = states.copy()
    rest = out[1:]
    rest[rest == 0.0] = np.nan
    return out


def segments(states) -> dict:
    """Differences between consecutive instants (work_12h_compSize_vert.m:506-586).

    Parameters
    ----------
    states : array, shape (n + 1, 8)
        (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇) at the re-plan instants, the start first [cm, rad, ...].

    Returns
    -------
    dict of ndarray, shape (n,)
        ``dx``, ``dy``, ``dr`` [cm] (the joint's displacement), ``dtheta``, ``dbeta`` [rad]
        with β = φ − θ − π (curateTheData_12h_fa_LSF_1.m:635).
    """
    s = np.asarray(states, dtype=np.float64)
    beta = s[:, 3] - s[:, 2] - math.pi
    dx, dy = np.diff(s[:, 0]), np.diff(s[:, 1])
    return {"dx": dx, "dy": dy, "dr": np.sqrt(dx**2 + dy**2), "dtheta": np.diff(s[:, 2]),
            "dbeta": np.diff(beta)}


def work_segments(states, controls, *, wing_torque: bool, force_shifted: bool, L1: float = 0.0,
                  L3: float = 0.0) -> np.ndarray:
    """The authors' work of each segment [erg] (work_12h_compSize_vert.m:303-323, 700-703).

    Parameters
    ----------
    states : array, shape (n + 1, 8)
    controls : array, shape (n, 4)
        (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]) of re-plan j, held over segment j.
    wing_torque : bool
        The treatment has a wing torque (fa, fs): the term |τ_wing Δθ|.
    force_shifted : bool
        The force acts off the head-thorax centre (fs, us): the term
        |(L3 − L1) F sin α Δθ| (the script's comment, lines 306-309; no code of it is
        published).
    L1, L3 : float
        Joint to the head-thorax centre and to the force point [cm]; used only when
        ``force_shifted``.

    Returns
    -------
    ndarray, shape (n,)
        Each term taken in absolute value, then summed (F ≥ 0, |Δr| ≥ 0).
    """
    d = segments(states)
    u = np.asarray(controls, dtype=np.float64)
    F, alpha, tau_abdo, tau_wing = u[:, 0], u[:, 1], u[:, 2], u[:, 3]
    w = np.abs(tau_abdo * d["dbeta"]) + np.abs(F * d["dr"])
    if wing_torque:
        w = w + np.abs(tau_wing * d["dtheta"])
    if force_shifted:
        w = w + np.abs((L3 - L1) * F * np.sin(alpha) * d["dtheta"])
    return w


def cost_segments(work, states, *, m1: float, g: float) -> np.ndarray:
    """Cost of transport of each segment, work / ((m1/2) g |Δr|) (work_12h_compSize_vert.m:851-855).

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless; +inf where |Δr| = 0 < work, NaN where both are 0 (as MATLAB divides).
    """
    dr = segments(states)["dr"]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(work, dtype=np.float64) / ((m1 / 2.0) * g * dr)


def authors_body_length(a1: float, a2: float, petiole_fraction: float = 0.0) -> float:
    """Their body length 2 (a1 + a2) + L_pet, L_pet = e · 2 (a1 + a2) [cm] (work_12h_compSize_vert.m:88-112).

    >>> authors_body_length(0.9, 1.9), round(authors_body_length(0.9, 1.9, 0.4), 6)
    (5.6, 7.84)
    """
    a1, a2 = _positive("a1", a1), _positive("a2", a2)
    e = _nonnegative("petiole_fraction", petiole_fraction)
    return 2.0 * (a1 + a2) + e * 2.0 * (a1 + a2)


def tracking_error_instants(states, goal_xy, body_length: float) -> np.ndarray:
    """Tracking error at each instant over the body length (curateTheData_12h_fa_LSF_1.m:717-734,
    work_12h_compSize_vert.m:973).

    Parameters
    ----------
    states : array, shape (m, 8)
    goal_xy : array, shape (m, 2)
        The goal's (x, y) at the same instants [cm].
    body_length : float
        :func:`authors_body_length` [cm].

    Returns
    -------
    ndarray, shape (m,)
        Dimensionless.
    """
    s, gxy = np.asarray(states, dtype=np.float64), np.asarray(goal_xy, dtype=np.float64)
    return np.sqrt((s[:, 0] - gxy[:, 0]) ** 2 + (s[:, 1] - gxy[:, 1]) ** 2) / body_length


def flight_metrics(times, states, controls, goal_xy, *, m1: float, g: float, a1: float,
                   a2: float, petiole_fraction: float = 0.0, wing_torque: bool = True,
                   force_shifted: bool = False, L1: float = 0.0, L3: float = 0.0,
                   zeros_as_missing: bool = True) -> dict:
    """One flight's ``ndTE``, ``cost`` and ``work`` under the authors' definitions (§D15).

    Parameters
    ----------
    times : array, shape (n + 1,)
        The re-plan instants [s], the start first, strictly increasing.
    states : array, shape (n + 1, 8)
        The executed states at those instants.
    controls : array, shape (n, 4)
        The control chosen at each re-plan (F, α, τ_abdo, τ_wing).
    goal_xy : array, shape (n + 1, 2)
        The goal's (x, y) at the instants [cm].
    m1 : float
        Head-thorax mass [g].
    g : float
        Gravity [cm/s²].
    a1, a2 : float
        Long semi-axes of the head-thorax and the abdomen [cm] (the body length).
    petiole_fraction : float
        e of L_pet = e · 2 (a1 + a2).
    wing_torque, force_shifted : bool
        Treatment flags (fa: True, False; fs: True, True; ua: False, False; us: False, True).
    L1, L3 : float
        [cm], for the force-shifted term only.
    zeros_as_missing : bool
        Apply the curation's zeros → NaN (all instants but the start). Default True.

    Returns
    -------
    dict
        ``ndTE`` (nanmean of the tracking error over instants 1..n), ``cost`` (nanmean of
        the segment costs), ``work_erg`` and ``work_mJ`` (nanmean of the segment work),
        ``n_segments``, ``n_cost_nan``, ``n_cost_inf`` (segments with |Δr| = 0),
        ``n_te_nan``, ``body_length`` [cm].

    Raises
    ------
    ValueError
        A wrong shape, a non-finite input, times not strictly increasing, or a
        non-positive m1, g, a1, a2; the message names the field.
    """
    t = _array("times", times, None, 1)
    s = _array("states", states, (8,), 2)
    u = _array("controls", controls, (4,), 2)
    gxy = _array("goal_xy", goal_xy, (2,), 2)
    n = t.size - 1
    if n < 1:
        raise ValueError(f"times: expected at least 2 instants (the start and one re-plan), "
                         f"got {t.size}")
    if not np.all(np.diff(t) > 0):
        raise ValueError("times: expected strictly increasing instants")
    for name, arr, rows in (("states", s, n + 1), ("controls", u, n), ("goal_xy", gxy, n + 1)):
        if arr.shape[0] != rows:
            raise ValueError(f"{name}: expected {rows} rows for {n + 1} instants, got "
                             f"{arr.shape[0]}")
    m1, g = _positive("m1", m1), _positive("g", g)
    L1, L3 = _nonnegative("L1", L1), _nonnegative("L3", L3)
    bl = authors_body_length(a1, a2, petiole_fraction)
    if zeros_as_missing:
        s = _missing_zeros(s)
    w = work_segments(s, u, wing_torque=bool(wing_torque), force_shifted=bool(force_shifted),
                      L1=L1, L3=L3)
    c = cost_segments(w, s, m1=m1, g=g)
    te = tracking_error_instants(s, gxy, bl)
    work = nanmean(w)
    return {
        "ndTE": nanmean(te[1:]),
        "cost": nanmean(c),
        "work_erg": work,
        "work_mJ": work * 1e-4,
        "n_segments": int(n),
        "n_cost_nan": int(np.isnan(c).sum()),
        "n_cost_inf": int(np.isinf(c).sum()),
        "n_te_nan": int(np.isnan(te[1:]).sum()),
        "body_length": bl,
    }
