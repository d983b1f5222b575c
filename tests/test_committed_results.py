"""The committed studies (docs/results/) are data a clone can re-use: reported from the manifest
and flights.csv alone, with the verdicts they were committed with, naming no folder of a machine."""

from __future__ import annotations

import json
import pathlib
import re
import shutil

import pandas as pd
import pytest

from moth import metric_table
from moth.figstyle import save_figure
from moth.study import report, stats
from moth.study.design import flight_seed

RESULTS = pathlib.Path(__file__).resolve().parent.parent / "docs" / "results"
HYBRID = RESULTS / "hybrid-2022-2019-40x10s"
#: Folders with a manifest: the studies a clone can report again.
# A Paper II validation folder (comparison.csv) is written by `moth paper2`, not `moth report`:
# tests/test_paper2_validation.py recomputes it from its committed files.
STUDIES = sorted(p.parent for p in RESULTS.glob("*/manifest.json")
                 if not (p.parent / "comparison.csv").exists())
#: The verdicts of the hybrid study's first report (commit 33481fe, the claims code before the
#: claims were data), in its order: 8 claims, then the 3 tracking-error claims under
#: authors-matlab.
FIRST_VERDICTS = ["agree", "agree", "disagree", "disagree", "disagree", "agree", "disagree",
                  "agree", "agree", "disagree", "disagree"]
_ABSOLUTE = re.compile(r"(?<![\w.])(/work/|/tmp/|/root/|/home/|/Users/|[A-Za-z]:\\)")


def test_no_committed_result_names_a_folder_of_a_machine():
    texts = [p for p in RESULTS.rglob("*") if p.is_file() and p.suffix in
             (".md", ".json", ".csv", ".toml", ".txt")]
    assert texts
    bad = [f"{p.relative_to(RESULTS)}: {m.group(0)}" for p in texts
           for m in [_ABSOLUTE.search(p.read_text(encoding="utf-8", errors="replace"))] if m]
    assert not bad, bad


def test_no_committed_figure_holds_the_writers_url_tag():
    """moth.figstyle.save_figure drops the PNG writer's software tag (a URL)."""
    pngs = sorted((RESULTS.parent).rglob("*.png"))
    pngs = [p for p in pngs if "_build" not in p.parts]
    assert pngs
    for path in pngs:
        assert b"matplotlib.org" not in path.read_bytes(), path


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_figures_are_written_through_the_atomic_writer(tmp_path, monkeypatch, suffix):
    """save_figure writes as every output is (moth.io.atomic_write): never through a link, and
    a failed write (a full disk) is one error naming the target, leaving the old file whole
    and no temporary beside it."""
    import errno
    import os

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 2))
    fig.subplots().plot(range(50), [(i * 37) % 23 for i in range(50)])
    out = tmp_path / f"f{suffix}"
    assert save_figure(fig, out, 100) == out
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG" if suffix == ".png" else b"<?xml")
    if suffix == ".png":
        assert b"tEXtSoftware" not in data and b"matplotlib.org" not in data
    target, link = tmp_path / f"target{suffix}", tmp_path / f"link{suffix}"
    target.write_bytes(b"mine")
    link.symlink_to(target.name)
    with pytest.raises(ValueError, match="symbolic link"):
        save_figure(fig, link, 100)
    assert target.read_bytes() == b"mine"

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space left") as err:
        save_figure(fig, target, 100)
    assert err.value.filename == str(target)
    assert target.read_bytes() == b"mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, target.name, link.name])


def test_the_hybrid_study_is_committed_with_its_manifest():
    assert HYBRID in STUDIES
    m = json.loads((HYBRID / "manifest.json").read_text())
    assert m["format"] == "moth-sweep/2" and m["design"]["base"]["name"] == "hybrid-2022-2019"
    assert m["history"][0]["flown"] == 320 and m["history"][0]["workers"] == 2
    assert not (HYBRID / "flights").exists()
    df = pd.read_csv(HYBRID / "flights.csv", dtype={"seed": str})
    assert len(df) == 320
    assert all(s == str(flight_seed(0, c, r)) for c, r, s in zip(df.cell, df.run, df.seed))


