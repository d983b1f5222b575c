"""Tests of moth.experiment.incidence and `moth incidence`."""

import json
import math

import numpy as np
import pytest
from scipy.stats import chi2 as chi2_dist
from scipy.stats import fisher_exact

from moth import cli
from moth.experiment.incidence import incidence, parse_count


def pearson(counts, yates=False):
    """Chi-squared of a groups x (yes, no) table, written out by hand."""
    obs = np.array([(y, t - y) for y, t in counts], float)
    exp = obs.sum(axis=1, keepdims=True) * obs.sum(axis=0, keepdims=True) / obs.sum()
    dev = np.abs(obs - exp) - (0.5 if yates else 0.0)
    return float(np.sum(dev**2 / exp))


def test_reproduces_paper_flight_incidence():
    r = incidence([(7, 40), (18, 37)])
    assert f"{r.chi2:.4f}" == "8.5053"
    assert f"{r.p:.6f}" == "0.003541"
    assert (r.df, r.n, r.yates, r.fisher_p) == (1, 77, False, None)
    assert str(r).startswith("chi2(1, N=77) = 8.5053, P = 0.003541")


def test_matches_hand_formula_with_and_without_yates():
    counts = [(7, 40), (18, 37)]
    assert incidence(counts).chi2 == pytest.approx(pearson(counts), rel=1e-12)
    ry = incidence(counts, yates=True)
    assert ry.yates and ry.chi2 == pytest.approx(pearson(counts, yates=True), rel=1e-12)
    assert ry.p == pytest.approx(chi2_dist.sf(ry.chi2, 1))
    three = [(3, 10), (5, 12), (9, 11)]
    r3 = incidence(three)
    assert r3.df == 2 and r3.chi2 == pytest.approx(pearson(three), rel=1e-12)


def test_fisher_exact():
    r = incidence([(7, 40), (18, 37)], fisher=True)
    assert r.fisher_p == pytest.approx(fisher_exact([[7, 33], [18, 19]])[1])
    with pytest.raises(ValueError, match="exactly two groups"):
        incidence([(1, 5), (2, 5), (3, 5)], fisher=True)


@pytest.mark.parametrize("counts, match", [
    ([(7, 40)], "at least two groups"),
    ([(7, 4), (1, 2)], "0 <= yes <= total"),
    ([(-1, 4), (1, 2)], "0 <= yes <= total"),
    ([(1.5, 4), (1, 2)], "integers"),
    ([(0, 4), (0, 2)], "same outcome"),
    ([(1, 2, 3), (1, 2)], "not a \\(yes, total\\) pair"),
])
def test_bad_counts(counts, match):
    with pytest.raises(ValueError, match=match):
        incidence(counts)


def test_parse_count():
    assert parse_count("7/40") == (7, 40)
    for bad in ("7", "7/4/0", "a/b", "7-40"):
        with pytest.raises(ValueError, match="YES/TOTAL"):
            parse_count(bad)


def test_cli_incidence(monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.incidence"])
    assert cli.main(["incidence", "7/40", "18/37", "--fisher"]) == 0
    out = capsys.readouterr().out
    assert "chi2(1, N=77) = 8.5053, P = 0.003541" in out and "Fisher" in out
    assert cli.main(["incidence", "7/40", "18/37", "--json", "--yates"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["yates"] and res["chi2"] == pytest.approx(pearson([(7, 40), (18, 37)], True))
    assert res["yes"] == [7, 18] and res["total"] == [40, 37]
    assert cli.main(["incidence", "7/40", "18of37"]) == 2
    assert "18of37" in capsys.readouterr().err


def test_proportions_and_odds_ratio_with_woolf_ci(monkeypatch, capsys):
    r = incidence([(7, 40), (18, 37)])
    assert r.proportions == pytest.approx([7 / 40, 18 / 37])
    o = r.odds_ratio()
    # by hand: (7/33) / (18/19); se = sqrt(1/7 + 1/33 + 1/18 + 1/19)
    se = math.sqrt(1 / 7 + 1 / 33 + 1 / 18 + 1 / 19)
    assert o["odds_ratio"] == pytest.approx((7 / 33) / (18 / 19), rel=1e-12)
    assert o["ci_low"] == pytest.approx(o["odds_ratio"] * math.exp(-1.959963984540054 * se))
    assert o["ci_high"] == pytest.approx(o["odds_ratio"] * math.exp(1.959963984540054 * se))
    from scipy.stats.contingency import odds_ratio  # the same sample OR and log CI

    ref = odds_ratio([[7, 33], [18, 19]], kind="sample")
    assert (o["ci_low"], o["ci_high"]) == pytest.approx(tuple(ref.confidence_interval()))
    assert not o["corrected"]
    z = incidence([(0, 10), (5, 10)]).odds_ratio()
    assert z["corrected"] and z["odds_ratio"] == pytest.approx((0.5 / 10.5) / (5.5 / 5.5))
    assert incidence([(1, 4), (2, 4), (3, 4)]).odds_ratio() is None
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.incidence"])
    assert cli.main(["incidence", "7/40", "18/37"]) == 0
    out = capsys.readouterr().out
    assert "group 1: 7 of 40 yes (17.5 %)" in out and "group 2: 18 of 37 yes (48.6 %)" in out
    assert "odds ratio of yes (group 1 vs group 2) = 0.224, 95% CI 0.0792 to 0.633" in out


def test_groups_are_named_in_every_line(monkeypatch, capsys):
    r = incidence([(7, 40), (18, 37)], names=["experimental", "sham"])
    assert r.groups == ("experimental", "sham")
    assert r.proportion_lines() == ["experimental: 7 of 40 yes (17.5 %)",
                                    "sham: 18 of 37 yes (48.6 %)"]
    assert "odds ratio of yes (experimental vs sham) = 0.224" in str(r)
    assert r.as_dict()["groups"] == ["experimental", "sham"]
    assert r.odds_ratio()["groups"] == "experimental vs sham"
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.incidence"])
    assert cli.main(["incidence", "7/40", "18/37", "--names", "experimental", "sham"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("experimental: 7 of 40 yes (17.5 %)\nsham: 18 of 37 yes (48.6 %)\n")
    assert "group 1" not in out and "(experimental vs sham)" in out
    assert cli.main(["incidence", "7/40", "18/37", "--names", "experimental", "sham",
                     "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["groups"] == ["experimental", "sham"]


@pytest.mark.parametrize("names, match", [
    (["experimental"], "names: 1 name[(]s[)] for 2 groups"),
    (["a", "b", "c"], "names: 3 name[(]s[)] for 2 groups"),
    (["a", " "], "names: a blank name"),
    (["sham", "sham"], "names: 'sham' is given twice"),
])
def test_bad_names(names, match):
    with pytest.raises(ValueError, match=match):
        incidence([(7, 40), (18, 37)], names=names)
