"""Batched integration of N samples with constant controls over a fixed horizon.

The method is ROS34PW2 (Rang & Angermann 2005), an L-stable Rosenbrock–W
scheme of order 3 with an embedded order-2 solution, on the generated analytic
Jacobian. Two settings:

- **fixed steps** (``steps=``), optionally with the Jacobian frozen for
  ``jac_every`` steps (a W-method keeps its order with any Jacobian): the
  cheap tiers of the controller's selection (:mod:`moth.controller.selection`);
- **error-controlled steps** (``tol=``), each sample with its own step size:
  the *accurate setting* (:data:`~moth.accuracy.ACCURATE_TOL`, scaled error ≤ 1e-5 against
  Radau at rtol 1e-11, checked in the tests and the benchmark for both abdomen
  sizes and both control presets).

Why this method (measured in ``scripts/bench.py``): the joint is heavily
overdamped, so the linearised system has a real eigenvalue near −6.4e4 s⁻¹
(−1.5e5 s⁻¹ with the reduced abdomen). Explicit RK4 must then stay under about
2.8/|λ| per step, i.e. 40 µs (20 µs). An L-stable linearly implicit method has
no step limit from that eigenvalue: its step is set by accuracy alone, i.e. by
how fast the bodies turn: from rest, 20 ms of the largest random torques spin the
reduced abdomen up to about 1600 rad/s under ``paper-2022``, 1800 rad/s under
``hybrid-2022-2019`` and 6900 rad/s under ``code-2019`` (2500 samples, measured).

The compiled core (:mod:`moth.engine.rosenbrock`) runs blocks of 64 samples stored
structure-of-arrays, so the generated lane kernels vectorise across samples.
Every sample is integrated on its own: results do not depend on the number of
threads or on the other samples in the batch.
"""

from __future__ import annotations

import functools
import math
import os

import numba as nb
import numpy as np
from numba import prange

from moth.accuracy import ACCURATE_TOL, MAX_STEPS
from moth.engine import rosenbrock
from moth.engine.jit import compiled
from moth.generated.kernels import N_CONSTANTS, constants_kernel, jacobian_kernel, rhs_kernel
from moth.model import Params

__all__ = [
    "Rollout",
    "block_size",
    "body_controls",
    "constants",
    "rollout",
    "set_threads",
]



_rhs = compiled(rhs_kernel)
_jac = compiled(jacobian_kernel)


@functools.lru_cache(maxsize=64)
def constants(params: Params) -> np.ndarray:
    """The kernels' constant vector c(p), shape (N_CONSTANTS,); cached per Params (do not modify)."""
    c = np.empty(N_CONSTANTS)
    constants_kernel(params.vector, c)
    return c


@compiled(parallel=True)
def _body_rows(u, ub):
    """Rows (F, α, τ_abdo, τ_wing) of u (N, 4) → (F cos α, F sin α, τ_abdo, τ_wing) into ub."""
    for i in prange(u.shape[0]):
        ub[i, 0] = u[i, 0] * math.cos(u[i, 1])
        ub[i, 1] = u[i, 0] * math.sin(u[i, 1])
        ub[i, 2] = u[i, 2]
        ub[i, 3] = u[i, 3]


def body_controls(u) -> np.ndarray:
    """(F, α, τ_abdo, τ_wing) → (F cos α, F sin α, τ_abdo, τ_wing), the kernels' controls.

    ``u`` (..., 4); returns a new C-contiguous float64 array of the same shape. sin and
    cos are the C library's (as NumPy's ``np.sin``/``np.cos`` on this platform: the same
    bits, checked in ``tests/test_integrate.py``), on all threads.
    """
    u = np.asarray(u, dtype=np.float64)
    if u.shape[-1:] != (4,):
        raise ValueError(f"u: expected an array of shape (..., 4), got shape {u.shape}")
    rows = np.ascontiguousarray(u.reshape(-1, 4))
    ub = np.empty_like(rows)
    _body_rows(rows, ub)
    return ub.reshape(u.shape)


