"""What a re-plan asks of a planner (:class:`Task`) and what a planner answers (:class:`Plan`).

One value in, one value out, as MuJoCo MPC's planners share one task: a planner
(:mod:`moth.controller.planner`) sees the true state, the goal at the horizon's end, the
loss weights, the control box, the horizon and which controls the treatment has; it
answers with one constant control, its own estimate of that control's loss, and a few
diagnostics. The receding-horizon loop (:func:`moth.controller.tracker.fly`) owns the plant:
it integrates the chosen control at the accurate setting from the true state, whatever
the planner estimated (docs/decisions.md §D17).

Also here: the loss of eq. 3 (:func:`loss`, :func:`weighted_loss`) and the loss weights
as a vector over the 8 state components (:func:`weight_vector`). This module is a value
type: it needs neither numba nor the engine.

Examples
--------
>>> import numpy as np
>>> from moth.controller.task import loss, weight_vector
>>> weight_vector()[:3]
array([1.e+09, 1.e+10, 1.e+10])
>>> end = np.zeros((1, 8)); goal = np.zeros(8); goal[1] = 0.01   # 0.1 mm off in y
>>> float(loss(end, goal)[0])
1000000.0
"""

from __future__ import annotations

import dataclasses

import numpy as np

from moth.controller.boxes import ControlBox
from moth.controller.settings import WEIGHTS
from moth.model import Params

__all__ = ["CONTROLS", "Plan", "Task", "loss", "weight_vector", "weighted_loss"]

#: The four controls, in the order of a control vector: F [dyn], α [rad], τ_abdo, τ_wing [dyn·cm].
CONTROLS = ("F", "alpha", "tau_abdo", "tau_wing")
_W_INDEX = {"x": 0, "y": 1, "theta": 2, "xd": 4, "yd": 5, "thetad": 6}


def weight_vector(weights: dict | None = None) -> np.ndarray:
    """Loss weights (default :data:`~moth.controller.settings.WEIGHTS`) as a vector over the 8
    state components (0 where not penalised)."""
    w = np.zeros(8)
    for name, wk in (WEIGHTS if weights is None else weights).items():
        w[_W_INDEX[name]] = wk
    return w


def weighted_loss(end, goal, w) -> np.ndarray:
    """Σ_k w_k (s_k − g_k)² over the components with w_k > 0 (eq. 3); inf where not finite.

    ``end`` and ``goal`` (..., 8), broadcast (NaN allowed where w_k = 0); w (8,).
    """
    end, goal = np.asarray(end), np.asarray(goal)
    total = np.zeros(np.broadcast_shapes(end.shape, goal.shape)[:-1])
    for k in np.flatnonzero(w > 0):  # a fixed order: the same bits for any batch size
        total = total + w[k] * (end[..., k] - goal[..., k]) ** 2
    return np.where(np.isfinite(total), total, np.inf)


def loss(end, goal, weights: dict | None = None) -> np.ndarray:
    """Loss of eq. 3: Σ w_k (s_k − goal_k)² over x, y, θ, ẋ, ẏ, θ̇; inf where not finite.

    ``weights`` by state name; default :data:`moth.controller.settings.WEIGHTS` (Table A3).
    """
    return weighted_loss(end, np.asarray(goal, dtype=np.float64), weight_vector(weights))


def _frozen(a, shape, name) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"task.{name}: expected shape {shape}, got {a.shape}")
    a.flags.writeable = False
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class Task:
    """One re-plan's question (module docstring). Arrays are read-only copies.

    Attributes
    ----------
    replan : int
        The re-plan's index k (0 first).
    state : ndarray (8,)
        The true state the horizon starts from [cm, rad, cm/s, rad/s].
    goal : ndarray (8,)
        The goal at the horizon's end, on the configuration's goal clock (φ, φ̇ NaN: not a goal).
    weights : ndarray (8,)
        Loss weight of each state component (:func:`weight_vector`).
    box : moth.controller.boxes.ControlBox
        The control box flown (scaling applied).
    horizon : float
        [s].
    execute : float
        Fraction of the horizon executed before the next re-plan.
    active : tuple of bool (4,)
        Which of F, α, τ_abdo, τ_wing the treatment has (τ_wing is not for ua and us); an
        inactive control must be 0.
    budget : int
        Horizon rollouts the planner may spend (``controller.samples``).
    model : moth.model.Params
        The model the loop integrates.
    tol : float
        The accurate setting's tolerance (the plant's).
    """

    replan: int
    state: np.ndarray
    goal: np.ndarray
    weights: np.ndarray
    box: ControlBox
    horizon: float
    execute: float
    active: tuple
    budget: int
    model: Params
    tol: float

    def __post_init__(self):
        object.__setattr__(self, "state", _frozen(self.state, (8,), "state"))
        object.__setattr__(self, "goal", _frozen(self.goal, (8,), "goal"))
        object.__setattr__(self, "weights", _frozen(self.weights, (8,), "weights"))
        object.__setattr__(self, "active", tuple(bool(a) for a in self.active))
        if len(self.active) != 4:
            raise ValueError(f"task.active: expected 4 flags (F, alpha, tau_abdo, tau_wing), got "
                             f"{self.active!r}")

    @property
    def bounds(self) -> np.ndarray:
        """(4, 2) low and high of each control; an inactive control's range is [0, 0]."""
        b = self.box.bounds()
        out = np.array([b[c] for c in CONTROLS], dtype=np.float64)
        out[~np.array(self.active)] = 0.0
        return out

    def loss(self, end) -> np.ndarray:
        """The loss of eq. 3 of end states (..., 8) against :attr:`goal`; inf where not finite."""
        return weighted_loss(end, self.goal, self.weights)


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """A planner's answer to a :class:`Task`.

    Attributes
    ----------
    control : ndarray (4,)
        The chosen constant control (F [dyn], α [rad], τ_abdo, τ_wing [dyn·cm]), in the box.
    estimate : float
        The planner's own estimate of its loss (from its internal evaluations; inf if none).
    diagnostics : dict
        ``rollouts`` (horizon rollouts spent, ≤ the budget unless the settings say otherwise),
        ``iterations``, ``diverged`` (rollouts whose state became non-finite) and
        ``accurate`` (rollouts integrated at the accurate setting), plus any of the planner's own.
    accurate : tuple of ndarray (8,) or None
        ``(end, at)``: the chosen control's accurate states at the horizon's end and at the
        executed fraction, from the task's state, when the planner integrated it at the
        plant's setting itself (the certified random sampling does); the loop then uses
        them instead of integrating again (the same bits: tested).
    """

    control: np.ndarray
    estimate: float
    diagnostics: dict
    accurate: tuple | None = None
