"""The generated equations of motion against an independent derivation.

The reference is built with ``sympy.physics.mechanics`` (frames, points, rigid
bodies, ``LagrangesMethod`` with a force list) and shares nothing with
``derive/`` except the physics stated in docs/decisions.md (§D2–§D4):

- r1 = (x, y) + L1 (cos θ, sin θ), r2 = (x, y) + L2 (cos φ, sin φ),
  wing force F at angle α to the head-thorax axis acting at
  r3 = (x, y) + L3 (cos θ, sin θ);
- V = ½ κ (φ − θ − π − β_rest)² + m1 g y1 + m2 g y2, D = ½ η (φ̇ − θ̇)²
  (given here as equal and opposite torques ±η (φ̇ − θ̇) on the two frames);
- τ_abdo on the head-thorax (+) and the abdomen (−), τ_wing on the head-thorax;
- sphere drag at the joint, per axis −½ ρ S_k C_d,k |ẋ| ẋ with
  C_d,k = 24/Re_k + 6/(1 + √Re_k) + 0.4, Re_k = ρ |v| 2 b_k / μ,
  |v| = √(ẋ² + ẏ² + v_eps²), times the ``drag`` switch (written in the plain
  24/Re form, not the Stokes-finite form the pipeline emits).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me
from sampling import random_samples

from moth import dynamics
from moth.model import params

N_SAMPLES = 250
RTOL = 1e-9

# Parameters as plain symbols; values are taken from Params attributes by name,
# so the parameter-vector order of the generated code is checked too.
PNAMES = ("m1", "m2", "I1", "I2", "L1", "L2", "L3", "kappa", "eta", "beta_rest", "g",
          "rho_air", "mu_air", "b1", "b2", "drag", "v_eps")


def _pvalues(p) -> list[float]:
    return [float(getattr(p, n)) for n in PNAMES]


@functools.lru_cache(maxsize=1)
def _reference():
    """Lambdified (M(q, p), f(q, q̇, u, p)) of the mechanics-module derivation."""
    m1, m2, I1, I2, L1, L2, L3, kappa, eta, beta_rest, g, rho, mu, b1, b2, drag, v_eps = (
        sp.symbols(" ".join(PNAMES), real=True))
    x, y, th, ph = me.dynamicsymbols("x y theta phi")
    F, alpha, tau_abdo, tau_wing = sp.symbols("F alpha tau_abdo tau_wing", real=True)
    t = me.dynamicsymbols._t

    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (th, N.z))   # head-thorax, A.x along its axis
    B = N.orientnew("B", "Axis", (ph, N.z))   # abdomen, B.x along its axis
    O = me.Point("O")
    O.set_vel(N, 0)
    J = O.locatenew("J", x * N.x + y * N.y)   # the joint
    J.set_vel(N, J.pos_from(O).dt(N))
    C1 = J.locatenew("C1", L1 * A.x)
    C2 = J.locatenew("C2", L2 * B.x)
    P3 = J.locatenew("P3", L3 * A.x)
    for pt, fr in ((C1, A), (C2, B), (P3, A)):
        pt.v2pt_theory(J, N, fr)

    head = me.RigidBody("head", C1, A, m1, (me.inertia(A, 0, 0, I1), C1))
    abdo = me.RigidBody("abdo", C2, B, m2, (me.inertia(B, 0, 0, I2), C2))
    flex = ph - th - sp.pi
    head.potential_energy = m1 * g * C1.pos_from(O).dot(N.y)
    abdo.potential_energy = (m2 * g * C2.pos_from(O).dot(N.y)
                             + sp.Rational(1, 2) * kappa * (flex - beta_rest) ** 2)
    L = me.Lagrangian(N, head, abdo)

    vj = J.vel(N)
    vx, vy = vj.dot(N.x), vj.dot(N.y)
    speed = sp.sqrt(vx**2 + vy**2 + v_eps**2)
    drag_force = 0 * N.x
    for b in (b1, b2):
        re = rho * speed * 2 * b / mu
        cd = 24 / re + 6 / (1 + sp.sqrt(re)) + sp.Rational(2, 5)
        s = sp.pi * b**2
        drag_force += -sp.Rational(1, 2) * rho * s * cd * (sp.Abs(vx) * vx * N.x + sp.Abs(vy) * vy * N.y)
    relative = B.ang_vel_in(N) - A.ang_vel_in(N)   # (φ̇ − θ̇) N.z
    loads = [
        (P3, F * (sp.cos(alpha) * A.x + sp.sin(alpha) * A.y)),
        (J, drag * drag_force),
        (A, (tau_abdo + tau_wing) * N.z + eta * relative),
        (B, -tau_abdo * N.z - eta * relative),
    ]
    lm = me.LagrangesMethod(L, [x, y, th, ph], forcelist=loads, frame=N)
    lm.form_lagranges_equations()
    M, f = lm.mass_matrix, lm.forcing

    qs = sp.symbols("x y theta phi", real=True)
    qds = sp.symbols("xd yd thetad phid", real=True)
    sub = {q.diff(t): s for q, s in zip((x, y, th, ph), qds)}
    sub.update({q: s for q, s in zip((x, y, th, ph), qs)})
    M, f = me.msubs(M, sub), me.msubs(f, sub)
    psyms = (m1, m2, I1, I2, L1, L2, L3, kappa, eta, beta_rest, g, rho, mu, b1, b2, drag, v_eps)
    M_fn = sp.lambdify((qs, psyms), M.tolist(), modules="math")
    f_fn = sp.lambdify((qs + qds, (F, alpha, tau_abdo, tau_wing), psyms), list(f), modules="math")
    return M_fn, f_fn


def _samples(seed: int, n: int = N_SAMPLES):
    """Random states and controls from the controller's box."""
    return random_samples(seed, n, position=20.0)


