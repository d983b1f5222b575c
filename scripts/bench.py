"""Flight-engine benchmark: prints one table, everything measured in this run.

Rows:
- the authors' method on the same dynamics: one scipy odeint (LSODA) call per
  sample with a numba-compiled right-hand side, run in a process pool over all
  cores as their multiprocessing did (measured on a subset);
- the engine's tiers: rollouts per second for 2500 samples at the selection's
  cheap tiers (5, 10, 20, 40, 80 fixed steps per 20 ms) and at the accurate setting;
- a peer: JAX + diffrax (Kvaerno5, an implicit 5th-order solver, vmap over the
  2500 samples) on the same generated right-hand side, at the tolerance whose
  error against Radau matches the accurate setting's, compiled before timing
  (when jax and diffrax are installed: ``pip install -e '.[jax]'``);
- one paper-scale flight (10 s, 2500 samples) of fa-regular under ``paper-2022``
  (the paper-text box; target ≤ 2.5 s and ≥ 400× the authors' method), and of the
  costliest group under ``hybrid-2022-2019`` (the paper's model with the authors-code
  box; target ≤ 8 s; the costliest is found from short flights of all eight groups),
  each with its configuration's selection tiers — skip both with --quick;
- a row per planner (``cem``, ``mppi``): its paper-scale fa-regular flight and the ratio to
  random sampling's flown just before it in the same run (target: cem ≤ 3×) — skipped
  with --quick;
- a sweep row: flights per hour at paper scale with 1 and 2 workers and on a
  Dask LocalCluster of 2 processes, extrapolated per re-plan from short flights
  of all eight groups (worker start-up left out) — skip with --quick;
- the accurate setting's worst scaled error against Radau (rtol 1e-11) for
  both abdomen sizes and both boxes, with the extreme torques included;
- the certificate: at states of real flights, the same winner as integrating
  every sample accurately, and every accurate loss inside its screened
  interval.

Usage: python scripts/bench.py [--quick] [--accuracy-samples 24] [--odeint-samples 60]
                               [--sweep-duration 2]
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
    from moth.controller.random_sampling import draw_controls

    u = draw_controls(rng, n, box, True)
    lo, hi = box.tau_abdo
    return np.vstack([u, [[box.F[1], 0.3, hi, box.tau_wing[1]], [box.F[1], 4.0, lo, box.tau_wing[0]]]])


def _jax_peer(p, ua, ref, acc_err, u, accurate_rate, odeint_rate):
    """The JAX + diffrax row: Kvaerno5, vmap over the samples, tolerance matched to the
    accurate setting's error against Radau (``ref`` at the end of 20 ms for controls ``ua``)."""
    label = "peer: JAX + diffrax, Kvaerno5, vmap over 2500 samples"
    try:
        import diffrax
        import jax
    except ImportError:
        return (label, "", "", "not installed (pip install -e '.[jax]')")
    import types

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    from moth.generated.kernels import rhs_kernel

    from moth.engine import integrate
    from moth.engine.reference import SCALE, scaled_error

    # The generated single-sample kernel, traced by JAX: its math calls go to jax.numpy.
    shim = types.SimpleNamespace(sin=jnp.sin, cos=jnp.cos, sqrt=jnp.sqrt, pi=math.pi)
    kernel = types.FunctionType(rhs_kernel.__code__, {**rhs_kernel.__globals__, "math": shim})
    c = jnp.asarray(integrate.constants(p))

    def rhs(t, y, ub):
        out = [None] * 8
        kernel(y, ub, c, out)
        return jnp.stack(out)

    term, solver, scale = diffrax.ODETerm(rhs), diffrax.Kvaerno5(), jnp.asarray(SCALE)

    @jax.jit
    def solve(ub, tol):  # the accurate setting's test: max_k |error_k| / (tol · SCALE_k) ≤ 1
        def one(ubi):
            ctrl = diffrax.PIDController(rtol=0.0, atol=tol * scale,
                                         norm=lambda x: jnp.max(jnp.abs(x)))
            sol = diffrax.diffeqsolve(term, solver, 0.0, 0.02, None, jnp.asarray(Y0), args=ubi,
                                      stepsize_controller=ctrl, saveat=diffrax.SaveAt(t1=True),
                                      max_steps=200_000)
            return sol.ys[-1]

        return jax.vmap(one)(ub)

    uba = jnp.asarray(integrate.body_controls(ua))
    chosen, chosen_err = None, None
    for tol in (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6):  # loosest first
        e = float(np.max(scaled_error(np.asarray(solve(uba, tol)), ref)))
        if e <= acc_err:
            chosen, chosen_err = tol, e
            break
    if chosen is None:
        return (label, "", "", f"no tolerance down to 1e-6 reaches the accurate setting's {acc_err:.1e}")
    ub = jnp.asarray(integrate.body_controls(u))
    solve(ub, chosen).block_until_ready()  # compile for this shape
    t = time.perf_counter()
    solve(ub, chosen).block_until_ready()
    rate = len(u) / (time.perf_counter() - t)
    note = (f"tol {chosen:g} (max norm, scaled like ours): error vs Radau {chosen_err:.1e} ≤ the "
            f"accurate setting's {acc_err:.1e}; the accurate setting is {accurate_rate / rate:.0f}× "
            "faster")
    return (label, f"{rate:,.0f}", f"{rate / odeint_rate:.1f}×", note)


