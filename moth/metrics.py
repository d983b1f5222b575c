"""Flight metrics of the paper: tracking error (eq. 4), work (eq. 5), cost of transport (eq. 6).

Each is evaluated per re-plan on the selected sample's 20 ms prediction (the
paper's "20 ms interval"): from the re-plan's initial state to the predicted
state at the horizon's end (docs/decisions.md §D9).

Tracking error has two named definitions (:data:`TRACKING_ERROR_DEFINITIONS`,
docs/decisions.md §D14): ``"horizon-end"`` (eq. 4 as the text words it; the
recorded series) and ``"authors-matlab"`` (the authors' curation scripts: the
executed trajectory against the goal at the same instant). A flight's score
under either is the mean (and median) of the finite values. Cost of transport
has one (:data:`COST_OF_TRANSPORT_DEFINITION`): the authors' repository does not
compute it.

Caveats
-------
- The cost of transport divides by the distance travelled |Δr|; an interval in
  which the joint barely moves gives a huge value (infinite at |Δr| = 0). Flight
  summaries therefore report the median beside the mean; do not compare means
  of CoT across groups without looking at the distribution.
- Positions are those of the joint (x, y), the model's translational coordinates.
"""

from __future__ import annotations

import numpy as np

from moth.controller.goal import goal_state

__all__ = ["COST_OF_TRANSPORT_DEFINITION", "TRACKING_ERROR_DEFINITIONS", "cost_of_transport",
           "summary", "tracking_error", "tracking_error_by", "tracking_error_executed", "work"]

#: The named tracking-error definitions and what each is (docs/decisions.md §D14).
TRACKING_ERROR_DEFINITIONS = {
    "horizon-end": "eq. 4 at each re-plan: the chosen sample's predicted position at the 20 ms "
                   "horizon's end against the goal there, over the body length 2 (L1 + L2); "
                   "flight score: mean over the re-plans",
    "authors-matlab": "the authors' curation scripts (curateTheData_MPC_12h_hws_LSF_1.m, "
                      "error_MPC_v12h_hws_LSF_1.m): the executed trajectory against the goal at the "
                      "same instant, over the body length 2 (L1 + L2); flight score: mean over the "
                      "trajectory points, the start included; here the points are the executed "
                      "states at the re-plan instants (every 5 ms), theirs every 0.2 ms",
}
#: The one cost-of-transport definition (eq. 6; docs/decisions.md §D14).
COST_OF_TRANSPORT_DEFINITION = "interval"


def tracking_error(end, goal, body_length: float) -> np.ndarray:
    """Non-dimensional tracking error (eq. 4).

    Parameters
    ----------
    end, goal : array, shape (..., 8) or (..., 2)
        Predicted state at the horizon's end and the goal there; only x, y are used.
    body_length : float
        2 (L1 + L2) [cm] (docs/decisions.md §D9).

    Returns
    -------
    ndarray, shape (...)
        √((x − x_goal)² + (y − y_goal)²) / body length.
    """
    end, goal = np.asarray(end), np.asarray(goal)
    return np.hypot(end[..., 0] - goal[..., 0], end[..., 1] - goal[..., 1]) / body_length


def tracking_error_executed(times, states, body_length: float, goal=None) -> np.ndarray:
    """Tracking error of the executed trajectory (definition ``"authors-matlab"``).

    Parameters
    ----------
    times : array, shape (m,)
        Instants of the executed states [s].
    states : array, shape (m, 8)
        Executed states at those instants (x, y in cm).
    body_length : float
        2 (L1 + L2) [cm].
    goal : array, shape (m, 8), optional
        The goal at those instants; default the paper's flower at ``times``
        (:func:`moth.controller.goal.goal_state`).

    Returns
    -------
    ndarray, shape (m,)
        √((x(t) − x_goal(t))² + (y(t) − y_goal(t))²) / body length, dimensionless.
    """
    if goal is None:
        goal = goal_state(np.asarray(times, float))
    return tracking_error(np.asarray(states), goal, body_length)


def tracking_error_by(definition: str, times, states, predicted, goal, body_length: float,
                      executed_goal=None):
    """Tracking-error series of a flight under a named definition (:data:`TRACKING_ERROR_DEFINITIONS`).

    Parameters
    ----------
    definition : {"horizon-end", "authors-matlab"}
    times : (n + 1,) s; states : (n + 1, 8) — re-plan instants and executed states.
    predicted, goal : (n, 8) — predicted states at each horizon's end and the goal there.
    body_length : float [cm]
    executed_goal : (n + 1, 8), optional
        The goal at the re-plan instants for ``"authors-matlab"`` (default: the paper's
        flower at ``times``; :func:`moth.metric_table.goal_at_instants` gives a flight's own).

    Returns
    -------
    ndarray, dimensionless: (n,) for ``"horizon-end"``, (n + 1,) for ``"authors-matlab"``.

    Raises
    ------
    ValueError
        An unknown definition.
    """
    if definition == "horizon-end":
        return tracking_error(predicted, goal, body_length)
    if definition == "authors-matlab":
        return tracking_error_executed(times, states, body_length, executed_goal)
    raise ValueError(f"tracking_error_definition: unknown {definition!r}; expected one of "
                     f"{', '.join(TRACKING_ERROR_DEFINITIONS)}")


def work(u, start, end, L3: float) -> np.ndarray:
    """Mechanical work over one interval (eq. 5) [erg].

    Work = F |Δr| + |(r × F) Δθ| + |τ_wing Δθ| + |τ_abdo Δβ|, with r × F = L3 F sin α
    the moment of the wing force about the joint and β = φ − θ − π the flexion.

    Parameters
    ----------
    u : array, shape (..., 4)
        Controls (F, α, τ_abdo, τ_wing).
    start, end : array, shape (..., 8)
        States at the start and the end of the interval.
    L3 : float
        Joint to the force point [cm].
    """
    u, start, end = np.asarray(u), np.asarray(start), np.asarray(end)
    F, alpha, tau_abdo, tau_wing = (u[..., i] for i in range(4))
    dr = np.hypot(end[..., 0] - start[..., 0], end[..., 1] - start[..., 1])
    dtheta = end[..., 2] - start[..., 2]
    dbeta = (end[..., 3] - end[..., 2]) - (start[..., 3] - start[..., 2])
    return (F * dr + np.abs(L3 * F * np.sin(alpha) * dtheta) + np.abs(tau_wing * dtheta)
            + np.abs(tau_abdo * dbeta))


def cost_of_transport(work_, start, end, m1: float, g: float) -> np.ndarray:
    """Cost of transport Work / (m1 g |Δr|) (eq. 6), dimensionless; inf where |Δr| = 0."""
    start, end = np.asarray(start), np.asarray(end)
    dr = np.hypot(end[..., 0] - start[..., 0], end[..., 1] - start[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(work_) / (m1 * g * dr)


def summary(values) -> dict:
    """Mean and median of the finite values, and how many were not finite."""
    v = np.asarray(values, dtype=np.float64)
    fin = v[np.isfinite(v)]
    return {
        "mean": float(np.mean(fin)) if fin.size else float("nan"),
        "median": float(np.median(fin)) if fin.size else float("nan"),
        "n": int(v.size),
        "n_nonfinite": int(v.size - fin.size),
    }
