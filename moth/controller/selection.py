"""Certified choice of the best sample of a re-plan.

The paper's controller keeps, among N constant controls, the one whose end
state has the lowest loss (eq. 3). Integrating all N samples at the accurate
setting (:data:`moth.accuracy.ACCURATE_TOL`) and taking the argmin defines
the *exact* winner. :func:`select` returns that same winner while integrating
accurately only the samples that could be it.

The argument
------------
Each sample is integrated at increasing accuracy, by tiers:

- all samples at the screening setting (``screen_steps`` = 5 fixed steps
  per horizon, one Jacobian per min(10, steps) steps);
- the survivors at twice as many steps, and so on up to ``mid_steps`` = 80
  (:func:`ladder`: 5, 10, 20, 40, 80), skipping a tier when the tier before it kept at
  least :data:`SKIP_KEEP` = 90 % of its batch (never two in a row; stiff regimes, where
  the first tiers prune almost nothing);
- past ``mid_steps``, the *far tiers* (160 and 320 steps, up to :data:`FAR_STEPS`),
  for the survivors that turn far in the horizon (more than :data:`FAR_TURN` = 10 rad
  at their last tier), or for all of them when more than :data:`FAR_BATCH` = 32 reach
  the tier, never for one its last tier could not integrate; the other survivors go
  straight to
- the accurate setting.

The far tiers exist because the accurate setting's cost grows with the turn (about 100
error-controlled steps per radian): a spinning abdomen under the ±1e6 torque box takes
10 000–25 000 steps a sample, and hundreds of samples can survive 80 steps in the
stiffest regimes (``code-2019``'s reduced abdomen; the 2019 geometry on the paper's
model), where the 80-step intervals are wide. Which tiers a sample goes through changes
only how narrow its interval gets, never the winner (below), so the far tiers change the
cost alone (docs/decisions.md §D13, "the far tiers").

The cheap tiers return the accumulated embedded error estimate E of every
sample (:mod:`moth.engine.rosenbrock`). With δ_k = s_k · E_k taken as a bound on
the end state's error (s the tier's safety factors, :func:`moth.controller.safety.safety_for`), the
loss L = Σ w_k (s_k − g_k)² of the accurate end
state lies in [Σ w_k max(0, |s_k − g_k| − δ_k)², Σ w_k (|s_k − g_k| + δ_k)²].
Each sample keeps the intersection of its tiers' intervals (each one bounds the
same accurate loss). A sample at the accurate tier has the interval [L, L]. A sample is promoted to
the next tier while its lower bound is ≤ the smallest upper bound of all
samples. The loop stops when every sample not integrated accurately has a
lower bound above the best accurate loss; so, if the bounds hold, no sample
left out can beat the winner, and the winner is the exact one (ties go to the
lowest index, as ``argmin`` does). The loop runs compiled, in one call per re-plan
(:func:`moth.controller.branch_bound.branch_and_bound`), and sends a lone candidate
straight to the accurate tier, which changes only the counts of the tiers it skips.

Samples that are not finite at a cheap tier get the interval [0, ∞) and are
promoted, so a sample that only the accurate setting can integrate is never
lost.

The bounds hold when δ bounds the true error. The embedded estimate is an
*estimate*, and how far it falls below the error depends on the state component,
the step count and the regime, chiefly on how stiff the joint is: at 20 steps
θ̇ is underestimated 249× for ``code-2019``'s reduced abdomen (fastest rate
4.5e5 1/s) but under 4× in the paper's regimes (6.4e4 and 1.5e5 1/s) and under 1×
for the Paper II grid's double-size moth (4e3 1/s). The factors are therefore per
component and per stiffness class (:mod:`moth.controller.safety`): 2× the worst
measured in every regime of that class.
``tests/test_selection.py`` checks the bound
itself (every sample's accurate loss lies in its interval) and the outcome:
at states from real flights of all eight groups under both control boxes,
integrating all 2500 samples accurately picks the same winner
(docs/decisions.md §D13).
"""

from __future__ import annotations

import dataclasses
import functools

import numba as nb
import numpy as np

from moth.accuracy import JAC_EVERY, MID_STEPS, SCREEN_STEPS
from moth.controller.branch_bound import branch_and_bound
from moth.controller.safety import safety_for
from moth.engine.integrate import ACCURATE_TOL, MAX_STEPS, body_controls, constants
from moth.engine.rosenbrock import ROS34PW2
from moth.model import Params

__all__ = ["FAR_BATCH", "FAR_STEPS", "FAR_TURN", "SKIP_KEEP", "Selection", "ladder", "loss_bounds",
           "select", "tiers_for"]

_JAC_EVERY = JAC_EVERY

