"""Measure how far the cheap tiers' error estimate falls below their true error, per regime.

At states of real flights in every regime of :data:`moth.controller.safety.MEASURED`
(the paper's eight groups under both control boxes, ``code-2019``'s eight groups, every
cell of the authors' Paper II grid on ``code-2020``), 2500 fresh controls each are
integrated at the accurate setting and at fixed steps (Jacobian every min(10, steps)
steps, as the selection's tiers do). For every sample finite at both and every state
component the loss weighs (x, y, θ, ẋ, ẏ, θ̇), the ratio |cheap − accurate| / E (E the
accumulated embedded estimate) is the factor by which the estimate underestimates the
error that the loss interval must cover.

The states are those of a 50 ms flight of 500 samples (seed 5) and the controls are drawn
with seeds 23, 24, …: neither is what ``tests/test_certification_regimes.py`` checks (300
samples, 30 ms, controls 17, 18), so that test is an independent check of the tables.

``--out FILE`` writes every regime's rate and worst ratios as JSON; ``--classes`` prints,
from such a file (``--from FILE``) or from this run, the tables of
:data:`moth.controller.safety.CLASSES` for the class bounds ``--bounds``, as Python
literals (the worst of the regimes whose rate the class covers; ``any``: the worst of all,
and of ``--keep``'s table when given).

Usage: python scripts/safety_factors.py [--steps 4,5,6,8,10,20,40,80,160,320] [--states 6]
           [--only TEXT] [--out FILE] [--from FILE] [--classes] [--bounds 1e4,1e5,2e5,3e5]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

NAMES = ("x", "y", "θ", "φ", "ẋ", "ẏ", "θ̇", "φ̇")


def measure(label, config, steps, states, samples):
    """{"rate": fast rate, "worst": {steps: [8 ratios]}} of one regime."""
    from moth.controller.random_sampling import RandomSampling
    from moth.controller.safety import fast_rate
    from moth.controller.tracker import fly
    from moth.engine.integrate import rollout

    model, horizon = config.model, config.controller.horizon
    f = fly(config.replace(samples=500), duration=0.05, seed=5)
    idx = np.linspace(2, len(f.loss), states).astype(int)
    worst = {s: np.zeros(8) for s in steps}
    for j, k in enumerate(idx):
        u = RandomSampling(config.replace(samples=samples), seed=23 + j).candidates(j)
        acc = rollout(f.states[k], u, horizon, model, full=True)
        for s in steps:
            r = rollout(f.states[k], u, horizon, model, steps=s, jac_every=min(10, s), full=True)
            ok = r.ok & acc.ok
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.abs(r.end[ok] - acc.end[ok]) / r.err[ok]
            ratio = np.where(np.isfinite(ratio), ratio, 0.0)
            worst[s] = np.maximum(worst[s], ratio.max(axis=0, initial=0.0))
    return {"rate": fast_rate(model), "worst": {str(s): w.tolist() for s, w in worst.items()}}


def class_tables(results, bounds):
    """[(name, bound, {steps: worst (8,)}, regimes)] for the bounds, then ``any``."""
    from moth.controller.safety import CLASSES

    out = []
    edges = [float(b) for b in bounds] + [float("inf")]
    for i, b in enumerate(edges):
        lo = edges[i - 1] if i else -1.0
        members = [k for k, r in results.items() if lo < r["rate"] <= b]
        if b == float("inf"):
            members = list(results)
        table = {}
        for k in members:
            for s, w in results[k]["worst"].items():
                table[int(s)] = np.maximum(table.get(int(s), np.zeros(8)), w)
        if b == float("inf"):  # never below the earlier all-regime measurement
            for s, w in CLASSES[-1].underestimate.items():
                if s in table:
                    table[s] = np.maximum(table[s], np.where(np.isinf(w), 0.0, w))
        out.append((f"rate ≤ {b:g}" if np.isfinite(b) else "any", b, table, members))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", default="4,5,6,8,10,20,40,80,160,320")
    ap.add_argument("--states", type=int, default=6, help="states per regime")
    ap.add_argument("--samples", type=int, default=2500)
    ap.add_argument("--only", default=None, help="only regimes whose label contains this")
    ap.add_argument("--out", default=None, help="write the per-regime results as JSON")
    ap.add_argument("--from", dest="source", default=None, help="read them instead")
    ap.add_argument("--classes", action="store_true", help="print the class tables")
    ap.add_argument("--bounds", default="1e4,1e5,2e5,3e5")
    args = ap.parse_args(argv)
    steps = [int(s) for s in args.steps.split(",")]

    from moth.configuration import configuration
    from moth.controller.safety import MEASURED
    from moth.controller.task import weight_vector

    comp = np.flatnonzero(weight_vector() > 0)
    if args.source:
        with open(args.source) as fh:
            results = json.load(fh)
    else:
        results = {}
        for label, (name, fields) in MEASURED.items():
            if args.only and args.only not in label:
                continue
            t = time.perf_counter()
            results[label] = measure(label, configuration(name).with_fields(fields), steps,
                                     args.states, args.samples)
            w = results[label]["worst"]
            print(f"{label:42s} rate {results[label]['rate']:9.3g}  "
                  + "  ".join(f"{s}:" + ",".join(f"{w[str(s)][c]:.3g}" for c in comp)
                              for s in (5, 10, 20, 40, 80) if str(s) in w)
                  + f"  ({time.perf_counter() - t:.0f} s)", flush=True)
        if args.out:
            with open(args.out, "w") as fh:
                json.dump(results, fh, indent=1)
    if args.classes:
        for name, bound, table, members in class_tables(results, args.bounds.split(",")):
            print(f"# {name}: {len(members)} regimes")
            for s in sorted(table):
                vals = ", ".join("_INF" if k not in comp else f"{table[s][k]:.1f}"
                                 for k in range(8))
                print(f"        {s}: ({vals}),")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
