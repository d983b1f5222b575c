"""Tests of moth.experiment.incidence and `moth incidence`."""

import json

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
