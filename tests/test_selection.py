"""The certified selection picks the winner that accurate integration of every sample picks.

States come from real flights of every group under both control boxes. At each,
all 2500 samples are integrated at the accurate setting (the brute-force
reference of the paper's method) and compared with :func:`moth.controller.selection.select`.
"""

import functools

import numpy as np
import pytest
from flying import flown

from moth.controller.boxes import ControlBox
from moth.controller.goal import goal_state
from moth.controller.random_sampling import draw_controls
from moth.controller.selection import ladder, loss_bounds, select
from moth.controller.task import loss, weight_vector
from moth.engine.integrate import rollout
from moth.model import params

BOXES = {"paper-text": ControlBox(), "authors-code": ControlBox(tau_abdo=(-1e6, 1e6))}
GROUPS = [(t, a) for t in ("fa", "fs", "ua", "us") for a in ("regular", "reduced")]
W = weight_vector()


def _states(group, abdomen, box, n=2):
    """n states along a short real flight (the last ones, after the controller has acted)."""
    f = flown(params(group, abdomen), duration=0.03, samples=300, seed=5, box=box)
    idx = np.linspace(2, len(f.loss), n).astype(int)
    return [(f.states[k], f.times[k]) for k in idx]


@pytest.mark.parametrize("box", list(BOXES), ids=list(BOXES))
@pytest.mark.parametrize("group, abdomen", GROUPS, ids=[f"{t}-{a}" for t, a in GROUPS])
def test_same_winner_as_integrating_every_sample_accurately(group, abdomen, box):
    p = params(group, abdomen)
    for j, (y, t) in enumerate(_states(group, abdomen, BOXES[box])):
        u = draw_controls(np.random.default_rng([17, j]), 2500, BOXES[box], p.wing_torque)
        g = goal_state(np.array([t + 0.02]))[0]
        exact = rollout(y, u, 0.02, p, fractions=(0.25,), full=True)
        la = loss(exact.end, g)
        la[~exact.ok] = np.inf
        sel = select(y, u, g, p, 0.02, 0.25, W)
        assert sel.index == int(np.argmin(la)), (sel.index, int(np.argmin(la)), sel.tiers)
        assert sel.loss == la[sel.index]
        np.testing.assert_array_equal(sel.at, exact.at[0.25][sel.index])
        assert sel.tiers[0] == 2500 and sel.refined < 2500
        # The bounds of the cheap tiers contain the accurate loss of every sample.
        for steps, safety in ladder(params=p):
            r = rollout(y, u, 0.02, p, steps=steps, jac_every=min(10, steps), full=True)
            lo, hi = loss_bounds(r.end, r.err, g, W, safety)
            fin = np.isfinite(la)
            assert np.all(lo[fin] <= la[fin] * (1 + 1e-12)) and np.all(la[fin] <= hi[fin] * (1 + 1e-12))


def test_brute_force_mode_integrates_every_sample():
    p = params("fa")
    y = np.array([0.0, 0.0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0])
    u = draw_controls(np.random.default_rng(1), 50, ControlBox(), True)
    g = goal_state(np.array([0.02]))[0]
    sel = select(y, u, g, p, 0.02, 0.25, W, screen_steps=None, mid_steps=None)
    assert sel.tiers == (50,)  # no cheap tier: every sample at the accurate setting
    assert sel.index == int(np.argmin(loss(rollout(y, u, 0.02, p), g)))


