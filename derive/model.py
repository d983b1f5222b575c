"""Energies and generalized efforts of the two-body moth (paper appendix A.6–A.21).

Everything is built from positions and velocities, not typed-in equations of
motion: the Euler–Lagrange step (:mod:`derive.lagrange`) differentiates these.

Conventions (docs/decisions.md §D3 drag, §D4 coordinates, masses and the spring):

- (x, y) is the thorax–abdomen joint; θ and φ are the head-thorax and abdomen
  angles from +x. Centres: r1 = (x, y) + L1 (cos θ, sin θ) (A.6) and
  r2 = (x, y) + L2 (cos φ, sin φ) (A.7).
- The wing force F acts at r3 = (x, y) + L3 (cos θ, sin θ), at angle α to the
  head-thorax axis, i.e. along (cos(θ + α), sin(θ + α)).
- τ_abdo acts on the head-thorax (+) and the abdomen (−); τ_wing on the
  head-thorax only.
- Drag: each body is a sphere of radius b_k (S_k = π b_k²) moving with the joint
  velocity; per axis the force is −½ ρ S_k C_d,k |ẋ| ẋ (same in y) with
  C_d,k = 24/Re_k + 6/(1 + √Re_k) + 0.4 and Re_k = ρ |v| 2 b_k / μ. The Stokes
  term 24/Re_k is kept in the Stokes-finite form 12 μ/(ρ b_k) · ẋ |ẋ| / |v|,
  with |v| = √(ẋ² + ẏ² + v_eps²) so nothing divides by zero at rest.
"""

import sympy as sp

from derive.symbols import QD, U_BODY, P, Q, U

__all__ = [
    "control_efforts",
    "dissipation",
    "drag_efforts",
    "efforts",
    "kinetic_coenergy",
    "positions",
    "potential",
]

x, y, th, ph = Q
xd, yd, thd, phd = QD
F, alpha, tau_abdo, tau_wing = U


def _velocity(r):
    """Time derivative of a position vector along q̇ (chain rule)."""
    return sp.Matrix([sum(sp.diff(c, qi) * qdi for qi, qdi in zip(Q, QD)) for c in r])


def positions():
    """Centres of the head-thorax, the abdomen and the wing-force point (A.6, A.7)."""
    r1 = sp.Matrix([x + P["L1"] * sp.cos(th), y + P["L1"] * sp.sin(th)])
    r2 = sp.Matrix([x + P["L2"] * sp.cos(ph), y + P["L2"] * sp.sin(ph)])
    r3 = sp.Matrix([x + P["L3"] * sp.cos(th), y + P["L3"] * sp.sin(th)])
    return r1, r2, r3


def kinetic_coenergy():
    """T* = ½ m1 |ṙ1|² + ½ I1 θ̇² + ½ m2 |ṙ2|² + ½ I2 φ̇² (A.10)."""
    r1, r2, _ = positions()
    v1, v2 = _velocity(r1), _velocity(r2)
    return (sp.Rational(1, 2) * P["m1"] * v1.dot(v1) + sp.Rational(1, 2) * P["I1"] * thd**2
            + sp.Rational(1, 2) * P["m2"] * v2.dot(v2) + sp.Rational(1, 2) * P["I2"] * phd**2)


def potential():
    """V = ½ κ (β − β_rest)² + m1 g y1 + m2 g y2 with β = φ − θ − π (A.12)."""
    r1, r2, _ = positions()
    beta = ph - th - sp.pi
    return (sp.Rational(1, 2) * P["kappa"] * (beta - P["beta_rest"]) ** 2
            + P["m1"] * P["g"] * r1[1] + P["m2"] * P["g"] * r2[1])


def dissipation():
    """Rayleigh dissipation D = ½ η (φ̇ − θ̇)² (A.13)."""
    return sp.Rational(1, 2) * P["eta"] * (phd - thd) ** 2


def _generalized(force, point):
    """Generalized force of a planar force acting at a point: Q_i = F · ∂r/∂q_i."""
    return sp.Matrix([force.dot(sp.diff(point, qi)) for qi in Q])


def control_efforts(frame="polar"):
    """Generalized efforts of the wing force and the two torques (virtual work, A.14–A.17).

    ``frame="polar"`` takes the force as (F, α); ``frame="body"`` as its body-frame
    components (Fx, Fy) = (F cos α, F sin α) along and across the head-thorax axis,
    the same force F (cos(θ + α), sin(θ + α)) = Fx e_axis + Fy e_perp.
    """
    _, _, r3 = positions()
    if frame == "polar":
        wing = sp.Matrix([F * sp.cos(th + alpha), F * sp.sin(th + alpha)])
    elif frame == "body":
        fx, fy = U_BODY[0], U_BODY[1]
        wing = sp.Matrix([fx * sp.cos(th) - fy * sp.sin(th), fx * sp.sin(th) + fy * sp.cos(th)])
    else:
        raise ValueError(f"frame: expected 'polar' or 'body', got {frame!r}")
    q_force = _generalized(wing, r3)
    # A torque τ on a body with angle ψ does virtual work τ δψ.
    q_torque = sp.Matrix([0, 0, tau_abdo + tau_wing, -tau_abdo])
    return (q_force + q_torque).applyfunc(sp.expand_trig).applyfunc(sp.simplify)


def speed():
    """Regularised joint speed |v| = √(ẋ² + ẏ² + v_eps²)."""
    return sp.sqrt(xd**2 + yd**2 + P["v_eps"] ** 2)


def drag_coefficient_times_speed(b, comp):
    """C_d(Re) |c| c for one velocity component c of a sphere of radius b, Stokes-finite."""
    rho, mu = P["rho_air"], P["mu_air"]
    v = speed()
    re = rho * v * 2 * b / mu
    stokes = 12 * mu / (rho * b) * comp * sp.Abs(comp) / v  # (24/Re) |c| c
    return stokes + (6 / (1 + sp.sqrt(re)) + sp.Rational(2, 5)) * sp.Abs(comp) * comp


def drag_efforts():
    """Generalized efforts of the sphere drag on both bodies, applied at the joint."""
    rho = P["rho_air"]
    fx = 0
    fy = 0
    for b in (P["b1"], P["b2"]):
        s = sp.pi * b**2
        fx += -sp.Rational(1, 2) * rho * s * drag_coefficient_times_speed(b, xd)
        fy += -sp.Rational(1, 2) * rho * s * drag_coefficient_times_speed(b, yd)
    joint = sp.Matrix([x, y])
    return P["drag"] * _generalized(sp.Matrix([fx, fy]), joint)


def efforts(frame="polar"):
    """All generalized applied efforts e_q (controls + drag)."""
    return control_efforts(frame) + drag_efforts()
