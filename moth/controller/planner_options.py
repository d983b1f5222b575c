"""Each planner's settings as a frozen, validated value, and the planners' names.

A configuration names its planner (``controller.planner``) and gives its options
(``controller.planner_options``, a table); :func:`planner_options` fills the options a
table leaves out with the planner's defaults and refuses an unknown one by name. The
defaults are fixed before any study is flown (docs/decisions.md §D17) and recorded in
every result file and manifest.

This module is a value type: it needs neither numba nor the engine (the planners
themselves are :mod:`moth.controller.planners`).

The budget of every planner is ``controller.samples`` horizon rollouts per re-plan
(the paper's 2500): a population planner splits it over its iterations.

Examples
--------
>>> from moth.controller.planner_options import planner_options
>>> o = planner_options("cem", {"iterations": 4})
>>> o.iterations, o.elite_fraction
(4, 0.05)
>>> planner_options("cem", {"iteration": 4})
Traceback (most recent call last):
...
ValueError: controller.planner_options: unknown option(s) ['iteration'] for planner 'cem'; expected eval_steps, init_std, elite_fraction, iterations, min_std, warm_start
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from moth import validate

__all__ = ["OPTIONS", "CEMOptions", "MPPIOptions", "PlannerOptions", "RandomSamplingOptions",
           "planner_options"]

#: Most iterations a population planner may take per re-plan.
ITERATIONS_MAX = 1000


class PlannerOptions:
    """What every options type shares: each field checked by its rule in ``_RULES``
    (``("number", low, high, low_open)``, ``("integer", low, high)`` or ``("flag",)``), and
    :meth:`as_dict`."""

    _RULES: ClassVar[dict] = {}

    def __post_init__(self):
        for name, rule in self._RULES.items():
            where, value = f"controller.planner_options.{name}", getattr(self, name)
            if rule[0] == "number":
                value = validate.number(where, value, low=rule[1], high=rule[2],
                                        low_open=rule[3])
            elif rule[0] == "integer":
                value = validate.integer(where, value, low=rule[1], high=rule[2])
            else:
                value = _flag(where, value)
            object.__setattr__(self, name, value)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class RandomSamplingOptions(PlannerOptions):
    """The paper's planner has no options of its own: ``controller.samples`` controls drawn
    uniformly in the box, the best chosen by the certified selection (its tiers are
    ``controller.screen_steps``, ``controller.mid_steps``)."""


@dataclasses.dataclass(frozen=True)
class CEMOptions(PlannerOptions):
    """The cross-entropy method over constant controls.

    Attributes
    ----------
    eval_steps : int
        Fixed Rosenbrock steps per horizon of each candidate's rollout (the engine's cheap
        setting; the random-sampling screen uses 5).
    init_std : float
        The Gaussian's initial standard deviation per control, as a fraction of the box's width.
    elite_fraction : float
        Share of each iteration's population refitted, in (0, 1].
    iterations : int
        Iterations per re-plan; the population is ``samples // iterations``.
    min_std : float
        Floor of the refitted standard deviation, as a fraction of the box's width.
    warm_start : bool
        Start each re-plan's Gaussian at the previous re-plan's chosen control (else at the
        box's centre).
    """

    eval_steps: int = 5
    init_std: float = 0.5
    elite_fraction: float = 0.05
    iterations: int = 5
    min_std: float = 0.01
    warm_start: bool = True

    _RULES: ClassVar[dict] = {"eval_steps": ("integer", 1, 10_000), "init_std": ("number", 0, 10, True),
              "elite_fraction": ("number", 0, 1, True),
              "iterations": ("integer", 1, ITERATIONS_MAX), "min_std": ("number", 0, 10, False),
              "warm_start": ("flag",)}


@dataclasses.dataclass(frozen=True)
class MPPIOptions(PlannerOptions):
    """Model-predictive path integral control over constant controls.

    Attributes
    ----------
    eval_steps : int
        Fixed Rosenbrock steps per horizon of each candidate's rollout.
    noise : float
        Standard deviation of the sampling noise per control, as a fraction of the box's width.
    temperature : float
        λ of the weights exp(−(L − L_min)/λ′), relative: λ′ = temperature × (median L − L_min)
        of the iteration's finite losses (the loss of eq. 3 spans many decades between
        re-plans, so a fixed λ would be right at none of them).
    iterations : int
        Weighted updates per re-plan; each evaluates ``(samples − 1) // iterations`` candidates,
        the current mean among them; the last rollout evaluates the final mean.
    warm_start : bool
        Start each re-plan at the previous re-plan's control (else at the box's centre).
    """

    eval_steps: int = 5
    noise: float = 0.1
    temperature: float = 0.001
    iterations: int = 5
    warm_start: bool = True

    _RULES: ClassVar[dict] = {"eval_steps": ("integer", 1, 10_000), "noise": ("number", 0, 10, True),
              "temperature": ("number", 0, 1e6, True),
              "iterations": ("integer", 1, ITERATIONS_MAX), "warm_start": ("flag",)}


def _flag(name, v) -> bool:
    if isinstance(v, bool):
        return v
    raise ValueError(f"{name}: expected true or false, got {v!r}")


#: The planners by name: their options' type.
OPTIONS = {"random-sampling": RandomSamplingOptions, "cem": CEMOptions, "mppi": MPPIOptions}


def planner_options(planner: str, given=None):
    """The validated options of ``planner`` (a name of :data:`OPTIONS`) from a table ``given``
    (missing options take their defaults; unknown ones are refused by name)."""
    validate.choice("controller.planner", planner, OPTIONS)
    kind = OPTIONS[planner]
    if isinstance(given, kind):
        return given
    if given is None:
        given = {}
    if isinstance(given, (list, tuple)):
        try:
            given = dict(given)
        except (TypeError, ValueError):
            given = None
    if not isinstance(given, dict):
        raise ValueError(f"controller.planner_options: expected a table of options, got "
                         f"{given!r}")
    names = [f.name for f in dataclasses.fields(kind)]
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ValueError(f"controller.planner_options: unknown option(s) {unknown} for planner "
                         f"{planner!r}; expected {', '.join(names) or 'none'}")
    return kind(**given)
