"""The flower's vertical motion, the goal signal of eq. 2.

y_goal(t) = Σ_n A_n sin(2π f_n t) with the 11 prime-number frequencies of
Table A1 and amplitudes from A.28, A_n = A₁ f₁ / f_n (A₁ = 5 cm, f₁ = 0.2 Hz),
so every component has the same peak speed 2π A₁ f₁. The other goals are
constant: x = 0, θ = π/2, ẋ = 0, θ̇ = 0 (φ is not a goal). See docs/decisions.md §D6.

Examples
--------
>>> from moth.goal import amplitudes
>>> [round(float(a), 4) for a in amplitudes()[:3]]
[5.0, 3.3333, 2.0]
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FREQUENCIES", "amplitudes", "goal_state", "y_goal", "yd_goal"]

#: Table A1 frequencies [Hz] (primes / 10).
FREQUENCIES = (0.2, 0.3, 0.5, 0.7, 1.1, 1.7, 2.9, 4.3, 7.9, 13.7, 19.9)


def amplitudes(a1: float = 5.0, f1: float = 0.2, frequencies=FREQUENCIES) -> np.ndarray:
    """A_n = A₁ / (2π f_n) · 2π f₁ [cm] (A.28)."""
    f = np.asarray(frequencies, dtype=np.float64)
    return a1 * f1 / f


def y_goal(t, a1: float = 5.0, f1: float = 0.2) -> np.ndarray:
    """Goal height [cm] at times t [s] (eq. 2)."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    f = np.asarray(FREQUENCIES)
    return np.sum(amplitudes(a1, f1) * np.sin(2 * math.pi * f * t), axis=-1)


def yd_goal(t, a1: float = 5.0, f1: float = 0.2) -> np.ndarray:
    """Goal vertical speed dy_goal/dt [cm/s]."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    f = np.asarray(FREQUENCIES)
    return np.sum(amplitudes(a1, f1) * 2 * math.pi * f * np.cos(2 * math.pi * f * t), axis=-1)


def goal_state(t, a1: float = 5.0, f1: float = 0.2) -> np.ndarray:
    """Goal as a state vector (..., 8): (0, y_goal, π/2, NaN, 0, ẏ_goal, 0, NaN); φ is free."""
    t = np.asarray(t, dtype=np.float64)
    g = np.zeros(t.shape + (8,))
    g[..., 1] = y_goal(t, a1, f1)
    g[..., 2] = math.pi / 2
    g[..., 3] = np.nan
    g[..., 5] = yd_goal(t, a1, f1)
    g[..., 7] = np.nan
    return g