#: Fixed steps per horizon of the last *far* tier: past ``mid_steps`` the ladder goes on
#: doubling up to here, for the samples that turn far (:data:`FAR_TURN`). The safety tables
#: are measured up to 320 steps per 20 ms (:mod:`moth.controller.safety`).
FAR_STEPS = 320
#: A sample goes through a far tier when its fastest turn rate at its last cheap tier,
#: max(|θ̇|, |φ̇|), times the horizon exceeds this [rad] (or by :data:`FAR_BATCH`). The accurate setting's cost
#: grows with that turn, by about 100 steps per radian (measured in eight regimes: median
#: 200–570 steps at 1–10 rad, 3 600–15 000 at 30–100 rad): at 10 rad it takes about 1 000
#: error-controlled steps, several times the 160 + 320 fixed steps of the far tiers.
FAR_TURN = 10.0
#: ... or every candidate, when more than this many reach the far tier: then the intervals
#: are wide rather than the samples costly (the reduced abdomen under the ±1e6 box, with the
#: 2019 geometry: 420–550 candidates past 80 steps, most of them turning less than 10 rad).
FAR_BATCH = 32
#: A mid tier (not the first, not the last before the far tiers) is skipped when the tier
#: just before it was integrated and at least this fraction of its batch are candidates for
#: it; never two in a row. Skipping a tier of s steps saves s a sample and costs the next
#: tier (2s) the samples it would have removed: it pays when the tier would keep more than
#: half. The tier before stands in for it, and overstates it where survival falls steeply
#: (a tier keeping 47 % before one keeping 9 %), so the threshold is set well above half
#: (docs/decisions.md §D13, "the skipped tier").
SKIP_KEEP = 0.9


def ladder(screen_steps: int | None = SCREEN_STEPS, mid_steps: int | None = MID_STEPS,
           horizon: float = 0.02, params: Params | None = None,
           far_steps: int | None = FAR_STEPS) -> list:
    """The cheap tiers [(steps, safety (8,)), ...]: screen_steps, doubled up to mid_steps,
    then the far tiers, doubled on up to far_steps.

    The safety factors are those of ``params``' stiffness class
    (:func:`moth.controller.safety.safety_for`; the worst of all classes for None).
    :func:`select` sends every candidate through the tiers up to ``mid_steps`` and through
    the tiers beyond only the far-turning ones (:data:`FAR_TURN`), or all of them when more
    than :data:`FAR_BATCH` reach a tier.

    ``screen_steps=None`` gives no cheap tier (every sample accurate); ``mid_steps=None``
    gives the first tier alone, with no far tier (``mid_steps`` ≤ screen_steps: the first
    tier, then the far tiers); ``far_steps=None`` (or < 2 × the last tier) gives no far
    tier.

    Examples
    --------
    >>> [steps for steps, _ in ladder()]
    [5, 10, 20, 40, 80, 160, 320]
    >>> [steps for steps, _ in ladder(10, 80, far_steps=None)]
    [10, 20, 40, 80]
    """
    if screen_steps is None:
        return []
    steps = [int(screen_steps)]
    while mid_steps is not None and steps[-1] < mid_steps:
        steps.append(min(2 * steps[-1], int(mid_steps)))
    while (mid_steps is not None and steps[-1] >= mid_steps and far_steps is not None
           and 2 * steps[-1] <= far_steps):
        steps.append(2 * steps[-1])
    return [(s, safety_for(s, horizon, params)) for s in steps]


def tiers_for(settings, params: Params) -> list:
    """The cheap tiers a flight of the model ``params`` under the controller ``settings``
    (:class:`moth.controller.settings.Settings`) uses: :func:`ladder` with the safety factors
    of its stiffness class (:func:`moth.controller.safety.stiffness_class`), the far tiers
    included."""
    return ladder(settings.screen_steps or None, settings.mid_steps or None, settings.horizon,
                  params)


def _tier_arrays(tiers):
    """(steps (T,) int64, factors (T, 8)) of the cheap tiers [(steps, safety), ...]."""
    steps = np.array([int(st) for st, _ in tiers], dtype=np.int64)
    factors = np.empty((len(tiers), 8))
    for i, (_, f) in enumerate(tiers):
        factors[i] = np.broadcast_to(np.asarray(f, dtype=np.float64), (8,))
    return steps, factors


@functools.lru_cache(maxsize=64)
def _ladder_arrays(screen_steps, mid_steps, horizon, params):
    """:func:`_tier_arrays` of :func:`ladder`, cached (shared: never modified)."""
    return _tier_arrays(ladder(screen_steps, mid_steps, horizon, params))


