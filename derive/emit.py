"""Printing of SymPy expressions as readable, batch-first numeric Python.

Each generated function has three sections, after SymForce's generated code:
``# Input arrays`` (unpacking of the trailing axis), ``# Intermediate terms``
(common subexpressions, shared by all outputs of the function) and
``# Output terms``. Three flavours are printed from the same CSE:

- *batch* functions on numpy arrays with any leading batch shape ``(..., n)``;
- *kernel* functions on one sample (1-D arrays, ``math`` only, writing into an
  ``out`` array) for compilation with numba by the runtime;
- *lane* functions (:func:`emit_lanes`) on many samples stored
  structure-of-arrays, branch-free, for the vectorised engine
  (``moth.engine.rosenbrock``).
"""

from __future__ import annotations

import dataclasses

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["Arg", "Function", "Output", "count_ops", "emit_function", "emit_lanes"]


class _PowMixin:
    """Small integer powers as products, negative ones as divisions."""

    def _print_Pow(self, expr, rational=False):
        b, e = expr.as_base_exp()
        if e.is_Integer and 2 <= int(e) <= 4:
            base = self.parenthesize(b, sp.printing.precedence.PRECEDENCE["Mul"])
            return "(" + "*".join([base] * int(e)) + ")"
        if e.is_Integer and -4 <= int(e) <= -1:
            return "1/(" + self._print(b ** (-e)) + ")"
        if e.is_Rational and e.q in (2, 4) and abs(e.p) <= 2 * e.q + 1:
            # b**(k/2) and b**(k/4) as products of square roots: no pow() call.
            whole, rest = divmod(abs(e.p), e.q)
            base = self._print(b)
            root = self._sqrt(base) if e.q == 2 else self._sqrt(self._sqrt(base))
            if e.q == 4 and rest in (2, 3):
                root = self._sqrt(base) if rest == 2 else f"{self._sqrt(base)}*{self._sqrt(self._sqrt(base))}"
            factors = [self.parenthesize(b, sp.printing.precedence.PRECEDENCE["Mul"])] * whole
            factors.append(root)
            body = "*".join(factors)
            return f"(1/({body}))" if e.p < 0 else f"({body})"
        return super()._print_Pow(expr, rational=rational)


class BatchPrinter(_PowMixin, NumPyPrinter):
    def _sqrt(self, s):
        return f"np.sqrt({s})"

    def _module_format(self, fqn, register=True):
        return super()._module_format(fqn, register).replace("numpy.", "np.")


class KernelPrinter(_PowMixin, PythonCodePrinter):
    def _sqrt(self, s):
        return f"math.sqrt({s})"

    def _print_sign(self, e):
        a = self._print(e.args[0])
        return f"(0.0 if {a} == 0 else math.copysign(1.0, {a}))"


@dataclasses.dataclass(frozen=True)
class Arg:
    """An input array: its name, the symbols along its trailing axis, a description."""

    name: str
    symbols: tuple
    doc: str


@dataclasses.dataclass(frozen=True)
class Output:
    """An output: a name, a SymPy Matrix (column for vectors) and a description."""

    name: str
    value: sp.Matrix
    doc: str
    vector: bool = True  # True: shape (..., n); False: shape (..., n, m)

    @property
    def shape(self):
        return (self.value.shape[0],) if self.vector else self.value.shape


@dataclasses.dataclass(frozen=True)
class Function:
    name: str
    summary: str
    args: tuple
    outputs: tuple


def count_ops(replacements, exprs) -> int:
    return int(sum(sp.count_ops(v) for _, v in replacements) + sum(sp.count_ops(e) for e in exprs))


def _cse(fn: Function):
    flat = []
    for out in fn.outputs:
        flat.extend(list(out.value))
    syms = sp.numbered_symbols("_t")
    repl, reduced = sp.cse(flat, symbols=syms, order="canonical", optimizations=None)
    return repl, reduced


