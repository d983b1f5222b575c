"""`moth walk`: the steps between two configurations, the points, their flights and report."""

import json
import shlex
import shutil
import sys

import numpy as np
import pytest

from moth import cli
from moth.configuration import configuration
from moth.flight import load_flight
from moth.study.walk import GROUP_FIELDS, STEPS, plan_walk, read_walk, steps
from moth.study.walk_report import STATISTICS, _draw, _ratio_ci, _wilson, point_statistics

SMALL = ["--runs", "1", "--duration", "0.04", "--samples", "40", "--workers", "1",
         "--no-progress"]


@pytest.mark.parametrize("b", ["code-2020", "code-2019", "hybrid-2022-2019"])
def test_steps_partition_the_differences(b):
    a = configuration("paper-2022")
    changes = {k: v for k, v in a.changes(configuration(b)).items() if k not in GROUP_FIELDS}
    st = steps(a, b)
    fields = [f for s in st for f in s.fields]
    assert sorted(fields) == sorted(changes)  # every difference in exactly one step
    assert len(fields) == len(set(fields))
    for s in st:
        assert dict(zip(s.fields, s.values)) == {f: changes[f] for f in s.fields}
    named = [name for name, _ in STEPS]
    assert [s.name for s in st] == [n for n in named if n in {s.name for s in st}]


def test_code_2019_steps_by_name():
    st = {s.name: s.fields for s in steps("paper-2022", "code-2019")}
    assert st == {
        "torque box": ("box.tau_abdo",),
        "pose and goal angle": ("goal.theta", "params.phi0", "params.theta0"),
        "geometry": ("params.L2", "params.a2", "params.b1", "params.b2"),
        "executed fraction and goal clock": ("controller.execute", "goal.lead", "goal.step"),
        "initial velocities": ("initial.xd", "initial.yd"),
        "spring": ("params.kappa",),
        "densities": ("params.rho1", "params.rho2"),
    }


def test_plan_points_and_endpoints():
    a, b = configuration("paper-2022"), configuration("code-2019")
    plan = plan_walk(a, b)
    n = len(plan.steps)
    assert len(plan.alone) == n and len(plan.path) == n + 1
    assert plan.path[0] == "start" and plan.path[1] == plan.alone[0] and plan.path[-1] == "end"
    assert len(plan.points) == 1 + n + (n - 1)  # the first step alone is the path's first point
    assert plan.point("start").config.identity() == a.identity()
    assert plan.point("end").config is b
    for label, s in zip(plan.alone, plan.steps):
        changed = plan.point(label).config.changes(a)
        assert sorted(changed) == sorted(s.fields)
    k = 3
    cum = plan.point(plan.path[k]).config.changes(a)
    assert sorted(cum) == sorted(f for s in plan.steps[:k] for f in s.fields)


def test_order_and_refusals():
    names = [s.name for s in steps("paper-2022", "code-2020")]
    rev = list(reversed(names))
    assert [s.name for s in steps("paper-2022", "code-2020", ",".join(rev))] == rev
    with pytest.raises(ValueError, match="expected every step of this walk once"):
        steps("paper-2022", "code-2020", rev[:-1])
    with pytest.raises(ValueError, match="expected every step of this walk once"):
        steps("paper-2022", "code-2020", rev + ["spring"])
    with pytest.raises(ValueError, match="do not differ"):
        steps("paper-2022", configuration("paper-2022").replace(treatment="us"))


def test_statistics_known_values():
    p, lo, hi = _wilson(5, 10)
    assert p == 0.5 and lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634,
                                                                                      abs=1e-4)
    assert _wilson(0, 0)[0] != _wilson(0, 0)[0]  # NaN without flights
    rng = np.random.default_rng(0)
    est, lo, hi = _ratio_ci(np.full(9, 6.0), np.full(7, 2.0), rng)
    assert (est, lo, hi) == (3.0, 3.0, 3.0)
    x, y = rng.lognormal(1.0, 0.3, 200), rng.lognormal(0.0, 0.3, 200)
    est, lo, hi = _ratio_ci(x, y, rng)
    assert lo < np.e < hi and lo < est < hi


def _flights(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("run-*.nc"))


def _same_flight(p, q):
    a, b = load_flight(p), load_flight(q)
    assert a.seed == b.seed
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.controls, b.controls)


