"""The compiled loop of the certified selection (:func:`moth.controller.selection.select`).

One call runs a whole re-plan's branch and bound: every tier's integration, the loss
intervals, the choice of the next batch and the winner, with no Python between the
tiers. :mod:`moth.controller.selection` states the argument; this module only
carries it out, in the same arithmetic as the Python loop it replaced: the same
winner, end state and loss, bit for bit (checked by ``tests/test_selection.py`` and
``tests/test_refly.py``), and the same tier counts but for one exact shortcut:

**A lone candidate goes straight to the accurate tier.** When no sample has been
integrated accurately yet and exactly one sample's lower bound is at or below the
smallest upper bound, that sample holds the smallest upper bound itself, every other
sample's lower bound lies above it, and intersecting its interval further can only
lower that bound. So the other samples can never become candidates again before it
is integrated accurately, and it is integrated accurately whatever the cheap tiers
between would say: they are skipped. The winner, its states and its loss are those
of the full ladder; only the counts of the skipped tiers change
(``Selection.tiers``; the accurate count ``Selection.refined`` is unchanged).

**A mid tier after one that kept most of its batch is skipped.** When the tier just
before tier k (a mid tier, neither the first nor the last before the far tiers) was
integrated and at least ``skip_keep`` of its batch are candidates for tier k, those
candidates go on to tier k + 1 without tier k; never two tiers in a row. In stiff regimes
the first tiers keep nearly every sample, and a tier that keeps more than half costs
more than the next tier saves by it (``skip_keep`` is set well above half, since the
tier before overstates the survival where it falls steeply).

**The far tiers take far-turning samples, or large batches.** The tiers from index
``always`` on (past ``mid_steps``) integrate the candidates whose fastest turn rate at
their last cheap tier, times the horizon, exceeds ``far_turn``, or every candidate when
more than ``far_batch`` reach the tier; the other candidates there go to the accurate
tier, and so does every candidate that its last tier could not integrate (not finite
there): the safety factors were never measured on such a sample, and under an extreme box
(τ ±1e8) a far tier's interval missed one, the all-accurate winner
(``tests/test_control.py``). Skipping a tier is exact for the same reason the ladder is:
the winner is the lowest accurate loss, and the loop stops only when every sample not
integrated accurately has a lower bound above it; a cheap tier can only narrow a sample's
interval, so skipping one changes how many samples are integrated accurately, never the
winner or its bits. The same holds for a skipped mid tier.
"""

from __future__ import annotations

import math

import numpy as np

from moth.engine.jit import compiled
from moth.engine.rosenbrock import adaptive_run, fixed_run, lanes_per_block

__all__ = ["branch_and_bound", "cost_order"]


@compiled
def _scatter_bounds(end, err, goal, w, safety, batch, lo, hi, spin):
    """The loss bounds of rows i of (end, err) (:func:`~moth.controller.selection.loss_bounds`),
    intersected with the interval [lo, hi] at batch[i] from the earlier tiers (each bounds the
    accurate loss), and the fastest turn rate max(|θ̇|, |φ̇|) into spin (inf where not finite)."""
    for i in range(batch.shape[0]):
        low = 0.0
        high = 0.0
        for k in range(8):
            if w[k] > 0.0:
                dev = abs(end[i, k] - goal[k])
                delta = safety[k] * err[i, k]
                below = max(dev - delta, 0.0)  # NaN stays NaN: the row gets [0, inf)
                low += w[k] * (below * below)
                high += w[k] * ((dev + delta) * (dev + delta))
        j = batch[i]
        if not (math.isfinite(low) and math.isfinite(high)):
            low, high = 0.0, math.inf  # this tier bounds nothing
        lo[j] = max(lo[j], low)
        hi[j] = min(hi[j], high)
        turn = max(abs(end[i, 6]), abs(end[i, 7]))
        spin[j] = turn if math.isfinite(turn) else math.inf


@compiled
def _accurate_losses(end, ok, goal, w, batch, lo, hi):
    """:func:`~moth.controller.task.weighted_loss` of the rows of ``end`` (inf where not ok
    or not finite) into lo and hi at ``batch``: the same arithmetic in the same order."""
    for i in range(batch.shape[0]):
        total = 0.0
        for k in range(8):
            if w[k] > 0.0:
                dev = end[i, k] - goal[k]
                total = total + w[k] * (dev * dev)
        if not (ok[i] and math.isfinite(total)):
            total = math.inf
        lo[batch[i]] = total
        hi[batch[i]] = total


