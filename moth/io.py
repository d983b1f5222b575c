"""Result-file helpers: atomic writes and JSON-ready values.

Files are written to a temporary file in the same folder, then renamed, so a
crash never leaves a half-written result. The flight file format itself is in
:mod:`moth.flight`.
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import tempfile

__all__ = ["OUTPUTS_LISTING", "ResultFileError", "atomic_output", "atomic_write", "json_safe",
           "output_folder", "read_table", "remove_temporaries", "temporary_glob"]

#: Marks a temporary file of :func:`atomic_output`: ``.<name>.<random>.tmp<suffix>``.
_TMP_MARK = ".tmp"


class ResultFileError(ValueError):
    """A result file that is missing, truncated, corrupt or not a moth flight."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def temporary_glob(path) -> str:
    """The glob pattern (relative to ``path``'s folder) of :func:`atomic_output`'s temporaries for ``path``.

    A temporary is named ``.<name>.<random>.tmp<suffix>``, e.g. ``.run-003.nc.k2j3h.tmp.nc``
    for ``run-003.nc``: hidden, never matched by ``run-*.nc``, and with the target's suffix.
    """
    path = pathlib.Path(path)
    return f".{path.name}.*{_TMP_MARK}{path.suffix}"


def remove_temporaries(path) -> list:
    """Remove the temporaries that a killed writer of ``path`` left beside it; return their paths.

    Call it only while no other process may be writing ``path`` (e.g. under a study's lock).
    """
    path = pathlib.Path(path)
    if not path.parent.is_dir():
        return []
    removed = sorted(path.parent.glob(temporary_glob(path)))
    for tmp in removed:
        tmp.unlink(missing_ok=True)
    return removed


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path``; move it into place on success.

    The temporary file lives in the same folder (so :func:`os.replace` is
    atomic), keeps the suffix (so writers that infer a format from it still
    work) and gets ordinary permissions (mkstemp's are 0600). On error it is
    removed and ``path`` is left untouched; a writer killed outright leaves it,
    named as :func:`temporary_glob` says, for :func:`remove_temporaries`.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f"{_TMP_MARK}{path.suffix}",
                               dir=path.parent)  # matches temporary_glob(path)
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


def json_safe(obj):
    """``obj`` with every value :func:`json.dumps` can write under ``allow_nan=False``.

    Dicts (keys as strings; tuple keys joined with "/"), lists and tuples are converted
    recursively; numpy arrays and scalars become lists and Python scalars; objects with
    ``to_dict()`` (pandas) are converted through it; NaN and ±inf become None.

    Examples
    --------
    >>> import numpy as np
    >>> json_safe({("a", "b"): np.array([1.0, np.nan]), "n": np.int64(3), "ok": np.bool_(True)})
    {'a/b': [1.0, None], 'n': 3, 'ok': True}
    """
    if isinstance(obj, dict):
        return {"/".join(k) if isinstance(k, tuple) else str(k): json_safe(v)
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if hasattr(obj, "to_dict"):  # pandas (a Series keeps its index as keys)
        return json_safe(obj.to_dict())
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return json_safe(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj


def read_table(path, what: str = "CSV table", **kwargs):
    """Read a CSV with :func:`pandas.read_csv`; a missing, empty, binary or malformed file is named.

    Parameters
    ----------
    path : path
    what : str
        What the file should be, for the message (e.g. ``"scores CSV"``).
    **kwargs
        Passed to :func:`pandas.read_csv`.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        ``"{path}: not a readable {what} (...)"`` for a folder, an empty, binary or malformed file.
    """
    import pandas as pd

    path = pathlib.Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: does not exist; expected a {what}")
    if path.is_dir():
        raise ValueError(f"{path}: is a folder; expected a {what}")
    try:
        return pd.read_csv(path, **kwargs)
    except (UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable {what} ({' '.join(str(exc).split())})") from None


#: The listing of the files a command wrote into an output folder (see :func:`output_folder`).
OUTPUTS_LISTING = ".moth-outputs.json"


@contextlib.contextmanager
def output_folder(folder, record: bool = True):
    """Write a command's set of result files into ``folder`` as one set.

    Yields a staging folder (hidden, inside ``folder``) to write the files
    into by name. On success every staged file replaces its namesake in
    ``folder`` (:func:`os.replace`), files that the previous run listed in
    ``folder/.moth-outputs.json`` but this run did not write are removed, and
    the listing is rewritten: a rerun leaves no stale result beside the new
    ones. Files the listing does not name (the user's own) are never touched.
    On error the staging folder is removed and ``folder`` is left as it was.
    With ``record=False`` no listing is kept (nothing is ever removed), for a
    folder that must hold only what is handed out, such as blinded clips.
    """
    import json
    import shutil

    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stage = pathlib.Path(tempfile.mkdtemp(prefix=".staging-", dir=folder))
    try:
        yield stage
        listing = folder / OUTPUTS_LISTING
        try:
            previous = set(json.loads(listing.read_text())["files"])
        except (OSError, ValueError, KeyError, TypeError):
            previous = set()
        written = sorted(p.name for p in stage.iterdir() if p.is_file())
        for name in written:
            os.chmod(stage / name, 0o666 & ~_umask())
            os.replace(stage / name, folder / name)
        for name in sorted(previous - set(written)):
            if pathlib.Path(name).name == name:  # a plain file name, never a path elsewhere
                (folder / name).unlink(missing_ok=True)
        if record:
            text = json.dumps({"files": written}, indent=1) + "\n"
            atomic_write(listing, lambda tmp: tmp.write_text(text))
    finally:
        shutil.rmtree(stage, ignore_errors=True)
