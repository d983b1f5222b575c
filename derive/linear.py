"""Linearisation of M(q) q̈ = f(q, q̇, u) about an operating point (q₀, q̇₀, u₀).

    M(q₀) δq̈ + C δq̇ + K δq = B δu,   C = −∂f/∂q̇,  K = −∂f/∂q,  B = ∂f/∂u,

all evaluated at the operating point, which stays symbolic (the generated
function takes any state and control). K here is the partial derivative of f
only: the term (∂M/∂q · q̈₀) δq, which vanishes at an equilibrium (q̈₀ = 0), is
not part of K; the runtime documents how it treats a non-equilibrium pose.
"""

import sympy as sp

from derive.symbols import QD, Q, U

__all__ = ["linearize"]


def linearize(M, f):
    """Return (M, C, K, B) as SymPy matrices in the state and control symbols."""
    C = -f.jacobian(sp.Matrix(QD))
    K = -f.jacobian(sp.Matrix(Q))
    B = f.jacobian(sp.Matrix(U))
    return M, C, K, B
