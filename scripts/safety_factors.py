"""Measure how far the cheap tiers' error estimate falls below their true error.

At states of real flights in every regime a committed study uses (the paper's
eight groups under both control boxes, and the regimes of
``tests/test_certification_regimes.py``: ``code-2019`` and the extremes of the
authors' Paper II grid), 2500 fresh controls each are integrated at the accurate
setting and at fixed steps
(Jacobian every min(10, steps) steps, as the selection's tiers do). For every
sample finite at both and every state component the loss weighs (x, y, θ, ẋ, ẏ,
θ̇), the ratio |cheap − accurate| / E (E the accumulated embedded estimate) is
the factor by which the estimate underestimates the error that the loss
interval must cover. The worst ratio per step count, and the group, box and
component where it occurs, is printed; :func:`moth.controller.selection.safety_for`
takes about twice the worst.

Usage: python scripts/safety_factors.py [--steps 4,5,6,8,10,20,40,80,160,320] [--states 4]
"""

from __future__ import annotations

import argparse

import numpy as np

NAMES = ("x", "y", "θ", "φ", "ẋ", "ẏ", "θ̇", "φ̇")


#: The regimes of tests/test_certification_regimes.py: (configuration name, fields).
REGIMES = {
    "code-2019": ("code-2019", {}),
    "code-2019-us-reduced": ("code-2019", {"treatment": "us", "abdomen": "reduced"}),
    "mass-x10": ("code-2020", {"abdomen_scale": 10.0}),
    "mass-x0.1": ("code-2020", {"abdomen_scale": 0.1}),
    "K-x0.1": ("code-2020", {"kappa": 2300.0}),
    "K-x10": ("code-2020", {"kappa": 230000.0}),
    "s-0.5": ("code-2020", {"length_scale": 0.5}),
    "s-2": ("code-2020", {"length_scale": 2.0}),
    "s-2-petiole-0.4": ("code-2020", {"length_scale": 2.0, "petiole": 0.4}),
    "petiole-0.4": ("code-2020", {"petiole": 0.4}),
    "hover": ("code-2020", {"goal.task": "hover"}),
    "hover-mass-x10-K-x0.1": ("code-2020", {"goal.task": "hover", "abdomen_scale": 10.0,
                                            "kappa": 2300.0}),
}


def regimes():
    """(label, configuration) of every regime measured."""
    from moth.configuration import configuration
    from moth.model import GROUPS

    out = []
    for box in ("paper-text", "authors-code"):
        for g in GROUPS:
            treatment, abdomen = g.split("-")
            out.append((f"{g} {box}", configuration("paper-2022", box=box, treatment=treatment,
                                                    abdomen=abdomen)))
    for label, (name, fields) in REGIMES.items():
        out.append((label, configuration(name).with_fields(fields)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", default="4,5,6,8,10,20,40,80,160,320")
    ap.add_argument("--states", type=int, default=4, help="states per regime")
    ap.add_argument("--samples", type=int, default=2500)
    ap.add_argument("--test-states", action="store_true",
                    help="the states and controls of tests/test_certification_regimes.py and "
                         "tests/test_selection.py instead (2 per regime)")
    args = ap.parse_args(argv)
    steps = [int(s) for s in args.steps.split(",")]

    from moth.controller.planner import RandomSampling, weight_vector
    from moth.controller.tracker import fly
    from moth.engine.integrate import rollout

    comp = np.flatnonzero(weight_vector() > 0)
    worst = {s: (0.0, "") for s in steps}
    per_comp = {s: np.zeros(8) for s in steps}
    finite = {s: [0, 0] for s in steps}
    for label, config in regimes():
        model, horizon = config.model, config.controller.horizon
        if args.test_states:
            f = fly(config.replace(samples=300), duration=0.03, seed=5)
            idx, seed0 = np.linspace(2, len(f.loss), 2).astype(int), 17
        else:
            f = fly(config.replace(samples=500), duration=0.05, seed=5)
            idx, seed0 = np.linspace(2, len(f.loss), args.states).astype(int), 23
        for j, k in enumerate(idx):
            u = RandomSampling(config.replace(samples=args.samples), seed=seed0 + j).propose(
                j, f.states[k])
            acc = rollout(f.states[k], u, horizon, model, full=True)
            for s in steps:
                r = rollout(f.states[k], u, horizon, model, steps=s, jac_every=min(10, s),
                            full=True)
                ok = r.ok & acc.ok
                finite[s][0] += int(ok.sum())
                finite[s][1] += ok.size
                with np.errstate(divide="ignore", invalid="ignore"):
                    ratio = np.abs(r.end[ok] - acc.end[ok]) / r.err[ok]
                ratio = np.where(np.isfinite(ratio), ratio, 0.0)
                per_comp[s] = np.maximum(per_comp[s], ratio.max(axis=0, initial=0.0))
                sub = ratio[:, comp]
                if sub.size and sub.max() > worst[s][0]:
                    _, c = np.unravel_index(np.argmax(sub), sub.shape)
                    worst[s] = (float(sub.max()), f"{label} state {k} {NAMES[comp[c]]}")
        print(f"  measured {label}", flush=True)
    print(f"{'steps':>5}  {'worst':>7}  {'finite':>15}  per component (x y θ ẋ ẏ θ̇)   where")
    for s in steps:
        pc = " ".join(f"{per_comp[s][c]:.1f}" for c in comp)
        print(f"{s:>5}  {worst[s][0]:>7.1f}  {finite[s][0]:>7}/{finite[s][1]:<7}  {pc:<28} "
              f"{worst[s][1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
