"""Flight-engine benchmark: prints one table, everything measured in this run.

Rows:
- the authors' method on the same dynamics: one scipy odeint (LSODA) call per
  sample with a numba-compiled right-hand side, run in a process pool over all
  cores as their multiprocessing did (measured on a subset);
- the engine's tiers: rollouts per second for 2500 samples at the selection's
  cheap tiers (10, 20, 40, 80 fixed steps per 20 ms) and at the accurate setting;
- one paper-scale flight (10 s, 2500 samples) of fa-regular under the
  paper-text box (target ≤ 10 s and ≥ 120× the authors' method), and of the
  costliest group under the authors-code box (target ≤ 20 s; the costliest is
  found from short flights of all eight groups) — skip both with --quick;
- the accurate setting's worst scaled error against Radau (rtol 1e-11) for
  both abdomen sizes and both boxes, with the extreme torques included;
- the certificate: at states of real flights, the same winner as integrating
  every sample accurately, and every accurate loss inside its screened
  interval.

Usage: python scripts/bench.py [--quick] [--accuracy-samples 24] [--odeint-samples 60]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

Y0 = np.array([0.0, 0.0, math.pi / 2, 3 * math.pi / 2, 0, 0, 0, 0])


def _odeint_chunk(args):
    """One worker of the authors' method: odeint per sample over [0, 5, 20] ms."""
    group, abdomen, ub = args
    from scipy.integrate import odeint

    from moth.engine import integrate
    from moth.model import params

    c = integrate.constants(params(group, abdomen))
    d = np.empty(8)

    def f(y, t, ui):
        integrate._rhs(y, ui, c, d)
        return d.copy()

    t = time.perf_counter()
    for ui in ub:
        odeint(f, Y0, [0.0, 0.005, 0.02], args=(ui,))
    return time.perf_counter() - t


def _warm(_):
    from moth.engine import integrate  # noqa: F401  (compiles / loads the rhs once per worker)
    return _odeint_chunk(("fa", "regular", np.zeros((1, 4))))