def emit_function(fn: Function, kernel: bool) -> tuple[str, int]:
    """Return the source of ``fn`` and its op count after CSE."""
    printer = KernelPrinter({"fully_qualified_modules": True}) if kernel else BatchPrinter()
    repl, reduced = _cse(fn)
    ops = count_ops(repl, reduced)
    used = set()
    for _, v in repl:
        used |= v.free_symbols
    for e in reduced:
        used |= e.free_symbols
    name = fn.name + ("_kernel" if kernel else "")
    argnames = [a.name for a in fn.args]
    outnames = [o.name for o in fn.outputs]
    sig = ", ".join(argnames + (["out_" + n for n in outnames] if kernel else []))
    lines = [f"def {name}({sig}):"]
    doc = [f'    """{fn.summary}', ""]
    if kernel:
        doc.append("    One sample: 1-D inputs; results are written into the ``out_*`` arrays.")
    else:
        doc.append("    Batch-first: inputs broadcast over any leading shape ``(...)``.")
    doc.append("")
    doc.append("    Parameters")
    doc.append("    ----------")
    for a in fn.args:
        doc.append(f"    {a.name} : array, shape {'(' if kernel else '(..., '}{len(a.symbols)})")
        doc.append(f"        {a.doc}")
    if kernel:
        for o in fn.outputs:
            doc.append(f"    out_{o.name} : array, shape {o.shape}, written")
            doc.append(f"        {o.doc}")
    else:
        doc.append("")
        doc.append("    Returns")
        doc.append("    -------")
        for o in fn.outputs:
            doc.append(f"    {o.name} : array, shape (..., {', '.join(map(str, o.shape))})")
            doc.append(f"        {o.doc}")
    doc.append("")
    doc.append(f"    Op count after CSE: {ops}.")
    doc.append('    """')
    lines += doc
    lines.append("    # Input arrays")
    if not kernel:
        for a in fn.args:
            lines.append(f"    {a.name} = np.asarray({a.name}, dtype=np.float64)")
        shapes = ", ".join(f"{a}.shape[:-1]" for a in argnames)
        lines.append(f"    shape = np.broadcast_shapes({shapes})")
    for a in fn.args:
        for k, s in enumerate(a.symbols):
            if s in used:
                idx = f"{a.name}[{k}]" if kernel else f"{a.name}[..., {k}]"
                lines.append(f"    {printer.doprint(s)} = {idx}")
    lines.append("")
    lines.append("    # Intermediate terms")
    for s, v in repl:
        lines.append(f"    {printer.doprint(s)} = {printer.doprint(v)}")
    lines.append("")
    lines.append("    # Output terms")
    k = 0
    for o in fn.outputs:
        oname = ("out_" + o.name) if kernel else o.name
        if not kernel:
            lines.append(f"    {oname} = np.zeros(shape + {tuple(o.shape)!r})")
        for idx in range(len(o.value)):
            e = reduced[k]
            k += 1
            if kernel:
                pos = f"{idx}" if o.vector else f"{idx // o.shape[1]}, {idx % o.shape[1]}"
                lines.append(f"    {oname}[{pos}] = {printer.doprint(e)}")
            elif e != 0:
                pos = f"..., {idx}" if o.vector else f"..., {idx // o.shape[1]}, {idx % o.shape[1]}"
                lines.append(f"    {oname}[{pos}] = {printer.doprint(e)}")
    if not kernel:
        lines.append(f"    return {', '.join(outnames)}")
    return "\n".join(lines) + "\n", ops


def emit_lanes(fn: Function, loop_args: tuple[str, ...], lanes: int) -> tuple[str, int]:
    """Return the source of ``fn`` as a *lane* kernel and its op count after CSE.

    A lane kernel evaluates ``n ≤ lanes`` samples stored structure-of-arrays in
    flat arrays: entry k of sample ``lane`` of an argument named in
    ``loop_args`` is ``arg[k * lanes + lane]``, and entry (i, j) of a matrix
    output is ``out[(i * ncols + j) * lanes + lane]``. The row stride is a
    literal, so a compiler can prove that rows never overlap and vectorise the
    loop across samples without run-time alias checks (numba with
    ``error_model="numpy"``). Arguments not in ``loop_args`` (the constant
    vector) are unpacked once, outside the loop; the body is branch-free.
    """
    printer = KernelPrinter({"fully_qualified_modules": True})
    repl, reduced = _cse(fn)
    ops = count_ops(repl, reduced)
    used = set()
    for _, v in repl:
        used |= v.free_symbols
    for e in reduced:
        used |= e.free_symbols
    name = fn.name + "_lanes"
    outnames = ["out_" + o.name for o in fn.outputs]
    sig = ", ".join([a.name for a in fn.args] + outnames + ["n"])
    lines = [f"def {name}({sig}):"]
    doc = [f'    """{fn.summary}', "",
           f"    Lanes: flat arrays, entry k of sample ``lane`` at ``[k * {lanes} + lane]``;",
           "    samples 0 … n − 1 are evaluated.", "",
           "    Parameters", "    ----------"]
    for a in fn.args:
        shape = f"({len(a.symbols)} * {lanes},)" if a.name in loop_args else f"({len(a.symbols)},)"
        doc += [f"    {a.name} : array, shape {shape}", f"        {a.doc}"]
    for o in fn.outputs:
        rows = " * ".join(map(str, o.shape))
        doc += [f"    out_{o.name} : array, shape ({rows} * {lanes},), written", f"        {o.doc}"]
    doc += ["    n : int", f"        Number of samples (lanes) to evaluate, ≤ {lanes}.", "",
            f"    Op count after CSE: {ops}.", '    """']
    lines += doc
    lines.append("    # Input arrays (constant over the lanes)")
    for a in fn.args:
        if a.name not in loop_args:
            for k, s in enumerate(a.symbols):
                if s in used:
                    lines.append(f"    {printer.doprint(s)} = {a.name}[{k}]")
    lines.append("    for lane in range(n):")
    lines.append("        # Input arrays")
    for a in fn.args:
        if a.name in loop_args:
            for k, s in enumerate(a.symbols):
                if s in used:
                    lines.append(f"        {printer.doprint(s)} = {a.name}[{k * lanes} + lane]")
    lines.append("")
    lines.append("        # Intermediate terms")
    for s, v in repl:
        lines.append(f"        {printer.doprint(s)} = {printer.doprint(v)}")
    lines.append("")
    lines.append("        # Output terms")
    k = 0
    for o in fn.outputs:
        for idx in range(len(o.value)):
            e = reduced[k]
            k += 1
            lines.append(f"        out_{o.name}[{idx * lanes} + lane] = {printer.doprint(e)}")
    return "\n".join(lines) + "\n", ops
