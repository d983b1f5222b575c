"""The authors' Paper II results and the cell-by-cell comparison with a project study.

The first author's per-flight results of his Paper II grid (17 cells × 2
tasks, fully actuated; docs/decisions.md §D15) are bundled as a byte-exact copy
with their provenance (``moth/data/authors_paper2/PROVENANCE.md``):

- :func:`read_authors_csv` reads one of his CSVs (or any file in that form),
  validated at the edge: the columns, their types, the factor values;
- :func:`authors_table` gives both tasks in one table with a ``task`` column
  (``"vertical"``, ``"hover"``);
- :func:`check_project_table` validates a project flights table (one row per
  flight: :data:`KEYS`, ``ndTE`` and ``cost`` under the authors' definitions,
  :mod:`moth.metrics_authors`);
- :func:`comparison` builds the table of :data:`COMPARISON_COLUMNS`: one row per
  cell and metric with the authors' and the project's n, median and quartiles
  and the two-sided Mann–Whitney P; :func:`write_comparison` writes it.

The figure of all cells is :func:`moth.study.paper2_figure.comparison_figure`.

Statistics use the finite values of each side (a flight whose cost is +inf, a
standstill under the authors' definition, is counted in ``nonfinite_*``);
quartiles are numpy's default (linear) quantiles.
"""

from __future__ import annotations

import importlib.resources
import math
import pathlib

import numpy as np

from moth.io import atomic_write, read_table
from moth.study.stats import mannwhitney

__all__ = [
    "AUTHORS_COLUMNS",
    "AUTHORS_FILES",
    "COMPARISON_COLUMNS",
    "FACTORS",
    "GRID",
    "KEYS",
    "METRICS",
    "TASKS",
    "authors_table",
    "cell_label",
    "check_project_table",
    "comparison",
    "read_authors_csv",
    "write_comparison",
]

#: The two tasks: the vertically oscillating flower and hovering.
TASKS = ("vertical", "hover")
#: The four factors of a cell (multipliers; the petiole as a fraction of the body length).
FACTORS = ("abdominal_mass", "spring_constant", "length_scale", "petiole_length")
#: The key columns of a flight row and of a comparison row.
KEYS = ("task", *FACTORS)
#: The compared metrics (the authors' definitions, docs/decisions.md §D15).
METRICS = ("ndTE", "cost")
#: The columns of the authors' CSVs.
AUTHORS_COLUMNS = ("ndTE", "work", "cost", *FACTORS)
#: The bundled files, by task.
AUTHORS_FILES = {"vertical": "AllData_vertically_oscillating.csv", "hover": "AllData_hovering.csv"}
#: The 17 cells of the grid (abdominal_mass, spring_constant, length_scale, petiole_length):
#: abdomen mass × spring at s = 1, e = 0 (the baseline among them), then length scale ×
#: petiole at mass and spring × 1 without the baseline.
GRID = tuple([(m, k, 1.0, 0.0) for m in (0.1, 1.0, 10.0) for k in (0.1, 1.0, 10.0)]
             + [(1.0, 1.0, s, e) for s in (0.5, 1.0, 2.0) for e in (0.0, 0.2, 0.4)
                if (s, e) != (1.0, 0.0)])
#: The columns of :func:`comparison`.
COMPARISON_COLUMNS = [*KEYS, "metric", "n_authors", "median_authors", "q25_authors", "q75_authors",
                      "n_project", "median_project", "q25_project", "q75_project", "mannwhitney_p",
                      "nonfinite_authors", "nonfinite_project"]

_DIGITS = 9  # factor values are matched after rounding to this many decimals


def _numeric_columns(df, columns, where: str):
    import pandas as pd

    for c in columns:
        if not pd.api.types.is_numeric_dtype(df[c]) or pd.api.types.is_bool_dtype(df[c]):
            bad = df[c][pd.to_numeric(df[c], errors="coerce").isna() & df[c].notna()]
            example = f" (e.g. {bad.iloc[0]!r})" if len(bad) else ""
            raise ValueError(f"{where}: column {c!r} holds non-numeric values{example}; expected "
                             f"numbers")


