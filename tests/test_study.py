"""Study statistics against scipy / scikit-posthocs, and the compact letter display."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
import scikit_posthocs as sp
from scipy import stats

from moth.study import stats as study


@pytest.fixture
def table():
    rng = np.random.default_rng(3)
    rows = []
    for i, g in enumerate(["fa-regular", "fs-regular", "ua-regular", "us-reduced"]):
        for r, v in enumerate(rng.normal(i * 0.6, 1.0, 9 + i)):
            rows.append({"cell": g, "run": r, "x": v})
    return pd.DataFrame(rows)


def test_kruskal_matches_scipy(table):
    groups = ["fa-regular", "fs-regular", "ua-regular", "us-reduced"]
    kw = study.kruskal(table, "x", groups)
    h, p = stats.kruskal(*[table.loc[table.cell == g, "x"] for g in groups])
    n, k = len(table), 4
    assert kw["H"] == pytest.approx(h) and kw["p"] == pytest.approx(p)
    assert kw["df"] == 3 and kw["n"] == n
    assert kw["eta2"] == pytest.approx((h - k + 1) / (n - k))


def test_kruskal_skips_empty_groups_and_nan(table):
    t = pd.concat([table, pd.DataFrame([{"cell": "fa-reduced", "run": 0, "x": np.nan}])])
    kw = study.kruskal(t, "x")  # all eight groups asked, four have data
    assert kw["k"] == 4 and kw["groups"] == ["fa-regular", "fs-regular", "ua-regular", "us-reduced"]
    assert study.kruskal(t[t.cell == "fa-regular"], "x")["H"] != study.kruskal(t, "x")["H"]
    assert math.isnan(study.kruskal(t[t.cell == "fa-regular"], "x")["p"])


def test_kruskal_identical_values_nan():
    t = pd.DataFrame({"cell": ["fa-regular"] * 3 + ["fs-regular"] * 3, "x": [1.0] * 6})
    assert math.isnan(study.kruskal(t, "x")["p"])


def test_dunn_matches_scikit_posthocs(table):
    groups = ["fa-regular", "fs-regular", "ua-regular", "us-reduced"]
    got = study.dunn(table, "x", groups)
    ref = sp.posthoc_dunn(table, val_col="x", group_col="cell", p_adjust="bonferroni")
    np.testing.assert_allclose(got.loc[groups, groups].to_numpy(),
                               ref.loc[groups, groups].to_numpy())
    full = study.dunn(table, "x")  # absent groups → NaN
    assert np.isnan(full.loc["fa-reduced", "fa-regular"]) and full.loc["fa-reduced", "fa-reduced"] == 1


def _pm(names, sig_pairs, p_sig=0.001):
    p = pd.DataFrame(0.9, index=names, columns=names)
    for a, b in sig_pairs:
        p.loc[a, b] = p.loc[b, a] = p_sig
    return p


@pytest.mark.parametrize("sig, expected", [
    ([], {"A": "a", "B": "a", "C": "a"}),
    ([("A", "C")], {"A": "a", "B": "ab", "C": "b"}),
    ([("A", "B"), ("A", "C"), ("B", "C")], {"A": "a", "B": "b", "C": "c"}),
    ([("A", "B")], {"A": "a", "B": "b", "C": "ab"}),
])
def test_letters_three_groups(sig, expected):
    assert study.letters(_pm(list("ABC"), sig)) == expected


def test_letters_four_groups_chain():
    # Classic example: 1–3, 1–4 and 2–4 differ → a, ab, bc, c
    p = _pm(list("1234"), [("1", "3"), ("1", "4"), ("2", "4")])
    assert study.letters(p) == {"1": "a", "2": "ab", "3": "bc", "4": "c"}


def test_letters_alpha_and_nan():
    p = _pm(list("AB"), [("A", "B")], p_sig=0.03)
    assert study.letters(p, alpha=0.05) == {"A": "a", "B": "b"}
    assert study.letters(p, alpha=0.01) == {"A": "a", "B": "a"}
    p.loc["A", "B"] = p.loc["B", "A"] = np.nan
    assert study.letters(p) == {"A": "a", "B": "a"}


def test_letters_order_gives_a_to_first():
    p = _pm(list("ABC"), [("A", "C")])
    assert study.letters(p, order=list("CBA")) == {"C": "a", "B": "ab", "A": "b"}


@pytest.mark.parametrize("seed", range(20))
def test_letters_property_random(seed):
    rng = np.random.default_rng(seed)
    names = [f"g{i}" for i in range(rng.integers(2, 9))]
    pairs = [pr for pr in itertools.combinations(names, 2) if rng.random() < 0.4]
    let = study.letters(_pm(names, pairs))
    sig = set(pairs)
    for a, b in itertools.combinations(names, 2):
        share = bool(set(let[a]) & set(let[b]))
        assert share == ((a, b) not in sig), (a, b, let)
    assert all(let[g] for g in names)


def test_best_set():
    groups = ["fa-regular", "fs-regular", "us-reduced"]
    t = pd.DataFrame({"cell": np.repeat(groups, 3), "x": [1, 2, 3, 2, 3, 4, 5, 6, 7.0]})
    p = _pm(groups, [("fa-regular", "us-reduced")])
    b = study.best_set(t, "x", p, groups=groups)
    assert b["best"] == "fa-regular" and b["set"] == ["fa-regular", "fs-regular"]
    assert b["medians"]["us-reduced"] == 6


def test_mannwhitney_matches_scipy():
    x, y = [1.0, 2.0, 3.5, np.nan, 4.0], [2.5, 5.0, 6.0, 7.0]
    r = study.mannwhitney(x, y)
    ref = stats.mannwhitneyu([1.0, 2.0, 3.5, 4.0], y, alternative="two-sided")
    assert r["U"] == ref.statistic and r["p"] == pytest.approx(ref.pvalue)
    assert r["n_x"] == 4 and r["median_y"] == 5.5
    assert math.isnan(study.mannwhitney([], y)["p"])


def test_spin():
    t = np.linspace(0, 2, 201)
    s = study.spin(t, 1.0 + 3 * 2 * np.pi * t / 2)
    assert s["turns"] == pytest.approx(3) and s["full_turn"]
    assert s["path_rad_per_s"] == pytest.approx(3 * np.pi)
    w = study.spin(t, 0.3 * np.sin(10 * t))
    assert not w["full_turn"] and w["turns"] < 0.05
    assert math.isnan(study.spin([0.0], [1.0])["turns"])
