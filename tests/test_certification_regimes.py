"""The certified winner in every regime a committed study uses (docs/decisions.md §D13, §D15, §D16).

The safety factors of the selection's cheap tiers are measured per stiffness class
(:mod:`moth.controller.safety`). Here the certificate is checked in every regime they were
measured in besides the paper's: ``code-2019``'s eight groups (its geometry, K 29.3, the
±1e6 torque box) and every cell of the authors' Paper II grid on ``code-2020`` (abdomen
mass × 0.1 and × 10, K × 0.1 and × 10, length scale 0.5 and 2, petiole 0.2 and 0.4 with
the authors' inertia term; tracking and hovering). At states of a short real flight of
each (not the measurement's), all 2500 samples are integrated at the accurate setting and
the selection must pick the same winner; every cheap tier's loss interval must contain
every sample's accurate loss, the far tiers' (160 and 320 steps) included. Four regimes the factors were not measured in (Paper II cells
under the ±1e6 torque box) check the class rule out of sample. Three regimes of the walk
``paper-2022`` → ``code-2019`` (the 2019 geometry on the paper's model) are checked too.
"""

import numpy as np
import pytest

from moth.configuration import configuration
from moth.controller.random_sampling import RandomSampling
from moth.controller.safety import MEASURED, stiffness_class
from moth.controller.selection import loss_bounds, select, tiers_for
from moth.controller.task import weight_vector, weighted_loss
from moth.controller.tracker import fly
from moth.engine.integrate import rollout

#: Every regime the safety factors were measured in (moth.controller.safety.MEASURED) but the
#: paper's sixteen, which tests/test_selection.py checks: code-2019's eight groups and every
#: cell of the Paper II grid (both tasks), at states and controls the measurement did not use.
REGIMES = {k: v for k, v in MEASURED.items() if not k.startswith(("paper-2022", "walk "))}
#: Regimes the factors were not measured in: Paper II cells under the other source's ±1e6
#: torque box (the class key is the model's rate alone, not its box), out of sample.
REGIMES.update({
    f"code-2020 {task} {label} authors-code (unmeasured)": (
        "code-2020", {"goal.task": task, **fields, "box.preset": "authors-code"})
    for task, label, fields in (("track", "m10", {"abdomen_scale": 10.0}),
                                ("track", "m0.1", {"abdomen_scale": 0.1}),
                                ("track", "k10", {"kappa": 230000.0}),
                                ("hover", "e0.4", {"petiole": 0.4}))})


def _states(config, n=2):
    """n states along a short real flight (after the controller has acted) and their goals."""
    f = fly(config.replace(samples=300), duration=0.03, seed=5)
    idx = np.linspace(2, len(f.loss), n).astype(int)
    s = config.controller
    goals = config.goal.state(config.goal.times(len(f.loss) + 1, s.horizon, s.interval))
    return [(f.states[k], goals[k]) for k in idx]


@pytest.mark.parametrize("regime", list(REGIMES))
def test_certified_winner_and_intervals(regime):
    name, fields = REGIMES[regime]
    _check_certificate(configuration(name).with_fields(fields), regime)


#: Regimes the walk paper-2022 → code-2019 makes and no source runs (``walk …`` in
#: MEASURED): the 2019 geometry with the paper's spring and densities, under the ±1e6 box
#: after the π/4 pose (path-3) and under the ±1e5 one (the geometry alone). Before they were
#: measured, fs-reduced at path-3 failed here (an accurate loss below the 80-step tier's
#: interval); five of the 24, at this test's own states and controls, two of them of the
#: class ≤ 3e5, which holds the walk's regular-abdomen regimes alone.
WALK_REGIMES = [("path-3-geometry", "fs-reduced"), ("path-3-geometry", "ua-reduced"),
                ("alone-3-geometry", "ua-reduced"),
                # the class ≤ 3e5 (the regular abdomen, 2.28e5 1/s) has only these regimes
                ("path-3-geometry", "ua-regular"), ("alone-3-geometry", "us-regular")]


@pytest.mark.parametrize("point,group", WALK_REGIMES)
def test_certified_winner_in_a_walks_regimes(point, group):
    from moth.study.design import paper_design
    from moth.study.walk import plan_walk

    design = paper_design(plan_walk("paper-2022", "code-2019").point(point).config, runs=1,
                          duration=1.0)
    _check_certificate(design.cell(group).config, f"walk {point} {group}")


def _check_certificate(config, regime):
    model, s = config.model, config.controller
    w = weight_vector(s.weight_dict)
    for j, (y, g) in enumerate(_states(config)):
        u = RandomSampling(config, seed=17 + j).candidates(j)
        exact = rollout(y, u, s.horizon, model, fractions=(s.execute,), full=True)
        la = weighted_loss(exact.end, g, w)
        la[~exact.ok] = np.inf
        tiers = tiers_for(s, model)
        sel = select(y, u, g, model, s.horizon, s.execute, w, tiers=tiers, tol=s.tol)
        assert sel.index == int(np.argmin(la)), (regime, stiffness_class(model), j, sel.index,
                                                 int(np.argmin(la)), sel.tiers)
        assert sel.loss == la[sel.index]
        np.testing.assert_array_equal(sel.at, exact.at[s.execute][sel.index])
        fin = np.isfinite(la)
        for steps, safety in tiers:
            r = rollout(y, u, s.horizon, model, steps=steps, jac_every=min(10, steps), full=True)
            lo, hi = loss_bounds(r.end, r.err, g, w, safety)
            assert np.all(lo[fin] <= la[fin] * (1 + 1e-12)), (regime, stiffness_class(model), steps)
            assert np.all(la[fin] <= hi[fin] * (1 + 1e-12)), (regime, stiffness_class(model), steps)


def test_the_measured_rates_end_at_rate_measured_max():
    """RATE_MEASURED_MAX is the fastest measured regime's rate, rounded up by under 1 %."""
    from moth.controller.safety import RATE_MEASURED_MAX, fast_rate

    top = max(fast_rate(configuration(n).with_fields(f).model) for n, f in MEASURED.values())
    assert top <= RATE_MEASURED_MAX < 1.01 * top


def test_a_model_beyond_every_measured_rate_warns():
    """Half-size is measured (1.04e6 1/s); 0.4 × size (2.5e6 1/s) is an extrapolation."""
    import warnings

    from moth.controller.safety import safety_for

    with pytest.warns(UserWarning, match="beyond every regime"):
        safety_for(5, 0.02, configuration("code-2020", length_scale=0.4).model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        safety_for(5, 0.02, configuration("code-2020", length_scale=0.5).model)
