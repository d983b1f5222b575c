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
The planner (:mod:`moth.controller.planner`) does steps 1–4; the paper's,
:class:`~moth.controller.planner.RandomSampling`, draws the samples and chooses
with :func:`moth.controller.selection.select`: it returns the sample that
integrating *every* sample at the accurate setting
(:data:`moth.engine.integrate.ACCURATE_TOL`, scaled error ≤ 1e-5 against Radau) would
choose, while integrating accurately only the few samples whose screened loss
bounds could still beat the best one (a certified branch and bound over the
cheap tiers of :attr:`moth.controller.settings.Settings.tiers` (5, 10, 20, 40 and
80 steps by default) and the accurate one; docs/decisions.md §D13). What the flight records (the next initial
state, the predicted end state, the loss and the metrics) always comes from
the accurate integration; ``Flight.refined`` counts the samples integrated
accurately per re-plan. With ``controller.screen_steps = 0`` every sample is
integrated at the accurate setting (the brute-force reference).

Samples whose state becomes non-finite at the accurate setting are never
selected (non-finite at a cheap tier, they are passed on to the accurate one).
If every sample of a re-plan diverges, :class:`FlightError` is raised; it
carries the flight up to that re-plan.

Everything that decides the flight is one value, a
:class:`moth.configuration.Configuration`; with it, a seed fixes the whole flight
(re-plan k draws from ``numpy.random.SeedSequence(seed, spawn_key=(k,))``).
Samples are integrated independently, so the flight is identical at any thread count.
"""

from __future__ import annotations

import time

import numpy as np

from moth import metrics, validate
from moth.configuration import Configuration, configuration
from moth.controller.planner import PLANNERS, Planner, RandomSampling
from moth.flight import Flight

__all__ = ["FlightError", "fly"]


class FlightError(RuntimeError):
    """A flight that could not go on; ``.flight`` holds what was flown so far."""

    def __init__(self, message, flight):
        super().__init__(message)
        self.flight = flight


def _configuration(config) -> Configuration:
    from moth.model import Params

    if isinstance(config, Params):
        raise ValueError("fly: expected a Configuration (moth.configuration.configuration(...)); "
                         "for a Params p, pass configuration(params=p)")
    return configuration(config)


def fly(config: Configuration | str | None = None, duration: float = 10.0, seed: int = 0,
        progress: bool = False, planner: type[Planner] | str = RandomSampling) -> Flight:
    """Fly the moth after the flower for ``duration`` seconds.

    Parameters
    ----------
    config : Configuration, str or path, optional
        Everything that decides the flight (:func:`moth.configuration.configuration`): a
        configuration, a shipped name or a TOML file; default ``paper-2022``.
    duration : float
        Flight time [s]; the flight has ceil(duration / (execute × horizon)) re-plans.
    seed : int
        Fixes the whole flight, in [0, 2⁶⁴).
    progress : bool
        Show progress on stderr (:func:`moth.progress.progress`: a tqdm bar on a
        terminal, plain lines in logs).
    planner : Planner subclass or name
        How each re-plan proposes and chooses (:mod:`moth.controller.planner`);
        default the paper's random sampling.

    Returns
    -------
    Flight
        With ``flight.config`` the configuration it was flown with.

    Raises
    ------
    ValueError
        For a bad option (named in the message).
    FlightError
        If a re-plan had no usable sample (all diverged); ``.flight`` has the flight so far.

    Examples
    --------
    >>> from moth.configuration import configuration
    >>> f = fly(configuration("paper-2022", samples=50), duration=0.01, seed=1)
    >>> f.controls.shape, f.config.name
    ((2, 4), 'paper-2022+changes')
    """
    config = _configuration(config)
    if isinstance(planner, str):
        planner = validate.choice("planner", planner, PLANNERS) and PLANNERS[planner]
    model, s = config.model, config.controller
    validate.flight_arguments(model, duration, s.samples, s.horizon, s.execute, seed, None,
                              None, config.initial_state)
    n = s.replans(duration)
    y = config.initial_state
    times = np.arange(n + 1) * s.interval
    states = np.full((n + 1, 8), np.nan)
    states[0] = y
    controls = np.full((n, 4), np.nan)
    predicted = np.full((n, 8), np.nan)
    goals = config.goal.state(config.goal.times(n, s.horizon, s.interval))
    losses = np.full(n, np.nan)
    diverged = np.zeros(n, dtype=np.int64)
    refined = np.zeros(n, dtype=np.int64)
    plan = planner(config, seed)

    def result(k, complete):
        start, end = states[:k], predicted[:k]
        w = metrics.work(controls[:k], start, end, model.L3)
        return Flight(times=times[:k + 1], states=states[:k + 1], controls=controls[:k],
                      predicted=end, goal=goals[:k], loss=losses[:k], diverged=diverged[:k],
                      refined=refined[:k],
                      tracking_error=metrics.tracking_error(end, goals[:k], model.body_length),
                      work=w, cost_of_transport=metrics.cost_of_transport(w, start, end, model.m1,
                                                                         model.g),
                      params=model, settings=settings_of(config, duration), seed=seed,
                      wall_time=time.perf_counter() - t0, complete=complete, config=config,
                      planner=plan.name)

    from moth.progress import progress as make_progress

    bar = make_progress(n, config.group, unit="replan", enabled=progress)
    t0 = time.perf_counter()
    try:
        for k in range(n):
            u = plan.propose(k, y)
            sel = plan.choose(k, y, u, goals[k])
            if sel is None:
                raise FlightError(f"re-plan {k} (t = {times[k]:.4f} s): all {len(u)} samples "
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


def settings_of(config: Configuration, duration: float) -> dict:
    """The flat settings a result file records (``setting_*``): duration, the controller's
    settings (a tier of 0 steps as -1, as files always have) and the control box flown."""
    s = config.controller
    return {"duration": duration, "samples": s.samples, "horizon": s.horizon,
            "execute": s.execute, "screen_steps": s.screen_steps or -1,
            "mid_steps": s.mid_steps or -1, "tol": float(s.tol), "weights": s.weight_dict,
            "box": config.control_box.as_dict()}
