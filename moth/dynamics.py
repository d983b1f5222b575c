"""Equations of motion of the two-body moth, evaluated from the generated code.

State y = (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇) [cm, rad, cm/s, rad/s]; controls
u = (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]). Every function takes
arrays with any leading batch shape; the batch shapes of ``y`` and ``u``
broadcast.

Examples
--------
>>> import numpy as np
>>> from moth.model import params
>>> from moth.dynamics import rhs
>>> p = params()
>>> y0 = np.array([0, 0, np.pi / 2, 3 * np.pi / 2, 0, 0, 0, 0])
>>> round(float(rhs(y0, np.zeros(4), p)[5]), 9)  # free fall at rest: ÿ = −g
-980.0
"""

from __future__ import annotations

import numpy as np

from moth.generated import dynamics as _dyn
from moth.generated import energy as _energy
from moth.generated import linear as _linear
from moth.model import Params

__all__ = ["CONTROL_UNITS", "STATE_UNITS", "as_array", "energy", "forcing", "jacobian",
           "linearization", "mass_matrix", "power", "rhs"]

#: CF/UDUNITS units of each state, by name (:data:`moth.generated.STATE_NAMES`).
STATE_UNITS = {"x": "cm", "y": "cm", "theta": "rad", "phi": "rad",
               "xd": "cm s-1", "yd": "cm s-1", "thetad": "rad s-1", "phid": "rad s-1"}
#: CF/UDUNITS units of each control, by name (:data:`moth.generated.CONTROL_NAMES`).
CONTROL_UNITS = {"F": "dyn", "alpha": "rad", "tau_abdo": "dyn cm", "tau_wing": "dyn cm"}


def as_array(a, n: int, name: str) -> np.ndarray:
    """``a`` as a float64 array whose last axis has length ``n``; ValueError otherwise."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"{name}: expected an array of shape (..., {n}), got shape {arr.shape}")
    return arr


def _p(params: Params) -> np.ndarray:
    if not isinstance(params, Params):
        raise ValueError(f"params: expected a moth.model.Params (from moth.model.params()), "
                         f"got {type(params).__name__}")
    return params.vector


def rhs(y, u, params: Params) -> np.ndarray:
    """ẏ = g(y, u): shape (..., 8)."""
    return _dyn.rhs(as_array(y, 8, "y"), as_array(u, 4, "u"), _p(params))


def jacobian(y, u, params: Params) -> np.ndarray:
    """∂g/∂y: shape (..., 8, 8)."""
    return _dyn.jacobian(as_array(y, 8, "y"), as_array(u, 4, "u"), _p(params))


def mass_matrix(q, params: Params) -> np.ndarray:
    """M(q): shape (..., 4, 4) [g, g·cm, g·cm²]."""
    return _dyn.mass_matrix(as_array(q, 4, "q"), _p(params))


def forcing(y, u, params: Params) -> np.ndarray:
    """f(q, q̇, u) of M q̈ = f: shape (..., 4) [dyn, dyn·cm]."""
    return _dyn.forcing(as_array(y, 8, "y"), as_array(u, 4, "u"), _p(params))


def energy(y, params: Params):
    """(T*, V) [erg], each of shape (...)."""
    T, V = _energy.energy(as_array(y, 8, "y"), _p(params))
    return T[..., 0], V[..., 0]


def power(y, u, params: Params):
    """(P_controls, P_drag, P_damping) [erg/s], each of shape (...).

    dE/dt = P_controls + P_drag − P_damping with E = T* + V.
    """
    pc, pd, pdamp = _energy.power(as_array(y, 8, "y"), as_array(u, 4, "u"), _p(params))
    return pc[..., 0], pd[..., 0], pdamp[..., 0]


def linearization(y, u, params: Params):
    """M, C, K, B of M δq̈ + C δq̇ + K δq = B δu about the state ``y`` and controls ``u``.

    Parameters
    ----------
    y : array, shape (..., 8)
        State (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇) [cm, rad, cm/s, rad/s].
    u : array, shape (..., 4)
        Controls (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]).
    params : Params

    Returns
    -------
    (M, C, K, B) : float64 arrays, each of shape (..., 4, 4)
        M(q) [g, g·cm, g·cm²], C = −∂f/∂q̇, K = −∂f/∂q [dyn/cm, dyn, dyn·cm/rad],
        B = ∂f/∂u (columns F, α, τ_abdo, τ_wing).
    """
    out = _linear.linearization(as_array(y, 8, "y"), as_array(u, 4, "u"), _p(params))
    return tuple(np.asarray(a, dtype=np.float64) for a in out)
