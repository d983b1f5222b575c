"""The paper's sampling receding-horizon flower tracker (Methods, Fig. 2).

Every re-plan (every ``execute × horizon`` = 5 ms by default) the controller

1. draws ``samples`` constant controls uniformly in the control box
   (τ_wing = 0 for the underactuated treatments ua and us);
2. integrates each over the ``horizon`` (20 ms) from the same state;
3. scores each end state with the loss of eq. 3 against the goal at the
   horizon's end (weights of Table A3; φ is not penalised);
4. keeps the best and moves to its state at ``execute`` (25 %) of the horizon.

Selection and the recorded flight
---------------------------------
Step 2–4 are done by :func:`moth.controller.selection.select`: it returns the sample that
integrating *every* sample at the accurate setting
(:data:`moth.engine.integrate.ACCURATE_TOL`, scaled error ≤ 1e-5 against Radau) would
choose, while integrating accurately only the few samples whose screened loss
bounds could still beat the best one (a certified branch and bound over three
tiers; docs/decisions.md §D13). What the flight records (the next initial
state, the predicted end state, the loss and the metrics) always comes from
the accurate integration; ``Flight.refined`` counts the samples integrated
accurately per re-plan. With ``screen_steps=None, mid_steps=None`` every
sample is integrated at the accurate setting (the brute-force reference).

Samples whose state becomes non-finite at the accurate setting are never
selected (non-finite at a cheap tier, they are passed on to the accurate one).
If every sample of a re-plan diverges, :class:`FlightError` is raised; it
carries the flight up to that re-plan.

A seed fixes the whole flight: re-plan k draws from
``numpy.random.SeedSequence(seed, spawn_key=(k,))``. Samples are integrated
independently, so the flight is identical at any thread count.
"""

from __future__ import annotations

import math
import time

import numpy as np

from moth import metrics, validate
from moth.controller import goal as goal_mod
from moth.controller.boxes import PRESETS, ControlBox, control_box
from moth.controller.selection import MID_STEPS, SCREEN_STEPS, select, weighted_loss
from moth.engine.integrate import ACCURATE_TOL
from moth.flight import Flight
from moth.model import Params

__all__ = ["PRESETS", "WEIGHTS", "ControlBox", "Flight", "FlightError", "control_box", "draw_controls",
           "fly", "loss"]

#: Loss weights of Table A3, by state variable (docs/decisions.md §D8). φ and φ̇ are not penalised.
WEIGHTS = {"x": 1e9, "y": 1e10, "theta": 1e10, "xd": 1e-5, "yd": 1e-5, "thetad": 1e8}
_W_INDEX = {"x": 0, "y": 1, "theta": 2, "xd": 4, "yd": 5, "thetad": 6}


def draw_controls(rng: np.random.Generator, n: int, box: ControlBox, wing_torque: bool) -> np.ndarray:
    """n controls (F, α, τ_abdo, τ_wing), uniform in the box; τ_wing = 0 if not wing_torque."""
    u = np.empty((n, 4))
    u[:, 0] = rng.uniform(*box.F, n)
    u[:, 1] = rng.uniform(*box.alpha, n)
    u[:, 2] = rng.uniform(*box.tau_abdo, n)
    u[:, 3] = rng.uniform(*box.tau_wing, n) if wing_torque else 0.0
    return u


def _weight_vector(weights=None) -> np.ndarray:
    """Loss weights as a vector over the 8 state components (0 where not penalised)."""
    w = np.zeros(8)
    for name, wk in (WEIGHTS if weights is None else weights).items():
        w[_W_INDEX[name]] = wk
    return w


def loss(end, goal, weights=None) -> np.ndarray:
    """Loss of eq. 3: Σ w_k (s_k − goal_k)² over x, y, θ, ẋ, ẏ, θ̇; inf where not finite."""
    return weighted_loss(end, np.asarray(goal, dtype=np.float64), _weight_vector(weights))


class FlightError(RuntimeError):
    """A flight that could not go on; ``.flight`` holds what was flown so far."""

    def __init__(self, message, flight):
        super().__init__(message)
        self.flight = flight


def _check_selection(mid_steps, tol):
    """The selection's settings (the other arguments are checked by moth.validate)."""
    if mid_steps is not None:
        validate.integer("mid_steps", mid_steps, low=1)
    validate.number("tol", tol, low=0, high=1, low_open=True, high_open=True)


