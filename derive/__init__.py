"""derive: the SymPy pipeline that writes ``generated/``.

Modules, one job each:

- :mod:`derive.symbols`   the symbols: coordinates, velocities, controls, parameters
- :mod:`derive.model`     the energies T*, V, D and the generalized efforts (virtual work)
- :mod:`derive.lagrange`  Euler–Lagrange equations → M(q) q̈ = f(q, q̇, u), rhs and Jacobian
- :mod:`derive.linear`    linearisation M, C, K, B about a symbolic operating point
- :mod:`derive.emit`      CSE and printing of readable numeric Python with a provenance header
- :mod:`derive.build`     assembles the generated modules and checks freshness

Run ``python -m derive --out generated`` (``make derive``) or
``python -m derive --check generated`` (``make check-generated``).
The runtime package :mod:`moth` never imports this package.
"""