def _check_factors(df, where: str):
    for c in FACTORS:
        v = df[c].to_numpy(dtype=np.float64)
        low_ok = v >= 0 if c == "petiole_length" else v > 0
        if not np.all(np.isfinite(v) & low_ok):
            i = int(np.flatnonzero(~(np.isfinite(v) & low_ok))[0])
            want = "a non-negative" if c == "petiole_length" else "a positive"
            raise ValueError(f"{where}: column {c!r} row {i + 1} is {float(v[i])!r}; "
                             f"expected {want} finite multiplier")


def _rounded(df):
    out = df.copy()
    for c in FACTORS:
        out[c] = out[c].astype(np.float64).round(_DIGITS)
    return out


def read_authors_csv(path, task: str):
    """One of the authors' per-flight CSVs, validated, with a ``task`` column.

    Parameters
    ----------
    path : path
        A CSV with the columns :data:`AUTHORS_COLUMNS` (others are ignored).
    task : {"vertical", "hover"}

    Returns
    -------
    pandas.DataFrame
        Columns :data:`KEYS` then ``ndTE``, ``work``, ``cost``; one row per flight.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        Not a readable CSV, no rows, a missing column, a non-numeric value, a factor
        that is not a positive (petiole: non-negative) finite number, or an unknown
        task; the message names the file and the column.
    """
    if task not in TASKS:
        raise ValueError(f"task: expected one of {', '.join(TASKS)}, got {task!r}")
    path = pathlib.Path(path)
    df = read_table(path, what="authors' per-flight CSV")
    missing = [c for c in AUTHORS_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; expected "
                         f"{', '.join(AUTHORS_COLUMNS)}")
    if not len(df):
        raise ValueError(f"{path}: no rows; expected one row per flight")
    _numeric_columns(df, AUTHORS_COLUMNS, str(path))
    _check_factors(df, str(path))
    out = df[list(AUTHORS_COLUMNS)].astype(np.float64)
    out.insert(0, "task", task)
    return _rounded(out[[*KEYS, "ndTE", "work", "cost"]]).reset_index(drop=True)


def authors_table(paths: dict | None = None):
    """Both tasks of the authors' results in one table (default: the bundled copies).

    Parameters
    ----------
    paths : dict, optional
        {task: path}; default the files of :data:`AUTHORS_FILES` in
        ``moth/data/authors_paper2/``.

    Returns
    -------
    pandas.DataFrame
        As :func:`read_authors_csv`, the tasks one after the other.
    """
    import pandas as pd

    if paths is None:
        root = importlib.resources.files("moth") / "data" / "authors_paper2"
        paths = {task: pathlib.Path(str(root / name)) for task, name in AUTHORS_FILES.items()}
    if not isinstance(paths, dict) or not paths:
        raise ValueError("paths: expected a dict {task: path} with at least one task")
    return pd.concat([read_authors_csv(p, t) for t, p in paths.items()], ignore_index=True)


def check_project_table(df):
    """A project flights table, validated: :data:`KEYS`, ``ndTE`` and ``cost`` per flight.

    ``ndTE`` and ``cost`` may be NaN or +inf (the authors' definitions allow both);
    they must be numbers.

    Returns
    -------
    pandas.DataFrame
        The key and metric columns, factors rounded for matching.

    Raises
    ------
    ValueError
        Not a table, a missing column, an unknown task, a non-numeric value or a bad
        factor; the message names the column.
    """
    import pandas as pd

    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"project flights: expected a pandas DataFrame, got {type(df).__name__}")
    need = [*KEYS, *METRICS]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ValueError(f"project flights: missing column(s) {', '.join(missing)}; expected "
                         f"{', '.join(need)}")
    bad = sorted(set(df["task"].astype(str)) - set(TASKS)) if len(df) else []
    if bad:
        raise ValueError(f"project flights: column 'task' holds {bad[0]!r}; expected one of "
                         f"{', '.join(TASKS)}")
    _numeric_columns(df, [*FACTORS, *METRICS], "project flights")
    _check_factors(df, "project flights")
    out = df[need].copy()
    out["task"] = out["task"].astype(str)
    for c in (*FACTORS, *METRICS):
        out[c] = out[c].astype(np.float64)
    return _rounded(out).reset_index(drop=True)


