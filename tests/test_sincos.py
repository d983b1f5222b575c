"""The branch-free sin/cos of the lane kernels against numpy's libm."""

import numpy as np
from moth.generated.lanes import LANES

from moth.engine.sincos import trig_lanes


def _trig(x):
    """(sin x, cos x, sin −x, cos −x), through the lane function block by block."""
    out = np.empty((4, x.size))
    for lo in range(0, x.size, LANES):
        n = min(LANES, x.size - lo)
        state = np.zeros((8, LANES))
        state[2, :n] = x[lo:lo + n]
        state[3, :n] = -x[lo:lo + n]
        trig = np.empty((4, LANES))
        trig_lanes(state.ravel(), trig.ravel(), n)
        out[:, lo:lo + n] = trig[:, :n]
    return out


def test_within_two_ulp_over_the_stated_range():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-10, 10, 50_000), rng.uniform(-1.5e6, 1.5e6, 50_000),
                        np.arange(-64, 65) * (np.pi / 4)])  # quadrant boundaries included
    t = _trig(x)
    for got, want in ((t[0], np.sin(x)), (t[1], np.cos(x)), (t[2], np.sin(-x)), (t[3], np.cos(-x))):
        ulp = np.spacing(np.maximum(np.abs(want), np.finfo(float).tiny))
        assert np.max(np.abs(got - want) / ulp) <= 2.0 + 1e-9


def test_exact_values_and_identity():
    x = np.array([0.0, np.pi / 2, np.pi, 3 * np.pi / 2])
    t = _trig(x)
    np.testing.assert_allclose(t[0], [0, 1, 0, -1], atol=2e-16)
    np.testing.assert_allclose(t[1], [1, 0, -1, 0], atol=2e-16)
    y = np.linspace(-1e3, 1e3, 10_001)
    s = _trig(y)
    np.testing.assert_allclose(s[0] ** 2 + s[1] ** 2, 1.0, atol=4e-16)


def test_non_finite_propagates():
    t = _trig(np.array([np.nan, np.inf, -np.inf]))
    assert np.isnan(t).all()
