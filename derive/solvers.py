"""Emission of the linear algebra of a Rosenbrock step, from the Jacobian's block structure.

The first-order form y = (q, v), ẏ = g = (v, a(q, v)) has the Jacobian
∂g/∂y = [[0, I], [J_q, J_v]] (:func:`block_structure` checks it on the derived
Jacobian and returns the number of coordinates n). A stage of a Rosenbrock
method solves (I − hγ J) U = (r_q, r_v); by blocks, with x the velocity part,

    S x = r_v + hγ J_q r_q,   S = I − hγ J_v − (hγ)² J_q,   U = (r_q + hγ x, x),

so only the n × n matrix S is factorised (LU without pivoting, a pivot below
``PIVOT_FLOOR`` of its row's largest entry gives NaN). The emitted lane kernels
(:func:`emit_solvers`) are fully unrolled for the model's n; the arithmetic and its
order are those of the hand-written engine they replace (``moth.engine.rosenbrock``),
so the results are the same bits.

Emitted (flat lane arrays, entry k of sample ``lane`` at ``[k * lanes + lane]``):

- ``factor_lanes(jac, hg, LU, hJq, dinv, n)``: from the acceleration rows of the
  Jacobian (n × 2n) and hγ per lane, hγ J_q, the LU of S and 1 / U_kk;
- ``stage_solve_lanes(ytmp, acc, P1, …, c1, …, hg, hJq, LU, dinv, Us, n)``: U_s of
  (I − hγ J) U_s = hγ g(ytmp) + Σ_j c_j P_j (``prev`` earlier stages);
- ``error_solve_lanes(U0, …, e0, …, hg, hJq, LU, dinv, d, n)``: the filtered error
  d = (I − hγ J)⁻¹ Σ_j e_j U_j (``prev + 1`` stages).
"""

from __future__ import annotations

import ast

import sympy as sp

__all__ = ["PIVOT_FLOOR", "STAGES", "block_structure", "count_ops", "emit_solvers"]

#: A pivot smaller than this fraction of its row's largest entry marks the lane as failed.
PIVOT_FLOOR = 1e-10
#: Stages of the runtime's Rosenbrock method (ROS34PW2, ``moth.engine.rosenbrock``).
STAGES = 4


def block_structure(J: sp.Matrix) -> int:
    """n for a Jacobian of the form [[0, I], [J_q, J_v]] (2n × 2n); ValueError otherwise."""
    m = J.shape[0]
    if J.shape != (m, m) or m % 2:
        raise ValueError(f"Jacobian: expected a square matrix of even size, got {J.shape}")
    n = m // 2
    if J[:n, :n] != sp.zeros(n, n) or J[:n, n:] != sp.eye(n):
        raise ValueError("Jacobian: expected the first-order form [[0, I], [J_q, J_v]]")
    return n


def _max_tree(terms):
    """max of terms as a balanced tree of two-argument max (pairs first)."""
    while len(terms) > 1:
        pairs = [f"max({terms[i]}, {terms[i + 1]})" for i in range(0, len(terms) - 1, 2)]
        terms = pairs + ([terms[-1]] if len(terms) % 2 else [])
    return terms[0]