class Rollout:
    """Result of :func:`rollout`.

    Attributes
    ----------
    end : ndarray, shape (N, 8)
        States at the end of the horizon (NaN rows where the sample diverged).
    at : dict[float, ndarray]
        States at the requested fractions of the horizon, each (N, 8).
    ok : ndarray of bool, shape (N,)
        False where the state became non-finite (the sample diverged) or, with
        ``tol``, where the step size collapsed.
    err : ndarray, shape (N, 8)
        Accumulated embedded error estimate E (see :mod:`moth.engine.rosenbrock`);
        inf where not ok.
    steps : ndarray of int, shape (N,)
        Steps taken by each sample.
    """

    def __init__(self, end, at, ok, err, steps):
        self.end, self.at, self.ok, self.err, self.steps = end, at, ok, err, steps


_METHODS = ("ros34pw2", "rk4")


def set_threads(n: int | None) -> None:
    """Number of numba threads for :func:`rollout` (None: all cores)."""
    nb.set_num_threads(nb.config.NUMBA_NUM_THREADS if n is None else int(n))


def block_size(n: int) -> int:
    """Lanes per block for a batch of n samples on the current thread count
    (:func:`moth.engine.rosenbrock.lanes_per_block`)."""
    return int(rosenbrock.lanes_per_block(n, nb.get_num_threads()))


def rollout(y0, u, duration: float, params: Params, steps: int | None = None,
            fractions=(), method: str = "ros34pw2", full: bool = False, jac_every: int = 1,
            tol: float | None = None):
    """Integrate N samples with constant controls over ``duration`` seconds.

    Parameters
    ----------
    y0 : array, shape (8,) or (N, 8)
        Initial state(s) (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇) [cm, rad, cm/s, rad/s].
    u : array, shape (N, 4)
        Constant controls (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]).
    duration : float
        Horizon [s], > 0.
    params : moth.model.Params
    steps : int, optional
        Fixed steps over the horizon. When neither ``steps`` nor ``tol`` is
        given, the accurate setting (``tol=ACCURATE_TOL``) is used.
    fractions : sequence of float in (0, 1]
        Also return the states at these fractions of the horizon (e.g. 0.25);
        with ``steps``, ``steps × fraction`` must be an integer.
    method : {"ros34pw2", "rk4"}
        The L-stable Rosenbrock–W scheme (default), or classical RK4 (only
        stable for h below about 2.8/|λ_fast|; kept for the benchmark).
    full : bool
        Return a :class:`Rollout` (end, fractions, ok, error estimate, steps)
        instead of the end states.
    jac_every : int
        With ``steps``: re-evaluate the Jacobian every ``jac_every`` steps
        (default every step). ROS34PW2 is a W-method: it keeps order 3 with any
        approximation of the Jacobian, and stays stable as long as the stiff
        joint mode is captured, which a recent Jacobian does (the stiff mode
        depends on the flexion φ − θ, which the damper holds nearly still).
    tol : float, optional
        Error-controlled steps instead: a step is accepted when its embedded
        error estimate is ≤ ``tol`` in every component scaled by 1 cm, 1 rad,
        100 cm/s, 100 rad/s. :data:`~moth.accuracy.ACCURATE_TOL` is the accurate setting.

    Returns
    -------
    ndarray, shape (N, 8), or Rollout
        End states; rows of diverged samples are NaN (``Rollout.ok`` is False).

    Examples
    --------
    >>> import numpy as np
    >>> from moth.model import params
    >>> from moth.engine.integrate import ACCURATE_TOL, rollout
    >>> y0 = np.array([0, 0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0])
    >>> end = rollout(y0, np.zeros((1, 4)), 0.02, params(), steps=200)
    >>> round(float(end[0, 1]), 4)  # free fall: y = −g t²/2
    -0.196
    >>> r = rollout(y0, np.zeros((1, 4)), 0.02, params(), tol=ACCURATE_TOL, full=True)
    >>> round(float(r.end[0, 1]), 4), bool(r.ok[0])
    (-0.196, True)
    """
    if not isinstance(params, Params):
        raise ValueError("params: expected a moth.model.Params from moth.model.params()")
    u = np.ascontiguousarray(u, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 4:
        raise ValueError(f"u: expected an array of shape (N, 4), got shape {u.shape}")
    n = u.shape[0]
    y0 = np.asarray(y0, dtype=np.float64)
    if y0.shape == (8,):
        y0 = np.broadcast_to(y0, (n, 8))
    if y0.shape != (n, 8):
        raise ValueError(f"y0: expected shape (8,) or ({n}, 8), got shape {y0.shape}")
    y0 = np.ascontiguousarray(y0)
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration: expected a positive number of seconds, got {duration!r}")
    if method not in _METHODS:
        raise ValueError(f"method: expected one of {sorted(_METHODS)}, got {method!r}")
    if tol is not None and steps is not None:
        raise ValueError("steps and tol: give one of them (fixed or error-controlled steps)")
    if steps is None and tol is None:
        tol = ACCURATE_TOL
    if tol is not None:
        if steps is not None:
            raise ValueError("steps and tol: give one of them (fixed or error-controlled steps)")
        if method != "ros34pw2":
            raise ValueError("tol: error-controlled steps need method='ros34pw2'")
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and 0 < tol < 1):
            raise ValueError(f"tol: expected a number in (0, 1), got {tol!r}")
    if steps is not None and (isinstance(steps, bool) or int(steps) != steps or steps < 1):
        raise ValueError(f"steps: expected a positive integer, got {steps!r}")
    if isinstance(jac_every, bool) or int(jac_every) != jac_every or jac_every < 1:
        raise ValueError(f"jac_every: expected a positive integer, got {jac_every!r}")
    for f in fractions:
        if not (0 < f <= 1):
            raise ValueError(f"fractions: {f!r} is not in (0, 1]")
        if steps is not None and abs(f * steps - round(f * steps)) > 1e-9:
            raise ValueError(f"fractions: {f!r} × steps ({steps}) must be an integer step in (0, steps]")
    marks = sorted({float(f) for f in fractions} | {1.0})
    slot = {f: i for i, f in enumerate(marks)}
    out = np.empty((n, len(marks), 8))
    ok = np.empty(n, dtype=np.bool_)
    err = np.empty((n, 8))
    nst = np.empty(n, dtype=np.int64)
    ub = body_controls(u)
    c = constants(params)
    if tol is not None:
        t_rec = np.array([f * duration for f in marks])
        _run_adaptive(y0, ub, c, t_rec, float(tol), out, ok, err, nst)
    else:
        steps = int(steps)
        record = np.array([round(f * steps) for f in marks], dtype=np.int64)
        if method == "ros34pw2":
            _run_fixed(y0, ub, c, duration, steps, record, out, ok, err, int(jac_every), full)
        else:
            rosenbrock.rk4_batch(y0, ub, c, duration / steps, steps, record, out, ok,
                                 block_size(n))
            err[:] = np.where(ok[:, None], np.nan, np.inf)
        nst[:] = steps
    bad = ~ok
    if bad.any():
        out[bad] = np.nan
    end = out[:, slot[1.0], :]
    if not full:
        return end
    at = {f: out[:, slot[float(f)], :] for f in fractions}
    return Rollout(end, at, ok, err, nst)