def _reference_eval(y, u, p):
    M_fn, f_fn = _reference()
    pv = _pvalues(p)
    M = np.array([np.array(M_fn(tuple(yi[:4]), pv), dtype=float) for yi in y])
    f = np.array([np.array(f_fn(tuple(yi), tuple(ui), pv), dtype=float).ravel()
                  for yi, ui in zip(y, u)])
    return M, f


CASES = [
    ("fa", "regular", {}),
    ("fa", "reduced", {}),
    ("fs", "regular", {}),
    ("us", "reduced", {}),
    ("fs", "reduced", {"drag": False}),
]


def _relerr(got, want):
    """Component-wise relative error |got − want| / |want| (want is never 0 here)."""
    return np.abs(got - want) / np.abs(want)


@pytest.mark.parametrize("treatment,abdomen,extra", CASES,
                         ids=[f"{t}-{a}{'-nodrag' if e else ''}" for t, a, e in CASES])
def test_rhs_mass_matrix_forcing_match_mechanics(treatment, abdomen, extra):
    """mass_matrix, forcing and rhs equal the sympy.physics.mechanics derivation to 1e-9 relative."""
    p = params(treatment, abdomen, **extra)
    y, u = _samples(seed=100 + CASES.index((treatment, abdomen, extra)))
    M_ref, f_ref = _reference_eval(y, u, p)
    qdd_ref = np.linalg.solve(M_ref, f_ref[..., None])[..., 0]

    M = dynamics.mass_matrix(y[:, :4], p)
    f = dynamics.forcing(y, u, p)
    ydot = dynamics.rhs(y, u, p)

    # The mass matrix has exact zeros (the x–y and θ–φ couplings): compare those exactly.
    zero = M_ref == 0
    assert np.array_equal(M[zero], M_ref[zero])
    assert _relerr(M[~zero], M_ref[~zero]).max() <= RTOL
    assert _relerr(f, f_ref).max() <= RTOL
    assert np.array_equal(ydot[:, :4], y[:, 4:])
    assert _relerr(ydot[:, 4:], qdd_ref).max() <= RTOL