#: B of the flown walk: two steps from paper-2022 (the spring, the initial velocities), so
#: four points (the walk of the shipped configurations is the same code with more steps).
B_TOML = """name = "stiff"
source = "tests/test_walk.py"
base = "paper-2022"
[params]
kappa = 46000.0
[initial]
xd = 1e-4
yd = 1e-4
"""


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    root = tmp_path_factory.mktemp("walk")
    (root / "stiff.toml").write_text(B_TOML)
    w = root / "my walks" / "W"  # a space: the recorded command must keep the path whole
    argv = ["walk", "paper-2022", str(root / "stiff.toml"), "--out", str(w), *SMALL]
    saved, sys.argv = sys.argv, ["moth", *argv]
    try:
        assert cli.main(argv) == 0
    finally:
        sys.argv = saved
    return root, w


def test_walk_json_records_the_command_with_no_folder_of_the_machine(walked):
    _, w = walked
    command = json.loads((w / "walk.json").read_text())["command"]
    assert command == " ".join(["moth", "walk", "paper-2022", "…/stiff.toml", "--out", ".",
                                *SMALL])
    # the path with a space came to moth as one token, and stays one in a copy's command
    assert shlex.split(command)[5] == "."


def test_walk_endpoints_are_the_direct_studies(walked, capsys):
    root, w = walked
    rec = read_walk(w)
    assert [s["name"] for s in rec["steps"]] == ["initial velocities", "spring"]
    assert [p["label"] for p in rec["points"]] == ["start", "alone-1-initial-velocities",
                                                   "alone-2-spring", "end"]
    for name, point in (("paper-2022", "start"), (str(root / "stiff.toml"), "end")):
        direct = root / f"direct-{point}"
        assert cli.main(["sweep", "--config", name, "--groups", "fa-regular,us-reduced",
                         "--out", str(direct), *SMALL]) == 0
        for rel in _flights(direct):
            _same_flight(direct / rel, w / "points" / point / rel)


def test_walk_report_and_recompute_from_flights_csv(walked, tmp_path, capsys):
    root, w = walked
    assert cli.main(["report", str(w)]) == 0
    text = (w / "report.md").read_text()
    plan = plan_walk("paper-2022", root / "stiff.toml")
    for p in plan.points:
        assert f"`{p.label}`" in text
    for key in ("KW TE", "1a", "1b", "1c", "2", "3a", "3b"):
        assert f" {key} |" in text
    rep = json.loads((w / "report.json").read_text())
    assert set(rep["points"]) == {p.label for p in plan.points}
    # the committed form: walk.json and flights.csv, no flight files
    c = tmp_path / "committed"
    c.mkdir()
    for f in ("walk.json", "flights.csv"):
        shutil.copyfile(w / f, c / f)
    assert cli.main(["report", str(c)]) == 2  # in place, flights.csv is the input
    assert "--replace" in capsys.readouterr().err
    assert cli.main(["report", str(c), "--replace"]) == 0
    assert json.loads((c / "report.json").read_text()) == rep
    elsewhere = tmp_path / "elsewhere"
    assert cli.main(["report", str(c), "--out", str(elsewhere)]) == 0
    assert json.loads((elsewhere / "report.json").read_text()) == rep
    mine, theirs = (json.loads((f / "walk.json").read_text()) for f in (elsewhere, c))
    assert {k: v for k, v in mine.items() if k != "command"} == \
        {k: v for k, v in theirs.items() if k != "command"}
    # a walk.json copied elsewhere names no folder of the machine (walks before it was so)
    rec = json.loads((c / "walk.json").read_text())
    rec["command"] = f"moth walk paper-2022 x --out {c} --reuse {tmp_path / 'donor'}"
    (c / "walk.json").write_text(json.dumps(rec))
    again = tmp_path / "again"
    assert cli.main(["report", str(c), "--out", str(again)]) == 0
    assert json.loads((again / "walk.json").read_text())["command"] == \
        "moth walk paper-2022 x --out . --reuse …/donor"
    # a row of the table changed: named
    csv = (c / "flights.csv").read_text().splitlines()
    csv[1] = csv[1].replace(",fa,regular,", ",ua,regular,", 1)
    (c / "flights.csv").write_text("\n".join(csv) + "\n")
    assert cli.main(["report", str(c), "--replace"]) == 2
    assert "flights.csv (point" in capsys.readouterr().err


def test_walk_resumes_and_reuses(walked, tmp_path, capsys):
    root, w = walked
    b = str(root / "stiff.toml")
    before = {rel: (w / rel).stat().st_mtime_ns for rel in _flights(w)}
    assert cli.main(["walk", "paper-2022", b, "--out", str(w), *SMALL]) == 0  # resumes
    assert {rel: (w / rel).stat().st_mtime_ns for rel in _flights(w)} == before
    w2 = tmp_path / "W2"
    assert cli.main(["walk", "paper-2022", b, "--out", str(w2), "--reuse", str(w), *SMALL]) == 0
    err = capsys.readouterr().err
    assert err.count("8 flight(s) copied") == 4
    assert _flights(w2) == _flights(w)
    for rel in _flights(w):
        assert (w / rel).read_bytes() == (w2 / rel).read_bytes()


