"""The batched ROS34PW2 rollouts: accuracy against Radau, convergence order, error estimates,
independence from the batch and the threads, divergence, shapes."""

import math

import numpy as np
import pytest

from moth.controller.boxes import ControlBox
from moth.controller.random_sampling import draw_controls
from moth.controller.selection import ladder
from moth.engine.integrate import ACCURATE_TOL, rollout, set_threads
from moth.engine.reference import reference_rollout, scaled_error
from moth.model import params

Y0 = np.array([0.0, 0.0, math.pi / 2, 3 * math.pi / 2, 0.0, 0.0, 0.0, 0.0])


PAPER_TEXT = ControlBox()
AUTHORS_CODE = ControlBox(tau_abdo=(-1e6, 1e6))


def _hard_controls(box, n, seed):
    """n random controls from the box plus the extremes: full force and ± the largest torques."""
    u = draw_controls(np.random.default_rng(seed), n, box, True)
    lo, hi = box.tau_abdo
    extremes = np.array([[box.F[1], 0.3, hi, box.tau_wing[1]], [box.F[1], 4.0, lo, box.tau_wing[0]],
                         [box.F[1], 2.0, hi, box.tau_wing[0]]])
    return np.vstack([u, extremes])


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("box", [PAPER_TEXT, AUTHORS_CODE], ids=["paper-text", "authors-code"])
def test_accuracy_against_radau(abdomen, box):
    """The accurate setting is within 1e-5 (scaled) of Radau at rtol 1e-11, at the end and at 25 %,
    for both abdomen sizes and both control boxes, fast-spinning samples included (issue 12)."""
    p = params("fa", abdomen)
    u = _hard_controls(box, 5, 42)
    ref = reference_rollout(Y0, u, 0.02, p, t_eval=[0.005, 0.02])
    r = rollout(Y0, u, 0.02, p, fractions=(0.25,), full=True)
    assert r.ok.all()
    err = np.maximum(scaled_error(r.end, ref[:, 1]), scaled_error(r.at[0.25], ref[:, 0]))
    assert np.all(err <= 1e-5), err
    if abdomen == "reduced" and box is AUTHORS_CODE:
        assert np.max(np.abs(ref[:, 1, 7])) > 1000  # the extremes really spin the abdomen


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("box", [PAPER_TEXT, AUTHORS_CODE], ids=["paper-text", "authors-code"])
def test_error_estimate_with_safety_bounds_the_cheap_tiers(abdomen, box):
    """The safety factor × the accumulated error estimate bounds the true error at every cheap tier
    of the selection (5, 10, 20, 40, 80 steps per 20 ms), its premise (moth.controller.selection)."""
    p = params("fa", abdomen)
    u = _hard_controls(box, 300, 7)
    exact = rollout(Y0, u, 0.02, p)
    loss_parts = [0, 1, 2, 4, 5, 6]  # the components the loss weighs
    for steps, safety in ladder(params=p):
        r = rollout(Y0, u, 0.02, p, steps=steps, jac_every=min(10, steps), full=True)
        err = np.abs(r.end - exact)[r.ok][:, loss_parts]
        bound = safety[loss_parts] * r.err[r.ok][:, loss_parts]
        # At the cheapest tier an extreme control may diverge; the selection passes it on
        # with the interval [0, inf) (test_selection.py).
        assert r.ok.sum() >= len(u) - (3 if steps < 10 else 0)
        assert np.all(err <= bound + 1e-9), (steps, np.max(err / bound))


