"""Batched integration of N samples with constant controls over a fixed horizon.

The method is a fixed-step, L-stable Rosenbrock–W scheme, ROS34PW2 (Rang &
Angermann 2005: 4 stages, order 3, stiffly accurate), on the generated analytic
Jacobian, compiled with numba and parallel over samples.

Why this method (measured in ``scripts/bench.py``): the joint is heavily
overdamped, so the linearised system has a real eigenvalue near −6.4e4 s⁻¹
(−1.5e5 s⁻¹ with the reduced abdomen). Explicit RK4 must then stay under about
2.8/|λ| per step, i.e. 40 µs (20 µs), which is 500 (1000) steps and 2000 (4000)
right-hand sides per 20 ms rollout. An L-stable linearly implicit method has no
step limit from that eigenvalue: its step is set by accuracy alone, i.e. by how
fast the bodies turn (hundreds of rad/s under the largest random torques).

The linear solve uses the structure ∂g/∂y = [[0, I], [J_q, J_v]]: with
W = I − hγ ∂g/∂y only the 4 × 4 matrix I − hγ J_v − (hγ)² J_q is factorised.

Every sample is integrated on its own, so results do not depend on the number
of threads or on the other samples in the batch.
"""

from __future__ import annotations

import functools
import math
import os

import numba as nb
import numpy as np

from moth.generated import SOURCE_HASH, SYMPY_VERSION
from moth.generated.kernels import N_CONSTANTS, constants_kernel, jacobian_kernel, rhs_kernel
from moth.model import Params

__all__ = [
    "DEFAULT_STEPS",
    "ROS34PW2",
    "SCREEN_JAC_EVERY",
    "SCREEN_STEPS",
    "Rollout",
    "body_controls",
    "constants",
    "rollout",
    "set_threads",
]

#: Steps per 20 ms horizon for the accurate setting (h = 20 µs).
DEFAULT_STEPS = 1000
#: Steps per 20 ms horizon for the screening setting of the controller (h = 2 ms).
SCREEN_STEPS = 10
#: Steps between Jacobian updates in the screening setting: once per rollout when
#: screen_steps ≤ SCREEN_JAC_EVERY, ⌈screen_steps / 10⌉ times otherwise (see :func:`rollout`).
SCREEN_JAC_EVERY = 10

def _cache_dir() -> str:
    """numba's on-disk cache for this module, one folder per version of the generated code.

    numba keys a cached function on its own source file only, so a caller
    compiled against old generated kernels would be reused after ``make derive``.
    A folder per generated-code hash makes that impossible.
    """
    base = (os.environ.get("MOTH_CACHE_DIR") or nb.config.CACHE_DIR
            or os.path.join(os.path.expanduser("~"), ".cache", "moth-numba"))
    return os.path.join(base, f"{SOURCE_HASH[:16]}-sympy{SYMPY_VERSION}")


_PREVIOUS_CACHE_DIR = nb.config.CACHE_DIR
nb.config.CACHE_DIR = _cache_dir()  # read when each cached function below is decorated

_rhs = nb.njit(cache=True, fastmath={"contract"})(rhs_kernel)
_jac = nb.njit(cache=True, fastmath={"contract"})(jacobian_kernel)


@functools.lru_cache(maxsize=64)
def constants(params: Params) -> np.ndarray:
    """The kernels' constant vector c(p), shape (N_CONSTANTS,); cached per Params (do not modify)."""
    c = np.empty(N_CONSTANTS)
    constants_kernel(params.vector, c)
    return c


def body_controls(u) -> np.ndarray:
    """(F, α, τ_abdo, τ_wing) → (F cos α, F sin α, τ_abdo, τ_wing), the kernels' controls."""
    u = np.asarray(u, dtype=np.float64)
    ub = np.empty_like(u)
    ub[..., 0] = u[..., 0] * np.cos(u[..., 1])
    ub[..., 1] = u[..., 0] * np.sin(u[..., 1])
    ub[..., 2:] = u[..., 2:]
    return np.ascontiguousarray(ub)


