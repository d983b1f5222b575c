"""Tests of moth.experiment.blinding and `moth blind` / `moth unblind`."""

import json

import pandas as pd
import pytest

from moth import cli
from moth.experiment.blinding import blind, parse_score, unblind
from moth.experiment.incidence import incidence


def make_videos(root, groups=(("restricted", 4), ("sham", 5))):
    """Fake clips whose contents name their origin; returns {relative path: treatment}."""
    truth = {}
    for g, n in groups:
        (root / g).mkdir(parents=True)
        for i in range(n):
            rel = f"{g}/bout{i}.MP4" if i == 0 else f"{g}/bout{i}.mp4"
            (root / rel).write_bytes(f"{rel}\n".encode())
            truth[rel] = g
    (root / "sham" / "notes.txt").write_text("not a video")
    return truth


def test_blind_from_subfolders(tmp_path):
    truth = make_videos(tmp_path / "videos")
    res = blind(tmp_path / "videos", tmp_path / "scoring", seed=3)
    assert res.key_path == tmp_path / "scoring_key.csv" and res.seed == 3
    key = pd.read_csv(res.key_path)
    assert list(key["clip"]) == [f"clip_{i:03d}.mp4" for i in range(1, 10)] == res.clips
    assert dict(zip(key["original"], key["treatment"])) == truth
    for clip, original in zip(key["clip"], key["original"]):  # each copy is its original
        assert (tmp_path / "scoring" / clip).read_bytes() == f"{original}\n".encode()
    assert sorted(p.name for p in (tmp_path / "scoring").iterdir()) == sorted(res.clips + [
        "scoresheet.csv"])  # no key, no notes, no original names among the scorers' files
    sheet = pd.read_csv(res.sheet_path, keep_default_na=False)
    assert list(sheet.columns) == ["clip", "scorer", "score", "blinding"]
    assert list(sheet["clip"]) == res.clips and set(sheet["blinding"]) == {res.blinding}


def test_shuffle_depends_on_seed_only(tmp_path):
    make_videos(tmp_path / "v")
    orders = []
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        res = blind(tmp_path / "v", tmp_path / name, seed=seed)
        orders.append(list(pd.read_csv(res.key_path)["original"]))
    assert orders[0] == orders[1] and orders[0] != orders[2]
    assert sorted(orders[0]) == sorted(orders[2])
    drawn = blind(tmp_path / "v", tmp_path / "d")  # a drawn seed is recorded: it redoes the order
    again = blind(tmp_path / "v", tmp_path / "e", seed=drawn.seed)
    assert list(pd.read_csv(drawn.key_path)["original"]) == list(pd.read_csv(again.key_path)[
        "original"])


def test_never_overwrites_a_key(tmp_path):
    make_videos(tmp_path / "v")
    blind(tmp_path / "v", tmp_path / "s", seed=1)
    before = (tmp_path / "s_key.csv").read_bytes()
    with pytest.raises(ValueError, match="key already exists; refusing to overwrite"):
        blind(tmp_path / "v", tmp_path / "s2", seed=2, key_path=tmp_path / "s_key.csv")
    assert (tmp_path / "s_key.csv").read_bytes() == before
    with pytest.raises(ValueError, match="already holds clip_"):
        blind(tmp_path / "v", tmp_path / "s", seed=2, key_path=tmp_path / "other_key.csv")
    with pytest.raises(ValueError, match="must not be inside"):
        blind(tmp_path / "v", tmp_path / "s3", key_path=tmp_path / "s3" / "key.csv")


def test_blind_from_manifest_and_errors(tmp_path):
    v = tmp_path / "v"
    v.mkdir()
    for i in range(4):
        (v / f"c{i}.avi").write_bytes(bytes([i]))
    (v / "manifest.csv").write_text("file,treatment\n" + "".join(
        f"c{i}.avi,{'ab'[i // 2]}\n" for i in range(4)))
    res = blind(v, tmp_path / "out", seed=0)
    key = pd.read_csv(res.key_path)
    assert dict(zip(key["original"], key["treatment"])) == {"c0.avi": "a", "c1.avi": "a",
                                                            "c2.avi": "b", "c3.avi": "b"}
    assert all(c.endswith(".avi") for c in key["clip"])
    (v / "manifest.csv").write_text("file,treatment\nc9.avi,a\n")
    with pytest.raises(FileNotFoundError, match="c9.avi"):
        blind(v, tmp_path / "out2")
    (v / "manifest.csv").write_text("file,group\nc1.avi,a\n")
    with pytest.raises(ValueError, match=r"manifest\.csv: missing column"):
        blind(v, tmp_path / "out3")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no clips found"):
        blind(tmp_path / "empty", tmp_path / "out4")