def test_samples_that_diverge_cheaply_are_still_considered():
    """A sample that is non-finite at a cheap tier gets [0, inf) and goes on to the accurate tier.

    code-2019's reduced abdomen under its ±1e6 torque box: from rest, about a third of the
    samples are not finite at 5 steps and all are finite accurately. The goal is one of
    them's accurate end state, so it is the exact winner (loss 0)."""
    from moth.configuration import configuration

    cfg = configuration("code-2019", treatment="fa", abdomen="reduced")
    p, y = cfg.model, cfg.initial_state
    u = draw_controls(np.random.default_rng(2), 200, cfg.control_box, p.wing_torque)
    cheap = rollout(y, u, 0.02, p, steps=5, jac_every=5, full=True)
    exact = rollout(y, u, 0.02, p, fractions=(0.25,), full=True)
    bad = np.flatnonzero(~cheap.ok)
    assert bad.size > 10 and exact.ok.all()  # the premise
    s = int(bad[bad.size // 2])
    sel = select(y, u, exact.end[s], p, 0.02, 0.25, W, tiers=ladder(5, 80, 0.02, p))
    assert sel.index == s and sel.loss == 0.0
    np.testing.assert_array_equal(sel.at, exact.at[0.25][s])
    # with the 5-step tier alone, every cheaply non-finite sample is integrated accurately
    # (none diverges there); with the whole ladder a later tier may leave some out
    alone = select(y, u, exact.end[s], p, 0.02, 0.25, W, mid_steps=None,
                   tiers=ladder(5, None, 0.02, p))
    assert alone.index == s and alone.tiers[0] == 200
    assert alone.refined >= bad.size and alone.diverged == np.count_nonzero(~exact.ok) == 0


def test_samples_that_diverge_accurately_are_never_chosen():
    """The three best samples get non-finite controls: they diverge at every tier, the
    accurate one included, and the fourth best wins."""
    p = params("fa")
    y = np.array([0.0, 0.0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0])
    u = draw_controls(np.random.default_rng(3), 200, ControlBox(), True)
    g = goal_state(np.array([0.02]))[0]
    order = np.argsort(loss(rollout(y, u, 0.02, p), g))
    u[order[:3], 2] = np.nan
    sel = select(y, u, g, p, 0.02, 0.25, W)
    assert sel.index == order[3] and sel.diverged == 3


@functools.lru_cache(maxsize=1)
def _code_2019_fs_reduced():
    """A state of code-2019's fs-reduced under its ±1e6 box, 2500 controls, the goal and every
    sample's accurate loss (inf where it diverged): (params, y, u, goal, losses)."""
    from moth.configuration import configuration

    cfg = configuration("code-2019", treatment="fs", abdomen="reduced")
    p = cfg.model
    f = flown(p, duration=0.03, samples=300, seed=5, box=cfg.control_box)
    y, t = f.states[-1], f.times[-1]
    u = draw_controls(np.random.default_rng(11), 2500, cfg.control_box, p.wing_torque)
    g = goal_state(np.array([t + 0.02]))[0]
    exact = rollout(y, u, 0.02, p, full=True)
    la = loss(exact.end, g)
    la[~exact.ok] = np.inf
    return p, y, u, g, la


def _without_skips(*args, **kw):
    """:func:`select` with no tier skipped (SKIP_KEEP above 1)."""
    from moth.controller import selection

    saved = selection.SKIP_KEEP
    try:
        selection.SKIP_KEEP = 2.0
        return select(*args, **kw)
    finally:
        selection.SKIP_KEEP = saved


def test_a_tier_after_one_that_kept_nearly_all_is_skipped_and_the_winner_stays():
    """code-2019's reduced abdomen: the 5-step tier keeps nearly every sample, so the 10-step
    tier is skipped and the 20-step tier takes exactly the samples it would have taken; the
    winner, its states and its loss are the same bits as with every tier, and the
    all-accurate argmin. Where the first tier prunes (the paper's fa-regular), nothing is
    skipped: the same counts."""
    from moth.controller.selection import SKIP_KEEP

    p, y, u, g, la = _code_2019_fs_reduced()
    skip = select(y, u, g, p, 0.02, 0.25, W)
    every = _without_skips(y, u, g, p, 0.02, 0.25, W)
    assert every.tiers[1] >= SKIP_KEEP * every.tiers[0]  # the premise: tier 5 kept most
    assert skip.tiers[1] == 0 and skip.tiers[2] == every.tiers[1], (skip.tiers, every.tiers)
    mid = skip.tiers[1:5]  # never two tiers skipped in a row while candidates remain
    assert not any(a == 0 and b == 0 and c > 0 for a, b, c in zip(mid, mid[1:], mid[2:] + (1,)))
    assert (skip.index, skip.loss) == (every.index, every.loss) and skip.index == np.argmin(la)
    np.testing.assert_array_equal(skip.end, every.end)
    np.testing.assert_array_equal(skip.at, every.at)
    mild = params("fa", "regular")
    for j, (y, t) in enumerate(_states("fa", "regular", BOXES["paper-text"])):
        u = draw_controls(np.random.default_rng([3, j]), 2500, BOXES["paper-text"], True)
        g = goal_state(np.array([t + 0.02]))[0]
        a, b = select(y, u, g, mild, 0.02, 0.25, W), _without_skips(y, u, g, mild, 0.02, 0.25, W)
        assert a.tiers == b.tiers and a.tiers[1] < SKIP_KEEP * a.tiers[0]
        assert a.index == b.index


def test_far_tiers_take_only_far_turning_samples_and_keep_the_winner():
    """The far tiers (160, 320 steps) change the cost alone: code-2019's reduced abdomen under
    its ±1e6 box spins, hundreds of samples survive 80 steps, and the far tiers leave most of
    them out of the accurate tier; the winner, its states and its loss are the same bits with
    and without them. A sample that does not turn far goes from 80 steps straight to the
    accurate tier: with FAR_TURN beyond every turn no far tier integrates anything."""
    from moth.controller import selection

    p, y, u, g, la = _code_2019_fs_reduced()
    far = select(y, u, g, p, 0.02, 0.25, W)
    near = select(y, u, g, p, 0.02, 0.25, W, tiers=ladder(5, 80, 0.02, p, far_steps=None))
    assert len(far.tiers) == 8 and len(near.tiers) == 6
    assert far.tiers[5] > 0 and far.refined < near.refined
    assert (far.index, far.loss) == (near.index, near.loss)
    np.testing.assert_array_equal(far.end, near.end)
    np.testing.assert_array_equal(far.at, near.at)
    assert far.index == int(np.argmin(la))
    saved = selection.FAR_TURN, selection.FAR_BATCH
    try:
        selection.FAR_TURN, selection.FAR_BATCH = np.inf, 1 << 62
        none = select(y, u, g, p, 0.02, 0.25, W)
    finally:
        selection.FAR_TURN, selection.FAR_BATCH = saved
    assert none.tiers[5:7] == (0, 0) and none.tiers[:5] == near.tiers[:5]
    assert none.refined == near.refined and none.index == near.index


def test_far_tiers_take_a_large_batch_whatever_it_turns():
    """The walk's path-3 ua-reduced (the 2019 geometry, the reduced abdomen, the ±1e6 box):
    hundreds of samples survive 80 steps with wide intervals and few turn 10 rad. With the
    turn rule alone most of them go to the accurate tier; a batch of more than FAR_BATCH goes
    through the far tiers, which leave most of them out; the winner is the same bits."""
    from moth.controller import selection
    from moth.controller.random_sampling import RandomSampling
    from moth.controller.task import weight_vector
    from moth.study.design import paper_design
    from moth.study.walk import plan_walk

    point = plan_walk("paper-2022", "code-2019").point("path-3-geometry").config
    cfg = paper_design(point, runs=1, duration=1.0).cell("ua-reduced").config
    p, s = cfg.model, cfg.controller
    w = weight_vector(s.weight_dict)
    from moth.controller.tracker import fly

    f = fly(cfg.replace(samples=300), duration=0.03, seed=5)
    goals = cfg.goal.state(cfg.goal.times(len(f.loss) + 1, s.horizon, s.interval))
    y, g = f.states[-2], goals[len(f.loss) - 1]
    u = RandomSampling(cfg, seed=4).candidates(0)
    big = select(y, u, g, p, s.horizon, s.execute, w)
    saved = selection.FAR_BATCH
    try:
        selection.FAR_BATCH = 1 << 62
        turn = select(y, u, g, p, s.horizon, s.execute, w)
    finally:
        selection.FAR_BATCH = saved
    assert turn.refined > 100 and big.refined < turn.refined / 4, (turn.tiers, big.tiers)
    assert (big.index, big.loss) == (turn.index, turn.loss)
    np.testing.assert_array_equal(big.at, turn.at)