def cell_label(cell) -> str:
    """A short label of a cell: "m×0.1 K×10", "s×2 e 0.4", or "baseline".

    >>> cell_label((0.1, 10.0, 1.0, 0.0)), cell_label((1.0, 1.0, 2.0, 0.4))
    ('m×0.1 K×10', 's×2 e 0.4')
    """
    m, k, s, e = (float(v) for v in cell)
    if (m, k, s, e) == (1.0, 1.0, 1.0, 0.0):
        return "baseline"
    if (s, e) == (1.0, 0.0):
        return f"m×{m:g} K×{k:g}"
    if (m, k) == (1.0, 1.0):
        return f"s×{s:g} e {e:g}"
    return f"m×{m:g} K×{k:g} s×{s:g} e {e:g}"


def _order(cells):
    """Cells in task order, the grid's order first, then any others sorted."""
    grid = {tuple(round(v, _DIGITS) for v in c): i for i, c in enumerate(GRID)}

    def key(c):
        task, factors = c[0], tuple(c[1:])
        t = TASKS.index(task) if task in TASKS else len(TASKS)
        return (t, grid.get(factors, len(grid)), factors)

    return sorted(cells, key=key)


def _stats(values) -> tuple:
    v = np.asarray(values, dtype=np.float64)
    fin = v[np.isfinite(v)]
    if not fin.size:
        return 0, math.nan, math.nan, math.nan, int(v.size)
    q25, q50, q75 = np.quantile(fin, [0.25, 0.5, 0.75])
    return int(fin.size), float(q50), float(q25), float(q75), int(v.size - fin.size)


def comparison(authors, project):
    """The comparison table: one row per cell and metric (:data:`COMPARISON_COLUMNS`).

    Parameters
    ----------
    authors : pandas.DataFrame
        :func:`authors_table` (or :func:`read_authors_csv` rows).
    project : pandas.DataFrame
        One row per project flight (:func:`check_project_table`).

    Returns
    -------
    pandas.DataFrame
        Rows for every cell of either table (the authors' grid first), metric
        ``ndTE`` then ``cost``: n, median, 25 % and 75 % quantiles of the finite
        values of each side, the two-sided Mann–Whitney U test's P (NaN if a side
        has no finite value) and the count of non-finite values of each side.
    """
    import pandas as pd

    a = _rounded(authors)
    p = check_project_table(project)
    cells = {tuple(r) for r in a[list(KEYS)].itertuples(index=False)}
    cells |= {tuple(r) for r in p[list(KEYS)].itertuples(index=False)}
    ga = {k: g for k, g in a.groupby(list(KEYS), sort=False)}
    gp = {k: g for k, g in p.groupby(list(KEYS), sort=False)}
    rows = []
    for cell in _order(cells):
        for metric in METRICS:
            xa = ga[cell][metric].to_numpy() if cell in ga else np.array([])
            xp = gp[cell][metric].to_numpy() if cell in gp else np.array([])
            na, meda, q25a, q75a, nfa = _stats(xa)
            npj, medp, q25p, q75p, nfp = _stats(xp)
            mw = mannwhitney(xa, xp)
            rows.append({**dict(zip(KEYS, cell)), "metric": metric,
                         "n_authors": na, "median_authors": meda, "q25_authors": q25a,
                         "q75_authors": q75a, "n_project": npj, "median_project": medp,
                         "q25_project": q25p, "q75_project": q75p, "mannwhitney_p": mw["p"],
                         "nonfinite_authors": nfa, "nonfinite_project": nfp})
    return pd.DataFrame(rows, columns=COMPARISON_COLUMNS)


def write_comparison(table, path) -> pathlib.Path:
    """Write :func:`comparison`'s table as CSV, atomically (no half-written file)."""
    return atomic_write(path, lambda tmp: table.to_csv(tmp, index=False, float_format="%.10g"))
