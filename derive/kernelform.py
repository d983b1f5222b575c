"""Rewrites that make the single-sample kernels cheap to evaluate inside a rollout.

Two exact rewrites, applied to the rhs and Jacobian before printing the kernels:

1. Body-frame force components. The controls are constant over a rollout, so
   the kernels are derived with u_b = (F cos α, F sin α, τ_abdo, τ_wing) instead
   of (F, α, ...) (see ``derive.model.control_efforts(frame="body")``), and sin
   and cos of sums (φ − θ) are expanded, which leaves only sin θ, cos θ, sin φ,
   cos φ to evaluate per call.
2. Parameter constants. Every subexpression that depends on parameters alone
   (sums, products, square roots and quotients of masses, lengths, ...) is
   hoisted into a constant vector c computed once by ``constants_kernel(p)``.
"""

import sympy as sp

from derive.symbols import P

__all__ = ["Hoister", "expand_sum_angles"]

_PSET = frozenset(P.values())


def expand_sum_angles(expr):
    """sin/cos of sums of angles as products of sin/cos of the angles (exact)."""
    return expr.replace(lambda e: isinstance(e, (sp.sin, sp.cos)) and e.args[0].is_Add,
                        lambda e: sp.expand_trig(e))


class Hoister:
    """Replace parameter-only subexpressions by constant symbols k0, k1, ... (memoised)."""

    def __init__(self):
        self.table: dict = {}
        self._memo: dict = {}

    def _const(self, e):
        if e not in self.table:
            self.table[e] = sp.Symbol(f"k{len(self.table)}", real=True)
        return self.table[e]

    def __call__(self, e):
        if e not in self._memo:
            self._memo[e] = self._hoist(e)
        return self._memo[e]

    def _hoist(self, e):
        if e in _PSET:
            return self._const(e)
        if e.is_Atom:
            return e
        fs = e.free_symbols
        if fs <= _PSET:
            return self._const(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            const = [a for a in e.args if a.free_symbols and a.free_symbols <= _PSET]
            if len(const) >= 2:
                rest = [self(a) for a in e.args if a not in const]
                return e.func(self._const(e.func(*const)), *rest)
        return e.func(*[self(a) for a in e.args])

    @property
    def symbols(self):
        return tuple(self.table.values())

    @property
    def values(self):
        return tuple(self.table.keys())
