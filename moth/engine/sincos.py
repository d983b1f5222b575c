"""sin and cos as branch-free arithmetic, so that loops over samples vectorise.

LLVM cannot vectorise a loop that calls libm's ``sin``/``cos`` (numba ships no
vector math library here), and the rollouts need sin θ, cos θ, sin φ, cos φ at
every stage of every step. :func:`sin_cos` is the classical fdlibm scheme, as
pure arithmetic and selects:

1. Cody–Waite reduction: k = round(x · 2/π), r = x − k·π/2 with π/2 split in
   three parts (33 + 33 + 53 bits), exact for |k| < 2²⁰ (|x| ≲ 1.6e6 rad);
2. the minimax polynomials of fdlibm's ``__kernel_sin`` / ``__kernel_cos`` on
   |r| ≤ π/4 (coefficients from fdlibm, Sun Microsystems 1993);
3. the quadrant k mod 4 selects ± sin r or ± cos r.

Error: ≤ 2 ulp of the result for |x| ≲ 1.6e6 rad (tested against numpy's
libm at 1e5 random points, ``tests/test_sincos.py``); ±inf and NaN give NaN. Beyond that range the reduction
loses bits; angles in a 20 ms rollout stay far below it.
"""

from __future__ import annotations

import math

from moth.engine.jit import compiled
from moth.generated.lanes import LANES as _L

__all__ = ["sin_cos", "trig_lanes"]

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_PIO2_1 = 1.57079632673412561417e+00   # first 33 bits of π/2
_PIO2_2 = 6.07710050630396597660e-11   # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21   # next 33 bits
_PIO2_3T = 8.47842766036889956997e-32  # π/2 − (_PIO2_1 + _PIO2_2 + _PIO2_3)
_INV_PIO2 = 6.36619772367581382433e-01


@compiled(inline=True)
def sin_cos(x):
    """(sin x, cos x) for a float x, branch-free (see the module docstring)."""
    k = math.floor(x * _INV_PIO2 + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * (_PIO2_3 + _PIO2_3T)
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    q = int(k - 4.0 * math.floor(k * 0.25))  # k mod 4 in {0, 1, 2, 3}
    sn = s if q == 0 else (c if q == 1 else (-s if q == 2 else -c))
    cs = c if q == 0 else (-s if q == 1 else (-c if q == 2 else s))
    nan_if_inf = 0.0 * x  # 0 for finite x, NaN for ±inf and NaN
    return sn + nan_if_inf, cs + nan_if_inf


@compiled
def trig_lanes(state, trig, n):
    """(sin θ, cos θ, sin φ, cos φ) of lanes 0 … n − 1 of a flat lane state.

    ``state`` (8 · LANES,) and ``trig`` (4 · LANES,) flat lane arrays (entry k of
    a lane at ``[k * LANES + lane]``, see :mod:`moth.engine.rosenbrock`).
    """
    for lane in range(n):
        s, c = sin_cos(state[2 * _L + lane])
        trig[lane] = s
        trig[_L + lane] = c
        s, c = sin_cos(state[3 * _L + lane])
        trig[2 * _L + lane] = s
        trig[3 * _L + lane] = c