def test_error_controlled_steps_converge_with_the_tolerance():
    p = params("fa", "reduced")
    u = _hard_controls(AUTHORS_CODE, 2, 1)
    ref = reference_rollout(Y0, u, 0.02, p)
    errs = [np.max(scaled_error(rollout(Y0, u, 0.02, p, tol=t), ref)) for t in (1e-5, 1e-6, 1e-7)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-5, errs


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


@pytest.mark.parametrize("kw", [{"steps": 40}, {"steps": 20, "jac_every": 10}, {}],
                         ids=["fixed", "frozen-jacobian", "accurate"])
def test_thread_count_does_not_change_results(kw):
    p = params("ua", "reduced")
    u = draw_controls(np.random.default_rng(8), 150, AUTHORS_CODE, False)
    set_threads(1)
    a = rollout(Y0, u, 0.02, p, full=True, fractions=(0.25,), **kw)
    set_threads(2)
    b = rollout(Y0, u, 0.02, p, full=True, fractions=(0.25,), **kw)
    set_threads(None)
    for x, y in ((a.end, b.end), (a.at[0.25], b.at[0.25]), (a.err, b.err), (a.steps, b.steps)):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("kw", [{"steps": 40}, {"steps": 20, "jac_every": 10}, {}],
                         ids=["fixed", "frozen-jacobian", "accurate"])
def test_a_sample_does_not_depend_on_its_batch(kw):
    """Alone, or at any place of a batch of any size, a sample gives the same bits (SIMD lanes)."""
    p = params("fs", "reduced")
    u = draw_controls(np.random.default_rng(12), 131, AUTHORS_CODE, True)
    whole = rollout(Y0, u, 0.02, p, full=True, **kw)
    for i in (0, 63, 64, 130):
        alone = rollout(Y0, u[i:i + 1], 0.02, p, full=True, **kw)
        np.testing.assert_array_equal(alone.end[0], whole.end[i])
        np.testing.assert_array_equal(alone.err[0], whole.err[i])
    shuffled = np.random.default_rng(0).permutation(131)
    again = rollout(Y0, u[shuffled], 0.02, p, **kw)
    np.testing.assert_array_equal(again, whole.end[shuffled])


def test_default_is_the_accurate_setting():
    p = params()
    u = np.array([[2e4, 1.0, 0.0, 0.0], [4e4, 5.0, -9e4, 9e4]])
    np.testing.assert_array_equal(rollout(Y0, u, 0.01, p), rollout(Y0, u, 0.01, p, tol=ACCURATE_TOL))


def test_error_controlled_states_at_fractions_are_accurate():
    p = params("fa")
    u = draw_controls(np.random.default_rng(4), 3, AUTHORS_CODE, True)
    r = rollout(Y0, u, 0.02, p, fractions=(0.25, 0.5), full=True)
    ref = reference_rollout(Y0, u, 0.02, p, t_eval=[0.005, 0.01])
    assert np.all(scaled_error(r.at[0.25], ref[:, 0]) <= 1e-5)
    assert np.all(scaled_error(r.at[0.5], ref[:, 1]) <= 1e-5)
    assert np.all(r.steps > 10)


@pytest.mark.parametrize("kw, match", [
    ({"u": np.zeros((3,))}, r"u: expected an array of shape \(N, 4\)"),
    ({"y0": np.zeros(7)}, r"y0: expected shape"),
    ({"duration": 0.0}, "duration"),
    ({"steps": 0}, "steps"),
    ({"fractions": (0.33,), "steps": 10}, "fractions"),
    ({"method": "euler"}, "method"),
    ({"jac_every": 0}, "jac_every"),
    ({"tol": 1e-7}, "steps and tol"),
    ({"steps": None, "tol": 0.0}, "tol"),
    ({"steps": None, "tol": float("nan")}, "tol"),
    ({"steps": None, "tol": 1e-6, "method": "rk4"}, "tol"),
])
def test_bad_input(kw, match):
    args = {"y0": Y0, "u": np.zeros((2, 4)), "duration": 0.02, "params": params(), "steps": 8}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        rollout(**args)


@pytest.mark.parametrize("kw", [{"steps": 10, "jac_every": 10}, {}], ids=["fixed", "accurate"])
@pytest.mark.parametrize("n", [2, 3, 5, 6, 7, 9, 61, 63, 65, 66])
def test_padding_lanes_never_reach_a_result(n, kw):
    """A block computes whole vectors of lanes, the extra ones repeating its first sample;
    with that sample diverging, every other sample still gives its own bits and flags."""
    p = params("fa")
    u = draw_controls(np.random.default_rng(n), n, ControlBox(), True)
    u[0] = [1e308, 0.3, 1e308, 1e308]
    r = rollout(Y0, u, 0.02, p, full=True, **kw)
    assert not r.ok[0] and r.ok[1:].all()
    for i in range(1, n):
        alone = rollout(Y0, u[i:i + 1], 0.02, p, full=True, **kw)
        np.testing.assert_array_equal(alone.end[0], r.end[i])
        np.testing.assert_array_equal(alone.err[0], r.err[i])
        np.testing.assert_array_equal(alone.steps[0], r.steps[i])


def test_body_controls_are_numpys_arithmetic():
    """The compiled conversion gives NumPy's bits (the flights of the committed studies were
    flown with np.cos/np.sin), over the control boxes and far outside them."""
    from moth.engine.integrate import body_controls

    rng = np.random.default_rng(4)
    u = np.column_stack([rng.uniform(-1e5, 1e5, 200_000), rng.uniform(-50, 50, 200_000),
                         rng.uniform(-1e6, 1e6, 200_000), rng.uniform(-1e6, 1e6, 200_000)])
    ub = body_controls(u)
    np.testing.assert_array_equal(ub[:, 0], u[:, 0] * np.cos(u[:, 1]))
    np.testing.assert_array_equal(ub[:, 1], u[:, 0] * np.sin(u[:, 1]))
    np.testing.assert_array_equal(ub[:, 2:], u[:, 2:])
    assert body_controls(u[:6].reshape(2, 3, 4)).shape == (2, 3, 4)
    with pytest.raises(ValueError, match="u: expected"):
        body_controls(np.zeros((3, 5)))
