"""The cross-entropy method over constant controls (Rubinstein 1999; as MuJoCo MPC's
cross-entropy planner, with one constant control per horizon as the paper's).

Re-plan k, from its own random stream (:func:`moth.controller.planner.replan_rng`):

1. a Gaussian per control, at the previous re-plan's chosen control (``warm_start``;
   the box's centre at the first re-plan) with standard deviation ``init_std`` × the
   box's width;
2. ``iterations`` times: draw ``samples // iterations`` controls (the current mean the
   first of them), clipped to the box (α wrapped on its turn), score each by the loss of
   eq. 3 of a fixed-step rollout (``eval_steps``; :func:`moth.controller.planner.cheap_losses`),
   refit mean and standard deviation to the ``elite_fraction`` best (α on the circle;
   the spread floored at ``min_std`` × the width);
3. return the best control seen, by its cheap loss.

The ranking is the cheap rollouts' estimate, not certified (docs/decisions.md §D17): the
loop integrates the returned control accurately, and records both losses.

Examples
--------
>>> from moth.configuration import configuration
>>> from moth.controller.tracker import fly
>>> f = fly(configuration(samples=60, planner="cem"), duration=0.01, seed=1)
>>> f.rollouts.tolist(), f.config.controller.planner
([60, 60], 'cem')
"""

from __future__ import annotations

import math

import numpy as np

from moth.controller.planner import Planner, fit, population
from moth.controller.task import Plan, Task

__all__ = ["CrossEntropy"]


class CrossEntropy(Planner):
    """The cross-entropy method (module docstring; options
    :class:`moth.controller.planner_options.CEMOptions`)."""

    name = "cem"

    def plan(self, task: Task) -> Plan | None:
        o = self.options
        rng, _, width, mean = self.start(task)
        iterations = min(o.iterations, task.budget)
        size = task.budget // iterations
        elites = max(1, math.ceil(o.elite_fraction * size))
        std = o.init_std * width
        best_u, best_loss, spent, diverged = None, math.inf, 0, 0
        for _ in range(iterations):
            u, losses, finite = population(rng, mean, std, size, task, o.eval_steps)
            spent += len(u)
            diverged += int((~finite).sum())
            if not finite.any():
                continue
            order = np.argsort(losses, kind="stable")
            if losses[order[0]] < best_loss:
                best_loss, best_u = float(losses[order[0]]), u[order[0]].copy()
            top = order[:min(elites, int(finite.sum()))]
            mean, std = fit(u[top], np.full(len(top), 1.0 / len(top)), task)
            std = np.maximum(std, o.min_std * width)
        if best_u is None:
            return None
        self.previous = best_u
        return Plan(control=best_u, estimate=best_loss,
                    diagnostics={"rollouts": spent, "iterations": iterations,
                                 "diverged": diverged, "accurate": 0})