def _paper_mass_matrix(q, p):
    """Inertial terms of A.22–A.25 as printed (coefficients of ẍ, ÿ, θ̈, φ̈)."""
    th, ph = q[2], q[3]
    m1, m2, L1, L2, I1, I2 = p.m1, p.m2, p.L1, p.L2, p.I1, p.I2
    return np.array([
        [m1 + m2, 0.0, -m1 * L1 * math.sin(th), -m2 * L2 * math.sin(ph)],  # A.22
        [0.0, m1 + m2, m1 * L1 * math.cos(th), m2 * L2 * math.cos(ph)],    # A.23
        [-m1 * L1 * math.sin(th), m1 * L1 * math.cos(th), m1 * L1**2 + I1, 0.0],  # A.24
        [-m2 * L2 * math.sin(ph), m2 * L2 * math.cos(ph), 0.0, m2 * L2**2 + I2],  # A.25
    ])


def _paper_forcing(y, u, p):
    """Everything of A.22–A.25 except the inertial terms, moved to the right side.

    Drag with C_d from docs/decisions.md §D3 (the printed C_d symbols are not defined further).
    """
    _, _, th, ph, xd, yd, thd, phd = y
    F, alpha, ta, tw = u
    m1, m2, L1, L2, L3 = p.m1, p.m2, p.L1, p.L2, p.L3
    speed = math.sqrt(xd**2 + yd**2 + p.v_eps**2)
    dx = dy = 0.0
    for b in (p.b1, p.b2):
        re = p.rho_air * speed * 2 * b / p.mu_air
        cd = 24 / re + 6 / (1 + math.sqrt(re)) + 0.4
        s = math.pi * b**2
        dx -= 0.5 * p.rho_air * s * cd * abs(xd) * xd
        dy -= 0.5 * p.rho_air * s * cd * abs(yd) * yd
    on = 1.0 if p.drag else 0.0
    flex = (ph - th - math.pi) - p.beta_rest
    return np.array([
        F * math.cos(th + alpha) + on * dx + m1 * L1 * thd**2 * math.cos(th)
        + m2 * L2 * phd**2 * math.cos(ph),
        F * math.sin(th + alpha) + on * dy + m1 * L1 * thd**2 * math.sin(th)
        + m2 * L2 * phd**2 * math.sin(ph) - (m1 + m2) * p.g,
        ta + tw + L3 * F * math.sin(alpha) + p.kappa * flex - m1 * p.g * L1 * math.cos(th)
        + p.eta * (phd - thd),
        -ta - p.kappa * flex - m2 * p.g * L2 * math.cos(ph) - p.eta * (phd - thd),
    ])


@pytest.mark.parametrize("treatment,abdomen", [("fa", "regular"), ("us", "reduced")])
def test_mass_matrix_matches_paper_A22_A25(treatment, abdomen):
    """The generated M(q) has exactly the inertial terms printed in A.22–A.25."""
    p = params(treatment, abdomen)
    y, _ = _samples(seed=7, n=200)
    M = dynamics.mass_matrix(y[:, :4], p)
    ref = np.array([_paper_mass_matrix(q, p) for q in y[:, :4]])
    zero = ref == 0
    assert np.array_equal(M[zero], ref[zero])
    assert _relerr(M[~zero], ref[~zero]).max() <= 1e-13


@pytest.mark.parametrize("treatment,abdomen", [("fa", "regular"), ("fs", "reduced")])
def test_forcing_matches_paper_A22_A25(treatment, abdomen):
    """The generated f equals the non-inertial terms of A.22–A.25 (with the C_d of docs/decisions.md §D3)."""
    p = params(treatment, abdomen)
    y, u = _samples(seed=11, n=200)
    f = dynamics.forcing(y, u, p)
    ref = np.array([_paper_forcing(yi, ui, p) for yi, ui in zip(y, u)])
    assert _relerr(f, ref).max() <= RTOL