@pytest.mark.parametrize("study", STUDIES, ids=[p.name for p in STUDIES])
def test_a_committed_study_reports_again_from_its_files(study, tmp_path):
    """On a clone (no flight files) the report reads flights.csv, checked against the manifest,
    and gives the claims it was committed with."""
    out = tmp_path / "r"
    text = report.write_report(study, out=out).read_text()
    assert "from the committed flight table `flights.csv`" in text
    assert "Figs. A2/A3 need the flight files" in text
    new = json.loads((out / "report.json").read_text())
    old = json.loads((study / "report.json").read_text())  # maybe of an older report
    assert new["claims"] == old["claims"]
    got, committed = pd.read_csv(out / "flights.csv"), pd.read_csv(study / "flights.csv")
    common = [c for c in committed.columns if c in got.columns]
    pd.testing.assert_frame_equal(got[common], committed[common])
    assert list(got["cell"]) == list(committed.get("cell", committed["group"]))
    for name in ("figA2_regular.png", "figA3_reduced.png"):
        if (study / name).exists():
            assert (out / name).read_bytes() == (study / name).read_bytes()
    assert not _ABSOLUTE.search(text) and not _ABSOLUTE.search(json.dumps(new))


def test_the_hybrid_verdicts_are_those_first_reported():
    js = json.loads((HYBRID / "report.json").read_text())
    assert [c["verdict"] for c in js["claims"]] == FIRST_VERDICTS


def test_committed_studies_side_by_side(tmp_path):
    other = tmp_path / "elsewhere" / HYBRID.name
    shutil.copytree(HYBRID, other)
    out = tmp_path / "cmp"
    report.write_comparison([HYBRID, other], out)
    text, js = (out / "report.md").read_text(), (out / "report.json").read_text()
    assert [s["label"] for s in json.loads(js)["studies"]] == [
        f"results/{HYBRID.name}", f"elsewhere/{HYBRID.name}"]
    assert "**Settings that differ:** none." in text
    assert not _ABSOLUTE.search(text) and not _ABSOLUTE.search(js)


def test_a_flight_table_is_checked_row_by_row(tmp_path):
    design = stats.study_design(HYBRID)
    df = pd.read_csv(HYBRID / "flights.csv", dtype={"seed": str})
    first = df.drop(columns=["cell", "tracking_error_paper2"])  # the first layout: group only
    first.to_csv(tmp_path / "first.csv", index=False)
    got = stats.read_flights_csv(tmp_path / "first.csv", design)
    assert list(got["cell"]) == list(df["cell"]) and got.attrs["missing_metrics"] == [
        "tracking_error_paper2", *(m.name for m in metric_table.FREQUENCY_RESPONSE_METRICS)]
    for change, match in ((lambda d: d.assign(run=d.run.where(d.index != 3, 40)),
                           r"row 5: run 40; expected an integer in \[0, 40\)"),
                          (lambda d: pd.concat([d, d.iloc[[7]]]), ("row 322: run 7 of cell "
                                                                  "fa-regular appears twice")),
                          (lambda d: d.assign(abdomen="reduced"), ("row 2: treatment-abdomen "
                                                                  "fa-reduced, expected fa-regular")),
                          (lambda d: d.assign(tracking_error_mean="low"),
                           "column 'tracking_error_mean' holds non-numeric values"),
                          (lambda d: d.drop(columns=["seed"]), r"no column\(s\) \['seed'\]")):
        change(df).to_csv(tmp_path / "bad.csv", index=False)
        with pytest.raises(ValueError, match=match):
            stats.read_flights_csv(tmp_path / "bad.csv", design)


#: The committed frequency-response folders: ``<study>/frf/`` (re-flown bit for bit) and
#: ``<study>/frf-<platform>/`` (re-flown on another platform; scripts/frf_study.py).
FRF_FOLDERS = sorted(p.parent for p in RESULTS.glob("*/frf*/frf_flights.csv"))