def _sweep_rows(duration, box):
    """Flights per hour at paper scale (10 s, 2500 samples) for the sweep backends.

    One run of each of the eight groups, ``duration`` seconds each, minus a sweep of
    one re-plan per flight (worker start-up, compilation cache loads), extrapolated
    per re-plan to 10 s flights.
    """
    import tempfile

    from moth.configuration import configuration
    from moth.study.design import paper_design
    from moth.study.sweep import run_sweep

    rows = []
    for label, kw in (("1 worker (in process, all threads)", {"workers": 1}),
                      ("2 workers (processes, 1 thread each)", {"workers": 2}),
                      ("Dask LocalCluster, 2 processes", {"workers": 2, "dask": "local"})):
        walls = []
        for d in (0.005, duration):
            with tempfile.TemporaryDirectory() as out:
                t = time.perf_counter()
                design = paper_design(configuration("paper-2022", box=box), runs=1, duration=d)
                run_sweep(out, design, progress=False, log=lambda msg: None, **kw)
                walls.append(time.perf_counter() - t)
        per_replan = (walls[1] - walls[0]) / (8 * (round(duration / 0.005) - 1))
        per_hour = 3600 / (per_replan * 2000)
        note = (f"{per_hour:.0f} flights/hour at paper scale ({box}; extrapolated per re-plan from "
                f"{duration:g} s flights of all 8 groups, start-up {walls[0]:.1f} s left out)")
        rows.append((f"sweep, {label}", "", "", note))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="skip the paper-scale flights")
    ap.add_argument("--accuracy-samples", type=int, default=24)
    ap.add_argument("--odeint-samples", type=int, default=60)
    ap.add_argument("--probe-duration", type=float, default=0.5,
                    help="flight time [s] of the short flights that find the costliest group")
    ap.add_argument("--sweep-duration", type=float, default=2.0,
                    help="flight time [s] of the short flights of the sweep rows")
    args = ap.parse_args(argv)

    import numba as nb

    from moth.configuration import configuration
    from moth.controller.boxes import ControlBox
    from moth.controller.random_sampling import draw_controls
    from moth.controller.selection import ladder, loss_bounds, select
    from moth.controller.task import weight_vector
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

    cheap = [(f"engine, cheap tier ({s} steps, Jacobian every {min(10, s)})",
              {"steps": s, "jac_every": min(10, s)}) for s, _ in ladder()]
    rates = {}
    for label, kw in (*cheap,
                      ("engine, accurate setting (error-controlled, tol 1e-7)", {}),
                      ("engine, fixed 1000 steps (the former accurate setting)", {"steps": 1000})):
        r = rates[label] = per_second(**kw)
        rows.append((label, f"{r:,.0f}", f"{r / odeint_rate:.1f}×", f"{threads} numba threads"))
    accurate_rate = rates["engine, accurate setting (error-controlled, tol 1e-7)"]
    # The peer row's tolerance is matched on the accuracy rows' first case (fa-regular, paper-text).
    ua0 = _hard(boxes["paper-text"], args.accuracy_samples, np.random.default_rng(7))
    ref0 = reference_rollout(Y0, ua0, 0.02, p)
    acc_err0 = float(np.max(scaled_error(integrate.rollout(Y0, ua0, 0.02, p), ref0)))
    rows.append(_jax_peer(p, ua0, ref0, acc_err0, u, accurate_rate, odeint_rate))
    r = per_second(repeat=1, steps=500, method="rk4")
    rows.append(("explicit RK4 at its stability limit (40 µs)", f"{r:,.0f}", f"{r / odeint_rate:.1f}×",
                 "for comparison"))
    rows.append(("authors' method: one 10 s flight (from the row above)", "", "",
                 f"{authors_flight / 60:.1f} min on {cores} cores"))

    def flight_row(label, name, group, abdomen, target):
        config = configuration(name, treatment=group, abdomen=abdomen)
        fly(config.replace(samples=100), duration=0.01, seed=1)  # warm
        t = time.perf_counter()
        f = fly(config, duration=10.0, seed=0)
        wall = time.perf_counter() - t
        s = f.summary()
        rows.append((label, "", "", (f"{wall:.1f} s wall (target ≤ {target} s); "
                     f"{authors_flight / wall:.0f}× the authors' method; accurate per re-plan "
                     f"median {s['refined_median']:.0f}, max {s['refined_max']}")))

    def planner_rows():
        """A paper-scale fa-regular flight per planner, each against random sampling's flown
        just before it (ratios within this run; the target: cem ≤ 3×)."""
        from moth.controller.planners import PLANNERS

        base = configuration("paper-2022")
        for name in sorted(PLANNERS):
            fly(base.replace(samples=100, planner=name), duration=0.01, seed=1)  # warm
        for name in sorted(set(PLANNERS) - {"random-sampling"}):
            walls = {}
            for who in ("random-sampling", name):
                t0 = time.perf_counter()
                f = fly(base.replace(planner=who), duration=10.0, seed=0)
                walls[who] = time.perf_counter() - t0
            ratio = walls[name] / walls["random-sampling"]
            target = " (target ≤ 3×)" if name == "cem" else ""
            rows.append((f"planner {name}: paper-scale fa-regular flight (10 s, 2500 rollouts)",
                         "", "", (f"{walls[name]:.1f} s wall, {ratio:.2f}× random sampling's "
                                  f"{walls['random-sampling']:.1f} s in this run{target}; "
                                  f"rollouts per re-plan max {int(f.rollouts.max())}")))

    if not args.quick:
        flight_row("paper-scale flight, fa-regular, paper-2022 (paper-text box; 10 s, 2500)",
                   "paper-2022", "fa", "regular", 2.5)
        planner_rows()
        cost = {}
        for g in GROUPS:
            t, a = g.split("-")
            config = configuration("hybrid-2022-2019", treatment=t, abdomen=a)
            fly(config.replace(samples=100), duration=0.01, seed=1)
            t0 = time.perf_counter()
            fly(config, duration=args.probe_duration, seed=0)
            cost[g] = time.perf_counter() - t0
        worst = max(cost, key=cost.get)
        rows.append((f"hybrid-2022-2019 (authors-code box), {args.probe_duration} s probes", "",
                     "", ", ".join(f"{g} {v / args.probe_duration * 10:.0f} s"
                                   for g, v in cost.items()) + " per 10 s (est.)"))
        t, a = worst.split("-")
        flight_row(f"paper-scale flight, {worst} (costliest), hybrid-2022-2019 (authors-code box)",
                   "hybrid-2022-2019", t, a, 8)
        rows.extend(_sweep_rows(args.sweep_duration, "paper-text"))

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
    # The paper's hardest groups under both boxes, and regimes of the other configurations
    # (code-2019, the Paper II grid's extremes; moth.controller.safety.MEASURED).
    from moth.controller.random_sampling import RandomSampling
    from moth.controller.safety import MEASURED, stiffness_class
    from moth.controller.selection import tiers_for
    from moth.controller.task import weighted_loss

    cases = [(f"{g} {box}", configuration("paper-2022", treatment=g.split("-")[0],
                                          abdomen=g.split("-")[1], box=box))
             for box in ("paper-text", "authors-code")
             for g in ("fs-reduced", "us-regular", "ua-reduced")]
    for label in ("code-2019 fa-regular", "code-2019 us-reduced",
                  "code-2020 track m10 k1 s1 e0", "code-2020 track m1 k0.1 s1 e0",
                  "code-2020 track m1 k1 s0.5 e0", "code-2020 track m1 k1 s2 e0.4",
                  "code-2020 track m1 k1 s1 e0.4", "code-2020 hover m0.1 k0.1 s1 e0"):
        name, fields = MEASURED[label]
        cases.append((label, configuration(name).with_fields(fields)))
    same = total = inside = checked = 0
    classes = set()
    for label, config in cases:
        model, s = config.model, config.controller
        w = weight_vector(s.weight_dict)
        tiers = tiers_for(s, model)
        classes.add(stiffness_class(model).name)
        f = fly(config.replace(samples=500), duration=0.1, seed=11)
        goals = config.goal.state(config.goal.times(len(f.loss) + 1, s.horizon, s.interval))
        for j, k in enumerate((5, 15)):
            uk = RandomSampling(config, seed=99 + j).candidates(k)
            exact = integrate.rollout(f.states[k], uk, s.horizon, model)
            la = weighted_loss(exact, goals[k], w)
            sel = select(f.states[k], uk, goals[k], model, s.horizon, s.execute, w,
                         tiers=tiers, tol=s.tol)
            same += sel.index == int(np.argmin(la))
            total += 1
            for steps, sf in tiers:
                rr = integrate.rollout(f.states[k], uk, s.horizon, model, steps=steps,
                                       jac_every=min(10, steps), full=True)
                lo, hi = loss_bounds(rr.end, rr.err, goals[k], w, sf)
                fin = np.isfinite(la) & rr.ok
                inside += int(np.sum((lo[fin] <= la[fin] * (1 + 1e-12))
                                     & (la[fin] <= hi[fin] * (1 + 1e-12))))
                checked += int(fin.sum())
    rows.append(("certified winner = winner of all 2500 accurate", "", "",
                 (f"{same}/{total} re-plans in {len(cases)} regimes (paper-2022 fs-reduced, "
                 "us-regular, ua-reduced × both boxes; code-2019; the Paper II grid's extremes; "
                 f"stiffness classes {', '.join(sorted(classes))})")))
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
