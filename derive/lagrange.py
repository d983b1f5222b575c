"""Euler–Lagrange equations (A.1) of the moth: M(q) q̈ = f(q, q̇, u).

For each coordinate q_i,

    d/dt ∂T*/∂q̇_i − ∂T*/∂q_i + ∂V/∂q_i + ∂D/∂q̇_i = e_i,

with d/dt ∂T*/∂q̇_i = Σ_j ∂²T*/∂q̇_i∂q̇_j q̈_j + Σ_j ∂²T*/∂q̇_i∂q_j q̇_j, so that
M_ij = ∂²T*/∂q̇_i∂q̇_j and f collects everything else. The first-order form is
ẏ = g(y, u) = (q̇, M⁻¹ f) for y = (q, q̇), and ∂g/∂y is its Jacobian.
"""

import sympy as sp

from derive.model import dissipation, efforts, kinetic_coenergy, potential
from derive.symbols import QD, STATE, Q

__all__ = ["accelerations", "equations_of_motion", "first_order", "state_jacobian"]


def equations_of_motion(frame="polar"):
    """Return (M, f) with M(q) q̈ = f(q, q̇, u), both derived from T*, V, D and e.

    ``frame`` selects how the wing force enters (see :func:`derive.model.control_efforts`).
    """
    T, V, D, e = kinetic_coenergy(), potential(), dissipation(), efforts(frame)
    n = len(Q)
    M = sp.zeros(n, n)
    f = sp.zeros(n, 1)
    for i in range(n):
        dT_dqd = sp.diff(T, QD[i])
        for j in range(n):
            M[i, j] = sp.simplify(sp.diff(dT_dqd, QD[j]))
        velocity_terms = sum(sp.diff(dT_dqd, Q[j]) * QD[j] for j in range(n))
        f[i] = (e[i] - velocity_terms + sp.diff(T, Q[i]) - sp.diff(V, Q[i])
                - sp.diff(D, QD[i]))
        f[i] = sp.expand(f[i])
    return M, f


def accelerations(M, f):
    """q̈ = M⁻¹ f, solved symbolically.

    M has the block form [[A, B], [Bᵀ, J]] with A = (m1 + m2) I diagonal. The
    solve eliminates the translations first: the angular accelerations solve
    S ω̇ = f_ang − Bᵀ A⁻¹ f_tr with the 2 × 2 Schur complement S = J − Bᵀ A⁻¹ B
    (simplified with trigsimp, which turns sin θ sin φ + cos θ cos φ into
    cos(θ − φ)), then ẍ = A⁻¹ (f_tr − B ω̇). The equations are checked against
    an independent derivation in the tests.
    """
    A, Bm, J = M[:2, :2], M[:2, 2:], M[2:, 2:]
    if any(A[i, j] != 0 for i in range(2) for j in range(2) if i != j):
        raise ValueError("expected a diagonal translational block of M")
    A_inv = sp.diag(*[1 / A[i, i] for i in range(2)])
    schur = (J - Bm.T * A_inv * Bm).applyfunc(sp.trigsimp)
    rhs_angles = f[2:, :] - Bm.T * A_inv * f[:2, :]
    det = sp.factor(schur.det())
    adj = schur.adjugate()
    angles = (adj * rhs_angles) / det
    trans = A_inv * (f[:2, :] - Bm * angles)
    return sp.Matrix.vstack(trans, angles)


def first_order(M, f):
    """g(y, u) = (q̇, M⁻¹ f)."""
    qdd = accelerations(M, f)
    return sp.Matrix(list(QD) + list(qdd))


def state_jacobian(g):
    """∂g/∂y, an 8 × 8 matrix."""
    return g.jacobian(sp.Matrix(STATE))
