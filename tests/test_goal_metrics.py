"""The flower goal (eq. 2, A.28, Table A1) and the metrics (eqs. 4–6) on cases checked by hand."""

import math

import numpy as np
import pytest

from moth import metrics
from moth.controller import goal

TABLE_A1 = [(0.2, "5"), (0.3, "3.3333"), (0.5, "2"), (0.7, "1.4286"), (1.1, "0.9091"),
            (1.7, "0.5882"), (2.9, "0.3448"), (4.3, "0.2326"), (7.9, "0.1266"), (13.7, "0.0730"),
            (19.9, "0.0503")]


def test_amplitudes_match_table_a1_to_printed_digits():
    amps = goal.amplitudes()
    assert goal.FREQUENCIES == tuple(f for f, _ in TABLE_A1)
    for a, (_, printed) in zip(amps, TABLE_A1):
        digits = len(printed.split(".")[1]) if "." in printed else 0
        assert round(a, digits) == pytest.approx(float(printed), abs=1e-12)


def test_goal_derivative_is_the_yd_goal():
    t = np.linspace(0, 3, 301)
    h = 1e-6
    fd = (goal.y_goal(t + h) - goal.y_goal(t - h)) / (2 * h)
    np.testing.assert_allclose(goal.yd_goal(t), fd, atol=1e-6)
    assert goal.y_goal(0.0) == 0.0


def test_goal_state_layout():
    g = goal.goal_state(np.array([0.1, 0.2]))
    assert g.shape == (2, 8)
    np.testing.assert_array_equal(g[:, 2], math.pi / 2)
    assert np.isnan(g[:, 3]).all() and np.isnan(g[:, 7]).all()
    np.testing.assert_array_equal(g[:, [0, 4, 6]], 0.0)


def test_tracking_error_by_hand():
    end = np.array([3.0, 4.0, 0, 0, 0, 0, 0, 0])
    g = np.array([0.0, 0.0, 0, 0, 0, 0, 0, 0])
    assert metrics.tracking_error(end, g, body_length=10.0) == pytest.approx(0.5)


def test_work_and_cost_of_transport_by_hand():
    # F = 2 dyn at α = π/2, the joint moves (3, 4) → 5 cm; θ turns by 0.1; β by 0.3 − 0.1 = 0.2.
    u = np.array([2.0, math.pi / 2, 10.0, -5.0])
    start = np.array([0.0, 0.0, 1.0, 2.0, 0, 0, 0, 0])
    end = np.array([3.0, 4.0, 1.1, 2.3, 0, 0, 0, 0])
    L3 = 0.5
    expected = 2.0 * 5.0 + abs(0.5 * 2.0 * 1.0 * 0.1) + abs(-5.0 * 0.1) + abs(10.0 * 0.2)
    w = metrics.work(u, start, end, L3)
    assert w == pytest.approx(expected, rel=1e-12)
    cot = metrics.cost_of_transport(w, start, end, m1=0.5, g=980.0)
    assert cot == pytest.approx(expected / (0.5 * 980.0 * 5.0), rel=1e-12)


def test_cost_of_transport_is_inf_without_displacement_and_summary_counts_it():
    s = np.zeros(8)
    cot = metrics.cost_of_transport(np.array([1.0]), s[None], s[None], m1=1.0, g=980.0)
    assert np.isinf(cot).all()
    summ = metrics.summary(np.array([1.0, 3.0, np.inf]))
    assert summ == {"mean": 2.0, "median": 2.0, "n": 3, "n_nonfinite": 1}
