"""Batch semantics of moth.dynamics: bitwise batch = loop, leading shapes, broadcasting, rest."""

from __future__ import annotations

import numpy as np
import pytest
from sampling import random_samples

from moth import dynamics
from moth.model import params


def _samples(seed, n):
    return random_samples(seed, n)


@pytest.fixture(scope="module")
def p():
    return params("fs", "regular")


def test_rhs_batch_equals_single_calls_bitwise(p):
    """One (2500, 8) rhs call equals 2500 single-sample calls bit for bit."""
    y, u = _samples(seed=31, n=2500)
    batch = dynamics.rhs(y, u, p)
    single = np.array([dynamics.rhs(y[i], u[i], p) for i in range(len(y))])
    assert batch.shape == (2500, 8)
    assert np.array_equal(batch, single)


def test_jacobian_batch_equals_single_calls_bitwise(p):
    """One (2500, 8) jacobian call equals 2500 single-sample calls bit for bit."""
    y, u = _samples(seed=32, n=2500)
    batch = dynamics.jacobian(y, u, p)
    single = np.array([dynamics.jacobian(y[i], u[i], p) for i in range(len(y))])
    assert batch.shape == (2500, 8, 8)
    assert np.array_equal(batch, single)


def test_forcing_and_mass_matrix_batch_equal_single_calls(p):
    """forcing and mass_matrix batch results equal per-sample calls bit for bit."""
    y, u = _samples(seed=33, n=300)
    f = dynamics.forcing(y, u, p)
    M = dynamics.mass_matrix(y[:, :4], p)
    assert np.array_equal(f, np.array([dynamics.forcing(a, b, p) for a, b in zip(y, u)]))
    assert np.array_equal(M, np.array([dynamics.mass_matrix(a[:4], p) for a in y]))


def test_leading_shape_3_4(p):
    """y and u of shape (3, 4, ·) give results of shape (3, 4, ·) equal to the flat batch."""
    y, u = _samples(seed=34, n=12)
    r = dynamics.rhs(y.reshape(3, 4, 8), u.reshape(3, 4, 4), p)
    J = dynamics.jacobian(y.reshape(3, 4, 8), u.reshape(3, 4, 4), p)
    assert r.shape == (3, 4, 8) and J.shape == (3, 4, 8, 8)
    assert np.array_equal(r.reshape(12, 8), dynamics.rhs(y, u, p))
    assert np.array_equal(J.reshape(12, 8, 8), dynamics.jacobian(y, u, p))
    T, V = dynamics.energy(y.reshape(3, 4, 8), p)
    assert T.shape == V.shape == (3, 4)
    pc, pd, pdamp = dynamics.power(y.reshape(3, 4, 8), u.reshape(3, 4, 4), p)
    assert pc.shape == pd.shape == pdamp.shape == (3, 4)


def test_broadcast_many_states_one_control(p):
    """y (5, 8) with u (4,) broadcasts: row i equals the call with y[i] and u."""
    y, u = _samples(seed=35, n=5)
    r = dynamics.rhs(y, u[0], p)
    J = dynamics.jacobian(y, u[0], p)
    assert r.shape == (5, 8) and J.shape == (5, 8, 8)
    for i in range(5):
        assert np.array_equal(r[i], dynamics.rhs(y[i], u[0], p))
        assert np.array_equal(J[i], dynamics.jacobian(y[i], u[0], p))


def test_broadcast_one_state_many_controls(p):
    """y (8,) with u (5, 4) broadcasts: row i equals the call with y and u[i]."""
    y, u = _samples(seed=36, n=5)
    r = dynamics.rhs(y[0], u, p)
    J = dynamics.jacobian(y[0], u, p)
    assert r.shape == (5, 8) and J.shape == (5, 8, 8)
    for i in range(5):
        assert np.array_equal(r[i], dynamics.rhs(y[0], u[i], p))
        assert np.array_equal(J[i], dynamics.jacobian(y[0], u[i], p))
    # Rows really differ (the controls were not ignored).
    assert not np.array_equal(r[0], r[1])


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
def test_finite_at_rest_with_drag(abdomen):
    """At zero velocity, drag on: rhs and jacobian are finite (no 0/0 in the Stokes term).

    Also with only one velocity component zero, and the drag force itself is zero at
    rest, so rhs equals the drag-free rhs there.
    """
    p = params("fa", abdomen)
    assert p.drag
    rng = np.random.default_rng(37)
    n = 50
    y = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-2 * np.pi, 2 * np.pi, (n, 2)),
                         np.zeros((n, 4))])
    _, u = _samples(seed=38, n=n)
    u[:10] = 0.0
    with np.errstate(all="raise"):
        r = dynamics.rhs(y, u, p)
        J = dynamics.jacobian(y, u, p)
        y1 = y.copy()
        y1[:, 5] = 3.0  # ẋ = 0 exactly, ẏ ≠ 0
        r1 = dynamics.rhs(y1, u, p)
        J1 = dynamics.jacobian(y1, u, p)
    for a in (r, J, r1, J1):
        assert np.all(np.isfinite(a))
    np.testing.assert_allclose(r, dynamics.rhs(y, u, params("fa", abdomen, drag=False)),
                               rtol=1e-14, atol=0)
    # Free fall at rest with no controls, abdomen and head-thorax held in line by the
    # spring at its rest angle: ÿ = −g.
    y0 = np.array([0, 0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0], dtype=float)
    r0 = dynamics.rhs(y0, np.zeros(4), p)
    np.testing.assert_allclose(r0[5], -p.g, rtol=1e-14)
    np.testing.assert_allclose(r0[[4, 6, 7]], 0.0, atol=1e-9)
