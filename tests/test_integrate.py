"""The batched ROS34PW2 rollouts: accuracy against Radau, convergence order, divergence, shapes."""

import math

import numpy as np
import pytest

from moth.control import ControlBox, draw_controls
from moth.integrate import DEFAULT_STEPS, rollout, set_threads
from moth.model import params
from moth.reference import reference_rollout, scaled_error

Y0 = np.array([0.0, 0.0, math.pi / 2, 3 * math.pi / 2, 0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
def test_accuracy_against_radau(abdomen):
    """Every sample's end state is within 1e-5 (scaled) of Radau at rtol 1e-11 (issue 3)."""
    p = params("fa", abdomen)
    u = draw_controls(np.random.default_rng(42), 4, ControlBox(), True)
    ref = reference_rollout(Y0, u, 0.02, p)
    err = scaled_error(rollout(Y0, u, 0.02, p), ref)
    assert np.all(err <= 1e-5), err


def test_third_order_convergence():
    """Halving the step cuts the error by ≈ 2³: the tableau really is third order."""
    p = params("fa")
    u = np.array([[30000.0, 1.2, 2e4, -3e4]])
    ref = rollout(Y0, u, 0.01, p, steps=4000)
    errs = [scaled_error(rollout(Y0, u, 0.01, p, steps=n), ref)[0] for n in (25, 50, 100)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(2.6 < o < 4.5 for o in orders), (errs, orders)


def test_rk4_matches_at_small_steps():
    """The explicit RK4 path (benchmark only) agrees with ROS34PW2 where it is stable."""
    p = params("fa")
    u = draw_controls(np.random.default_rng(3), 3, ControlBox(), True)
    a = rollout(Y0, u, 0.01, p, steps=1000, method="rk4")
    b = rollout(Y0, u, 0.01, p, steps=1000)
    assert np.all(scaled_error(a, b) < 1e-7)


def test_free_fall_is_exact():
    """No controls, at rest: the joint falls as −g t²/2 and the angles stay put (drag ~ 0)."""
    p = params("fa", drag=False)
    end = rollout(Y0, np.zeros((1, 4)), 0.02, p, steps=50)[0]
    assert end[1] == pytest.approx(-0.5 * p.g * 0.02**2, rel=1e-12)
    assert end[5] == pytest.approx(-p.g * 0.02, rel=1e-12)
    np.testing.assert_allclose(end[[0, 2, 3, 4, 6, 7]], Y0[[0, 2, 3, 4, 6, 7]], atol=1e-12)


def test_fraction_state_is_the_state_after_that_many_steps():
    p = params("fs")
    u = draw_controls(np.random.default_rng(5), 6, ControlBox(), True)
    r = rollout(Y0, u, 0.02, p, steps=40, fractions=(0.25,), full=True)
    short = rollout(Y0, u, 0.005, p, steps=10)
    np.testing.assert_array_equal(r.at[0.25], short)
    assert r.ok.all()


def test_diverged_samples_are_marked():
    """A sample whose state overflows is NaN and not ok; the others are untouched."""
    p = params("fa")
    u = np.array([[1e4, 0.3, 0.0, 0.0], [1e308, 0.3, 1e308, 1e308], [2e4, 2.0, 1e3, 0.0]])
    r = rollout(Y0, u, 0.02, p, steps=20, full=True)
    assert r.ok.tolist() == [True, False, True]
    assert np.isnan(r.end[1]).all() and np.isfinite(r.end[[0, 2]]).all()
    np.testing.assert_array_equal(r.end[[0, 2]], rollout(Y0, u[[0, 2]], 0.02, p, steps=20))


def test_thread_count_does_not_change_results():
    p = params("ua", "reduced")
    u = draw_controls(np.random.default_rng(8), 64, ControlBox(), False)
    set_threads(1)
    a = rollout(Y0, u, 0.02, p, steps=40)
    set_threads(2)
    b = rollout(Y0, u, 0.02, p, steps=40)
    set_threads(None)
    np.testing.assert_array_equal(a, b)


def test_default_steps_scale_with_duration():
    p = params()
    u = np.array([[2e4, 1.0, 0.0, 0.0]])
    np.testing.assert_array_equal(rollout(Y0, u, 0.01, p),
                                  rollout(Y0, u, 0.01, p, steps=DEFAULT_STEPS // 2))


@pytest.mark.parametrize("kw, match", [
    ({"u": np.zeros((3,))}, r"u: expected an array of shape \(N, 4\)"),
    ({"y0": np.zeros(7)}, r"y0: expected shape"),
    ({"duration": 0.0}, "duration"),
    ({"steps": 0}, "steps"),
    ({"fractions": (0.33,), "steps": 10}, "fractions"),
    ({"method": "euler"}, "method"),
    ({"jac_every": 0}, "jac_every"),
])
def test_bad_input(kw, match):
    args = {"y0": Y0, "u": np.zeros((2, 4)), "duration": 0.02, "params": params(), "steps": 8}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        rollout(**args)