def _hard(box, n, rng):
    from moth.controller.planner import draw_controls

    u = draw_controls(rng, n, box, True)
    lo, hi = box.tau_abdo
    return np.vstack([u, [[box.F[1], 0.3, hi, box.tau_wing[1]], [box.F[1], 4.0, lo, box.tau_wing[0]]]])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="skip the paper-scale flights")
    ap.add_argument("--accuracy-samples", type=int, default=24)
    ap.add_argument("--odeint-samples", type=int, default=60)
    ap.add_argument("--probe-duration", type=float, default=0.5,
                    help="flight time [s] of the short flights that find the costliest group")
    args = ap.parse_args(argv)

    import numba as nb

    from moth.configuration import configuration
    from moth.controller.boxes import ControlBox
    from moth.controller.goal import goal_state
    from moth.controller.planner import draw_controls, loss, weight_vector
    from moth.controller.selection import ladder, loss_bounds, select
    from moth.controller.tracker import fly
    from moth.engine import integrate
    from moth.engine.reference import reference_rollout, scaled_error
    from moth.model import GROUPS, params

    boxes = {"paper-text": ControlBox(), "authors-code": ControlBox(tau_abdo=(-1e6, 1e6))}
    cores = os.cpu_count() or 1
    threads = nb.get_num_threads()
    rows = []
    rng = np.random.default_rng(2026)
    p = params("fa", "regular")
    u = draw_controls(rng, 2500, boxes["paper-text"], True)
    integrate.rollout(Y0, u[:4], 0.02, p, steps=4)  # compile
    integrate.rollout(Y0, u[:4], 0.02, p)

    # -- the authors' method: odeint per sample, compiled rhs, a pool over all cores -------
    ub = integrate.body_controls(u[: args.odeint_samples])
    chunks = np.array_split(ub, cores)
    with ProcessPoolExecutor(cores) as pool:
        list(pool.map(_warm, range(cores)))
        t = time.perf_counter()
        per_worker = list(pool.map(_odeint_chunk, [("fa", "regular", ch) for ch in chunks]))
        wall = time.perf_counter() - t
    odeint_rate = len(ub) / wall
    rows.append(("authors' method: odeint (LSODA) per sample, numba rhs", f"{odeint_rate:,.0f}",
                 "1.0×", f"{cores} processes; {1e3 * sum(per_worker) / len(ub):.2f} ms/rollout/core"))
    authors_flight = 2000 * 2500 / odeint_rate

    def per_second(repeat=3, **kw):
        best = math.inf
        for _ in range(repeat):
            t = time.perf_counter()
            integrate.rollout(Y0, u, 0.02, p, **kw)
            best = min(best, time.perf_counter() - t)
        return 2500 / best

    cheap = [(f"engine, cheap tier ({s} steps, Jacobian every 10, safety {f:g})",
              {"steps": s, "jac_every": 10}) for s, f in ladder()]
    for label, kw in (*cheap,
                      ("engine, accurate setting (error-controlled, tol 1e-7)", {}),
                      ("engine, fixed 1000 steps (the former accurate setting)", {"steps": 1000})):
        r = per_second(**kw)
        rows.append((label, f"{r:,.0f}", f"{r / odeint_rate:.1f}×", f"{threads} numba threads"))
    r = per_second(repeat=1, steps=500, method="rk4")
    rows.append(("explicit RK4 at its stability limit (40 µs)", f"{r:,.0f}", f"{r / odeint_rate:.1f}×",
                 "for comparison"))
    rows.append(("authors' method: one 10 s flight (from the row above)", "", "",
                 f"{authors_flight / 60:.1f} min on {cores} cores"))

    def flight_row(label, group, abdomen, box, target):
        pg = params(group, abdomen)
        fly(configuration(params=pg, box=box, samples=100), duration=0.01, seed=1)  # warm
        t = time.perf_counter()
        f = fly(configuration(params=pg, box=box, samples=2500), duration=10.0, seed=0)
        wall = time.perf_counter() - t
        s = f.summary()
        rows.append((label, "", "", (f"{wall:.1f} s wall (target ≤ {target} s); "
                     f"{authors_flight / wall:.0f}× the authors' method; accurate per re-plan "
                     f"median {s['refined_median']:.0f}, max {s['refined_max']}")))

    if not args.quick:
        flight_row("paper-scale flight, fa-regular, paper-text (10 s, 2500)", "fa", "regular",
                   boxes["paper-text"], 10)
        cost = {}
        for g in GROUPS:
            t, a = g.split("-")
            pg = params(t, a)
            fly(configuration(params=pg, box=boxes["authors-code"], samples=100), duration=0.01, seed=1)
            t0 = time.perf_counter()
            fly(configuration(params=pg, box=boxes["authors-code"], samples=2500), duration=args.probe_duration, seed=0)
            cost[g] = time.perf_counter() - t0
        worst = max(cost, key=cost.get)
        rows.append((f"authors-code, {args.probe_duration} s probe flights", "", "",
                     ", ".join(f"{g} {v / args.probe_duration * 10:.0f} s" for g, v in cost.items())
                     + " per 10 s (est.)"))
        t, a = worst.split("-")
        flight_row(f"paper-scale flight, {worst} (costliest), authors-code", t, a,
                   boxes["authors-code"], 20)

    # -- accuracy of the accurate setting against Radau ----------------------------------
    for ab in ("regular", "reduced"):
        for name, box in boxes.items():
            pa = params("fa", ab)
            ua = _hard(box, args.accuracy_samples, rng)
            ref = reference_rollout(Y0, ua, 0.02, pa, t_eval=[0.005, 0.02])
            r = integrate.rollout(Y0, ua, 0.02, pa, fractions=(0.25,), full=True)
            err = np.maximum(scaled_error(r.end, ref[:, 1]), scaled_error(r.at[0.25], ref[:, 0]))
            rows.append((f"accurate setting vs Radau, {ab}, {name}", "", "",
                         (f"max {np.max(err):.1e} (limit 1e-5) over {len(ua)} controls, "
                          f"max |φ̇| {np.max(np.abs(ref[:, 1, 7])):.0f} rad/s, "
                          f"steps median {np.median(r.steps):.0f}, max {r.steps.max()}")))

    # -- the certificate at states of real flights ---------------------------------------
    w = weight_vector()
    same = total = inside = checked = 0
    for name, box in boxes.items():
        for g in ("fs-reduced", "us-regular", "ua-reduced"):
            t, a = g.split("-")
            pg = params(t, a)
            f = fly(configuration(params=pg, box=box, samples=500), duration=0.1, seed=11)
            for k in (5, 15):
                uk = draw_controls(np.random.default_rng([99, k]), 2500, box, pg.wing_torque)
                gk = goal_state(np.array([f.times[k] + 0.02]))[0]
                exact = integrate.rollout(f.states[k], uk, 0.02, pg)
                la = loss(exact, gk)
                sel = select(f.states[k], uk, gk, pg, 0.02, 0.25, w)
                same += sel.index == int(np.argmin(la))
                total += 1
                for steps, sf in ladder():
                    rr = integrate.rollout(f.states[k], uk, 0.02, pg, steps=steps, jac_every=10,
                                           full=True)
                    lo, hi = loss_bounds(rr.end, rr.err, gk, w, sf)
                    fin = np.isfinite(la)
                    inside += int(np.sum((lo[fin] <= la[fin] * (1 + 1e-12))
                                         & (la[fin] <= hi[fin] * (1 + 1e-12))))
                    checked += int(fin.sum())
    rows.append(("certified winner = winner of all 2500 accurate", "", "",
                 f"{same}/{total} re-plans (fs-reduced, us-regular, ua-reduced × both boxes)"))
    rows.append(("accurate loss inside its interval at every cheap tier", "", "",
                 f"{inside}/{checked} samples × tiers"))

    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'rollouts/s':>12}  {'vs authors':>10}  notes")
    print("-" * (width + 40))
    for r in rows:
        print(f"{r[0]:<{width}}  {r[1]:>12}  {r[2]:>10}  {r[3]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
