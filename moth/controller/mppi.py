"""Model-predictive path integral control over constant controls (Williams et al. 2017;
the information-theoretic update, as MuJoCo MPC's sampling planners), one constant control
per horizon as the paper's.

Re-plan k, from its own random stream (:func:`moth.controller.planner.replan_rng`):

1. the mean starts at the previous re-plan's control (``warm_start``; the box's centre at
   the first re-plan);
2. ``iterations`` times: draw ``(samples − 1) // iterations`` controls around the mean with
   standard deviation ``noise`` × the box's width (the mean itself the first of them),
   clipped to the box (α wrapped on its turn); score each by the loss of eq. 3 of a
   fixed-step rollout (``eval_steps``); weight them by exp(−(L − L_min)/λ′) with the
   relative temperature λ′ = ``temperature`` × (median L − L_min) over the finite losses
   (a diverged rollout weighs 0), and move the mean to the weighted mean (α on the circle);
3. return the final mean, its loss estimated by one more fixed-step rollout.

The noise does not shrink: MPPI's sampling covariance is fixed. The weighted mean is an
estimate of the best control, never certified (docs/decisions.md §D17): the loop
integrates it accurately and records both losses.

Examples
--------
>>> from moth.configuration import configuration
>>> from moth.controller.tracker import fly
>>> f = fly(configuration(samples=61, planner="mppi"), duration=0.01, seed=1)
>>> f.rollouts.tolist()
[61, 61]
"""

from __future__ import annotations

import numpy as np

from moth.controller import planner as _planner
from moth.controller.planner import Planner, fit, population
from moth.controller.task import Plan, Task

__all__ = ["MPPI"]


class MPPI(Planner):
    """MPPI (module docstring; options :class:`moth.controller.planner_options.MPPIOptions`)."""

    name = "mppi"

    def plan(self, task: Task) -> Plan | None:
        o = self.options
        rng, _, width, mean = self.start(task)
        iterations = max(1, min(o.iterations, task.budget - 1))
        size = max(1, (task.budget - 1) // iterations)
        std = o.noise * width
        spent, diverged = 0, 0
        for _ in range(iterations):
            u, losses, finite = population(rng, mean, std, size, task, o.eval_steps)
            spent += len(u)
            diverged += int((~finite).sum())
            if not finite.any():
                continue
            low = losses[finite].min()
            spread = float(np.median(losses[finite]) - low)
            w = np.zeros(len(u))
            if spread > 0:
                w[finite] = np.exp(-(losses[finite] - low) / (o.temperature * spread))
            else:
                w[finite] = (losses[finite] == low).astype(float)
            mean, _ = fit(u, w / w.sum(), task)
        estimate, _ = _planner.cheap_losses(task, mean[None, :], o.eval_steps)
        spent += 1
        self.previous = mean
        return Plan(control=mean, estimate=float(estimate[0]),
                    diagnostics={"rollouts": spent, "iterations": iterations,
                                 "diverged": diverged + int(not np.isfinite(estimate[0])),
                                 "accurate": 0})
