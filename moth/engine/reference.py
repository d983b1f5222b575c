"""High-accuracy reference integration with SciPy, for checking the flight engine.

``solve_ivp(method="Radau", rtol=1e-11, atol=1e-12)`` on the compiled generated
right-hand side and its analytic Jacobian, one sample at a time. This is the
yardstick of the accuracy tests and of ``make bench``; it is far too slow for
flights.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from moth.engine.integrate import _jac, _rhs, body_controls, constants
from moth.model import Params

__all__ = ["SCALE", "reference_rollout", "scaled_error"]

#: Per-component error scale: 1 cm, 1 rad, 100 cm/s, 100 rad/s.
SCALE = np.array([1.0, 1.0, 1.0, 1.0, 100.0, 100.0, 100.0, 100.0])


def scaled_error(a, b) -> np.ndarray:
    """max_k |a_k − b_k| / SCALE_k per row: shape (...)."""
    return np.max(np.abs((np.asarray(a) - np.asarray(b)) / SCALE), axis=-1)


def reference_rollout(y0, u, duration: float, params: Params, rtol: float = 1e-11,
                      atol: float = 1e-12, method: str = "Radau", t_eval=None) -> np.ndarray:
    """End states (N, 8) of N constant-control samples, integrated with SciPy.

    With ``t_eval`` (times in [0, duration]) the states at those times are
    returned instead, shape (N, len(t_eval), 8).
    """
    u = np.atleast_2d(np.asarray(u, dtype=np.float64))
    y0 = np.broadcast_to(np.asarray(y0, dtype=np.float64), (u.shape[0], 8))
    c = constants(params)
    ub = body_controls(u)
    out = []
    for yi, ui in zip(y0, ub):
        def f(t, y, ui=ui):
            d = np.empty(8)
            _rhs(y, ui, c, d)
            return d

        def jac(t, y, ui=ui):
            J = np.empty((8, 8))
            _jac(y, ui, c, J)
            return J

        kw = {"jac": jac} if method in ("Radau", "BDF", "LSODA") else {}
        sol = solve_ivp(f, (0.0, duration), np.array(yi), method=method, rtol=rtol, atol=atol,
                        t_eval=t_eval, **kw)
        if sol.status != 0:
            out.append(np.full((len(t_eval), 8) if t_eval is not None else 8, np.nan))
        else:
            out.append(sol.y.T if t_eval is not None else sol.y[:, -1])
    return np.array(out)