@compiled
def cost_order(batch, cost, threads):
    """Order a batch for the error-controlled tier: each block gets a share of the costly
    samples (blocks balanced over the threads), costliest first within the block (the
    block's work shrinks as its last samples finish). No result depends on the order."""
    order = batch[np.argsort(-cost, kind="mergesort")]  # stable: ties keep their order
    size = order.shape[0]
    block = lanes_per_block(size, threads, True)  # as adaptive_run splits the batch
    nblocks = (size + block - 1) // block
    out = np.empty_like(order)
    i = 0
    for b in range(nblocks):
        for j in range(b, size, nblocks):
            out[i] = order[j]
            i += 1
    return out


@compiled
def _rows(src, batch, width):
    """src[batch] for a 2-D float array, as a new C-contiguous array."""
    out = np.empty((batch.shape[0], width))
    for i in range(batch.shape[0]):
        for k in range(width):
            out[i, k] = src[batch[i], k]
    return out


@compiled
def branch_and_bound(y, ub, c, horizon, steps, factors, always, far_turn, far_batch, skip_keep,
                     jac_cap, tol, t_rec, at_slot, max_steps, goal, w, gam, a, C, m, e, threads):
    """The certified best of the samples ``ub`` from state ``y`` (one re-plan).

    Parameters
    ----------
    y : (8,) float64
        Initial state of every sample.
    ub : (N, 4) float64, C-contiguous
        Body-frame controls (:func:`moth.engine.integrate.body_controls`).
    c : (N_CONSTANTS,) float64
        :func:`moth.engine.integrate.constants`.
    horizon : float
        [s].
    steps : (T,) int64
        Fixed steps of the cheap tiers, in order (T = 0: every sample accurate).
    factors : (T, 8) float64
        Their safety factors.
    always : int
        Tiers [0, always) take every candidate; the far tiers [always, T) only those whose
        fastest turn rate at their last tier times ``horizon`` exceeds ``far_turn``, or all
        of them when more than ``far_batch`` reach the tier; never one not finite at its
        last tier.
    far_turn : float
        [rad].
    far_batch : int
    skip_keep : float
        A tier k in [1, always − 1) is skipped (its candidates go on to tier k + 1) when the
        tier before it was integrated just before and at least this fraction of its batch
        are candidates for tier k; never two tiers in a row. Above 1: no tier is skipped.
    jac_cap : int
        A cheap tier re-evaluates the Jacobian every min(jac_cap, steps) steps.
    tol : float
        Tolerance of the accurate tier.
    t_rec : (R,) float64
        Times the accurate tier records (the last is the horizon).
    at_slot : int
        The record returned as ``at``.
    max_steps : int
        :data:`moth.accuracy.MAX_STEPS`.
    goal, w : (8,) float64
        Goal at the horizon's end and loss weights.
    gam, a, C, m, e :
        :data:`moth.engine.rosenbrock.ROS34PW2`.
    threads : int
        Thread count (blocks as :func:`moth.engine.rosenbrock.lanes_per_block`).

    Returns
    -------
    index : int
        The winner's row, or -1 when no sample is usable (every one diverged).
    end, at : (8,) float64
        Its accurate states at the horizon's end and at ``t_rec[at_slot]``.
    loss : float
    counts : (T + 1,) int64
        Samples integrated at each cheap tier, then accurately.
    diverged : int
        Samples integrated accurately that diverged: not finite (or the step size collapsed)
        at the accurate setting. A sample a cheap tier could not integrate gets [0, ∞) and
        goes on, but a finer tier may bound it above the winner; such a sample is not
        integrated accurately and not counted.
    """
    n = ub.shape[0]
    last = steps.shape[0]  # the accurate tier
    nrec = t_rec.shape[0]
    y0 = np.empty((n, 8))
    for i in range(n):
        for k in range(8):
            y0[i, k] = y[k]
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    tier = np.zeros(n, dtype=np.int64)  # the next tier each sample goes to; last + 1: done
    counts = np.zeros(last + 1, dtype=np.int64)
    acc_end = np.empty((n, 8))  # rows are set when a sample is integrated accurately
    acc_at = np.empty((n, 8))
    spin = np.zeros(n)  # the fastest turn rate seen at a cheap tier: a proxy for the cost
    pick = np.empty(n, dtype=np.int64)
    diverged = 0
    best = np.inf
    prev_k = -2  # the cheap tier integrated last, and its batch size (for the skip rule)
    prev_size = 0
    while True:
        threshold = best
        for i in range(n):
            threshold = min(threshold, hi[i])
        ncand = 0
        k = last + 1
        lone = -1
        for i in range(n):
            if lo[i] <= threshold and tier[i] <= last:
                ncand += 1
                k = min(k, tier[i])
                lone = i
        if ncand == 0:
            break
        size = 0
        if ncand == 1 and best == np.inf:  # the lone candidate (module docstring)
            k = last
            pick[0] = lone
            size = 1
        else:
            for i in range(n):
                if lo[i] <= threshold and tier[i] == k:
                    pick[size] = i
                    size += 1
        if 1 <= k < always - 1 and k == prev_k + 1 and size >= skip_keep * prev_size:
            for i in range(size):  # the tier before kept nearly all: skip this one
                tier[pick[i]] = k + 1
            prev_k = -2  # the next tier is integrated, whatever it keeps
            continue
        if always <= k < last:  # a far tier: the far-turning samples, or a whole large batch
            keep = 0
            for i in range(size):
                turn = spin[pick[i]] * horizon  # inf: not finite at its last tier
                if math.isfinite(turn) and (size > far_batch or turn > far_turn):
                    pick[keep] = pick[i]
                    keep += 1
                else:
                    tier[pick[i]] = last  # straight to the accurate tier
            if keep == 0:
                continue
            size = keep
        batch = pick[:size].copy()
        if k < last:
            nsteps = steps[k]
            ubk = ub if size == n else _rows(ub, batch, 4)
            out = np.empty((size, 1, 8))
            ok = np.empty(size, dtype=np.bool_)
            err = np.empty((size, 8))
            record = np.full(1, nsteps, dtype=np.int64)
            fixed_run(y0[:size], ubk, c, horizon / nsteps, nsteps, record, out, ok, err,
                      min(jac_cap, nsteps), True, gam, a, C, m, e, threads)
            end = np.empty((size, 8))
            for i in range(size):
                for q in range(8):
                    end[i, q] = out[i, 0, q] if ok[i] else np.nan
            _scatter_bounds(end, err, goal, w, factors[k], batch, lo, hi, spin)
            prev_k = k
            prev_size = size
        else:
            cost = np.empty(size)
            for i in range(size):
                cost[i] = spin[batch[i]]
            batch = cost_order(batch, cost, threads)
            out = np.empty((size, nrec, 8))
            ok = np.empty(size, dtype=np.bool_)
            err = np.empty((size, 8))
            nst = np.empty(size, dtype=np.int64)
            adaptive_run(y0[:size], _rows(ub, batch, 4), c, t_rec, tol, max_steps, out, ok, err,
                         nst, gam, a, C, m, e, threads)
            end = np.empty((size, 8))
            for i in range(size):
                diverged += not ok[i]
                for q in range(8):
                    end[i, q] = out[i, nrec - 1, q] if ok[i] else np.nan
                    acc_end[batch[i], q] = end[i, q]
                    acc_at[batch[i], q] = out[i, at_slot, q] if ok[i] else np.nan
            _accurate_losses(end, ok, goal, w, batch, lo, hi)
            for i in range(size):
                best = min(best, lo[batch[i]])
        for i in range(size):
            tier[batch[i]] = k + 1
        counts[k] += size
    j = -1
    for i in range(n):
        if tier[i] == last + 1 and (j < 0 or lo[i] < lo[j]):
            j = i
    if j < 0 or not math.isfinite(best):
        return -1, np.full(8, np.nan), np.full(8, np.nan), math.inf, counts, diverged
    return j, acc_end[j].copy(), acc_at[j].copy(), lo[j], counts, diverged