def test_walk_refuses_other_walks_and_folders(walked, tmp_path, capsys):
    root, w = walked
    assert cli.main(["walk", "paper-2022", str(root / "stiff.toml"), "--out", str(w), "--runs", "2",
                     "--duration", "0.04", "--samples", "40", "--no-progress"]) == 2
    assert "another walk is recorded here" in capsys.readouterr().err
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert cli.main(["walk", "paper-2022", "code-2020", "--out", str(other), *SMALL]) == 2
    assert "holds no walk.json" in capsys.readouterr().err
    assert cli.main(["walk", "paper-2022", "paper-2022", "--list"]) == 2
    assert "do not differ" in capsys.readouterr().err
    bad = tmp_path / "bad"
    bad.mkdir()
    rec = json.loads((w / "walk.json").read_text())
    rec["points"][0]["label"] = "../../x"
    rec["points"][0]["folder"] = "points/../../x"
    (bad / "walk.json").write_text(json.dumps(rec))
    assert cli.main(["report", str(bad)]) == 2
    assert "expected a plain label" in capsys.readouterr().err


def test_walk_list_prints_steps(capsys):
    assert cli.main(["walk", "paper-2022", "code-2019", "--list"]) == 0
    out = capsys.readouterr().out
    assert "step 1: torque box: box.tau_abdo" in out
    assert "point end (end)" in out


def test_point_statistics_on_a_table():
    import pandas as pd

    rows = []
    for g, te, cot, turn in (("fa-regular", 1.0, 10.0, False), ("fa-reduced", 1.0, 30.0, False),
                             ("us-reduced", 4.0, 5.0, False), ("ua-regular", 2.0, 5.0, True),
                             ("us-regular", 2.0, 5.0, False)):
        for i in range(4):
            rows.append({"cell": g, "complete": True, "tracking_error_mean": te * (1 + i / 100),
                         "cost_of_transport_mean": cot * (1 + i / 100),
                         "abdomen_full_turn": turn})
    st = point_statistics(pd.DataFrame(rows))
    assert st["te_ratio_usr_far"][0] == pytest.approx(4.0)
    assert st["cot_ratio_fa"][0] == pytest.approx(3.0)
    assert st["spin_share"][0] == 0.5


def test_the_path_line_breaks_at_a_point_not_flown_and_never_bridges_it():
    plan = plan_walk("paper-2022", "code-2019")
    missing = {"path-5-initial-velocities", "path-6-spring"}
    res = {p.label: {"statistics": {key: (0.6, 0.5, 0.7) for key in STATISTICS}}
           for p in plan.points if p.label not in missing}
    fig = _draw(plan, res)
    path = list(plan.path)
    assert len(fig.axes) == 2 * len(STATISTICS)
    for row in fig.axes[1::2]:  # the path's column
        lines = [ln for ln in row.get_lines() if len(ln.get_xdata()) == len(path)]
        assert len(lines) == 1
        y = np.asarray(lines[0].get_ydata(), float)
        gap = [path.index(lab) for lab in missing]
        assert np.isnan(y[gap]).all()  # matplotlib draws no segment through a NaN
        assert np.isfinite(np.delete(y, gap)).all()
        labels = [t.get_text() for t in row.get_xticklabels()]
        assert all("not yet flown" in labels[i] for i in gap)


