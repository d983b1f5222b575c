"""numba compilation settings shared by the compiled parts of the runtime.

Every compiled function of ``moth`` is decorated with :func:`compiled`:

- ``cache=True`` into a folder per version of the generated code (see
  :func:`cache_dir`), so ``make derive`` can never leave stale machine code;
- ``fastmath=False``: plain IEEE arithmetic, no fused multiply-adds. LLVM
  fuses differently in a vectorised loop and in its scalar remainder, which
  would make a sample's bits depend on its place in the batch; without
  contraction they do not (tested), at a cost of about 15 % in speed;
- ``error_model="numpy"``: a division by zero gives inf/NaN instead of a
  Python exception. This removes the per-division branch that stops LLVM from
  vectorising the lane loops; non-finite results are caught as divergence.
"""

from __future__ import annotations

import hashlib
import os
import pathlib

import numba as nb

from moth.generated import SOURCE_HASH, SYMPY_VERSION

__all__ = ["cache_dir", "compiled"]


def cache_dir() -> str:
    """numba's on-disk cache, one folder per version of the generated code.

    numba keys a cached function on its own source file only, so a caller
    compiled against old generated kernels would be reused after ``make derive``.
    A folder per generated-code hash makes that impossible; the hash of this
    file is part of the name too, so changing a compiler setting here never
    reuses code compiled with the old one. ``MOTH_CACHE_DIR``
    overrides the base folder (default ``~/.cache/moth-numba``).
    """
    base = (os.environ.get("MOTH_CACHE_DIR") or os.environ.get("NUMBA_CACHE_DIR")
            or os.path.join(os.path.expanduser("~"), ".cache", "moth-numba"))
    settings = hashlib.sha256(pathlib.Path(__file__).read_bytes()).hexdigest()[:8]
    return os.path.join(base, f"{SOURCE_HASH[:16]}-sympy{SYMPY_VERSION}-jit{settings}")


def compiled(fn=None, *, parallel: bool = False, inline: bool = False):
    """``numba.njit`` with the project's settings (see the module docstring)."""

    def wrap(f):
        previous = nb.config.CACHE_DIR
        nb.config.CACHE_DIR = cache_dir()  # read when the dispatcher's cache is created
        try:
            return nb.njit(cache=True, fastmath=False, error_model="numpy",
                           parallel=parallel, inline="always" if inline else "never")(f)
        finally:
            nb.config.CACHE_DIR = previous

    return wrap(fn) if fn is not None else wrap
