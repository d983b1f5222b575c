"""The authors' Paper II data (bundled copy) and the comparison code, on a small slice."""

from __future__ import annotations

import hashlib
import importlib.resources
import math
import pathlib
import re

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from moth.study import paper2 as p2

DATA = pathlib.Path(str(importlib.resources.files("moth") / "data" / "authors_paper2"))


def test_bundled_copy_matches_its_provenance():
    text = (DATA / "PROVENANCE.md").read_text()
    for name in p2.AUTHORS_FILES.values():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}`"))
        digest = re.search(r"\b([0-9a-f]{64})\b", row).group(1)
        assert hashlib.sha256((DATA / name).read_bytes()).hexdigest() == digest, name
        assert "JorgeBJr/multibodyDynamicsModel" in row
        assert "7891f76f69bebed18aea4b90f686dbc5bcf01bf6" in row


@pytest.fixture(scope="module")
def authors():
    return p2.authors_table()


def test_the_grid_is_the_csvs(authors):
    assert len(p2.GRID) == 17
    for task in p2.TASKS:
        sub = authors[authors["task"] == task]
        cells = {tuple(r) for r in sub[list(p2.FACTORS)].itertuples(index=False)}
        assert cells == set(p2.GRID), task
        counts = sub.groupby(list(p2.FACTORS)).size()
        baseline = counts.loc[(1.0, 1.0, 1.0, 0.0)]
        assert baseline == (80 if task == "hover" else 40)
        assert (counts.drop((1.0, 1.0, 1.0, 0.0)) == 40).all()
    assert len(authors) == 680 + 720
    assert np.isfinite(authors[["ndTE", "work", "cost"]].to_numpy()).all()


# a slice: three cells of the vertical task
SLICE = [(0.1, 0.1, 1.0, 0.0), (1.0, 1.0, 1.0, 0.0), (1.0, 1.0, 2.0, 0.4)]


def _slice(authors):
    sel = authors["task"] == "vertical"
    keep = np.zeros(len(authors), bool)
    for cell in SLICE:
        c = sel.copy()
        for col, v in zip(p2.FACTORS, cell):
            c &= authors[col] == v
        keep |= c.to_numpy()
    return authors[keep].reset_index(drop=True)


def _project(cell, ndte, cost, task="vertical"):
    return pd.DataFrame({"task": task, **dict(zip(p2.FACTORS, cell)), "ndTE": ndte, "cost": cost})


def test_comparison_on_a_slice_with_known_project_medians(authors):
    a = _slice(authors)
    project = pd.concat([
        # cell 1: 1..5 -> median 3, quartiles 2 and 4; far above the authors' ndTE
        _project(SLICE[0], [1.0, 2.0, 3.0, 4.0, 5.0], [10.0, 20.0, 30.0, 40.0, 50.0]),
        # cell 2: the authors' own flights -> the same statistics, P = 1
        _project(SLICE[1], *(a.loc[(a["length_scale"] == 1.0) & (a["abdominal_mass"] == 1.0),
                                   m].to_numpy() for m in ("ndTE", "cost"))),
        # cell 3: two flights, one with an infinite cost
        _project(SLICE[2], [0.01, 0.03], [100.0, math.inf]),
    ], ignore_index=True)
    table = p2.comparison(a, project)
    assert list(table.columns) == p2.COMPARISON_COLUMNS
    assert len(table) == 3 * 2
    assert list(table["metric"]) == ["ndTE", "cost"] * 3
    assert [tuple(r) for r in table[list(p2.FACTORS)].itertuples(index=False)][::2] == SLICE

    def row(cell, metric):
        sel = (table["metric"] == metric)
        for c, v in zip(p2.FACTORS, cell):
            sel &= table[c] == v
        (i,) = np.flatnonzero(sel)
        return table.iloc[i]

    r = row(SLICE[0], "ndTE")
    assert (r["n_project"], r["median_project"], r["q25_project"], r["q75_project"]) == (5, 3.0,
                                                                                         2.0, 4.0)
    x = a.loc[a["abdominal_mass"] == 0.1, "ndTE"].to_numpy()
    assert r["n_authors"] == 40 and r["median_authors"] == pytest.approx(np.median(x))
    assert r["q25_authors"] == pytest.approx(np.percentile(x, 25))
    assert r["mannwhitney_p"] == pytest.approx(
        stats.mannwhitneyu(x, [1, 2, 3, 4, 5], alternative="two-sided").pvalue)
    assert r["mannwhitney_p"] < 1e-3
    assert row(SLICE[0], "cost")["median_project"] == 30.0
    same = row(SLICE[1], "cost")
    assert same["median_project"] == same["median_authors"] and same["mannwhitney_p"] == 1.0
    inf = row(SLICE[2], "cost")
    assert (inf["n_project"], inf["median_project"], inf["nonfinite_project"]) == (1, 100.0, 1)
    assert row(SLICE[2], "ndTE")["median_project"] == pytest.approx(0.02)


def test_cells_on_one_side_only(authors):
    a = _slice(authors)
    project = _project((10.0, 10.0, 1.0, 0.0), [0.2], [3.0], task="hover")
    table = p2.comparison(a, project)
    missing = table[(table["abdominal_mass"] == 0.1) & (table["metric"] == "ndTE")].iloc[0]
    assert missing["n_project"] == 0 and math.isnan(missing["median_project"])
    assert math.isnan(missing["mannwhitney_p"])
    extra = table[table["task"] == "hover"]
    assert list(extra["n_authors"]) == [0, 0] and list(extra["n_project"]) == [1, 1]
    assert table["task"].iloc[-1] == "hover"  # the vertical task first


def test_write_comparison_is_atomic_csv(authors, tmp_path):
    a = _slice(authors)
    table = p2.comparison(a, _project(SLICE[0], [1.0], [2.0]))
    path = p2.write_comparison(table, tmp_path / "comparison.csv")
    back = pd.read_csv(path)
    assert list(back.columns) == p2.COMPARISON_COLUMNS and len(back) == len(table)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["comparison.csv"]


def _csv(tmp_path, text, name="a.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


HEADER = "ndTE,work,cost,abdominal_mass,spring_constant,length_scale,petiole_length\n"


@pytest.mark.parametrize("text, message", [
    ("ndTE,cost\n0.1,2\n", "missing column(s) work, abdominal_mass"),
    (HEADER, "no rows; expected one row per flight"),
    (HEADER + "0.1,0.2,fast,1,1,1,0\n", "column 'cost' holds non-numeric values (e.g. 'fast')"),
    (HEADER + "0.1,0.2,3,-1,1,1,0\n", "column 'abdominal_mass' row 1 is -1.0; expected a positive"),
    (HEADER + "0.1,0.2,3,1,1,1,-0.2\n", "column 'petiole_length' row 1 is -0.2; expected a non-neg"),
    (HEADER + "0.1,0.2,3,1,1,,0\n", "column 'length_scale' row 1 is nan"),
])
def test_bad_authors_csv_is_named(tmp_path, text, message):
    path = _csv(tmp_path, text)
    with pytest.raises(ValueError, match=re.escape(f"{path}: {message}")):
        p2.read_authors_csv(path, "vertical")


def test_bad_authors_file_kinds(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        p2.read_authors_csv(tmp_path / "none.csv", "hover")
    binary = tmp_path / "b.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="not a readable authors' per-flight CSV"):
        p2.read_authors_csv(binary, "hover")
    with pytest.raises(ValueError, match="task: expected one of vertical, hover, got 'up'"):
        p2.read_authors_csv(_csv(tmp_path, HEADER + "0.1,0.2,3,1,1,1,0\n"), "up")


@pytest.mark.parametrize("change, message", [
    (lambda d: d.drop(columns=["cost"]), "project flights: missing column(s) cost"),
    (lambda d: d.assign(task="sideways"), "column 'task' holds 'sideways'"),
    (lambda d: d.assign(ndTE="low"), "column 'ndTE' holds non-numeric values"),
    (lambda d: d.assign(length_scale=0.0), "column 'length_scale' row 1 is 0.0"),
])
def test_bad_project_table_is_named(change, message):
    good = _project(SLICE[0], [0.1], [2.0])
    with pytest.raises(ValueError, match=re.escape(message)):
        p2.check_project_table(change(good))
    with pytest.raises(ValueError, match="expected a pandas DataFrame"):
        p2.check_project_table([1, 2])


def test_figure_of_a_slice(authors, tmp_path):
    from moth.study.paper2_figure import comparison_figure

    a = _slice(authors)
    path = comparison_figure(a, _project(SLICE[1], [0.03, 0.04], [60.0, 70.0]), tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
