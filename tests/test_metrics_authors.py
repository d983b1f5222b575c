"""The authors' Paper II metrics (docs/decisions.md §D15) on hand-built flights, results by hand."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from moth import metrics_authors as ma

Q = math.pi / 4


def _flight():
    """Three segments: a move, a standstill, a move (positions at the 4 instants)."""
    pos = np.array([
        # x,   y,   theta,         phi
        [0.0, 0.0, Q, 5 * Q],
        [3.0, 4.0, Q + 0.1, 5 * Q + 0.3],      # dr 5, dtheta 0.1, dbeta 0.2
        [3.0, 4.0, Q + 0.1, 5 * Q + 0.3],      # standstill: dr 0, dtheta 0, dbeta 0
        [9.0, 12.0, Q - 0.2, 5 * Q + 0.2],     # dr 10, dtheta -0.3, dbeta 0.2
    ])
    states = np.hstack([pos, np.full((4, 4), 0.5)])
    controls = np.array([
        # F, alpha, tau_abdo, tau_wing
        [2.0, 0.3, 10.0, -5.0],
        [7.0, 1.1, 4.0, 3.0],
        [1.0, 0.7, -3.0, 2.0],
    ])
    times = np.array([0.0, 0.005, 0.010, 0.015])
    goal = np.zeros((4, 2))
    return times, states, controls, goal


def test_segments_by_hand():
    _, states, _, _ = _flight()
    d = ma.segments(states)
    np.testing.assert_allclose(d["dr"], [5.0, 0.0, 10.0])
    np.testing.assert_allclose(d["dtheta"], [0.1, 0.0, -0.3], atol=1e-15)
    np.testing.assert_allclose(d["dbeta"], [0.2, 0.0, 0.2], atol=1e-15)


def test_fully_actuated_flight_by_hand():
    times, states, controls, goal = _flight()
    out = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5)
    # work: |tau_w dtheta| + |tau_a dbeta| + F dr
    w1 = 5 * 0.1 + 10 * 0.2 + 2 * 5      # 12.5
    w2 = 0.0                              # nothing moved
    w3 = 2 * 0.3 + 3 * 0.2 + 1 * 10       # 11.2
    np.testing.assert_allclose(ma.work_segments(states, controls, wing_torque=True,
                                                force_shifted=False), [w1, w2, w3])
    # cost: work / ((m1/2) g dr) with (m1/2) g = 1; segment 2 is 0/0 = NaN and is dropped
    assert out["cost"] == pytest.approx((w1 / 5 + w3 / 10) / 2)       # (2.5 + 1.12) / 2
    assert out["n_cost_nan"] == 1 and out["n_cost_inf"] == 0
    assert out["work_erg"] == pytest.approx((w1 + w2 + w3) / 3)
    assert out["work_mJ"] == pytest.approx((w1 + w2 + w3) / 3 * 1e-4)
    # tracking error at instants 1..3 (start excluded) over 2 (a1 + a2) = 5: 5, 5, 15 cm
    assert out["body_length"] == pytest.approx(5.0)
    assert out["ndTE"] == pytest.approx((1 + 1 + 3) / 3)
    assert out["n_segments"] == 3


def test_petiole_lengthens_the_body():
    times, states, controls, goal = _flight()
    out = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5,
                            petiole_fraction=0.2)
    assert out["body_length"] == pytest.approx(5.0 + 0.2 * 5.0)
    assert out["ndTE"] == pytest.approx((5 + 5 + 15) / 6.0 / 3)


def test_treatment_terms():
    _, states, controls, _ = _flight()
    ua = ma.work_segments(states, controls, wing_torque=False, force_shifted=False)
    np.testing.assert_allclose(ua, [10 * 0.2 + 2 * 5, 0.0, 3 * 0.2 + 1 * 10])
    us = ma.work_segments(states, controls, wing_torque=False, force_shifted=True, L1=0.9,
                          L3=0.75)
    arm = 0.75 - 0.9
    np.testing.assert_allclose(us, ua + np.abs(arm * controls[:, 0] * np.sin(controls[:, 1])
                                               * np.array([0.1, 0.0, -0.3])))
    fs = ma.work_segments(states, controls, wing_torque=True, force_shifted=True, L1=0.9, L3=0.75)
    np.testing.assert_allclose(fs - us, np.abs(controls[:, 3] * np.array([0.1, 0.0, -0.3])))


def test_a_standstill_with_work_makes_the_flight_cost_infinite():
    """MATLAB's nanmean drops NaN (0/0) but keeps inf (work/0)."""
    times, states, controls, goal = _flight()
    states = states.copy()
    states[2, 3] += 0.5           # the abdomen moves while the joint stands still
    states[3, 3] += 0.5           # (keeps segment 3 as it was)
    out = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5)
    assert out["n_cost_inf"] == 1 and math.isinf(out["cost"])
    assert math.isfinite(out["work_erg"])


