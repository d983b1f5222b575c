"""Planners compared re-plan by re-plan at the same states.

Flights flown by different planners soon fly through different states, so their
per-re-plan losses are not comparable one to one. Here each planner re-plans from the
*same* states: states taken from recorded flights, each with its goal at the horizon's end
and the control the flight chose at the re-plan before (the warm start a planner would have
had, :meth:`moth.controller.planner.Planner.warm_start`). Every chosen control is then
integrated at the accurate setting (:func:`moth.controller.tracker.plant_step`), so the
losses compared are accurate losses, never a planner's own estimates (which are recorded
beside them).

Used by the planners study (``scripts/planners_study.py``), its conformance tests
(``tests/test_planners.py``) and to estimate how far each planner is from the best control
a re-plan could find (a planner at ten times the budget as the reference).

Examples
--------
>>> from moth.configuration import configuration
>>> from moth.controller.tracker import fly
>>> from moth.study.planner_states import replan_from, states_of
>>> f = fly(configuration(samples=40), duration=0.02, seed=0)
>>> st = states_of(f, every=2)
>>> [s.replan for s in st]
[1, 3]
>>> r = replan_from(configuration(samples=40, planner="cem"), st[0], seed=5)
>>> r["rollouts"], r["loss"] > 0
(40, True)
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from moth.controller.planners import make_planner
from moth.controller.task import Task, weight_vector
from moth.controller.tracker import plant_step

__all__ = ["ReplanState", "compare", "replan_from", "states_of"]


@dataclasses.dataclass(frozen=True, eq=False)
class ReplanState:
    """One re-plan of a recorded flight: its index, true state (8,), goal at the horizon's end
    (8,), the control chosen at the re-plan before (4,) and the flight's label."""

    replan: int
    state: np.ndarray
    goal: np.ndarray
    previous: np.ndarray
    label: str = ""


def states_of(flight, every: int = 50, label: str = "") -> list:
    """The re-plans 1, 1 + every, 1 + 2 every, … of a flight as :class:`ReplanState` (re-plan 0
    has no previous control)."""
    if int(every) < 1:
        raise ValueError(f"every: expected a positive integer, got {every!r}")
    n = len(flight.loss)
    return [ReplanState(replan=k, state=np.array(flight.states[k]), goal=np.array(flight.goal[k]),
                        previous=np.array(flight.controls[k - 1]), label=label or flight.params.group)
            for k in range(1, n, int(every))]


def replan_from(config, state: ReplanState, seed: int = 0) -> dict:
    """One re-plan of ``config``'s planner from ``state`` (warm-started from its previous
    control), the chosen control integrated accurately.

    Returns
    -------
    dict
        ``loss`` (accurate, eq. 3; inf if the control diverged), ``estimate`` (the planner's
        own), ``rollouts``, ``accurate`` (rollouts at the accurate setting), ``seconds`` (wall
        time of the re-plan and its plant step), ``control`` (4,).
    """
    s, model = config.controller, config.model
    planner = make_planner(config, seed)
    planner.warm_start(state.previous)
    task = Task(replan=state.replan, state=state.state, goal=state.goal,
                weights=weight_vector(s.weight_dict), box=config.control_box, horizon=s.horizon,
                execute=s.execute, active=(True, True, True, bool(model.wing_torque)),
                budget=s.samples, model=model, tol=s.tol)
    t0 = time.perf_counter()
    plan = planner.plan(task)
    if plan is None:
        return {"loss": np.inf, "estimate": np.inf, "rollouts": s.samples, "accurate": 0,
                "seconds": time.perf_counter() - t0, "control": np.full(4, np.nan)}
    end = plan.accurate[0] if plan.accurate is not None else plant_step(task, plan.control)[0]
    return {"loss": float(task.loss(end)), "estimate": float(plan.estimate),
            "rollouts": int(plan.diagnostics["rollouts"]),
            "accurate": int(plan.diagnostics["accurate"]), "seconds": time.perf_counter() - t0,
            "control": np.array(plan.control)}


def compare(states, planners: dict, seed: int = 0):
    """Every planner of ``planners`` (``{name: configuration}``) re-planned from every state.

    Returns
    -------
    pandas.DataFrame
        One row per (state, planner): ``label``, ``replan``, ``planner``, ``loss``,
        ``estimate``, ``rollouts``, ``accurate``, ``seconds``. A state's re-plan uses
        the seed ``seed + its index``, the same for every planner.
    """
    import pandas as pd

    rows = []
    for i, st in enumerate(states):
        for name, config in planners.items():
            r = replan_from(config, st, seed=seed + i)
            rows.append({"label": st.label, "replan": st.replan, "state": i, "planner": name,
                         **{k: r[k] for k in ("loss", "estimate", "rollouts", "accurate",
                                              "seconds")}})
    return pd.DataFrame(rows)
