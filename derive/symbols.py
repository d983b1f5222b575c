"""Symbols of the two-body moth model.

All symbols are real. Units are CGS (cm, g, s, dyn, dyn·cm, rad).

The parameter vector order :data:`PARAMS` is the contract between the generated
code and :mod:`moth.model`: every generated function takes ``p`` with these
entries in this order.
"""

import sympy as sp

__all__ = ["PARAMS", "QD", "QDD", "STATE", "U_BODY", "P", "Q", "U"]

_R = {"real": True}

#: Generalized coordinates q = (x, y, θ, φ): the joint position [cm] and the
#: head-thorax and abdomen angles from +x [rad].
Q = sp.symbols("x y theta phi", **_R)
#: Generalized velocities q̇ [cm/s, rad/s].
QD = sp.symbols("xd yd thetad phid", **_R)
#: Generalized accelerations q̈ (used only while deriving).
QDD = sp.symbols("xdd ydd thetadd phidd", **_R)
#: Controls u = (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]).
U = sp.symbols("F alpha tau_abdo tau_wing", **_R)
#: Body-frame controls of the compiled kernels: (F cos α, F sin α, τ_abdo, τ_wing).
U_BODY = sp.symbols("Fx Fy", real=True) + U[2:]
#: The state y = (q, q̇).
STATE = tuple(Q) + tuple(QD)

#: Parameter names in vector order, with units.
PARAMS = (
    ("m1", "g", "head-thorax mass"),
    ("m2", "g", "abdomen mass"),
    ("I1", "g*cm^2", "head-thorax moment of inertia about its centre"),
    ("I2", "g*cm^2", "abdomen moment of inertia about its centre"),
    ("L1", "cm", "joint to head-thorax centre"),
    ("L2", "cm", "joint to abdomen centre"),
    ("L3", "cm", "joint to the point where the wing force acts"),
    ("kappa", "dyn*cm/rad", "torsional spring constant of the joint"),
    ("eta", "dyn*cm*s/rad", "torsional damping coefficient of the joint"),
    ("beta_rest", "rad", "spring rest angle of the flexion phi - theta - pi"),
    ("g", "cm/s^2", "gravitational acceleration"),
    ("rho_air", "g/cm^3", "air density"),
    ("mu_air", "g/(cm*s)", "air dynamic viscosity"),
    ("b1", "cm", "head-thorax semi-minor axis (drag sphere radius)"),
    ("b2", "cm", "abdomen semi-minor axis (drag sphere radius)"),
    ("drag", "1", "drag switch: 1 on, 0 off"),
    ("v_eps", "cm/s", "speed regulariser: |v| = sqrt(xd^2 + yd^2 + v_eps^2)"),
)

#: Parameter symbols, by name.
P = {name: sp.Symbol(name, positive=True) if name not in ("beta_rest", "drag") else sp.Symbol(name, real=True)
     for name, _, _ in PARAMS}
