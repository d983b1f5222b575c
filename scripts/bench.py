"""Flight-engine benchmark: prints one table, everything measured in this process.

Rows:
- the engine's 20 ms rollouts per second for 2500 samples, at the screening and
  at the accurate setting;
- the authors' method on the same dynamics: one scipy odeint (LSODA) call per
  sample with a numba-compiled right-hand side, measured on a subset on one core
  and scaled to 2500 samples on all cores (as their multiprocessing did);
- the engine's speed-up over that;
- the wall time of one paper-scale flight (10 s, 2500 samples; target ≤ 60 s
  on 2 cores) — skip with --quick;
- the maximum scaled error against Radau (rtol 1e-11, atol 1e-12) over random
  controls from the paper's box;
- on a few re-plans of a real flight, the share where the engine picks the same
  winner as a Radau screening of the same samples.

Usage: python scripts/bench.py [--quick] [--accuracy-samples 100] [--winner-replans 3]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np


def _box(rng, n, wing=True):
    from moth.control import ControlBox, draw_controls

    return draw_controls(rng, n, ControlBox(), wing)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="skip the 10 s paper-scale flight")
    ap.add_argument("--accuracy-samples", type=int, default=100)
    ap.add_argument("--winner-replans", type=int, default=3)
    ap.add_argument("--winner-samples", type=int, default=300)
    ap.add_argument("--odeint-samples", type=int, default=40)
    args = ap.parse_args(argv)

    import numba as nb
    from scipy.integrate import odeint

    from moth import integrate
    from moth.control import fly, loss
    from moth.goal import goal_state
    from moth.model import params
    from moth.reference import reference_rollout, scaled_error

    cores = os.cpu_count() or 1
    threads = nb.get_num_threads()
    rows = []
    rng = np.random.default_rng(2026)
    y0 = np.array([0.0, 0.0, math.pi / 2, 3 * math.pi / 2, 0, 0, 0, 0])
    p = params("fa", "regular")
    u = _box(rng, 2500)
    integrate.rollout(y0, u[:4], 0.02, p, steps=4)  # compile

    def per_second(steps, method="ros34pw2", repeat=3):
        best = math.inf
        for _ in range(repeat):
            t = time.perf_counter()
            integrate.rollout(y0, u, 0.02, p, steps=steps, method=method)
            best = min(best, time.perf_counter() - t)
        return 2500 / best

    # -- the authors' method: odeint per sample, compiled rhs, one core ----------
    c = integrate.constants(p)
    ub = integrate.body_controls(u)

    def odeint_rollout(i):
        def f(y, t):
            d = np.empty(8)
            integrate._rhs(y, ub[i], c, d)
            return d
        return odeint(f, y0, [0.0, 0.005, 0.02])[-1]

    odeint_rollout(0)
    m = args.odeint_samples
    t = time.perf_counter()
    for i in range(m):
        odeint_rollout(i)
    odeint_per_sample = (time.perf_counter() - t) / m
    odeint_rate = cores / odeint_per_sample  # rollouts/s on all cores
    rows.append(("authors' method: odeint (LSODA) per sample, numba rhs", f"{odeint_rate:,.0f}",
                 "1.0×", f"{odeint_per_sample * 1e3:.2f} ms/rollout on 1 core, ×{cores} cores"))

    for label, steps in (("engine, screening setting", integrate.SCREEN_STEPS),
                         ("engine, accurate setting", integrate.DEFAULT_STEPS)):
        r = per_second(steps)
        rows.append((f"{label} (ROS34PW2, {steps} steps / 20 ms)", f"{r:,.0f}",
                     f"{r / odeint_rate:.1f}×", f"{threads} numba threads"))
    r = per_second(int(0.02 / 40e-6), "rk4", repeat=1)
    rows.append(("explicit RK4 at its stability limit (40 µs)", f"{r:,.0f}", f"{r / odeint_rate:.1f}×",
                 "for comparison"))

    # -- one re-plan of the controller (screen 2500 + refine) -------------------
    t = time.perf_counter()
    f = fly(p, duration=0.1, samples=2500, seed=1)
    per_replan = (time.perf_counter() - t) / len(f.loss)
    rows.append(("controller: one re-plan (screen 2500 + refine 8)", f"{2500 / per_replan:,.0f}",
                 f"{2500 / per_replan / odeint_rate:.1f}×",
                 f"{per_replan * 1e3:.1f} ms/re-plan → {per_replan * 2000:.0f} s per 10 s flight"))
    authors_flight = 2000 * 2500 / odeint_rate
    rows.append(("authors' method: one 10 s flight (estimated)", "", "",
                 f"{authors_flight / 60:.1f} min on {cores} cores"))

    if not args.quick:
        t = time.perf_counter()
        f = fly(p, duration=10.0, samples=2500, seed=0)
        wall = time.perf_counter() - t
        rows.append(("paper-scale flight, fa-regular (10 s, 2500 samples)", "", "",
                     f"{wall:.1f} s wall (target ≤ 60 s); speed-up {authors_flight / wall:.1f}×"))

    # -- accuracy against Radau ------------------------------------------------
    worst = {}
    for ab in ("regular", "reduced"):
        pa = params("fa", ab)
        ua = _box(rng, args.accuracy_samples)
        ref = reference_rollout(y0, ua, 0.02, pa)
        for steps in (integrate.DEFAULT_STEPS, integrate.SCREEN_STEPS):
            err = scaled_error(integrate.rollout(y0, ua, 0.02, pa, steps=steps), ref)
            worst[(ab, steps)] = float(np.max(err))
    for (ab, steps), e in worst.items():
        rows.append((f"max scaled error vs Radau, {ab}, {steps} steps", "", "",
                     f"{e:.2e} over {args.accuracy_samples} controls"
                     + (" (limit 1e-5)" if steps == integrate.DEFAULT_STEPS else " (screening only)")))

    # -- winner agreement with a Radau screening --------------------------------
    f = fly(p, duration=0.2, samples=500, seed=5)
    same = 0
    idx = np.linspace(0, len(f.loss) - 1, args.winner_replans).astype(int)
    for k in idx:
        y = f.states[k]
        g = goal_state(f.times[k] + 0.02)
        uk = _box(np.random.default_rng([7, int(k)]), args.winner_samples)
        ref_win = int(np.argmin(loss(reference_rollout(y, uk, 0.02, p, rtol=1e-10, atol=1e-11), g)))
        # same samples through the engine's screening + refine
        screened = integrate.rollout(y, uk, 0.02, p, steps=integrate.SCREEN_STEPS)
        ls = loss(screened, g)
        best = np.argsort(ls, kind="stable")[:8]
        acc = integrate.rollout(y, uk[best], 0.02, p)
        eng_win = int(best[np.argmin(loss(acc, g))])
        same += eng_win == ref_win
    rows.append(("same winner as a Radau screening", "", "",
                 f"{same}/{len(idx)} re-plans ({args.winner_samples} samples each)"))

    w = max(len(r[0]) for r in rows)
    print(f"{'what':<{w}}  {'rollouts/s':>12}  {'vs authors':>10}  notes")
    print("-" * (w + 40))
    for r in rows:
        print(f"{r[0]:<{w}}  {r[1]:>12}  {r[2]:>10}  {r[3]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