def test_there_are_committed_frequency_responses():
    names = {f"{p.parent.name}/{p.name}" for p in FRF_FOLDERS}
    assert {"planners-cem-10x10s/frf", "planners-mppi-10x10s/frf",
            "paper-2022-40x10s/frf-avx2"} <= names


@pytest.mark.parametrize("folder", FRF_FOLDERS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_committed_frequency_responses_agree_with_their_study(folder):
    """Per flight, the per-frequency table is the per-flight one; a bit-for-bit folder's numbers
    are its study's flights.csv columns; another platform's folder lists every committed value
    of its flights beside the re-flown one, and its flights are the study's (cell, run, seed)."""
    flights = pd.read_csv(folder / "frf_flights.csv", dtype={"seed": str})
    per_f = pd.read_csv(folder / "frf.csv", dtype={"seed": str})
    committed = pd.read_csv(folder.parent / "flights.csv", dtype={"seed": str})
    if "cell" not in committed.columns:
        committed["cell"] = committed["group"]
    key = ["cell", "run", "seed"]
    assert len(per_f) == len(flights) * per_f["frequency_hz"].nunique()
    for q, col in (("gain", "gain"), ("phase", "phase_deg"), ("epsilon", "epsilon")):
        for f, d in per_f.groupby("frequency_hz"):
            m = flights.merge(d, on=key)
            assert len(m) == len(flights)
            assert m[f"frf_{q}_f{f:g}"].to_numpy() == pytest.approx(m[col].to_numpy(),
                                                                     rel=1e-12, nan_ok=True)
    m = flights.merge(committed, on=key, suffixes=("", "_committed"))
    assert len(m) == len(flights), "every flight of the folder is a flight of its study"
    if folder.name == "frf":
        names = [c for c in flights.columns if c.startswith("frf_")]
        for c in names:
            assert m[c].to_numpy() == pytest.approx(m[f"{c}_committed"].to_numpy(), rel=1e-12,
                                                    nan_ok=True), c
    else:
        diff = pd.read_csv(folder / "refly-differences.csv")
        assert set(zip(diff["cell"], diff["run"])) == set(zip(flights["cell"], flights["run"]))
        both = diff.merge(committed, on=["cell", "run"])
        for c, d in both.groupby("column"):
            assert d["committed"].to_numpy() == pytest.approx(d[c].to_numpy(), rel=1e-12,
                                                              nan_ok=True), c
        assert (diff["relative_difference"] > 0).any(), "another platform's flights differ"


#: The committed walks (docs/decisions.md §D19): walk.json and flights.csv, no flight files.
WALKS = sorted(p.parent for p in RESULTS.glob("*/walk.json"))


def test_there_are_committed_walks():
    assert {"walk-paper-2022-code-2020", "walk-paper-2022-code-2019"} <= {p.name for p in WALKS}


@pytest.mark.parametrize("walk", WALKS, ids=lambda p: p.name)
def test_a_committed_walk_recomputes_from_its_walk_json_and_flights_csv(walk, tmp_path):
    """Every claim per point, where each claim turns and every statistic with its interval."""
    from moth.study.walk_report import write_walk_report

    w = tmp_path / walk.name
    w.mkdir()
    for name in ("walk.json", "flights.csv"):
        shutil.copyfile(walk / name, w / name)
    write_walk_report(w, out=tmp_path / "out")
    assert json.loads((tmp_path / "out" / "report.json").read_text()) == \
        json.loads((walk / "report.json").read_text())
    findings = (walk / "findings.md").read_text()
    assert "turn" in findings and "(report.md)" in findings
    pending = json.loads((walk / "report.json").read_text()).get("pending", {})
    # a walk committed while it flies says so, and names each point not yet flown
    assert ("in progress" in findings) == bool(pending)
    for label in pending:
        assert f"`{label}`" in findings