def test_walk_in_progress_is_reported_by_its_flown_points(walked, tmp_path, capsys):
    _, w = walked
    assert cli.main(["report", str(w)]) == 0
    whole = json.loads((w / "report.json").read_text())
    part = tmp_path / "part"
    shutil.copytree(w / "points", part / "points")
    shutil.copyfile(w / "walk.json", part / "walk.json")
    shutil.rmtree(part / "points" / "alone-2-spring")  # not started
    gone = sorted((part / "points" / "end" / "flights").rglob("run-*.nc"))[:3]
    for f in gone:  # under way
        f.unlink()
    assert cli.main(["report", str(part)]) == 0
    assert cli.main(["report", str(part)]) == 0  # again, in place, while it flies
    rep = json.loads((part / "report.json").read_text())
    assert rep["pending"] == {"alone-2-spring": {"flights": 0, "expected": 8},
                              "end": {"flights": 5, "expected": 8}}
    # the flown points read as in the finished walk's report, number for number
    assert set(rep["points"]) == {"start", "alone-1-initial-velocities"}
    for label, point in rep["points"].items():
        assert point == whole["points"][label]
    for key, row in rep["turns"].items():
        assert row["b"] is None and row["a"] == whole["turns"][key]["a"]
        assert not any(t.startswith("spring") for t in row["alone"] + row["path"])
    text = (part / "report.md").read_text()
    assert "(in progress)" in text and "2 of 4 points flown, 21 of 32 flights" in text
    assert "| `alone-2-spring` | alone | spring | 0 of 8: not yet flown |" in text
    assert "| `end` | end | initial velocities, spring | 5 of 8: not yet flown |" in text
    assert "→ not yet flown |" in text
    assert (part / "walk.png").stat().st_size > 0
    # the committed form of a walk in progress recomputes to the same report
    c = tmp_path / "committed"
    c.mkdir()
    for f in ("walk.json", "flights.csv"):
        shutil.copyfile(part / f, c / f)
    assert cli.main(["report", str(c), "--replace"]) == 0
    assert json.loads((c / "report.json").read_text()) == rep
    # no flight anywhere: said, for a committed walk and for one just started
    empty = tmp_path / "empty"
    empty.mkdir()
    shutil.copyfile(w / "walk.json", empty / "walk.json")
    assert cli.main(["report", str(empty)]) == 2
    assert "no flights for point start" in capsys.readouterr().err
    (empty / "points" / "start").mkdir(parents=True)
    assert cli.main(["report", str(empty)]) == 2
    assert "no point of this walk has a flight yet" in capsys.readouterr().err


def test_walk_carries_a_committed_table_and_flies_only_what_it_lacks(walked, tmp_path, capsys):
    import pandas as pd

    root, w = walked
    b = str(root / "stiff.toml")
    c = tmp_path / "committed"
    assert cli.main(["report", str(w), "--out", str(c)]) == 0  # walk.json and flights.csv
    whole = json.loads((c / "report.json").read_text())  # the walk flown at once
    # the committed table lacks the end's flights and three of alone-2-spring's
    df = pd.read_csv(c / "flights.csv", dtype=str, keep_default_na=False)
    drop = df.index[df["point"] == "end"].tolist() + \
        df.index[df["point"] == "alone-2-spring"].tolist()[:3]
    df.drop(index=drop).to_csv(c / "flights.csv", index=False)
    w3 = tmp_path / "W3"
    assert cli.main(["walk", "paper-2022", b, "--out", str(w3), "--carry", str(c), *SMALL]) == 0
    assert capsys.readouterr().err.count("8 flights carried in from") == 2
    for label in ("start", "alone-1-initial-velocities"):  # held whole: carried, not flown
        assert (w3 / "points" / label / "carried.csv").is_file()
        assert not (w3 / "points" / label / "flights").exists()
    # the others flown here, whole: the same flights as the walk flown at once
    flown = [rel for rel in _flights(w) if rel.split("/")[1] in ("alone-2-spring", "end")]
    assert _flights(w3) == flown and len(flown) == 16
    for rel in flown:
        _same_flight(w / rel, w3 / rel)
    # a resume, without --carry, flies nothing and carries nothing again
    before = {rel: (w3 / rel).stat().st_mtime_ns for rel in _flights(w3)}
    assert cli.main(["walk", "paper-2022", b, "--out", str(w3), *SMALL]) == 0
    err = capsys.readouterr().err
    assert err.count("carried in as a table") == 2 and "carried in from" not in err
    assert {rel: (w3 / rel).stat().st_mtime_ns for rel in _flights(w3)} == before
    # its report is the walk's flown at once, number for number
    assert cli.main(["report", str(w3)]) == 0
    assert json.loads((w3 / "report.json").read_text()) == whole
    # refused: another walk's table (named), a point with both flight files and a table,
    # a carried row that is no flight of the point
    other = tmp_path / "other"
    shutil.copytree(c, other)
    rec = json.loads((other / "walk.json").read_text())
    rec["scale"]["duration"] = 0.08
    (other / "walk.json").write_text(json.dumps(rec))
    assert cli.main(["walk", "paper-2022", b, "--out", str(tmp_path / "W4"), "--carry",
                     str(other), *SMALL]) == 2
    err = capsys.readouterr().err
    assert "--carry" in err and "records another walk" in err
    assert not (tmp_path / "W4").exists()  # nothing written
    shutil.copyfile(w3 / "points" / "start" / "carried.csv", w3 / "points" / "end" / "carried.csv")
    assert cli.main(["report", str(w3)]) == 2
    assert "holds flight files and a carried table" in capsys.readouterr().err
    (w3 / "points" / "end" / "carried.csv").unlink()
    table = w3 / "points" / "start" / "carried.csv"
    table.write_text(table.read_text().replace(",fa,regular,", ",ua,regular,", 1))
    assert cli.main(["report", str(w3)]) == 2
    assert "carried.csv row 2" in capsys.readouterr().err