def _run_fixed(y0, ub, c, duration, steps, record, out, ok, err, jac_every, with_err):
    """The fixed-step kernel (:func:`moth.engine.rosenbrock.fixed_run`)."""
    gam, a, C, m, e = rosenbrock.ROS34PW2
    rosenbrock.fixed_run(y0, ub, c, duration / steps, steps, record, out, ok, err, jac_every,
                         with_err, gam, a, C, m, e, nb.get_num_threads())


def _run_adaptive(y0, ub, c, t_rec, tol, out, ok, err, nst):
    """The error-controlled kernel (:func:`moth.engine.rosenbrock.adaptive_run`)."""
    gam, a, C, m, e = rosenbrock.ROS34PW2
    rosenbrock.adaptive_run(y0, ub, c, t_rec, tol, MAX_STEPS, out, ok, err, nst, gam, a, C, m, e,
                            nb.get_num_threads())


def _threads_from_environment() -> None:
    """Apply ``MOTH_THREADS`` (numba threads), refusing a value that is not a thread count."""
    text = os.environ.get("MOTH_THREADS", "").strip()
    if not text:
        return
    top = nb.config.NUMBA_NUM_THREADS
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or not 1 <= n <= top:
        raise ValueError(f"MOTH_THREADS (environment): expected an integer in [1, {top}], "
                         f"got {text!r}")
    set_threads(n)


_threads_from_environment()
