"""Random states and controls shared by the derivation tests."""

import numpy as np


def random_samples(seed: int, n: int, position: float = 5.0):
    """n states (positions ±position cm, angles ±2π, velocities ±300) and controls from the box."""
    rng = np.random.default_rng(seed)
    y = np.column_stack([
        rng.uniform(-position, position, n), rng.uniform(-position, position, n),
        rng.uniform(-2 * np.pi, 2 * np.pi, n), rng.uniform(-2 * np.pi, 2 * np.pi, n),
        rng.uniform(-300, 300, n), rng.uniform(-300, 300, n),
        rng.uniform(-300, 300, n), rng.uniform(-300, 300, n),
    ])
    u = np.column_stack([
        rng.uniform(0, 44300, n), rng.uniform(0, 2 * np.pi, n),
        rng.uniform(-1e5, 1e5, n), rng.uniform(-1e5, 1e5, n),
    ])
    return y, u
