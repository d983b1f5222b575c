"""The paper's sampling receding-horizon flower tracker (Methods, Fig. 2).

Every re-plan (every ``execute × horizon`` = 5 ms by default) the controller

1. draws ``samples`` constant controls uniformly in the control box
   (τ_wing = 0 for the underactuated treatments ua and us);
2. integrates each over the ``horizon`` (20 ms) from the same state;
3. scores each end state with the loss of eq. 3 against the goal at the
   horizon's end (weights of Table A3; φ is not penalised);
4. keeps the best and moves to its state at ``execute`` (25 %) of the horizon.

Screening and the recorded flight
---------------------------------
Step 2 runs at a cheap *screening* setting (:data:`moth.integrate.SCREEN_STEPS`
steps per horizon, the Jacobian re-evaluated every
:data:`moth.integrate.SCREEN_JAC_EVERY` steps: once per rollout when
screen_steps ≤ 10; docs/decisions.md §D13). The ``refine`` best screened
samples are then re-integrated at the accurate setting (:data:`moth.integrate.DEFAULT_STEPS`, scaled error
≤ 1e-5 against Radau), re-scored, and the best of those is the winner. What the
flight records (the next initial state, the predicted end state, the loss and
the metrics) always comes from the accurate re-integration. With
``screen_steps=None`` every sample is integrated at the accurate setting.

Samples whose state becomes non-finite are marked diverged and never selected.
If every sample of a re-plan diverges, :class:`FlightError` is raised; it
carries the flight up to that re-plan.

A seed fixes the whole flight: re-plan k draws from
``numpy.random.SeedSequence(seed, spawn_key=(k,))``. Samples are integrated
independently, so the flight is identical at any thread count.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from moth import goal as goal_mod
from moth import metrics, validate
from moth.boxes import PRESETS, ControlBox, control_box
from moth.flight import Flight
from moth.integrate import DEFAULT_STEPS, SCREEN_JAC_EVERY, SCREEN_STEPS, rollout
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


def loss(end, goal, weights=None) -> np.ndarray:
    """Loss of eq. 3: Σ w_k (s_k − goal_k)² over x, y, θ, ẋ, ẏ, θ̇; inf where not finite."""
    w = WEIGHTS if weights is None else weights
    end = np.asarray(end)
    total = np.zeros(end.shape[:-1])
    for name, wk in w.items():
        k = _W_INDEX[name]
        total = total + wk * (end[..., k] - goal[..., k]) ** 2
    return np.where(np.isfinite(total), total, np.inf)


class FlightError(RuntimeError):
    """A flight that could not go on; ``.flight`` holds what was flown so far."""

    def __init__(self, message, flight):
        super().__init__(message)
        self.flight = flight


def _validate(duration, samples, horizon, execute, screen_steps, steps, refine):
    if isinstance(samples, bool) or int(samples) != samples or samples < 1:
        raise ValueError(f"samples: expected an integer ≥ 1, got {samples!r}")
    if not (math.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon: expected a positive number of seconds, got {horizon!r}")
    if not (math.isfinite(execute) and 0 < execute <= 1):
        raise ValueError(f"execute: expected a fraction in (0, 1], got {execute!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration: expected a positive number of seconds, got {duration!r}")
    for name, v in (("steps", steps), ("screen_steps", screen_steps)):
        if v is not None and (int(v) != v or v < 1):
            raise ValueError(f"{name}: expected a positive integer, got {v!r}")
    if abs(steps * execute - round(steps * execute)) > 1e-9:
        raise ValueError(f"steps × execute must be an integer (steps={steps}, execute={execute})")
    if int(refine) != refine or refine < 1:
        raise ValueError(f"refine: expected an integer ≥ 1, got {refine!r}")


def fly(params: Params, duration: float = 10.0, samples: int = 2500, horizon: float = 0.02,
        execute: float = 0.25, seed: int = 0, weights: dict | None = None,
        box: ControlBox | None = None, screen_steps: int | None = SCREEN_STEPS,
        steps: int | None = None, refine: int = 8, y0=None, progress: bool = False) -> Flight:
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
    screen_steps : int or None
        Steps per horizon for screening all samples; None screens at the accurate setting.
    steps : int, optional
        Steps per horizon of the accurate setting; default DEFAULT_STEPS per 20 ms.
    refine : int
        How many of the best screened samples are re-integrated accurately.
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
                              screen_steps, y0, steps, known_weights=WEIGHTS)
    box = control_box(box)
    if weights is not None:
        unknown = set(weights) - set(_W_INDEX)
        if unknown:
            raise ValueError(f"weights: unknown names {sorted(unknown)}; expected {sorted(_W_INDEX)}")
    if steps is None:
        steps = max(4, round(DEFAULT_STEPS * horizon / 0.02))
    _validate(duration, samples, horizon, execute, screen_steps, steps, refine)
    samples, steps, refine = int(samples), int(steps), min(int(refine), int(samples))
    if screen_steps is not None:
        screen_steps = int(screen_steps)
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
                "steps": steps, "refine": refine, "weights": dict(weights or WEIGHTS),
                "box": {k: [float(x) for x in v] for k, v in dataclasses.asdict(box).items()}}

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
            g = goals[k]
            if screen_steps is not None:
                screened = rollout(y, u, horizon, params, steps=screen_steps,
                                   jac_every=min(SCREEN_JAC_EVERY, screen_steps))
                lk = loss(screened, g, weights)
                diverged[k] = int(np.sum(~np.isfinite(screened).all(axis=1)))
                finite = np.flatnonzero(np.isfinite(lk))
                if finite.size == 0:
                    raise FlightError(f"re-plan {k} (t = {times[k]:.4f} s): all {samples} samples "
                                      "diverged", result(k, False))
                best = finite[np.argsort(lk[finite], kind="stable")[:refine]]
            else:
                best = np.arange(samples)
            acc = rollout(y, u[best], horizon, params, steps=steps, fractions=(execute,), full=True)
            refined[k] = len(best)
            la = loss(acc.end, g, weights)
            if screen_steps is None:
                diverged[k] = int(np.sum(~acc.ok))
            if not np.any(np.isfinite(la)):
                raise FlightError(f"re-plan {k} (t = {times[k]:.4f} s): every candidate diverged",
                                  result(k, False))
            j = int(np.argmin(la))
            controls[k] = u[best[j]]
            predicted[k] = acc.end[j]
            losses[k] = la[j]
            y = acc.at[execute][j].copy()
            states[k + 1] = y
            bar.update(1)
    finally:
        bar.close()
    return result(n, True)