def fly(params: Params, duration: float = 10.0, samples: int = 2500, horizon: float = 0.02,
        execute: float = 0.25, seed: int = 0, weights: dict | None = None,
        box: ControlBox | str | None = None, screen_steps: int | None = SCREEN_STEPS,
        mid_steps: int | None = MID_STEPS, tol: float = ACCURATE_TOL,
        y0=None, progress: bool = False) -> Flight:
    """Fly the moth after the flower for ``duration`` seconds.

    Parameters
    ----------
    params : moth.model.Params
    duration : float
        Flight time [s]; the flight has ceil(duration / (execute × horizon)) re-plans.
    samples : int
        Controls drawn per re-plan (paper: 2500).
    horizon : float
        Rollout horizon [s] (paper: 0.02).
    execute : float
        Fraction of the horizon executed before re-planning, in (0, 1] (paper: 0.25).
    seed : int
        Fixes the whole flight.
    weights : dict, optional
        Loss weights by state name (x, y, theta, xd, yd, thetad); default Table A3.
    box : str or ControlBox, optional
        Control ranges: a preset name (``"paper-text"``, the default, or ``"authors-code"``)
        or a box (:func:`control_box`; docs/decisions.md §D7).
    screen_steps, mid_steps : int or None
        Fixed steps per horizon of the selection's first and last cheap tiers
        (:func:`moth.controller.selection.ladder`: 10, 20, 40, 80 by default);
        ``screen_steps=None`` integrates every sample at the accurate setting
        (the brute-force reference). They change the cost, never the winner.
    tol : float
        Tolerance of the accurate setting (default :data:`moth.engine.integrate.ACCURATE_TOL`).
    y0 : array (8,), optional
        Initial state; default at rest at the origin, θ₀ = params.theta0, φ₀ = params.phi0.
    progress : bool
        Show progress on stderr (:func:`moth.progress.progress`: a tqdm bar on a
        terminal, plain lines in logs).

    Returns
    -------
    Flight

    Raises
    ------
    ValueError
        For a bad option (named in the message).
    FlightError
        If every sample of a re-plan diverged; ``.flight`` has the flight so far.
    """
    validate.flight_arguments(params, duration, samples, horizon, execute, seed, weights,
                              screen_steps, y0, known_weights=WEIGHTS)
    box = control_box(box)
    _check_selection(mid_steps, tol)
    samples = int(samples)
    screen_steps = None if screen_steps is None else int(screen_steps)
    mid_steps = None if mid_steps is None else int(mid_steps)
    w = _weight_vector(weights)
    dt = execute * horizon
    n = math.ceil(duration / dt - 1e-9)
    if y0 is None:
        y0 = np.array([0.0, 0.0, params.theta0, params.phi0, 0.0, 0.0, 0.0, 0.0])
    y = np.asarray(y0, dtype=np.float64).copy()
    if y.shape != (8,) or not np.all(np.isfinite(y)):
        raise ValueError(f"y0: expected 8 finite numbers, got {y0!r}")

    times = np.arange(n + 1) * dt
    states = np.full((n + 1, 8), np.nan)
    states[0] = y
    controls = np.full((n, 4), np.nan)
    predicted = np.full((n, 8), np.nan)
    goals = goal_mod.goal_state(times[:-1] + horizon)
    losses = np.full(n, np.nan)
    diverged = np.zeros(n, dtype=np.int64)
    refined = np.zeros(n, dtype=np.int64)
    settings = {"duration": duration, "samples": samples, "horizon": horizon, "execute": execute,
                "screen_steps": screen_steps if screen_steps is not None else -1,
                "mid_steps": mid_steps if mid_steps is not None else -1,
                "tol": float(tol), "weights": dict(weights or WEIGHTS),
                "box": box.as_dict()}

    def result(k, complete):
        start, end = states[:k], predicted[:k]
        w = metrics.work(controls[:k], start, end, params.L3)
        return Flight(times=times[:k + 1], states=states[:k + 1], controls=controls[:k],
                      predicted=end, goal=goals[:k], loss=losses[:k], diverged=diverged[:k],
                      refined=refined[:k],
                      tracking_error=metrics.tracking_error(end, goals[:k], params.body_length),
                      work=w, cost_of_transport=metrics.cost_of_transport(w, start, end, params.m1,
                                                                         params.g),
                      params=params, settings=settings, seed=seed,
                      wall_time=time.perf_counter() - t0, complete=complete)

    from moth.progress import progress as make_progress

    bar = make_progress(n, params.group, unit="replan", enabled=progress)
    t0 = time.perf_counter()
    try:
        for k in range(n):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
            u = draw_controls(rng, samples, box, params.wing_torque)
            sel = select(y, u, goals[k], params, horizon, execute, w, screen_steps=screen_steps,
                         mid_steps=mid_steps, tol=tol)
            if sel is None:
                raise FlightError(f"re-plan {k} (t = {times[k]:.4f} s): all {samples} samples "
                                  "diverged", result(k, False))
            diverged[k] = sel.diverged
            refined[k] = sel.refined
            controls[k] = u[sel.index]
            predicted[k] = sel.end
            losses[k] = sel.loss
            y = sel.at.copy()
            states[k + 1] = y
            bar.update(1)
    finally:
        bar.close()
    return result(n, True)
