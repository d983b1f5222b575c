"""The planner seam: what a re-plan proposes and how it chooses; the paper's random-sampling planner.

A planner is built once per flight from the configuration and the flight's seed,
and keeps its own state between re-plans. At re-plan k, from the state y, the
receding-horizon loop (:func:`moth.controller.tracker.fly`) asks it to

1. :meth:`Planner.propose` candidate constant controls (N, 4): F [dyn], α [rad],
   τ_abdo and τ_wing [dyn·cm];
2. :meth:`Planner.choose` one of them against the goal at the horizon's end,
   returning a :class:`moth.controller.selection.Selection` (its accurate end
   state, its state at the executed fraction, its loss) or None if none is usable.

Another optimiser (cross-entropy, gradient-based shooting, …) is a new subclass;
``fly`` is unchanged. :class:`RandomSampling` is the paper's: ``samples`` controls
drawn uniformly in the control box, the best by the loss of eq. 3, chosen by the
certified selection (docs/decisions.md §D6, §D13).

Examples
--------
>>> import numpy as np
>>> from moth.configuration import configuration
>>> from moth.controller.planner import RandomSampling
>>> planner = RandomSampling(configuration(samples=4), seed=0)
>>> planner.propose(0, np.zeros(8)).shape
(4, 4)
"""

from __future__ import annotations

import numpy as np

from moth.controller.boxes import ControlBox
from moth.controller.selection import Selection, select, weighted_loss
from moth.controller.settings import WEIGHTS

__all__ = ["PLANNERS", "Planner", "RandomSampling", "draw_controls", "loss", "weight_vector"]

_W_INDEX = {"x": 0, "y": 1, "theta": 2, "xd": 4, "yd": 5, "thetad": 6}


def weight_vector(weights: dict | None = None) -> np.ndarray:
    """Loss weights (default :data:`~moth.controller.settings.WEIGHTS`) as a vector over the 8
    state components (0 where not penalised)."""
    w = np.zeros(8)
    for name, wk in (WEIGHTS if weights is None else weights).items():
        w[_W_INDEX[name]] = wk
    return w


def loss(end, goal, weights: dict | None = None) -> np.ndarray:
    """Loss of eq. 3: Σ w_k (s_k − goal_k)² over x, y, θ, ẋ, ẏ, θ̇; inf where not finite.

    ``weights`` by state name; default :data:`moth.controller.settings.WEIGHTS` (Table A3).
    """
    return weighted_loss(end, np.asarray(goal, dtype=np.float64), weight_vector(weights))


def draw_controls(rng: np.random.Generator, n: int, box: ControlBox, wing_torque: bool) -> np.ndarray:
    """n controls (F, α, τ_abdo, τ_wing), uniform in the box; τ_wing = 0 if not wing_torque."""
    u = np.empty((n, 4))
    u[:, 0] = rng.uniform(*box.F, n)
    u[:, 1] = rng.uniform(*box.alpha, n)
    u[:, 2] = rng.uniform(*box.tau_abdo, n)
    u[:, 3] = rng.uniform(*box.tau_wing, n) if wing_torque else 0.0
    return u


class Planner:
    """The interface of a planner (module docstring). Subclasses set :attr:`name`."""

    #: The name recorded in result files.
    name = "planner"

    def __init__(self, config, seed: int):
        self.config = config
        self.seed = int(seed)

    def propose(self, k: int, y: np.ndarray) -> np.ndarray:
        """Candidate controls (N, 4) for re-plan ``k`` from state ``y`` (8,)."""
        raise NotImplementedError

    def choose(self, k: int, y: np.ndarray, u: np.ndarray, goal: np.ndarray) -> Selection | None:
        """The chosen candidate of ``u`` against ``goal`` (8,) at the horizon's end, or None."""
        raise NotImplementedError


class RandomSampling(Planner):
    """The paper's planner: uniform random constant controls, the certified best (eq. 3).

    Re-plan k draws from ``numpy.random.SeedSequence(seed, spawn_key=(k,))``, so a
    seed fixes the flight and a re-plan does not depend on the ones before it.
    τ_wing is 0 for the underactuated treatments (ua, us).
    """

    name = "random-sampling"

    def __init__(self, config, seed: int):
        super().__init__(config, seed)
        self._model = config.model
        self._box = config.control_box
        s = config.controller
        self._w = weight_vector(s.weight_dict)
        self._settings = s

    def propose(self, k, y):
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(int(k),)))
        return draw_controls(rng, self._settings.samples, self._box, self._model.wing_torque)

    def choose(self, k, y, u, goal):
        s = self._settings
        # the ladder of Settings.tiers_for, its arrays cached per model
        return select(y, u, goal, self._model, s.horizon, s.execute, self._w,
                      screen_steps=s.screen_steps or None, mid_steps=s.mid_steps or None,
                      tol=s.tol)


#: The planners by name.
PLANNERS = {RandomSampling.name: RandomSampling}
