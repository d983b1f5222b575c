"""Lane-blocked ROS34PW2 (and RK4) rollouts: the compiled core of :mod:`moth.integrate`.

Samples are processed in blocks of :data:`LANES`, stored structure-of-arrays
(``y[k, lane]``), so every loop over a block's lanes is straight-line
arithmetic that LLVM vectorises (AVX2/AVX-512). The dynamics come only from
the generated lane kernels (``moth.generated.lanes``); sin and cos come from
:func:`moth.sincos.trig_lanes`. Blocks run in parallel (numba ``prange``).

Every lane is computed on its own, with the same instructions whatever its
neighbours, so a sample's result does not depend on the batch it is in or on
the thread count (tested bit for bit).

Method
------
ROS34PW2 (Rang & Angermann 2005): 4 stages, order 3, L-stable, stiffly
accurate, a W-method (order 3 with any Jacobian approximation), with an
embedded order-2 solution (weights b̂). In the transformed form of Hairer &
Wanner (IV.7.25) stage s solves (I − hγ J) U_s = hγ (g(y + Σ a_sj U_j) +
Σ (c_sj / h) U_j) and y₁ = y + Σ m_j U_j, ŷ₁ = y + Σ m̂_j U_j. With
∂g/∂y = [[0, I], [J_q, J_v]] only S = I − hγ J_v − (hγ)² J_q (4 × 4) is
factorised, here by LU without pivoting (S = I + O(hγ) with a dominant
diagonal from the joint damper; a lane whose pivot falls below
:data:`PIVOT_FLOOR` of its row is flagged, see :func:`_factor`).

Error estimate
--------------
Each step's embedded difference y₁ − ŷ₁, filtered as d = (I − hγJ)⁻¹ (y₁ − ŷ₁)
(Shampine's filter, which removes the stiff joint transient that only ŷ₁
keeps), estimates the local error of the order-2 solution, an overestimate of
the order-3 one. Along a rollout the
estimates are accumulated with the kinematic coupling q̇ = v:
E_v ← E_v + |d_v|, E_q ← E_q + |d_q| + h E_v. :mod:`moth.control` multiplies E
by a safety factor to bound the screened loss.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from moth.generated.lanes import acc_jacobian_lanes, acc_lanes
from moth.jit import compiled
from moth.sincos import trig_lanes

__all__ = ["LANES", "PIVOT_FLOOR", "ROS34PW2", "SCALE", "adaptive_batch", "fixed_batch", "rk4_batch"]

#: Samples per block (one column of the structure-of-arrays work arrays each).
LANES = 64
#: A pivot smaller than this fraction of its row's largest entry marks the lane as failed.
PIVOT_FLOOR = 1e-10
#: Per-component scale of states: 1 cm, 1 rad, 100 cm/s, 100 rad/s (error norms).
SCALE = np.array([1.0, 1.0, 1.0, 1.0, 100.0, 100.0, 100.0, 100.0])

_acc = compiled(acc_lanes)
_acc_jac = compiled(acc_jacobian_lanes)


def _ros34pw2():
    """γ, a, C, m, m − m̂ of ROS34PW2 in the transformed form (Hairer & Wanner IV.7.25).

    Source table (Rang & Angermann 2005): γ, α_ij, γ_ij, b and the embedded
    b̂. a = α Γ⁻¹, C = diag(1/γ) − Γ⁻¹, m = bᵀ Γ⁻¹, m̂ = b̂ᵀ Γ⁻¹.
    """
    gam = 4.3586652150845900e-1
    alpha = np.array([
        [0.0, 0.0, 0.0, 0.0],
        [8.7173304301691801e-1, 0.0, 0.0, 0.0],
        [8.4457060015369423e-1, -1.1299064236484185e-1, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ])
    gamma_ij = np.array([
        [0.0, 0.0, 0.0, 0.0],
        [-8.7173304301691801e-1, 0.0, 0.0, 0.0],
        [-9.0338057013044082e-1, 5.4180672388095326e-2, 0.0, 0.0],
        [2.4212380706095346e-1, -1.2232505839045147, 5.4526025533510214e-1, 0.0],
    ])
    b = np.array([2.4212380706095346e-1, -1.2232505839045147, 1.5452602553351020,
                  4.3586652150845900e-1])
    bhat = np.array([3.7810903145819369e-1, -9.6042292212423178e-2, 5.0e-1,
                     2.1793326075422950e-1])
    G = gamma_ij + gam * np.eye(4)
    Gi = np.linalg.inv(G)
    a = alpha @ Gi
    C = np.diag(np.full(4, 1.0 / gam)) - Gi
    m = b @ Gi
    e = (b - bhat) @ Gi
    return (gam, np.ascontiguousarray(a), np.ascontiguousarray(C), np.ascontiguousarray(m),
            np.ascontiguousarray(e))


#: (γ, a, C, m, m − m̂) of ROS34PW2, transformed form.
ROS34PW2 = _ros34pw2()


@compiled
def _factor(jac, hg, S, hJq, dinv, n):
    """S = I − hγ J_v − (hγ)² J_q, LU in place without pivoting; hJq = hγ J_q.

    ``hg`` is per lane (L,). dinv[k] = 1 / pivot k. Returns the number of lanes
    whose smallest pivot ratio |u_kk| / max_j |S_kj| fell below PIVOT_FLOOR; their
    dinv is set to NaN so they are caught as non-finite.
    """
    for i in range(4):
        for j in range(4):
            for lane in range(n):
                h = hg[lane]
                q = h * jac[i, j, lane]
                hJq[i, j, lane] = q
                S[i, j, lane] = -h * jac[i, 4 + j, lane] - h * q + (1.0 if i == j else 0.0)
    bad = 0
    for k in range(4):
        for lane in range(n):
            rowmax = max(max(abs(S[k, 0, lane]), abs(S[k, 1, lane])),
                         max(abs(S[k, 2, lane]), abs(S[k, 3, lane])))
            piv = S[k, k, lane]
            ok = abs(piv) > PIVOT_FLOOR * rowmax
            dinv[k, lane] = 1.0 / piv if ok else math.nan
            bad += 0 if ok else 1
        for i in range(k + 1, 4):
            for lane in range(n):
                S[i, k, lane] *= dinv[k, lane]
            for j in range(k + 1, 4):
                for lane in range(n):
                    S[i, j, lane] -= S[i, k, lane] * S[k, j, lane]
    return bad


@compiled
def _solve(S, dinv, r, n):
    """Solve (LU) x = r in place for every lane (after _factor); r (4, L)."""
    for i in range(1, 4):
        for j in range(i):
            for lane in range(n):
                r[i, lane] -= S[i, j, lane] * r[j, lane]
    for i in range(3, -1, -1):
        for j in range(i + 1, 4):
            for lane in range(n):
                r[i, lane] -= S[i, j, lane] * r[j, lane]
        for lane in range(n):
            r[i, lane] *= dinv[i, lane]


@compiled
def _ros_step(y, ub, c, hg, gam, a, C, m, e, refresh, S, hJq, dinv, jac, U, ytmp, trig, acc,
              rq, rv, y1, d, n):
    """One ROS34PW2 step for n lanes with per-lane hγ (hg, (L,)): y1 = y + Σ m_j U_j, d = y1 − ŷ1.

    With ``refresh`` the Jacobian is evaluated at y (fused with stage 1's
    accelerations) and S refactorised; otherwise the previous factorisation is
    reused (W-method). Returns the count of lanes flagged by _factor.
    """
    bad = 0
    for s in range(4):
        for k in range(8):
            for lane in range(n):
                ytmp[k, lane] = y[k, lane]
            for j in range(s):
                asj = a[s, j]
                for lane in range(n):
                    ytmp[k, lane] += asj * U[j, k, lane]
        trig_lanes(ytmp, trig, n)
        if s == 0 and refresh:
            _acc_jac(ytmp, trig, ub, c, acc, jac, n)
            bad = _factor(jac, hg, S, hJq, dinv, n)
        else:
            _acc(ytmp, trig, ub, c, acc, n)
        # r = hγ g(ytmp) + γ Σ c_sj U_j   (hγ · c_sj / h = γ c_sj)
        for i in range(4):
            for lane in range(n):
                rq[i, lane] = hg[lane] * ytmp[4 + i, lane]
                rv[i, lane] = hg[lane] * acc[i, lane]
            for j in range(s):
                gc = gam * C[s, j]
                for lane in range(n):
                    rq[i, lane] += gc * U[j, i, lane]
                    rv[i, lane] += gc * U[j, 4 + i, lane]
        for i in range(4):
            for j in range(4):
                for lane in range(n):
                    rv[i, lane] += hJq[i, j, lane] * rq[j, lane]
        _solve(S, dinv, rv, n)
        for i in range(4):
            for lane in range(n):
                U[s, i, lane] = rq[i, lane] + hg[lane] * rv[i, lane]
                U[s, 4 + i, lane] = rv[i, lane]
    for k in range(8):
        for lane in range(n):
            y1[k, lane] = y[k, lane] + m[0] * U[0, k, lane] + m[1] * U[1, k, lane] \
                + m[2] * U[2, k, lane] + m[3] * U[3, k, lane]
    # Filtered error estimate d = (I − hγ J)⁻¹ (y1 − ŷ1) (Shampine): the plain
    # difference keeps the stiff joint transient that the L-stable y1 damps and
    # the embedded ŷ1 does not, so it would not shrink with h.
    for i in range(4):
        for lane in range(n):
            rq[i, lane] = e[0] * U[0, i, lane] + e[1] * U[1, i, lane] \
                + e[2] * U[2, i, lane] + e[3] * U[3, i, lane]
            rv[i, lane] = e[0] * U[0, 4 + i, lane] + e[1] * U[1, 4 + i, lane] \
                + e[2] * U[2, 4 + i, lane] + e[3] * U[3, 4 + i, lane]
    for i in range(4):
        for j in range(4):
            for lane in range(n):
                rv[i, lane] += hJq[i, j, lane] * rq[j, lane]
    _solve(S, dinv, rv, n)
    for i in range(4):
        for lane in range(n):
            d[i, lane] = rq[i, lane] + hg[lane] * rv[i, lane]
            d[4 + i, lane] = rv[i, lane]
    return bad


@compiled
def _finite_lanes(y, bad, n):
    """bad[l] = 1 where any component of y[:, l] is not finite."""
    for lane in range(n):
        v = y[0, lane] + y[1, lane] + y[2, lane] + y[3, lane] + y[4, lane] + y[5, lane] \
            + y[6, lane] + y[7, lane]
        if not (v - v == 0.0):
            bad[lane] = 1


@compiled
def _load(y0, ub_in, lo, n, y, ub):
    for lane in range(n):
        for k in range(8):
            y[k, lane] = y0[lo + lane, k]
        for k in range(4):
            ub[k, lane] = ub_in[lo + lane, k]


@compiled
def _store(y, lo, n, out, slot):
    for lane in range(n):
        for k in range(8):
            out[lo + lane, slot, k] = y[k, lane]


@compiled(parallel=True)
def fixed_batch(y0, ub_in, c, h, nsteps, record, out, ok, err, jac_every, with_err, gam, a, C, m,
                e):
    """Fixed-step ROS34PW2 for N samples (rows of y0 (N, 8) and ub_in (N, 4)).

    States at the step indices ``record`` (sorted) go to out (N, len(record), 8);
    ok[i] is False where sample i became non-finite; with ``with_err`` the
    accumulated error estimate E goes to err (N, 8).
    """
    N = y0.shape[0]
    nblocks = (N + LANES - 1) // LANES
    nrec = record.shape[0]
    for b in prange(nblocks):
        lo = b * LANES
        n = min(LANES, N - lo)
        y = np.empty((8, LANES))
        ub = np.empty((4, LANES))
        S = np.empty((4, 4, LANES))
        hJq = np.empty((4, 4, LANES))
        dinv = np.empty((4, LANES))
        jac = np.empty((4, 8, LANES))
        U = np.empty((4, 8, LANES))
        ytmp = np.empty((8, LANES))
        trig = np.empty((4, LANES))
        acc = np.empty((4, LANES))
        rq = np.empty((4, LANES))
        rv = np.empty((4, LANES))
        y1 = np.empty((8, LANES))
        d = np.empty((8, LANES))
        E = np.zeros((8, LANES))
        hg = np.full(LANES, h * gam)
        bad = np.zeros(LANES, dtype=np.int64)
        _load(y0, ub_in, lo, n, y, ub)
        ri = 0
        while ri < nrec and record[ri] == 0:
            _store(y, lo, n, out, ri)
            ri += 1
        for step in range(1, nsteps + 1):
            _ros_step(y, ub, c, hg, gam, a, C, m, e, (step - 1) % jac_every == 0, S, hJq, dinv,
                      jac, U, ytmp, trig, acc, rq, rv, y1, d, n)
            for k in range(8):
                for lane in range(n):
                    y[k, lane] = y1[k, lane]
            if with_err:
                for i in range(4):
                    for lane in range(n):
                        E[4 + i, lane] += abs(d[4 + i, lane])
                        E[i, lane] += abs(d[i, lane]) + h * E[4 + i, lane]
            _finite_lanes(y, bad, n)
            while ri < nrec and record[ri] == step:
                _store(y, lo, n, out, ri)
                ri += 1
        for lane in range(n):
            ok[lo + lane] = bad[lane] == 0
            for k in range(8):
                err[lo + lane, k] = E[k, lane] if bad[lane] == 0 else math.inf


@compiled(parallel=True)
def adaptive_batch(y0, ub_in, c, t_rec, tol, h0, max_steps, out, ok, err, nsteps, gam, a, C, m,
                   e):
    """Error-controlled ROS34PW2 for N samples, each with its own step size.

    A step is accepted when max_k |d_k| / (tol · SCALE_k) ≤ 1 (d the embedded
    difference); the next step is h · clamp(0.9 · err^(−1/3), 0.2, 5). Steps are
    shortened to land exactly on the times ``t_rec`` (sorted, last = the end),
    where states go to out (N, len(t_rec), 8). The Jacobian is evaluated at the
    start of every step. A sample that needs more than ``max_steps`` steps, or
    whose step falls below 1e-12 of the horizon, is marked not ok. nsteps[i]
    counts sample i's accepted steps; err (N, 8) gets the accumulated estimate.
    """
    N = y0.shape[0]
    nblocks = (N + LANES - 1) // LANES
    nrec = t_rec.shape[0]
    T = t_rec[nrec - 1]
    hmin = 1e-12 * T
    for b in prange(nblocks):
        lo = b * LANES
        n = min(LANES, N - lo)
        y = np.empty((8, LANES))
        ub = np.empty((4, LANES))
        S = np.empty((4, 4, LANES))
        hJq = np.empty((4, 4, LANES))
        dinv = np.empty((4, LANES))
        jac = np.empty((4, 8, LANES))
        U = np.empty((4, 8, LANES))
        ytmp = np.empty((8, LANES))
        trig = np.empty((4, LANES))
        acc = np.empty((4, LANES))
        rq = np.empty((4, LANES))
        rv = np.empty((4, LANES))
        y1 = np.empty((8, LANES))
        d = np.empty((8, LANES))
        E = np.zeros((8, LANES))
        t = np.zeros(LANES)
        hnext = np.full(LANES, h0)
        hstep = np.empty(LANES)
        hg = np.empty(LANES)
        enorm = np.empty(LANES)
        ri = np.zeros(LANES, dtype=np.int64)
        done = np.zeros(LANES, dtype=np.int64)
        bad = np.zeros(LANES, dtype=np.int64)
        count = np.zeros(LANES, dtype=np.int64)
        _load(y0, ub_in, lo, n, y, ub)
        for lane in range(n):
            while ri[lane] < nrec and t_rec[ri[lane]] <= 0.0:
                for k in range(8):
                    out[lo + lane, ri[lane], k] = y[k, lane]
                ri[lane] += 1
            if ri[lane] == nrec:
                done[lane] = 1
        remaining = 0
        for lane in range(n):
            remaining += 1 - done[lane]
        while remaining > 0:
            for lane in range(n):
                target = t_rec[min(ri[lane], nrec - 1)]
                hl = min(hnext[lane], target - t[lane])
                hstep[lane] = hl if done[lane] == 0 else hnext[lane]
                hg[lane] = hstep[lane] * gam
            _ros_step(y, ub, c, hg, gam, a, C, m, e, True, S, hJq, dinv, jac, U, ytmp, trig, acc,
                      rq, rv, y1, d, n)
            for lane in range(n):
                en = 0.0
                for k in range(8):
                    en = max(en, abs(d[k, lane]) / (tol * SCALE[k]))
                enorm[lane] = en
            remaining = 0
            for lane in range(n):
                if done[lane] == 1:
                    continue
                en = enorm[lane]
                hl = hstep[lane]
                if en <= 1.0:  # accept (NaN is never accepted)
                    for k in range(8):
                        y[k, lane] = y1[k, lane]
                    for i in range(4):
                        E[4 + i, lane] += abs(d[4 + i, lane])
                        E[i, lane] += abs(d[i, lane]) + hl * E[4 + i, lane]
                    t[lane] += hl
                    count[lane] += 1
                    target = t_rec[ri[lane]]
                    if t[lane] >= target * (1.0 - 1e-13):
                        t[lane] = target
                        for k in range(8):
                            out[lo + lane, ri[lane], k] = y[k, lane]
                        ri[lane] += 1
                        if ri[lane] == nrec:
                            done[lane] = 1
                    fac = 5.0 if en < 1e-12 else min(5.0, max(0.2, 0.9 * en ** (-1.0 / 3.0)))
                    if hl >= hnext[lane]:  # not a step shortened to land on a record time
                        hnext[lane] = hl * fac
                else:
                    fac = 0.2 if en != en else max(0.2, min(0.9, 0.9 * en ** (-1.0 / 3.0)))
                    hnext[lane] = hl * fac
                if done[lane] == 0 and (count[lane] >= max_steps or hnext[lane] < hmin):
                    bad[lane] = 1
                    done[lane] = 1
                    for j in range(ri[lane], nrec):
                        for k in range(8):
                            out[lo + lane, j, k] = math.nan
                remaining += 1 - done[lane]
        for lane in range(n):
            ok[lo + lane] = bad[lane] == 0
            nsteps[lo + lane] = count[lane]
            for k in range(8):
                err[lo + lane, k] = E[k, lane] if bad[lane] == 0 else math.inf


@compiled
def _rk4_stage(y, k_prev, w, ytmp, n):
    for i in range(8):
        for lane in range(n):
            ytmp[i, lane] = y[i, lane] + w * k_prev[i, lane]


@compiled
def _deriv(ytmp, trig, ub, c, acc, kk, n):
    trig_lanes(ytmp, trig, n)
    _acc(ytmp, trig, ub, c, acc, n)
    for i in range(4):
        for lane in range(n):
            kk[i, lane] = ytmp[4 + i, lane]
            kk[4 + i, lane] = acc[i, lane]


@compiled(parallel=True)
def rk4_batch(y0, ub_in, c, h, nsteps, record, out, ok):
    """Classical RK4 with lanes (stable only for h below about 2.8/|λ_fast|; for the benchmark)."""
    N = y0.shape[0]
    nblocks = (N + LANES - 1) // LANES
    nrec = record.shape[0]
    for b in prange(nblocks):
        lo = b * LANES
        n = min(LANES, N - lo)
        y = np.empty((8, LANES))
        ub = np.empty((4, LANES))
        trig = np.empty((4, LANES))
        acc = np.empty((4, LANES))
        ytmp = np.empty((8, LANES))
        k1 = np.empty((8, LANES))
        k2 = np.empty((8, LANES))
        k3 = np.empty((8, LANES))
        k4 = np.empty((8, LANES))
        bad = np.zeros(LANES, dtype=np.int64)
        _load(y0, ub_in, lo, n, y, ub)
        ri = 0
        while ri < nrec and record[ri] == 0:
            _store(y, lo, n, out, ri)
            ri += 1
        for step in range(1, nsteps + 1):
            _deriv(y, trig, ub, c, acc, k1, n)
            _rk4_stage(y, k1, 0.5 * h, ytmp, n)
            _deriv(ytmp, trig, ub, c, acc, k2, n)
            _rk4_stage(y, k2, 0.5 * h, ytmp, n)
            _deriv(ytmp, trig, ub, c, acc, k3, n)
            _rk4_stage(y, k3, h, ytmp, n)
            _deriv(ytmp, trig, ub, c, acc, k4, n)
            for i in range(8):
                for lane in range(n):
                    y[i, lane] += h / 6.0 * (k1[i, lane] + 2.0 * k2[i, lane] + 2.0 * k3[i, lane]
                                             + k4[i, lane])
            _finite_lanes(y, bad, n)
            while ri < nrec and record[ri] == step:
                _store(y, lo, n, out, ri)
                ri += 1
        for lane in range(n):
            ok[lo + lane] = bad[lane] == 0
