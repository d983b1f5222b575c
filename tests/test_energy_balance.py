"""Energy bookkeeping of the generated model: conservation and the power balance.

E = T* + V from ``moth.dynamics.energy``; ``moth.dynamics.power`` returns
(P_controls, P_drag, P_damping) with dE/dt = P_controls + P_drag − P_damping.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from moth.generated import kernels
from sampling import random_samples
from scipy.integrate import solve_ivp

from moth import dynamics
from moth.model import params


def _kernel_rhs(p, u):
    """f(t, y) through the single-sample rhs kernel (equal to dynamics.rhs, see
    test_jacobian.py), ~5x faster than the batch function on one state. Handles both
    kernel interfaces: (state, u, p, out) and constants_kernel + body-frame controls."""
    if hasattr(kernels, "constants_kernel"):
        k = np.empty(kernels.N_CONSTANTS)
        kernels.constants_kernel(p.vector, k)
        uk = np.array([u[0] * np.cos(u[1]), u[0] * np.sin(u[1]), u[2], u[3]])
    else:
        k, uk = p.vector, np.asarray(u, dtype=float)

    def f(t, y):
        out = np.empty(8)
        kernels.rhs_kernel(y, uk, k, out)
        return out

    return f


def _total(y, p):
    T, V = dynamics.energy(y, p)
    return T + V


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
def test_conservative_motion_keeps_energy(abdomen):
    """With F = τ = 0, no drag and η = 0, a 1 s DOP853 run keeps T* + V constant to 1e-8.

    Relative to max_t T*(t): gravity turns potential into kinetic energy, so the
    kinetic energy reached is the size of the terms whose sum must stay constant.
    """
    p = params("fa", abdomen, drag=False, eta=0.0)
    u = np.zeros(4)
    y0 = np.array([0.3, -0.2, math.pi / 2 + 0.3, 3 * math.pi / 2 - 0.4, 40.0, -25.0, 12.0, -30.0])

    f = _kernel_rhs(p, u)

    sol = solve_ivp(f, (0.0, 1.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=False)
    assert sol.success, sol.message
    E = _total(sol.y.T, p)
    T, _ = dynamics.energy(sol.y.T, p)
    scale = max(np.abs(T).max(), abs(E[0]))
    assert np.abs(E - E[0]).max() <= 1e-8 * scale
    # The run is not trivial: the bodies swing and fall.
    assert np.ptp(sol.y[2]) > 0.1 and np.ptp(sol.y[3]) > 0.1 and sol.y[1, -1] < -100


def _samples(seed, n):
    return random_samples(seed, n)


def _grad_energy(y, p):
    """∂E/∂y by 4th-order (Richardson) central differences.

    E is trigonometric in θ, φ and linear in y: step 1e-3 (truncation ~h⁴/30 of E).
    E is quadratic in the velocities, where a central difference is exact up to
    rounding whatever the step: step 0.1 · max(1, |y_i|) keeps the rounding small.
    """
    grad = np.empty_like(y)
    for i in range(y.shape[-1]):
        h = np.full(len(y), 1e-3) if i < 4 else 0.1 * np.maximum(1.0, np.abs(y[:, i]))
        e = np.zeros_like(y)
        e[:, i] = h

        def d(k, e=e, h=h):
            return (_total(y + k * e, p) - _total(y - k * e, p)) / (2 * k * h)

        grad[:, i] = (4 * d(1) - d(2)) / 3
    return grad


@pytest.mark.parametrize("treatment,abdomen", [("fa", "regular"), ("fs", "reduced"), ("us", "regular")])
def test_power_balance(treatment, abdomen):
    """dE/dt = ∇E · ẏ equals P_controls + P_drag − P_damping at random states and controls.

    Tolerance 1e-9 of the sum of the magnitudes of all terms (Σ|∂E/∂y_i ẏ_i| + |P_c| +
    |P_drag| + |P_damp|): the balance is a cancellation among terms of that size,
    and the finite-difference gradient carries ~1e-12 relative rounding/truncation
    error (measured ≤ 1e-11 here). Changing η by 1e-4 alone already breaks it by 5e-5.
    """
    p = params(treatment, abdomen)
    y, u = _samples(seed=3, n=300)
    ydot = dynamics.rhs(y, u, p)
    terms = _grad_energy(y, p) * ydot
    dEdt = terms.sum(axis=-1)
    pc, pd, pdamp = dynamics.power(y, u, p)
    scale = np.abs(terms).sum(axis=-1) + np.abs(pc) + np.abs(pd) + np.abs(pdamp)
    assert np.all(np.abs(dEdt - (pc + pd - pdamp)) <= 1e-9 * scale)


def test_power_terms_individually():
    """P_damping = η (φ̇ − θ̇)², P_drag ≤ 0 (and = F_drag · ẋ_joint), P_controls = F·ṙ3 + torques·ω."""
    p = params("fs", "regular")
    y, u = _samples(seed=5, n=500)
    pc, pd, pdamp = dynamics.power(y, u, p)
    th, xd, yd, thd, phd = y[:, 2], y[:, 4], y[:, 5], y[:, 6], y[:, 7]
    F, alpha, ta, tw = u.T

    np.testing.assert_allclose(pdamp, p.eta * (phd - thd) ** 2, rtol=1e-13, atol=0)
    assert np.all(pd <= 0)
    assert np.all(pd < 0)  # nonzero joint velocity everywhere in these samples

    speed = np.sqrt(xd**2 + yd**2 + p.v_eps**2)
    want_drag = np.zeros_like(xd)
    for b in (p.b1, p.b2):
        re = p.rho_air * speed * 2 * b / p.mu_air
        cd = 24 / re + 6 / (1 + np.sqrt(re)) + 0.4
        want_drag += -0.5 * p.rho_air * np.pi * b**2 * cd * (np.abs(xd) * xd**2 + np.abs(yd) * yd**2)
    np.testing.assert_allclose(pd, want_drag, rtol=1e-12, atol=0)

    v3x = xd - p.L3 * np.sin(th) * thd
    v3y = yd + p.L3 * np.cos(th) * thd
    want_ctrl = F * (np.cos(th + alpha) * v3x + np.sin(th + alpha) * v3y) + (ta + tw) * thd - ta * phd
    mag = (np.abs(F) * np.hypot(v3x, v3y) + np.abs(ta + tw) * np.abs(thd) + np.abs(ta * phd))
    assert np.all(np.abs(pc - want_ctrl) <= 1e-12 * mag)


def test_drag_switch_removes_drag_power():
    """params(drag=False) makes P_drag exactly 0."""
    y, u = _samples(seed=9, n=50)
    _, pd, _ = dynamics.power(y, u, params(drag=False))
    assert np.array_equal(pd, np.zeros_like(pd))
