"""The planners by name, and the one way to build a flight's planner.

- ``random-sampling`` — :class:`moth.controller.random_sampling.RandomSampling`, the paper's
  (certified; docs/decisions.md §D13), the default;
- ``cem`` — :class:`moth.controller.cem.CrossEntropy`, the cross-entropy method;
- ``mppi`` — :class:`moth.controller.mppi.MPPI`, model-predictive path integral control.

A configuration names its planner (``controller.planner``) and options
(``controller.planner_options``, :mod:`moth.controller.planner_options`); every planner
spends at most ``controller.samples`` horizon rollouts per re-plan. A new planner is a
:class:`moth.controller.planner.Planner` subclass, an options type in
:data:`moth.controller.planner_options.OPTIONS` and an entry here; it must pass the
conformance suite (``tests/test_planners.py``).

Examples
--------
>>> from moth.configuration import configuration
>>> from moth.controller.planners import make_planner
>>> make_planner(configuration(planner="mppi"), seed=0).name
'mppi'
"""

from __future__ import annotations

from moth.controller.cem import CrossEntropy
from moth.controller.mppi import MPPI
from moth.controller.planner import Planner
from moth.controller.planner_options import OPTIONS
from moth.controller.random_sampling import RandomSampling

__all__ = ["PLANNERS", "make_planner"]

#: The planners by name (the names of :data:`moth.controller.planner_options.OPTIONS`).
PLANNERS = {p.name: p for p in (RandomSampling, CrossEntropy, MPPI)}
if set(PLANNERS) != set(OPTIONS):  # a planner without options, or options without a planner
    raise ImportError(f"planners {sorted(PLANNERS)} and their options {sorted(OPTIONS)} differ")


def make_planner(config, seed: int) -> Planner:
    """The planner ``config.controller.planner`` of a flight seeded ``seed``, with its options."""
    return PLANNERS[config.controller.planner](config, seed)
