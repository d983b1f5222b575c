"""Atomic result files: written to a temporary file in the same folder, then renamed.

A crash never leaves a half-written result. The flight file format itself is
in :mod:`moth.flight`.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile

__all__ = ["ResultFileError", "atomic_output", "atomic_write"]


class ResultFileError(ValueError):
    """A result file that is missing, truncated, corrupt or not a moth flight."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path``; move it into place on success.

    The temporary file lives in the same folder (so :func:`os.replace` is
    atomic), keeps the suffix (so writers that infer a format from it still
    work) and gets ordinary permissions (mkstemp's are 0600). On error it is
    removed and ``path`` is left untouched.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix or ".tmp",
                               dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())
    try:
        yield pathlib.Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path, write) -> pathlib.Path:
    """Call ``write(tmp_path)`` on a temporary file next to ``path``, then rename it to ``path``."""
    with atomic_output(path) as tmp:
        write(tmp)
    return pathlib.Path(path)
