"""The paper's planner: uniform random constant controls, the certified best (Methods, Fig. 2).

Re-plan k draws ``controller.samples`` controls uniformly in the control box from
:func:`moth.controller.planner.replan_rng` (τ_wing = 0 for the underactuated treatments
ua and us) and keeps the one whose accurate end state has the lowest loss of eq. 3,
chosen by the certified selection (:func:`moth.controller.selection.select`,
docs/decisions.md §D6, §D13): the winner that integrating every sample at the accurate
setting would choose. Its loss estimate is therefore its accurate loss, and the plan
carries the winner's accurate states, which the loop uses as its plant step (the same
bits as integrating the control again: ``tests/test_planners.py``).

Examples
--------
>>> import numpy as np
>>> from moth.controller.boxes import ControlBox
>>> from moth.controller.random_sampling import draw_controls
>>> u = draw_controls(np.random.default_rng(0), 3, ControlBox(), wing_torque=False)
>>> u.shape, float(u[:, 3].max())
((3, 4), 0.0)
"""

from __future__ import annotations

import numpy as np

from moth.controller.boxes import ControlBox
from moth.controller.planner import Planner, replan_rng
from moth.controller.selection import select
from moth.controller.task import Plan, Task

__all__ = ["RandomSampling", "draw_controls"]


def draw_controls(rng: np.random.Generator, n: int, box: ControlBox, wing_torque: bool) -> np.ndarray:
    """n controls (F, α, τ_abdo, τ_wing), uniform in the box; τ_wing = 0 if not wing_torque."""
    u = np.empty((n, 4))
    u[:, 0] = rng.uniform(*box.F, n)
    u[:, 1] = rng.uniform(*box.alpha, n)
    u[:, 2] = rng.uniform(*box.tau_abdo, n)
    u[:, 3] = rng.uniform(*box.tau_wing, n) if wing_torque else 0.0
    return u


class RandomSampling(Planner):
    """The paper's planner (module docstring); a seed fixes the flight."""

    name = "random-sampling"

    def candidates(self, k: int) -> np.ndarray:
        """The controls (samples, 4) re-plan ``k`` draws."""
        c = self.config
        return draw_controls(replan_rng(self.seed, k), c.controller.samples, c.control_box,
                             c.model.wing_torque)

    def plan(self, task: Task) -> Plan | None:
        s = self.config.controller
        u = draw_controls(replan_rng(self.seed, task.replan), task.budget, task.box,
                          task.active[3])
        # the ladder of the model's stiffness class, its arrays cached per model
        sel = select(task.state, u, task.goal, task.model, task.horizon, task.execute,
                     task.weights, screen_steps=s.screen_steps or None,
                     mid_steps=s.mid_steps or None, tol=task.tol)
        if sel is None:
            return None
        return Plan(control=u[sel.index], estimate=sel.loss, accurate=(sel.end, sel.at),
                    diagnostics={"rollouts": len(u), "iterations": 1, "diverged": sel.diverged,
                                 "accurate": sel.refined, "tiers": sel.tiers})
