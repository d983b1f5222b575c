"""The sampling flower tracker: reproducibility, divergence handling, bad input."""

import dataclasses

import numpy as np
import pytest
from flying import flown

from moth.controller.boxes import ControlBox
from moth.controller.goal import goal_state
from moth.controller.random_sampling import draw_controls
from moth.controller.task import loss
from moth.controller.tracker import FlightError
from moth.engine.integrate import set_threads
from moth.model import params

SMALL = {"duration": 0.02, "samples": 60}


def _same(a, b):
    for f in ("times", "states", "controls", "predicted", "loss", "tracking_error", "work",
              "cost_of_transport"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def test_same_seed_same_flight_and_other_seed_differs():
    p = params("fa")
    a, b = flown(p, seed=3, **SMALL), flown(p, seed=3, **SMALL)
    _same(a, b)
    c = flown(p, seed=4, **SMALL)
    assert not np.array_equal(a.controls, c.controls)


def test_one_and_two_threads_fly_the_same():
    p = params("us", "reduced")
    set_threads(1)
    a = flown(p, seed=9, **SMALL)
    set_threads(2)
    b = flown(p, seed=9, **SMALL)
    set_threads(None)
    _same(a, b)


def test_flight_shapes_and_recorded_state_is_the_accurate_one():
    p = params("fs")
    f = flown(p, seed=1, **SMALL)
    n = 4  # 20 ms / 5 ms
    assert f.states.shape == (n + 1, 8) and f.controls.shape == (n, 4) and f.loss.shape == (n,)
    np.testing.assert_allclose(np.diff(f.times), 0.005)
    # Re-integrating the chosen control accurately from each state gives the recorded states.
    from moth.engine.integrate import rollout

    for k in range(n):
        r = rollout(f.states[k], f.controls[k:k + 1], 0.02, p, fractions=(0.25,), full=True)
        np.testing.assert_array_equal(r.at[0.25][0], f.states[k + 1])
        np.testing.assert_array_equal(r.end[0], f.predicted[k])
    assert f.loss == pytest.approx(loss(f.predicted, f.goal))


def test_underactuated_never_uses_wing_torque():
    f = flown(params("ua"), seed=2, **SMALL)
    assert np.all(f.controls[:, 3] == 0.0)


def test_winner_is_the_best_of_all_samples_without_screening():
    """With screen_steps=None every sample is integrated accurately: the winner has the least loss."""
    p = params("fa")
    f = flown(p, duration=0.005, samples=40, seed=6, screen_steps=None, mid_steps=None)
    rng = np.random.default_rng(np.random.SeedSequence(6, spawn_key=(0,)))
    u = draw_controls(rng, 40, ControlBox(), True)
    from moth.engine.integrate import rollout

    losses = loss(rollout(f.states[0], u, 0.02, p), goal_state(0.02))
    np.testing.assert_array_equal(f.controls[0], u[np.argmin(losses)])


@pytest.mark.parametrize("screen_steps", [5, 0])
def test_diverged_counts_the_samples_that_diverge_with_or_without_screening(screen_steps):
    """Flight.diverged counts samples whose accurate integration diverges, never those a cheap
    tier merely failed to integrate: the strongest box the physical ranges allow, where some
    of the 40 samples from rest diverge and some do not, checked against all 40 integrated
    accurately. Here every diverging sample is not finite at every cheap tier, so it is
    integrated accurately and counted (in general a tier may bound a diverging sample above
    the winner, and it is then not counted: Selection.diverged); the winner is the
    all-accurate one (under this box a far tier once missed it)."""
    from moth.configuration import configuration
    from moth.controller.random_sampling import RandomSampling
    from moth.controller.tracker import fly
    from moth.engine.integrate import rollout

    cfg = configuration("paper-2022", samples=40, screen_steps=screen_steps,
                        box={"F": (0.0, 1e6), "tau_abdo": (-1e8, 1e8), "tau_wing": (-1e8, 1e8)})
    u = RandomSampling(cfg, 0).candidates(0)
    exact = rollout(cfg.initial_state, u, cfg.controller.horizon, cfg.model, full=True)
    bad = int(np.count_nonzero(~exact.ok))
    assert 0 < bad < 40
    f = fly(cfg, duration=cfg.controller.interval, seed=0)
    if screen_steps:
        cheap = rollout(cfg.initial_state, u, cfg.controller.horizon, cfg.model, steps=5,
                        jac_every=5, full=True)
        assert np.count_nonzero(~cheap.ok & exact.ok) > 0  # cheap failures that are not counted
        # every diverging sample is not finite at any tier up to 80 steps, so no tier bounds
        # it (and the far tiers do not take it): each is integrated accurately and counted
        for steps in (5, 10, 20, 40, 80):
            tier = rollout(cfg.initial_state, u, cfg.controller.horizon, cfg.model, steps=steps,
                           jac_every=min(10, steps), full=True)
            assert not tier.ok[~exact.ok].any(), steps
    assert f.diverged[0] == bad
    accurate = fly(cfg.with_fields({"controller.screen_steps": 0}), duration=cfg.controller.interval,
                   seed=0)
    np.testing.assert_array_equal(f.controls, accurate.controls)


def test_all_samples_diverging_raises_with_the_flight_so_far():
    # the strongest box the physical ranges allow (moth.controller.boxes.BOUND_RANGES): the
    # flight spins up until, at re-plan 2, all 10 samples diverge
    box = ControlBox(F=(9e5, 1e6), tau_abdo=(-1e8, 1e8), tau_wing=(-1e8, 1e8))
    with pytest.raises(FlightError, match="re-plan 2 .*all 10 samples diverged") as info:
        flown(params("fa"), duration=0.02, samples=10, seed=0, box=box)
    flight = info.value.flight
    assert flight.complete is False and len(flight.loss) == 2 and flight.states.shape == (3, 8)
    assert np.all(np.isfinite(flight.states))


@pytest.mark.parametrize("kw, match", [
    ({"samples": 0}, "samples"),
    ({"horizon": 0.0}, "horizon"),
    ({"horizon": -0.02}, "horizon"),
    ({"execute": 0.0}, "execute"),
    ({"execute": 1.5}, "execute"),
    ({"box": {"F": (1.0, 1.0)}}, r"box\.F: empty range"),
    ({"box": {"tau_abdo": (5.0, -5.0)}}, r"box\.tau_abdo: empty range"),
    ({"box": {"tau_abdo": (0.0, 1e5)}}, r"box\.tau_abdo: expected a symmetric range"),
    ({"weights": {"z": 1.0}}, "weights"),
    ({"duration": -1.0}, "duration"),
    ({"screen_steps": -1}, "screen_steps"),
    ({"screen_steps": 10**6}, "screen_steps"),
    ({"mid_steps": 2.5}, "mid_steps"),
    ({"tol": 0.0}, "tol"),
])
def test_bad_options_name_the_option(kw, match):
    args = dict(SMALL)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        flown(params(), **args)


def test_control_box_is_a_frozen_dataclass():
    box = ControlBox()
    assert dataclasses.is_dataclass(box) and box.F == (0.0, 44300.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        box.F = (0.0, 1.0)
    assert box.F == (0.0, 44300.0)