def test_parse_score():
    assert [parse_score(v) for v in ("Yes", "y", "1", "TRUE", "no", "N", "0", "1.0", "", None)] == [
        True, True, True, True, False, False, False, True, None, None]
    with pytest.raises(ValueError, match="not yes/no"):
        parse_score("maybe")


def scored(tmp_path, yes_clips_per_scorer):
    """Blind 9 clips, then have each scorer say yes to the clips whose original is chosen."""
    make_videos(tmp_path / "v")
    res = blind(tmp_path / "v", tmp_path / "s", seed=5)
    key = pd.read_csv(res.key_path)
    rows = []
    for scorer, chosen in yes_clips_per_scorer.items():
        for clip, original in zip(key["clip"], key["original"]):
            rows.append({"clip": clip, "scorer": scorer, "score": "yes" if chosen(original) else "no",
                         "blinding": res.blinding})
    return res, key, pd.DataFrame(rows)


def test_unblind_tallies_and_tests(tmp_path):
    yes_rule = {
        "s1": lambda o: o.startswith("restricted"),
        "s2": lambda o: o.startswith("restricted") and not o.endswith("3.mp4"),
        "s3": lambda o: o == "sham/bout1.mp4",
    }
    res, key, scores = scored(tmp_path, yes_rule)
    scores.to_csv(tmp_path / "scores.csv", index=False)
    out = unblind(tmp_path / "scores.csv", res.key_path)
    # by construction: restricted 4 + 3 + 0 yes of 12, sham 0 + 0 + 1 of 15
    assert out.tally.loc["restricted", ["yes", "total", "clips"]].tolist() == [7, 12, 4]
    assert out.tally.loc["sham", ["yes", "total", "clips"]].tolist() == [1, 15, 5]
    ref = incidence([(7, 12), (1, 15)], fisher=True)
    assert out.test.chi2 == pytest.approx(ref.chi2) and out.test.fisher_p == pytest.approx(ref.fisher_p)
    assert out.rank_sum["first"] == "restricted" and 0 < out.rank_sum["p"] < 1
    assert out.unscored == []

    wide = scores.pivot(index="clip", columns="scorer", values="score").reset_index()
    wide["blinding"] = res.blinding  # as the scoring sheets carry it
    wide.loc[wide["clip"] == key["clip"][0], "s3"] = ""  # one blank: unscored, skipped
    wide.to_csv(tmp_path / "wide.csv", index=False)
    out2 = unblind(tmp_path / "wide.csv", res.key_path)
    assert out2.tally["total"].sum() == 26


def test_unblind_errors(tmp_path):
    res, _key, scores = scored(tmp_path, {"s1": lambda o: True})
    bad = scores.copy()
    bad.loc[0, "clip"] = "clip_999.mp4"
    bad.to_csv(tmp_path / "unknown.csv", index=False)
    with pytest.raises(ValueError, match=r"unknown\.csv: clip\(s\) not in the key.*clip_999"):
        unblind(tmp_path / "unknown.csv", res.key_path)
    bad = scores.copy()
    bad.loc[2, "score"] = "perhaps"
    bad.to_csv(tmp_path / "perhaps.csv", index=False)
    with pytest.raises(ValueError, match=r"perhaps\.csv: clip .* \(row 4\).*not yes/no"):
        unblind(tmp_path / "perhaps.csv", res.key_path)
    with pytest.raises(FileNotFoundError, match="missing.csv"):
        unblind(tmp_path / "missing.csv", res.key_path)


def test_cli_blind_unblind_round_trip(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", ["moth.commands.blind", "moth.commands.unblind"])
    make_videos(tmp_path / "v")
    assert cli.main(["blind", str(tmp_path / "v"), "--out", str(tmp_path / "s"), "--seed", "9"]) == 0
    assert "9 clips" in capsys.readouterr().out
    key = pd.read_csv(tmp_path / "s_key.csv")
    sheet = pd.read_csv(tmp_path / "s" / "scoresheet.csv")
    treat = dict(zip(key["clip"], key["treatment"]))
    sheet["scorer"] = "v1"
    sheet["score"] = ["yes" if treat[c] == "restricted" else "no" for c in sheet["clip"]]
    sheet.to_csv(tmp_path / "scores.csv", index=False)
    assert cli.main(["unblind", str(tmp_path / "scores.csv"), str(tmp_path / "s_key.csv"),
                     "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["tally"] == {"restricted": {"yes": 4, "total": 4, "clips": 4},
                            "sham": {"yes": 0, "total": 5, "clips": 5}}
    assert res["test"]["chi2"] == pytest.approx(incidence([(4, 4), (0, 5)]).chi2)
    assert cli.main(["blind", str(tmp_path / "v"), "--out", str(tmp_path / "s")]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert cli.main(["unblind", str(tmp_path / "scores.csv"), str(tmp_path / "s_key.csv")]) == 0
    assert "restricted: 4 of 4" in capsys.readouterr().out
