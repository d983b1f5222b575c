"""Derivatives of the generated code against finite differences, and the kernels.

The reference derivatives are 4th-order (Richardson-extrapolated) central
differences of the generated ``rhs`` / ``forcing`` themselves, so these tests
check the symbolic differentiation and its emission, not the physics (that is
test_independent_derivation.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from moth.generated import kernels
from moth.generated import linear as glinear
from sampling import random_samples

from moth import dynamics
from moth.model import params

RTOL = 1e-6


def _samples(seed, n):
    return random_samples(seed, n)


def _steps(a, angle_like):
    """Per-column step: 1e-3 for angles (and positions), 1e-3 · max(1, |a|) otherwise."""
    h = np.where(angle_like, 1e-3, 1e-3 * np.maximum(1.0, np.abs(a)))
    return h


EPS = np.finfo(np.float64).eps
#: Rounding of one evaluation of the generated code, in ulps of the largest output
#: of that sample: all outputs come from one joint solve M⁻¹ f, so a small output
#: (a near-cancellation) carries the rounding of the large ones; its intermediate
#: terms can exceed even those, hence 1e3 ulp.
ULPS = 1e3


def _fd(fun, a, angle_like, blocks=None):
    """(∂fun/∂a, noise): Richardson-extrapolated central differences, shape (n, m, k).

    ``noise`` bounds the rounding part of the difference quotient,
    ULPS · eps · max |fun(a)| / h_j, the max over the output's block (the rows
    computed together: for rhs, q̇ and q̈); the truncation part is O(h⁴) ≈ 1e-12 relative.
    """
    k = a.shape[1]
    g = np.abs(fun(a))
    g0 = np.empty_like(g)
    for blk in blocks or [slice(None)]:
        g0[:, blk] = g[:, blk].max(axis=-1, keepdims=True)
    cols, noise = [], []
    for j in range(k):
        h = _steps(a[:, j], angle_like[j])
        e = np.zeros_like(a)
        e[:, j] = h

        def d(s, e=e, h=h):
            return (fun(a + s * e) - fun(a - s * e)) / (2 * s * h)[:, None]

        cols.append((4 * d(1) - d(2)) / 3)
        noise.append(ULPS * EPS * g0 / h[:, None])
    return np.stack(cols, axis=-1), np.stack(noise, axis=-1)


def _assert_close(got, want_noise, rtol=RTOL):
    """Entry-wise |got − want| ≤ rtol · |want| + noise (the finite-difference rounding bound)."""
    want, noise = want_noise
    bound = rtol * np.abs(want) + noise
    bad = np.abs(got - want) > bound
    assert not bad.any(), (
        f"{bad.sum()} entries off, e.g. sample/row/col {np.argwhere(bad)[0]}: "
        f"got {got[bad][0]!r}, want {want[bad][0]!r}")


def _neg(t):
    return -t[0], t[1]


STATE_ANGLE_LIKE = [True] * 4 + [False] * 4
RHS_BLOCKS = [slice(0, 4), slice(4, 8)]


@pytest.mark.parametrize("treatment,abdomen", [("fa", "regular"), ("us", "reduced")])
def test_jacobian_matches_finite_differences(treatment, abdomen):
    """jacobian(y, u) = ∂rhs/∂y to 1e-6 relative at 200 random states and controls."""
    p = params(treatment, abdomen)
    y, u = _samples(seed=21, n=200)
    J = dynamics.jacobian(y, u, p)
    J_fd = _fd(lambda yy: dynamics.rhs(yy, u, p), y, STATE_ANGLE_LIKE, RHS_BLOCKS)
    assert J.shape == (200, 8, 8)
    _assert_close(J, J_fd)


@pytest.mark.parametrize("speed", [(0.5, 2.0), (2.0, 300.0)], ids=["stokes", "fast"])
def test_drag_block_of_jacobian_resolved(speed):
    """∂q̈/∂(ẋ, ẏ), the drag block, matches finite differences where they resolve it.

    At random states and controls the drag derivatives are ~1e-9 of the row's size and
    drown in rounding; here u = 0, θ̇ = φ̇ = 0 and the spring is relaxed, so the rows are
    ~g in size and the rounding allowance is < 1e-4 of the main drag entries ∂ẍ/∂ẋ and
    ∂ÿ/∂ẏ, which are thereby checked to ~1e-6 (Stokes regime ~1 cm/s and fast flight).
    """
    p = params("fa", "regular")
    rng = np.random.default_rng(2)
    n = 100
    th = rng.uniform(-2 * np.pi, 2 * np.pi, n)
    v = rng.uniform(*speed, (n, 2)) * rng.choice([-1.0, 1.0], (n, 2))
    y = np.column_stack([rng.uniform(-5, 5, (n, 2)), th, th + np.pi + p.beta_rest, v,
                         np.zeros((n, 2))])
    u = np.zeros((n, 4))
    J = dynamics.jacobian(y, u, p)
    want, noise = _fd(lambda yy: dynamics.rhs(yy, u, p), y, [True] * 8, RHS_BLOCKS)
    _assert_close(J, (want, noise))
    for i in (4, 5):
        assert np.all(noise[:, i, i] < 1e-4 * np.abs(J[:, i, i]))


@pytest.mark.parametrize("treatment,abdomen", [("fs", "regular"), ("ua", "reduced")])
def test_linearization_matches_finite_differences(treatment, abdomen):
    """linearization gives M = mass_matrix, C = −∂f/∂q̇, K = −∂f/∂q, B = ∂f/∂u."""
    p = params(treatment, abdomen)
    pv = p.vector
    y, u = _samples(seed=23, n=200)
    M, C, K, B = glinear.linearization(y, u, pv)

    np.testing.assert_array_equal(M, dynamics.mass_matrix(y[:, :4], p))

    def f_of_q(q):
        return dynamics.forcing(np.concatenate([q, y[:, 4:]], axis=-1), u, p)

    def f_of_qd(qd):
        return dynamics.forcing(np.concatenate([y[:, :4], qd], axis=-1), u, p)

    _assert_close(K, _neg(_fd(f_of_q, y[:, :4], [True] * 4)))
    _assert_close(C, _neg(_fd(f_of_qd, y[:, 4:], [False] * 4)))
    _assert_close(B, _fd(lambda uu: dynamics.forcing(y, uu, p), u, [False, True, False, False]))


def test_linearization_at_rest_pose_has_spring_and_damper():
    """At the modal pose (θ = π/4, φ = 5π/4, at rest) C and K carry η and κ where A.24–A.25 put them."""
    p = params("fa", "regular")
    y = np.array([0, 0, np.pi / 4, 5 * np.pi / 4, 0, 0, 0, 0], dtype=float)
    _, C, K, _ = glinear.linearization(y, np.zeros(4), p.vector)
    np.testing.assert_allclose(C[2:, 2:], p.eta * np.array([[1, -1], [-1, 1]]), rtol=1e-14)
    # K_θθ = κ − m1 g L1 sin θ, K_φφ = κ − m2 g L2 sin φ, K_θφ = −κ (from A.24–A.25).
    want = np.array([[p.kappa - p.m1 * p.g * p.L1 * np.sin(np.pi / 4), -p.kappa],
                     [-p.kappa, p.kappa - p.m2 * p.g * p.L2 * np.sin(5 * np.pi / 4)]])
    np.testing.assert_allclose(K[2:, 2:], want, rtol=1e-13)


def kernel_functions(pv):
    """(rhs(y, u), jac(y, u)) for one sample through the single-sample kernels.

    The kernels take constants_kernel(p) → c and body-frame controls
    u_b = (F cos α, F sin α, τ_abdo, τ_wing).
    """
    c = np.full(kernels.N_CONSTANTS, np.nan)
    kernels.constants_kernel(pv, c)

    def prep(u):
        return np.array([u[0] * np.cos(u[1]), u[0] * np.sin(u[1]), u[2], u[3]]), c

    def rhs(y, u):
        ub, k = prep(u)
        out = np.full(8, np.nan)
        kernels.rhs_kernel(y, ub, k, out)
        return out

    def jac(y, u):
        ub, k = prep(u)
        out = np.full((8, 8), np.nan)
        kernels.jacobian_kernel(y, ub, k, out)
        return out

    return rhs, jac


@pytest.mark.parametrize("treatment,abdomen", [("fa", "regular"), ("us", "reduced")])
def test_kernels_equal_batch(treatment, abdomen):
    """rhs_kernel and jacobian_kernel (plain Python, one sample) equal the batch functions.

    To 1e-13 of each sample's largest entry: the kernels may be a rearranged but
    exact rewrite of the same expressions, so equality holds to rounding, not bits.
    """
    p = params(treatment, abdomen)
    k_rhs, k_jac = kernel_functions(p.vector)
    y, u = _samples(seed=24, n=200)
    y[:5, 4:] = 0.0  # include states at rest
    ydot = dynamics.rhs(y, u, p)
    jac = dynamics.jacobian(y, u, p)
    for i in range(len(y)):
        np.testing.assert_allclose(k_rhs(y[i], u[i]), ydot[i], rtol=1e-13,
                                   atol=1e-13 * np.abs(ydot[i]).max())
        np.testing.assert_allclose(k_jac(y[i], u[i]), jac[i], rtol=1e-13,
                                   atol=1e-13 * np.abs(jac[i]).max())