@dataclasses.dataclass(frozen=True)
class Selection:
    """The winner of a re-plan and what it cost.

    Attributes
    ----------
    index : int
        Winner's row in the controls.
    end, at : ndarray (8,)
        Its accurate state at the horizon's end and at the execute fraction.
    loss : float
        Its accurate loss.
    tiers : tuple of int
        Samples integrated at each cheap tier, in order, then at the accurate setting
        (eight entries with the default ladder of 5, 10, 20, 40, 80 and the far tiers' 160
        and 320 steps).
    diverged : int
        Samples integrated at the accurate setting that diverged there. A sample a cheap
        tier cannot integrate gets the interval [0, ∞) and goes on, so it is never lost, but a
        finer tier may then bound it above the winner and leave it out (the far tiers often
        do, under extreme boxes): without cheap tiers this counts every diverging sample,
        with them it can count fewer, and never one that only a cheap tier failed on.
    """

    index: int
    end: np.ndarray
    at: np.ndarray
    loss: float
    tiers: tuple
    diverged: int

    @property
    def refined(self) -> int:
        """Samples integrated at the accurate setting."""
        return self.tiers[-1]


def loss_bounds(end, err, goal, w, safety):
    """Lower and upper bounds of the loss Σ w_k (s_k − g_k)² given |error_k| ≤ safety_k · err_k.

    ``end`` and ``err`` (N, 8), goal (8,) (entries with w_k = 0 are ignored,
    NaN allowed there), w (8,), safety a number or (8,). Rows that are not finite get [0, inf).
    """
    mask = w > 0
    dev = np.abs(end[:, mask] - goal[mask])
    delta = np.broadcast_to(safety, (8,))[mask] * err[:, mask]
    lo = (np.maximum(dev - delta, 0.0) ** 2) @ w[mask]
    hi = ((dev + delta) ** 2) @ w[mask]
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    lo[bad] = 0.0
    hi[bad] = np.inf
    return lo, hi


def select(y, u, goal, params: Params, horizon: float, execute: float, w, *,
           screen_steps: int | None = SCREEN_STEPS, mid_steps: int | None = MID_STEPS,
           tol: float = ACCURATE_TOL, tiers=None) -> Selection | None:
    """The sample of ``u`` whose accurate end state has the lowest loss (certified).

    Parameters
    ----------
    y : array (8,)
        Initial state of every sample.
    u : array (N, 4)
        Controls.
    goal : array (8,)
        Goal at the horizon's end.
    params : moth.model.Params
    horizon : float
        [s].
    execute : float
        Fraction of the horizon whose state is returned as ``at``.
    w : array (8,)
        Loss weight of each state component.
    screen_steps, mid_steps : int or None
        The cheap tiers (:func:`ladder`): ``screen_steps`` fixed steps per
        horizon, doubled up to ``mid_steps`` (every candidate), then up to
        :data:`FAR_STEPS` (the far tiers: only candidates that turn more than
        :data:`FAR_TURN` in the horizon, or all when more than :data:`FAR_BATCH` reach
        one; the others go to the accurate setting).
        ``screen_steps=None``: every sample is integrated accurately (the
        brute-force reference).
    tol : float
        Tolerance of the accurate setting.
    tiers : sequence of (steps, safety), optional
        The cheap tiers in order, instead of the ladder; those of more than ``mid_steps``
        steps (but the first) are far tiers, none when ``mid_steps`` is None.

    Returns
    -------
    Selection, or None if every sample diverged at the accurate setting.
    ``Selection.tiers`` counts the samples of each cheap tier, then the accurate one.
    """
    if tiers is None:
        steps, factors = _ladder_arrays(screen_steps, mid_steps, float(horizon), params)
    else:
        steps, factors = _tier_arrays(tiers)
    # the far tiers: those past mid_steps (never the first)
    always = (len(steps) if mid_steps is None or len(steps) == 0
              else int(np.count_nonzero(steps <= max(int(mid_steps), int(steps[0])))))
    marks = sorted({float(execute), 1.0})
    gam, a, C, m, e = ROS34PW2
    index, end, at, best, counts, diverged = branch_and_bound(
        np.ascontiguousarray(y, dtype=np.float64), body_controls(u), constants(params),
        float(horizon), steps, factors, always, FAR_TURN, FAR_BATCH, SKIP_KEEP, _JAC_EVERY,
        float(tol), np.array([f * horizon for f in marks]), marks.index(float(execute)), MAX_STEPS,
        np.ascontiguousarray(goal, dtype=np.float64), np.ascontiguousarray(w, dtype=np.float64),
        gam, a, C, m, e, nb.get_num_threads())
    if index < 0:
        return None
    return Selection(index=int(index), end=end, at=at, loss=float(best),
                     tiers=tuple(counts.tolist()), diverged=int(diverged))