def _factor_body(n: int, L: int) -> list:
    lines = ["    for lane in range(n):", "        h = hg[lane]"]
    for i in range(n):
        for j in range(n):
            lines.append(f"        q{i}{j} = h * jac[{(i * 2 * n + j) * L} + lane]")
    for i in range(n):
        for j in range(n):
            lines.append(f"        hJq[{(i * n + j) * L} + lane] = q{i}{j}")
    for i in range(n):
        for j in range(n):
            jv = f"jac[{(i * 2 * n + n + j) * L} + lane]"
            head = f"1.0 - h * {jv}" if i == j else f"-h * {jv}"
            lines.append(f"        a{i}{j} = {head} - h * q{i}{j}")
    for k in range(n):
        row = ["0.0"] * k + [f"a{k}{j}" for j in range(k, n)]
        big = _max_tree([f"abs({r})" for r in row])
        lines.append(f"        big = {big}")
        lines.append(f"        d{k} = 1.0 / a{k}{k} if abs(a{k}{k}) > {PIVOT_FLOOR!r} * big else math.nan")
        for i in range(k + 1, n):
            lines.append(f"        l{i}{k} = a{i}{k} * d{k}")
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                lines.append(f"        a{i}{j} -= l{i}{k} * a{k}{j}")
    for i in range(n):
        for j in range(n):
            if j > i:
                lines.append(f"        LU[{(i * n + j) * L} + lane] = a{i}{j}")
            elif j < i:
                lines.append(f"        LU[{(i * n + j) * L} + lane] = l{i}{j}")
    for k in range(n):
        lines.append(f"        dinv[{k * L} + lane] = d{k}")
    return lines


def _solve_lines(n: int, L: int, out: str) -> list:
    """Solve (I − hγ J) U = (q, v) for the lane's q0…, v0… and store U in ``out``."""
    lines = []
    for i in range(n):
        terms = " + ".join([f"v{i}"] + [f"hJq[{(i * n + j) * L} + lane] * q{j}" for j in range(n)])
        lines.append(f"        r{i} = {terms}")
    for i in range(1, n):
        terms = " + ".join(f"LU[{(i * n + j) * L} + lane] * r{j}" for j in range(i))
        lines.append(f"        r{i} -= {terms}")
    for i in reversed(range(n)):
        expr = f"r{i}"
        for j in range(i + 1, n):
            expr += f" - LU[{(i * n + j) * L} + lane] * x{j}"
        expr = f"({expr})" if i < n - 1 else expr
        lines.append(f"        x{i} = {expr} * dinv[{i * L} + lane]")
    for i in range(n):
        lines.append(f"        {out}[{i * L} + lane] = q{i} + h * x{i}")
    for i in range(n):
        lines.append(f"        {out}[{(n + i) * L} + lane] = x{i}")
    return lines


def _stage_body(n: int, L: int, prev: int) -> list:
    lines = ["    for lane in range(n):", "        h = hg[lane]"]
    for i in range(n):
        rq = " + ".join([f"h * ytmp[{(n + i) * L} + lane]"]
                        + [f"c{j + 1} * P{j + 1}[{i * L} + lane]" for j in range(prev)])
        rv = " + ".join([f"h * acc[{i * L} + lane]"]
                        + [f"c{j + 1} * P{j + 1}[{(n + i) * L} + lane]" for j in range(prev)])
        lines += [f"        q{i} = {rq}", f"        v{i} = {rv}"]
    return lines + _solve_lines(n, L, "Us")


def _error_body(n: int, L: int, stages: int) -> list:
    lines = ["    for lane in range(n):", "        h = hg[lane]"]
    for i in range(n):
        rq = " + ".join(f"e{j} * U{j}[{i * L} + lane]" for j in range(stages))
        rv = " + ".join(f"e{j} * U{j}[{(n + i) * L} + lane]" for j in range(stages))
        lines += [f"        q{i} = {rq}", f"        v{i} = {rv}"]
    return lines + _solve_lines(n, L, "d")


def count_ops(body: list) -> int:
    """Arithmetic operations per lane of an emitted loop body (+, −, ×, ÷, unary −, max, abs)."""
    tree = ast.parse("\n".join(line[4:] for line in body))
    def is_op(node):
        return (isinstance(node, (ast.BinOp, ast.AugAssign))
                or (isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub))
                or (isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("max", "abs")))

    return sum(1 for node in ast.walk(tree) if is_op(node))


