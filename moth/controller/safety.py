"""The safety factors of the selection's cheap tiers, measured per stiffness class.

The selection (:mod:`moth.controller.selection`) bounds each sample's accurate end
state by its cheap tier's end state ± s_k · E_k, where E is the accumulated embedded
error estimate of the fixed-step integration and s the safety factor of component k.
How far E falls below the true error depends on the step count and on the regime:
chiefly on how stiff the joint is. The factors are therefore measured per *stiffness
class*, keyed by the model's fastest rate (:func:`fast_rate`), and each configuration
takes the table of the first class whose bound covers its rate (:func:`stiffness_class`).

The rule
--------
- :func:`fast_rate` is a property of the model alone: the largest eigenvalue modulus
  of the right-hand side's Jacobian at rest, zero controls, over twelve joint angles
  φ − θ around the circle [1/s].
- Every class's table is :data:`MARGIN` × the worst underestimate measured by
  ``scripts/safety_factors.py`` at 2500 fresh controls at each of several states of
  real flights of every regime in :data:`MEASURED` whose rate lies in the class, under
  the control boxes those regimes use (both boxes wherever a class holds the paper's
  groups).
- The last class, ``any``, has no bound: its table is the worst over every regime
  measured (rates 2.6e3 to 1.04e6 1/s) and is what a model beyond every measured rate
  gets. That is an extrapolation: :func:`safety_for` warns for a model faster than
  :data:`RATE_MEASURED_MAX`, and ``tests/test_certification_regimes.py`` is the check to
  run on a new regime (or ``controller.screen_steps = 0``: every sample accurate, no
  factors needed).

``tests/test_certification_regimes.py`` checks the outcome at states and controls not
used by the measurement: in every regime a committed study uses, the selection picks
the winner that integrating every sample accurately picks, and every sample's accurate
loss lies inside every cheap tier's interval (docs/decisions.md §D13).
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np

from moth.dynamics import jacobian
from moth.model import Params

__all__ = ["CLASSES", "MARGIN", "MEASURED", "RATE_MEASURED_MAX", "StiffnessClass", "fast_rate",
           "safety_for", "stiffness_class"]

_INF = float("inf")
_HEAVY = [4, 5]  # ẋ, ẏ

#: Safety factor = MARGIN × the worst underestimate measured.
MARGIN = 2.0


class StiffnessClass:
    """A class of models by their fastest rate, and the worst underestimate measured in it.

    Attributes
    ----------
    name : str
    bound : float
        The largest :func:`fast_rate` in the class [1/s] (inf for the last).
    underestimate : dict
        Fixed steps per 20 ms → the worst ratio |true error| / E per state component
        (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇); φ and φ̇ are not weighed by the loss (inf).
    """

    def __init__(self, name: str, bound: float, underestimate: dict):
        self.name, self.bound = name, float(bound)
        self.underestimate = {int(k): tuple(float(x) for x in v) for k, v in underestimate.items()}

    def __repr__(self) -> str:
        return f"StiffnessClass({self.name!r}, bound={self.bound:g})"


#: The regimes the tables were measured in: label → (configuration name, fields).
#: The paper's eight groups under both boxes, ``code-2019``'s eight groups, and every
#: cell of the authors' Paper II grid on ``code-2020`` (both tasks), with the length
#: scales 0.5 and 2 also under the ±1e6 torque box.
def _measured() -> dict:
    groups = [(t, a) for a in ("regular", "reduced") for t in ("fa", "fs", "ua", "us")]
    out = {}
    for box in ("paper-text", "authors-code"):
        for t, a in groups:
            out[f"paper-2022 {t}-{a} {box}"] = ("paper-2022", {"treatment": t, "abdomen": a,
                                                               "box.preset": box})
    for t, a in groups:
        out[f"code-2019 {t}-{a}"] = ("code-2019", {"treatment": t, "abdomen": a})
    grid = ([(m, k, 1.0, 0.0) for m in (0.1, 1.0, 10.0) for k in (0.1, 1.0, 10.0)]
            + [(1.0, 1.0, s, e) for s in (0.5, 1.0, 2.0) for e in (0.0, 0.2, 0.4)])
    for task in ("track", "hover"):
        for m, k, s, e in dict.fromkeys(grid):
            out[f"code-2020 {task} m{m:g} k{k:g} s{s:g} e{e:g}"] = (
                "code-2020", {"goal.task": task, "abdomen_scale": m, "kappa": 23000.0 * k,
                              "length_scale": s, "petiole": e})
    for s in (0.5, 2.0):
        out[f"code-2020 track s{s:g} authors-code"] = (
            "code-2020", {"length_scale": s, "box.preset": "authors-code"})
    # Regimes that the walk paper-2022 → code-2019 makes and no source runs (docs/decisions.md
    # §D19): code-2019's geometry (moth/configs/code-2019.toml) on the paper's model, alone
    # (its point alone-3), after the ±1e6 torque box and the π/4 pose (path-3), and with
    # code-2019's spring as well (path-6). Their reduced abdomen's underestimates exceeded
    # the earlier ``any`` table at every step count (worst θ̇ at 40 steps, 483 against 75),
    # and its certificate failed at a state of tests/test_certification_regimes.py.
    geometry = {"params.a2": 1.7475, "params.L2": 1.7475, "params.b1": 0.507, "params.b2": 0.1295}
    path = {"box.tau_abdo": [-1e6, 1e6], "params.theta0": math.pi / 4,
            "params.phi0": 5 * math.pi / 4, "goal.theta": math.pi / 4}
    for point, extra in (("alone-3", {}), ("path-3", path),
                         ("path-6", {**path, "params.kappa": 29.3})):
        for t, a in groups:
            out[f"walk paper-2022 code-2019 {point} {t}-{a}"] = (
                "paper-2022", {"treatment": t, "abdomen": a, **geometry, **extra})
    return out


MEASURED = _measured()

#: The fastest :func:`fast_rate` among the regimes of :data:`MEASURED` (``code-2020`` at half
#: size: 1.0405e6 1/s), rounded up [1/s]. A faster model's factors are extrapolated.
RATE_MEASURED_MAX = 1.05e6

#: The stiffness classes, in order of their bound: the tables printed by
#: ``python scripts/safety_factors.py --classes`` (6 states per regime of :data:`MEASURED`,
#: 2500 controls each; the worst over the regimes whose rate the class covers). ``any`` is
#: the worst over every regime, and never below the earlier all-regime measurement (four
#: runs, the certification test's states included); since 2026-12-20 it includes the 24
#: regimes of the walk paper-2022 → code-2019 (``walk …`` in :data:`MEASURED`; rates 2.28e5
#: and 9.36e5 1/s), which raised it at every step count.
CLASSES = (
    StiffnessClass("rate<=1e4", 1e4, {
        4: (5.7, 9.6, 5.2, _INF, 527.6, 8940.6, 800.6, _INF),
        5: (12.2, 7.5, 5.5, _INF, 39.5, 85.7, 144.9, _INF),
        6: (3.9, 4.0, 5.0, _INF, 138.5, 135.3, 143.1, _INF),
        8: (6.8, 11.2, 4.0, _INF, 40.0, 31.0, 143.3, _INF),
        10: (4.7, 10.5, 3.1, _INF, 12.5, 15.7, 71.5, _INF),
        20: (1.8, 2.0, 1.4, _INF, 4.6, 6.8, 3.9, _INF),
        40: (0.9, 0.9, 0.4, _INF, 3.0, 3.0, 1.7, _INF),
        80: (0.4, 0.4, 0.1, _INF, 1.3, 1.2, 0.7, _INF),
        160: (0.2, 0.2, 0.0, _INF, 0.5, 0.5, 0.3, _INF),
        320: (0.3, 0.2, 0.0, _INF, 0.2, 0.2, 0.1, _INF),
    }),
    StiffnessClass("rate<=1e5", 1e5, {
        4: (12.5, 12.9, 9.7, _INF, 203.9, 160.7, 253.5, _INF),
        5: (15.8, 16.8, 11.0, _INF, 236.1, 167.2, 124.9, _INF),
        6: (18.1, 20.7, 12.3, _INF, 208.6, 143.6, 58.8, _INF),
        8: (26.4, 23.1, 10.0, _INF, 98.5, 89.3, 23.2, _INF),
        10: (28.3, 27.5, 9.8, _INF, 98.7, 74.2, 22.1, _INF),
        20: (23.3, 28.4, 1.8, _INF, 44.4, 53.8, 2.3, _INF),
        40: (1.5, 43.7, 0.5, _INF, 2.2, 52.3, 0.6, _INF),
        80: (0.2, 23.7, 0.1, _INF, 0.6, 32.9, 0.3, _INF),
        160: (0.5, 6.8, 0.1, _INF, 0.2, 7.0, 0.3, _INF),
        320: (1.3, 1.1, 0.0, _INF, 0.5, 1.9, 0.1, _INF),
    }),
    StiffnessClass("rate<=2e5", 2e5, {
        4: (14.8, 12.3, 12.9, _INF, 4010.1, 161.7, 771.9, _INF),
        5: (16.5, 17.0, 11.9, _INF, 417.5, 364.0, 341.5, _INF),
        6: (19.2, 20.1, 15.3, _INF, 164.1, 217.9, 132.0, _INF),
        8: (25.1, 25.5, 17.4, _INF, 212.2, 107.2, 82.1, _INF),
        10: (32.6, 31.4, 18.8, _INF, 146.2, 154.1, 53.7, _INF),
        20: (34.9, 36.0, 4.4, _INF, 82.0, 65.0, 5.2, _INF),
        40: (42.9, 54.9, 1.5, _INF, 74.5, 81.4, 1.9, _INF),
        80: (13.7, 50.1, 0.3, _INF, 14.0, 59.0, 0.4, _INF),
        160: (1.1, 54.9, 0.1, _INF, 0.8, 55.8, 0.2, _INF),
        320: (1.1, 40.4, 0.0, _INF, 0.2, 41.5, 0.1, _INF),
    }),
    # The 12 regular-abdomen regimes of the walk paper-2022 → code-2019 (2.28e5 1/s: the 2019
    # geometry on the paper's model), the only measured rates in (2e5, 3e5]; they were in
    # ``any`` before (docs/decisions.md §D13, "the class ≤ 3e5").
    StiffnessClass("rate<=3e5", 3e5, {
        4: (15.6, 13.1, 18.7, _INF, 1826.3, 1082.7, 358.5, _INF),
        5: (18.4, 15.7, 24.5, _INF, 71082.1, 869.9, 370.5, _INF),
        6: (20.5, 20.6, 27.0, _INF, 2975.3, 294.8, 230.6, _INF),
        8: (21.9, 22.9, 27.4, _INF, 417.7, 127.0, 165.5, _INF),
        10: (25.1, 23.8, 35.8, _INF, 155.4, 72.1, 136.5, _INF),
        20: (36.8, 31.5, 18.1, _INF, 87.8, 47.5, 18.8, _INF),
        40: (45.6, 73.8, 2.3, _INF, 80.3, 125.8, 3.6, _INF),
        80: (28.7, 50.9, 0.6, _INF, 34.4, 60.2, 0.8, _INF),
        160: (1.7, 46.8, 0.1, _INF, 2.3, 51.7, 0.2, _INF),
        320: (0.3, 17.5, 0.1, _INF, 0.5, 18.2, 0.2, _INF),
    }),
    StiffnessClass("any", _INF, {
        4: (18.9, 13.3, 25.0, _INF, 4010.1, 8940.6, 2494.8, _INF),
        5: (22.5, 17.5, 24.9, _INF, 71082.1, 11873.3, 525.2, _INF),
        6: (24.1, 21.1, 34.9, _INF, 5194.2, 11319.8, 1577.1, _INF),
        8: (30.1, 25.5, 32.0, _INF, 417.7, 35981.7, 319.4, _INF),
        10: (35.1, 31.4, 42.2, _INF, 757.8, 639.2, 321.9, _INF),
        20: (54.3, 48.5, 101.8, _INF, 310.5, 131.3, 459.8, _INF),
        40: (80.2, 93.3, 180.9, _INF, 258.6, 178.3, 483.4, _INF),
        80: (137.2, 96.1, 108.0, _INF, 417.5, 185.8, 167.0, _INF),
        160: (90.4, 125.0, 56.9, _INF, 213.1, 379.9, 61.4, _INF),
        320: (19.9, 62.8, 7.3, _INF, 49.1, 67.2, 8.1, _INF),
    }),
)


def _rest_states() -> np.ndarray:
    beta = np.arange(12) * (2 * math.pi / 12)
    y = np.zeros((12, 8))
    y[:, 2] = math.pi / 4
    y[:, 3] = math.pi / 4 + beta
    return y


@functools.lru_cache(maxsize=256)
def fast_rate(params: Params) -> float:
    """The model's fastest rate [1/s]: max |eigenvalue| of ∂g/∂y at rest, zero controls,
    over twelve joint angles φ − θ = 0, 30°, …, 330°.

    Examples
    --------
    >>> from moth.model import params
    >>> round(fast_rate(params("fa", "regular")), -3) > 1e4
    True
    """
    jac = jacobian(_rest_states(), np.zeros(4), params)
    return float(np.abs(np.linalg.eigvals(jac)).max())


def stiffness_class(params: Params | None = None) -> StiffnessClass:
    """The first class of :data:`CLASSES` whose bound covers ``params``' :func:`fast_rate`;
    the last (``any``) for None."""
    if params is None:
        return CLASSES[-1]
    rate = fast_rate(params)
    return next(c for c in CLASSES if rate <= c.bound)


def safety_for(steps: int, horizon: float = 0.02, params: Params | None = None) -> np.ndarray:
    """Safety factors (8,) on the error estimate at ``steps`` fixed steps per ``horizon``.

    :data:`MARGIN` × the worst underestimate measured in ``params``' stiffness class
    (:func:`stiffness_class`; the worst of all classes for None) per state component, at
    least 1; for ẋ and ẏ, whose tails are heavy at few steps (4467× at 5 steps somewhere)
    and whose loss weight (1e-5) makes a wide interval cost nothing, the worst of every
    class. Between two measured step counts (per 20 ms) the larger factor of the two is
    taken, at or beyond the last one that of the last two; below the first, inf (no sample
    is left out on such a tier).
    """
    if params is not None and fast_rate(params) > RATE_MEASURED_MAX:
        warnings.warn(f"the model's fastest rate, {fast_rate(params):.3g} 1/s, is beyond every "
                      f"regime the selection's safety factors were measured in (up to "
                      f"{RATE_MEASURED_MAX:.3g} 1/s): the factors are extrapolated, so the "
                      "certified winner is not established; check the regime with "
                      "tests/test_certification_regimes.py, or set controller.screen_steps = 0 "
                      "(every sample accurate)", UserWarning, stacklevel=2)
    worst = _worst(stiffness_class(params).underestimate, steps * 0.02 / horizon)
    # ẋ and ẏ: the worst of every class (heavy tails; weighed 1e-5, they cost nothing)
    worst[_HEAVY] = np.maximum(worst[_HEAVY], _worst(CLASSES[-1].underestimate,
                                                     steps * 0.02 / horizon)[_HEAVY])
    return np.maximum(MARGIN * worst, 1.0)


def _worst(table: dict, per_20ms: float) -> np.ndarray:
    known = sorted(table)
    if per_20ms < known[0]:
        return np.full(8, np.inf)
    below = [k for k in known if k <= per_20ms]
    above = [k for k in known if k >= per_20ms]
    pair = (below[-1], above[0]) if above else (known[-2], known[-1])
    return np.maximum(np.array(table[pair[0]]), np.array(table[pair[1]]))