def test_nanmean_is_matlabs():
    assert ma.nanmean([1.0, np.nan, 3.0]) == 2.0
    assert ma.nanmean([1.0, np.inf]) == math.inf
    assert math.isnan(ma.nanmean([np.nan, np.nan]))
    assert math.isnan(ma.nanmean([np.inf, -np.inf]))


def test_exact_zeros_are_missing_except_at_the_start():
    """The curation turns exact zeros into NaN (a coordinate that happens to be 0 is dropped)."""
    times, states, controls, goal = _flight()
    states = states.copy()
    states[1, 0] = 0.0            # x exactly 0 at instant 1: now (0, 4), 4 cm from the goal
    on = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5)
    assert on["n_te_nan"] == 1
    assert on["ndTE"] == pytest.approx((1 + 3) / 2)   # instants 2 and 3 only
    assert on["n_cost_nan"] == 2                      # segments 1 and 2 lose their dr
    assert on["cost"] == pytest.approx(11.2 / 10)
    off = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5,
                            zeros_as_missing=False)
    assert off["n_te_nan"] == 0 and off["ndTE"] == pytest.approx((4 / 5 + 1 + 3) / 3)


def test_the_goal_moves_with_the_instants():
    times, states, controls, _ = _flight()
    goal = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [9.0, 12.0]])
    out = ma.flight_metrics(times, states, controls, goal, m1=2.0, g=1.0, a1=1.0, a2=1.5)
    assert out["ndTE"] == pytest.approx((4 / 5 + 0 + 0) / 3)


@pytest.mark.parametrize("kwargs, message", [
    ({"states": np.zeros((3, 8))}, "states: expected 4 rows for 4 instants, got 3"),
    ({"controls": np.zeros((3, 3))}, "controls: expected shape (n, 4), got (3, 3)"),
    ({"goal_xy": np.full((4, 2), np.nan)}, "goal_xy: expected finite numbers"),
    ({"times": [0.0, 0.01, 0.01, 0.02]}, "times: expected strictly increasing instants"),
    ({"times": [0.0]}, "times: expected at least 2 instants"),
    ({"m1": 0.0}, "m1: expected a number in (0, inf), got 0.0"),
    ({"g": "earth"}, "g: expected a number in (0, inf), got 'earth'"),
    ({"petiole_fraction": -0.2}, "petiole_fraction: expected a number in [0, inf), got -0.2"),
    ({"a2": math.nan}, "a2: expected a number in (0, inf), got nan"),
    ({"controls": [["a"] * 4] * 3}, "controls: expected an array of numbers"),
])
def test_bad_inputs_name_the_field(kwargs, message):
    times, states, controls, goal = _flight()
    args = {"times": times, "states": states, "controls": controls, "goal_xy": goal}
    extra = {"m1": 2.0, "g": 1.0, "a1": 1.0, "a2": 1.5}
    for k, v in kwargs.items():
        (args if k in args else extra)[k] = v
    if "times" in kwargs and len(kwargs["times"]) == 1:
        args.update(states=states[:1], goal_xy=goal[:1], controls=controls[:0])
    with pytest.raises(ValueError, match=re.escape(message)):
        ma.flight_metrics(args["times"], args["states"], args["controls"], args["goal_xy"],
                          **extra)
