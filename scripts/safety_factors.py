"""Measure how far the cheap tiers' error estimate falls below their true error.

At states of real flights of all eight groups under both control boxes, 2500
fresh controls each are integrated at the accurate setting and at fixed steps
(Jacobian every min(10, steps) steps, as the selection's tiers do). For every
sample finite at both and every state component the loss weighs (x, y, θ, ẋ, ẏ,
θ̇), the ratio |cheap − accurate| / E (E the accumulated embedded estimate) is
the factor by which the estimate underestimates the error that the loss
interval must cover. The worst ratio per step count, and the group, box and
component where it occurs, is printed; :func:`moth.controller.selection.safety_for`
takes about twice the worst.

Usage: python scripts/safety_factors.py [--steps 4,5,6,8,10,20,40,80] [--states 2]
"""

from __future__ import annotations

import argparse

import numpy as np

NAMES = ("x", "y", "θ", "φ", "ẋ", "ẏ", "θ̇", "φ̇")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", default="4,5,6,8,10,20,40,80")
    ap.add_argument("--states", type=int, default=2, help="states per group and box")
    ap.add_argument("--samples", type=int, default=2500)
    args = ap.parse_args(argv)
    steps = [int(s) for s in args.steps.split(",")]

    from moth.controller.boxes import control_box
    from moth.controller.tracker import _weight_vector, draw_controls, fly
    from moth.engine.integrate import rollout
    from moth.model import GROUPS, params

    comp = np.flatnonzero(_weight_vector() > 0)
    worst = {s: (0.0, "") for s in steps}
    per_comp = {s: np.zeros(8) for s in steps}
    finite = {s: [0, 0] for s in steps}
    for box in ("paper-text", "authors-code"):
        for g in GROUPS:
            treatment, abdomen = g.split("-")
            p = params(treatment, abdomen)
            f = fly(p, duration=0.05, samples=500, seed=5, box=box)
            for j, k in enumerate(np.linspace(2, len(f.loss), args.states).astype(int)):
                u = draw_controls(np.random.default_rng([23, j]), args.samples, control_box(box),
                                  p.wing_torque)
                acc = rollout(f.states[k], u, 0.02, p, full=True)
                for s in steps:
                    r = rollout(f.states[k], u, 0.02, p, steps=s, jac_every=min(10, s), full=True)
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
                        worst[s] = (float(sub.max()), f"{g} {box} state {k} {NAMES[comp[c]]}")
    print(f"{'steps':>5}  {'worst':>7}  {'finite':>13}  per component (x y θ ẋ ẏ θ̇)   where")
    for s in steps:
        pc = " ".join(f"{per_comp[s][c]:.1f}" for c in comp)
        print(f"{s:>5}  {worst[s][0]:>7.1f}  {finite[s][0]:>6}/{finite[s][1]:<6}  {pc:<28} "
              f"{worst[s][1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
