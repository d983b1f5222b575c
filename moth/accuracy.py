"""The accuracy constants shared by the engine and the controller's settings.

They live in the core, below both, so the value types (:mod:`moth.controller.settings`,
:mod:`moth.configuration`) need neither numba nor the engine.

Examples
--------
>>> from moth.accuracy import ACCURATE_TOL, MID_STEPS, SCREEN_STEPS
>>> ACCURATE_TOL, SCREEN_STEPS, MID_STEPS
(1e-07, 5, 80)
"""

from __future__ import annotations

__all__ = ["ACCURATE_TOL", "JAC_EVERY", "MAX_STEPS", "MID_STEPS", "SCREEN_STEPS"]

#: Local error tolerance (scaled by 1 cm, 1 rad, 100 cm/s, 100 rad/s) of the accurate setting.
ACCURATE_TOL = 1e-7
#: Most steps a sample may take at the accurate setting before it counts as failed.
MAX_STEPS = 200_000
#: Fixed steps per 20 ms of the selection's first cheap tier (all samples).
SCREEN_STEPS = 5
#: Fixed steps per 20 ms of the last cheap tier; the tiers between double the steps.
MID_STEPS = 80
#: Steps between Jacobian evaluations in a fixed-step tier (a W-method keeps its order).
JAC_EVERY = 10