def _ros34pw2():
    """ROS34PW2 coefficients in the transformed form of Hairer & Wanner (IV.7.25).

    Source table (Rang & Angermann 2005): γ, α_ij, γ_ij and b below. We solve
    (1/(hγ) I − J) U_i = g(y + Σ a_ij U_j) + Σ (c_ij / h) U_j, y₁ = y + Σ m_j U_j
    with a = α Γ⁻¹, C = diag(1/γ) − Γ⁻¹ and m = bᵀ Γ⁻¹.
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
    G = gamma_ij + gam * np.eye(4)
    Gi = np.linalg.inv(G)
    a = alpha @ Gi
    C = np.diag(np.full(4, 1.0 / gam)) - Gi
    m = b @ Gi
    return gam, np.ascontiguousarray(a), np.ascontiguousarray(C), np.ascontiguousarray(m)


ROS34PW2 = _ros34pw2()


@nb.njit(cache=True)
def _lu4(A, piv):
    """In-place LU with partial pivoting of a 4 × 4 matrix."""
    for k in range(4):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, 4):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(4):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        d = 1.0 / A[k, k]
        for i in range(k + 1, 4):
            A[i, k] *= d
            f = A[i, k]
            for j in range(k + 1, 4):
                A[i, j] -= f * A[k, j]


@nb.njit(cache=True)
def _solve4(LU, piv, b, o):
    """Solve LU x = b[o:o+4] in place (after _lu4)."""
    for k in range(4):
        p = piv[k]
        if p != k:
            t = b[o + k]
            b[o + k] = b[o + p]
            b[o + p] = t
    for i in range(1, 4):
        s = b[o + i]
        for j in range(i):
            s -= LU[i, j] * b[o + j]
        b[o + i] = s
    for i in range(3, -1, -1):
        s = b[o + i]
        for j in range(i + 1, 4):
            s -= LU[i, j] * b[o + j]
        b[o + i] = s / LU[i, i]


@nb.njit(cache=True)
def _factor(y, u, p, hg, J, S, piv, hJq):
    """Evaluate J at y; factorise S = I − hγ J_v − (hγ)² J_q; keep hγ J_q."""
    _jac(y, u, p, J)
    for i in range(4):
        for j in range(4):
            hJq[i, j] = hg * J[4 + i, j]
            S[i, j] = -hg * J[4 + i, 4 + j] - hg * hJq[i, j]
        S[i, i] += 1.0
    _lu4(S, piv)


@nb.njit(cache=True)
def _ros_step(y, u, p, hg, a, Ch, m, S, piv, hJq, U, ytmp, g, r):
    """One ROS34PW2 step in place on y (8,), with the factorisation from _factor.

    Stage s solves (I − hγ J) U_s = hγ (g(y + Σ a_sj U_j) + Σ (c_sj / h) U_j) by
    blocks: S U_v = r_v + hγ J_q r_q, then U_q = r_q + hγ U_v.
    """
    for s in range(4):
        for k in range(8):
            acc = y[k]
            for j in range(s):
                acc += a[s, j] * U[j, k]
            ytmp[k] = acc
        _rhs(ytmp, u, p, g)
        for k in range(8):
            acc = g[k]
            for j in range(s):
                acc += Ch[s, j] * U[j, k]
            r[k] = hg * acc
        for i in range(4):
            acc = r[4 + i]
            for j in range(4):
                acc += hJq[i, j] * r[j]
            r[4 + i] = acc
        _solve4(S, piv, r, 4)
        for i in range(4):
            U[s, i] = r[i] + hg * r[4 + i]
            U[s, 4 + i] = r[4 + i]
    for k in range(8):
        acc = y[k]
        for j in range(4):
            acc += m[j] * U[j, k]
        y[k] = acc


@nb.njit(cache=True)
def _rk4_step(y, u, p, h, k1, k2, k3, k4, ytmp):
    _rhs(y, u, p, k1)
    for i in range(8):
        ytmp[i] = y[i] + 0.5 * h * k1[i]
    _rhs(ytmp, u, p, k2)
    for i in range(8):
        ytmp[i] = y[i] + 0.5 * h * k2[i]
    _rhs(ytmp, u, p, k3)
    for i in range(8):
        ytmp[i] = y[i] + h * k3[i]
    _rhs(ytmp, u, p, k4)
    for i in range(8):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@nb.njit(cache=True)
def _one(y, u, p, h, nsteps, record, out, method, gam, a, C, m, jac_every):
    """Integrate one sample; write states at the recorded step indices. Returns ok."""
    J = np.empty((8, 8))
    S = np.empty((4, 4))
    hJq = np.empty((4, 4))
    piv = np.empty(4, dtype=np.int64)
    U = np.empty((4, 8))
    ytmp = np.empty(8)
    g = np.empty(8)
    r = np.empty(8)
    k2 = np.empty(8)
    k3 = np.empty(8)
    k4 = np.empty(8)
    Ch = C / h
    hg = h * gam
    nrec = record.shape[0]
    ri = 0
    while ri < nrec and record[ri] == 0:
        out[ri, :] = y
        ri += 1
    for step in range(1, nsteps + 1):
        if method == 0:
            if (step - 1) % jac_every == 0:
                _factor(y, u, p, hg, J, S, piv, hJq)
            _ros_step(y, u, p, hg, a, Ch, m, S, piv, hJq, U, ytmp, g, r)
        else:
            _rk4_step(y, u, p, h, g, k2, k3, k4, ytmp)
        finite = True
        for k in range(8):
            if not math.isfinite(y[k]):
                finite = False
        if not finite:
            for j in range(ri, nrec):
                out[j, :] = np.nan
            return False
        while ri < nrec and record[ri] == step:
            out[ri, :] = y
            ri += 1
    return True


@nb.njit(cache=True, parallel=True)
def _batch(y0, u, p, h, nsteps, record, out, ok, method, gam, a, C, m, jac_every):
    n = u.shape[0]
    for i in nb.prange(n):
        y = y0[i].copy()
        ok[i] = _one(y, u[i], p, h, nsteps, record, out[i], method, gam, a, C, m, jac_every)


class Rollout:
    """Result of :func:`rollout`.

    Attributes
    ----------
    end : ndarray, shape (N, 8)
        States at the end of the horizon (NaN rows where the sample diverged).
    at : dict[float, ndarray]
        States at the requested fractions of the horizon, each (N, 8).
    ok : ndarray of bool, shape (N,)
        False where the state became non-finite (the sample diverged).
    """

    def __init__(self, end, at, ok):
        self.end, self.at, self.ok = end, at, ok


_METHODS = {"ros34pw2": 0, "rk4": 1}


def set_threads(n: int | None) -> None:
    """Number of numba threads for :func:`rollout` (None: all cores)."""
    nb.set_num_threads(nb.config.NUMBA_NUM_THREADS if n is None else int(n))


def rollout(y0, u, duration: float, params: Params, steps: int | None = None,
            fractions=(), method: str = "ros34pw2", full: bool = False, jac_every: int = 1):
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
        Fixed steps over the horizon. Default: :data:`DEFAULT_STEPS` per 20 ms
        (h = 20 µs), the accurate setting (scaled error ≤ 1e-5 against Radau at
        rtol 1e-11, see the tests and the benchmark).
    fractions : sequence of float in (0, 1]
        Also return the states at these fractions of the horizon (e.g. 0.25);
        ``steps × fraction`` must be an integer.
    method : {"ros34pw2", "rk4"}
        The L-stable Rosenbrock–W scheme (default), or classical RK4 (only
        stable for h below about 2.8/|λ_fast|; kept for the benchmark).
    full : bool
        Return a :class:`Rollout` (end, fractions, ok) instead of the end states.
    jac_every : int
        Re-evaluate the Jacobian every ``jac_every`` steps (default every step).
        ROS34PW2 is a W-method: it keeps order 3 with any approximation of the
        Jacobian, and stays stable as long as the stiff joint mode is captured,
        which a Jacobian from the rollout's start does (the stiff mode depends on
        the flexion φ − θ, which the damper holds nearly still). The controller's
        screening re-evaluates it every :data:`SCREEN_JAC_EVERY` steps: one Jacobian
        per rollout at the default :data:`SCREEN_STEPS` (docs/decisions.md §D13).

    Returns
    -------
    ndarray, shape (N, 8), or Rollout
        End states; rows of diverged samples are NaN (``Rollout.ok`` is False).

    Examples
    --------
    >>> import numpy as np
    >>> from moth.model import params
    >>> from moth.integrate import rollout
    >>> y0 = np.array([0, 0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0])
    >>> end = rollout(y0, np.zeros((1, 4)), 0.02, params(), steps=200)
    >>> round(float(end[0, 1]), 4)  # free fall: y = −g t²/2
    -0.196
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
    if steps is None:
        steps = max(1, round(DEFAULT_STEPS * duration / 0.02))
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps: expected a positive integer, got {steps!r}")
    if int(jac_every) != jac_every or jac_every < 1:
        raise ValueError(f"jac_every: expected a positive integer, got {jac_every!r}")
    steps = int(steps)
    rec = []
    for f in fractions:
        k = f * steps
        if not (0 < f <= 1) or abs(k - round(k)) > 1e-9:
            raise ValueError(f"fractions: {f!r} × steps ({steps}) must be an integer step in (0, steps]")
        rec.append(round(k))
    rec.append(steps)
    order = np.argsort(rec, kind="stable")
    record = np.array(sorted(rec), dtype=np.int64)
    out = np.empty((n, len(record), 8))
    ok = np.empty(n, dtype=np.bool_)
    gam, a, C, m = ROS34PW2
    _batch(y0, body_controls(u), constants(params), duration / steps, steps, record, out, ok,
           _METHODS[method], gam, a, C, m, int(jac_every))
    by_slot = {}
    for slot, idx in enumerate(order):
        by_slot[idx] = out[:, slot, :]
    end = by_slot[len(rec) - 1]
    if not full:
        return end
    at = {f: by_slot[i] for i, f in enumerate(fractions)}
    return Rollout(end, at, ok)


nb.config.CACHE_DIR = _PREVIOUS_CACHE_DIR

if os.environ.get("MOTH_THREADS"):
    set_threads(int(os.environ["MOTH_THREADS"]))