def emit_solvers(n: int, lanes: int, prev: int) -> tuple[list[str], dict[str, int]]:
    """Sources of factor_lanes, stage_solve_lanes, error_solve_lanes and their op counts."""
    L = lanes
    common = (f"    hg : array, shape ({L},)\n        hγ of each lane [s].\n"
              f"    hJq : array, shape ({n} * {n} * {L},)\n        hγ J_q (from factor_lanes).\n"
              f"    LU : array, shape ({n} * {n} * {L},)\n        Unit-lower L below the "
              "diagonal, U above it (from factor_lanes).\n"
              f"    dinv : array, shape ({n} * {L},)\n        1 / U_kk, NaN where the pivot test "
              "failed.\n")
    srcs, ops = [], {}
    body = _factor_body(n, L)
    ops["factor_lanes"] = count_ops(body)
    srcs.append("\n".join([
        "def factor_lanes(jac, hg, LU, hJq, dinv, n):",
        '    """hγ J_q, the LU (no pivoting) of S = I − hγ J_v − (hγ)² J_q and 1 / U_kk, per lane.',
        "",
        "    Parameters",
        "    ----------",
        f"    jac : array, shape ({n} * {2 * n} * {L},)",
        "        Rows n … 2n − 1 of ∂g/∂y (the accelerations' Jacobian), from acc_jacobian_lanes.",
        f"    hg : array, shape ({L},)\n        hγ of each lane [s].",
        f"    LU, hJq : arrays, shape ({n} * {n} * {L},), written",
        f"    dinv : array, shape ({n} * {L},), written",
        f"        1 / U_kk; NaN where |U_kk| ≤ {PIVOT_FLOOR!r} × the row's largest entry.",
        "    n : int\n        Number of lanes to evaluate.",
        "",
        f"    Op count per lane: {ops['factor_lanes']}.",
        '    """',
        *body]))
    stage_args = ", ".join([f"P{j + 1}" for j in range(prev)] + [f"c{j + 1}" for j in range(prev)])
    body = _stage_body(n, L, prev)
    ops["stage_solve_lanes"] = count_ops(body)
    srcs.append("\n".join([
        f"def stage_solve_lanes(ytmp, acc, {stage_args}, hg, hJq, LU, dinv, Us, n):",
        "    \"\"\"U_s from (I − hγ J) U_s = hγ g(ytmp) + Σ_j c_j P_j, per lane (by blocks).",
        "",
        "    Parameters",
        "    ----------",
        f"    ytmp : array, shape ({2 * n} * {L},)\n        The stage's state (its velocities enter).",
        f"    acc : array, shape ({n} * {L},)\n        The accelerations at ytmp.",
        f"    P1 … P{prev} : arrays, shape ({2 * n} * {L},)\n        Earlier stages U_j.",
        f"    c1 … c{prev} : float\n        Their weights (γ c_sj of the transformed method).",
        common.rstrip("\n"),
        f"    Us : array, shape ({2 * n} * {L},), written",
        "    n : int\n        Number of lanes to evaluate.",
        "",
        f"    Op count per lane: {ops['stage_solve_lanes']}.",
        '    """',
        *body]))
    err_args = ", ".join([f"U{j}" for j in range(prev + 1)] + [f"e{j}" for j in range(prev + 1)])
    body = _error_body(n, L, prev + 1)
    ops["error_solve_lanes"] = count_ops(body)
    srcs.append("\n".join([
        f"def error_solve_lanes({err_args}, hg, hJq, LU, dinv, d, n):",
        "    \"\"\"Filtered error estimate d = (I − hγ J)⁻¹ Σ_j e_j U_j, per lane (Shampine's filter).",
        "",
        "    Parameters",
        "    ----------",
        f"    U0 … U{prev} : arrays, shape ({2 * n} * {L},)\n        The stages.",
        f"    e0 … e{prev} : float\n        m_j − m̂_j of the method and its embedded solution.",
        common.rstrip("\n"),
        f"    d : array, shape ({2 * n} * {L},), written",
        "    n : int\n        Number of lanes to evaluate.",
        "",
        f"    Op count per lane: {ops['error_solve_lanes']}.",
        '    """',
        *body]))
    return srcs, ops
