"""The planner seam: one interface over one task, and what every planner shares.

A planner is built once per flight (:func:`moth.controller.planners.make_planner`) from the
configuration and the flight's seed, and keeps its own state between re-plans (a warm
start). At re-plan k the receding-horizon loop (:func:`moth.controller.tracker.fly`) gives it
one :class:`moth.controller.task.Task` (the true state, the goal at the horizon's end,
the weights, the box, the horizon, the treatment's active controls, the rollout budget)
and gets back one :class:`moth.controller.task.Plan` (the chosen control, the planner's own
estimate of its loss, diagnostics) or None when it found no usable control. The loop,
not the planner, integrates the chosen control at the accurate setting from the true
state (docs/decisions.md §D17).

What a planner may use to score candidates: :func:`cheap_losses`, the engine's fixed-step
setting (``steps`` Rosenbrock–W steps per horizon, as the random-sampling selection's
cheap tiers). Its ranking is then an estimate, not certified: only the paper's random
sampling (:class:`moth.controller.random_sampling.RandomSampling`) certifies its winner
against exact evaluation of its samples (§D13).

Shared helpers: :func:`replan_rng` (the random stream of re-plan k of a seed),
:func:`gaussian_controls` (a Gaussian population around a mean, clipped to the box, α
wrapped when the box spans a full turn) and :func:`fit` (the mean and spread of weighted
controls, α on the circle).

Examples
--------
>>> import numpy as np
>>> from moth.controller.planner import replan_rng
>>> a = replan_rng(0, 3).uniform(size=2); b = replan_rng(0, 3).uniform(size=2)
>>> bool((a == b).all())
True
"""

from __future__ import annotations

import math

import numpy as np

from moth.accuracy import JAC_EVERY
from moth.controller.task import Plan, Task
from moth.engine.integrate import rollout

__all__ = ["Planner", "cheap_losses", "fit", "gaussian_controls", "periodic_alpha", "population",
           "replan_rng"]


class Planner:
    """The interface of a planner (module docstring). Subclasses set :attr:`name` and
    implement :meth:`plan`."""

    #: The name a configuration gives (``controller.planner``).
    name = "planner"

    def __init__(self, config, seed: int):
        self.config = config
        self.seed = int(seed)
        self.options = config.controller.options
        #: The control the next re-plan warm-starts from (None: none yet); a planner that
        #: warm-starts sets it to each plan's control.
        self.previous = None

    def plan(self, task: Task) -> Plan | None:
        """The control for ``task``, or None if no candidate was usable."""
        raise NotImplementedError

    def start(self, task: Task):
        """What a population planner's re-plan starts from: ``(rng, bounds (4, 2), width (4,),
        mean (4,))``, its random stream (:func:`replan_rng`), the box (inactive controls
        [0, 0]), its widths, and the mean: the previous re-plan's control when the options
        warm-start and there is one, else the box's centre."""
        rng = replan_rng(self.seed, task.replan)
        b = task.bounds
        mean = self.previous if (self.options.warm_start and self.previous is not None) \
            else b.mean(axis=1)
        return rng, b, b[:, 1] - b[:, 0], mean

    def warm_start(self, control) -> None:
        """Warm-start the next re-plan from ``control`` (4,), as if the previous re-plan had
        chosen it (for re-plans from states of another flight; a no-op for a planner
        without memory)."""
        self.previous = None if control is None else np.array(control, dtype=np.float64)


def replan_rng(seed: int, k: int) -> np.random.Generator:
    """The random stream of re-plan ``k`` of the flight seeded ``seed``:
    ``SeedSequence(seed, spawn_key=(k,))``, so a re-plan never depends on the draws before it."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(k),)))


def cheap_losses(task: Task, u: np.ndarray, steps: int):
    """Losses (N,) and end states (N, 8) of the controls ``u`` (N, 4) from ``task.state``, each
    integrated over the horizon with ``steps`` fixed Rosenbrock–W steps (the Jacobian every
    :data:`~moth.accuracy.JAC_EVERY` steps). A diverged rollout has loss inf."""
    end = rollout(task.state, u, task.horizon, task.model, steps=int(steps),
                  jac_every=min(JAC_EVERY, int(steps)))
    return task.loss(end), end


def population(rng, mean, std, n: int, task: Task, steps: int):
    """One population: n Gaussian controls around ``mean`` (:func:`gaussian_controls`; the
    mean itself the first of them) and their losses by :func:`cheap_losses` at ``steps``.
    Returns ``(u (n, 4), losses (n,), finite (n,) bool)``."""
    u = gaussian_controls(rng, mean, std, n, task)
    u[0] = mean
    losses, _ = cheap_losses(task, u, steps)
    return u, losses, np.isfinite(losses)


def periodic_alpha(task: Task) -> bool:
    """Whether the box's α range is one full turn (α is then drawn and averaged on the circle)."""
    lo, hi = task.box.alpha
    return task.active[1] and (hi - lo) >= 2 * math.pi - 1e-12


def _into_box(u, task: Task):
    b = task.bounds
    if periodic_alpha(task):
        lo = b[1, 0]
        u[:, 1] = lo + np.mod(u[:, 1] - lo, 2 * math.pi)
        # mod can return exactly the period for tiny negatives: the range is [lo, lo + 2π)
        u[:, 1] = np.where(u[:, 1] >= lo + 2 * math.pi, lo, u[:, 1])
        cols = [0, 2, 3]
    else:
        cols = [0, 1, 2, 3]
    u[:, cols] = np.clip(u[:, cols], b[cols, 0], b[cols, 1])
    return u


def gaussian_controls(rng: np.random.Generator, mean, std, n: int, task: Task) -> np.ndarray:
    """n controls (n, 4) drawn from N(mean, diag(std²)), clipped to the box (α wrapped into its
    turn when :func:`periodic_alpha`); inactive controls are 0."""
    mean, std = np.asarray(mean, dtype=np.float64), np.asarray(std, dtype=np.float64)
    u = mean + std * rng.standard_normal((int(n), 4))
    u = _into_box(u, task)
    u[:, ~np.array(task.active)] = 0.0
    return u


def fit(u: np.ndarray, weights, task: Task):
    """Weighted mean (4,) and standard deviation (4,) of the controls ``u`` (n, 4), weights
    summing to 1; α's mean and spread on the circle when :func:`periodic_alpha` (the mean
    wrapped into the box's turn, the spread that of the wrapped deviations)."""
    w = np.asarray(weights, dtype=np.float64)
    mean = w @ u
    dev = u - mean
    if periodic_alpha(task):
        c, s = w @ np.cos(u[:, 1]), w @ np.sin(u[:, 1])
        mean[1] = math.atan2(s, c)
        d = np.mod(u[:, 1] - mean[1] + math.pi, 2 * math.pi) - math.pi
        dev[:, 1] = d
    std = np.sqrt(w @ dev ** 2)
    mean = _into_box(mean[None, :].copy(), task)[0]
    mean[~np.array(task.active)] = 0.0
    return mean, std
