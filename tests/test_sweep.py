"""The study sweep: seeds, determinism across backends, resume after SIGKILL, bad input."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from flying import swept

from moth.flight import load_flight
from moth.model import GROUPS
from moth.study import design, records

TINY = {"duration": 0.02, "samples": 20, "screen_steps": 4, "seed": 7, "progress": False}
PAIR = ["ua-reduced", "fa-regular"]
ARRAYS = ("times", "states", "controls", "predicted", "loss", "tracking_error", "work",
          "cost_of_transport")


def _data(out):
    files = sorted((out / "flights").glob("*/run-*.nc"))
    return {f.relative_to(out).as_posix(): load_flight(f) for f in files}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].seed == b[k].seed, k
        for name in ARRAYS:
            np.testing.assert_array_equal(getattr(a[k], name), getattr(b[k], name), err_msg=k)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    res = swept(out, runs=2, groups=PAIR, workers=1, **TINY)
    return out, res


def test_flight_seed_by_group_and_run():
    s = {design.flight_seed(0, g, r) for g in GROUPS for r in range(5)}
    assert len(s) == 40
    assert design.flight_seed(0, "fa-regular", 3) == design.flight_seed(0, "fa-regular", 3)
    assert design.flight_seed(1, "fa-regular", 3) != design.flight_seed(0, "fa-regular", 3)


def test_serial_layout_and_manifest(serial):
    out, res = serial
    assert (res.total, res.flown, res.skipped, res.failed) == (4, 4, 0, 0)
    for g in PAIR:
        for r in range(2):
            f = load_flight(records.flight_path(out, g, r))
            assert f.params.group == g and f.seed == design.flight_seed(7, g, r) and f.complete
    m = json.loads((out / "manifest.json").read_text())
    assert m["design"]["runs"] == 2 and m["design"]["seed"] == 7 and m["format"] == "moth-sweep/2"
    assert [c["name"] for c in m["design"]["cells"]] == [g for g in GROUPS if g in PAIR]
    assert set(m["versions"]) >= {"moth", "numpy", "numba", "python"}
    from moth.generated import SOURCE_HASH
    assert m["generated_hash"] == SOURCE_HASH and m["status"] == "complete"


def test_manifest_command_names_no_folder_of_the_machine(tmp_path):
    """The command is recorded as the study folder sees it: `--out .`, outside files by name."""
    out = tmp_path / "study"
    (tmp_path / "d.toml").write_text("runs = 1\n")
    swept(out, runs=1, groups=["fa-regular"], workers=1, **TINY,
          command=f"moth sweep --out {out} --design {tmp_path}/d.toml --params={out}/p.toml")
    m = json.loads((out / "manifest.json").read_text())
    assert m["command"] == "moth sweep --out . --design …/d.toml --params=p.toml"
    assert m["history"][-1]["command"] == m["command"]
    assert str(tmp_path) not in (out / "manifest.json").read_text()
    assert records.portable_command(["moth", "sweep", "--out", "study", "--config", "code-2020"],
                                    "study", cwd=tmp_path) == \
        "moth sweep --out . --config code-2020"


def test_open_study_is_one_dataset_over_cell_and_run(serial, tmp_path):
    from moth.study.stats import open_study

    out, _ = serial
    ds = open_study(out)
    assert list(ds["cell"].values) == [g for g in GROUPS if g in PAIR]  # the design's order
    assert list(ds["group"].values) == list(ds["cell"].values) and ds["group"].dims == ("cell",)
    assert list(ds["run"].values) == [0, 1]
    assert ds["theta"].dims == ("cell", "run", "time") and ds["theta"].attrs["units"] == "rad"
    assert ds["F"].dims == ("cell", "run", "replan_time")
    assert ds["summary_tracking_error_paper2"].dims == ("cell", "run")
    for g in PAIR:
        for r in range(2):
            f = load_flight(records.flight_path(out, g, r))
            one = ds.sel(cell=g, run=r)
            np.testing.assert_array_equal(one["theta"], f.states[:, 2])
            np.testing.assert_array_equal(one["tracking_error"], f.tracking_error)
            assert int(one["seed"]) == f.seed == design.flight_seed(7, g, r)  # uint64, exact
            assert str(one["param_abdomen"].values) == f.params.abdomen
    assert ds["seed"].dtype == np.uint64
    assert ds.attrs["setting_samples"] == TINY["samples"]  # the same for every flight
    assert ds.attrs["study_status"] == "complete" and "param_abdomen" not in ds.attrs
    with pytest.raises(FileNotFoundError, match="not a study folder"):
        open_study(tmp_path)


def test_rerun_skips_everything(serial):
    out, _ = serial
    res = swept(out, runs=2, groups=PAIR, workers=1, **TINY)
    assert (res.flown, res.skipped) == (0, 4)


def test_two_workers_same_data_any_order(serial, tmp_path):
    out, _ = serial
    res = swept(tmp_path, runs=2, groups=list(reversed(PAIR)), workers=2, **TINY)
    assert res.flown == 4
    _same(_data(out), _data(tmp_path))


def test_subset_reproduces(serial, tmp_path):
    out, _ = serial
    swept(tmp_path, runs=1, groups=["fa-regular"], workers=1, **TINY)
    a = load_flight(records.flight_path(out, "fa-regular", 0))
    b = load_flight(records.flight_path(tmp_path, "fa-regular", 0))
    np.testing.assert_array_equal(a.states, b.states)


def test_dask_local_cluster_same_data(serial, tmp_path):
    pytest.importorskip("distributed")
    out, _ = serial
    res = swept(tmp_path, runs=2, groups=PAIR, workers=2, dask="local", **TINY)
    assert res.flown == 4
    _same(_data(out), _data(tmp_path))


def test_corrupt_and_truncated_files_named_and_reflown(serial, tmp_path):
    out, _ = serial
    work = tmp_path / "study"
    shutil.copytree(out, work)
    bad = records.flight_path(work, "fa-regular", 1)
    trunc = records.flight_path(work, "ua-reduced", 0)
    bad.write_bytes(b"not a netcdf file")
    data = trunc.read_bytes()
    trunc.write_bytes(data[: len(data) // 3])
    messages = []
    res = swept(work, runs=2, groups=PAIR, workers=1, log=messages.append, **TINY)
    assert res.flown == 2 and sorted(res.rerun) == sorted([str(bad), str(trunc)])
    text = "\n".join(messages)
    assert str(bad) in text and str(trunc) in text
    _same(_data(out), _data(work))


def test_failed_flight_saved_and_not_retried(tmp_path, monkeypatch):
    from moth.controller import tracker as control

    real = control.fly

    def failing(config, duration, seed, **kw):
        partial = real(config, duration=0.005, seed=seed)
        partial.complete = False
        partial.settings = {**partial.settings, "duration": duration}  # as a real failure
        raise control.FlightError("all samples diverged", partial)

    monkeypatch.setattr(control, "fly", failing)
    res = swept(tmp_path, runs=1, groups=["ua-regular"], workers=1, log=lambda m: None,
                          **TINY)
    assert (res.flown, res.failed) == (1, 1)
    assert not load_flight(records.flight_path(tmp_path, "ua-regular", 0)).complete
    monkeypatch.setattr(control, "fly", real)
    res = swept(tmp_path, runs=1, groups=["ua-regular"], workers=1, **TINY)
    assert (res.flown, res.skipped, res.failed) == (0, 1, 1)


def _killed_writer(path):
    """A process killed (SIGKILL) inside moth.io.atomic_output(path), after writing half a file."""
    code = ("import os, signal, sys\n"
            "from moth.io import atomic_output\n"
            "with atomic_output(sys.argv[1]) as tmp:\n"
            "    tmp.write_bytes(b'half')\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n")
    old = path.read_bytes() if path.exists() else None
    done = subprocess.run([sys.executable, "-c", code, str(path)], check=False)
    assert done.returncode == -signal.SIGKILL
    assert (path.read_bytes() if path.exists() else None) == old  # the target is untouched
    assert len(list(path.parent.glob(f".{path.name}.*"))) == 1  # and the temporary is left


def _all_nc(out):
    """Every .nc file under out/flights, hidden ones (temporaries) included."""
    return sorted(p for p in (out / "flights").rglob("*") if p.name.endswith(".nc"))


def test_sigkill_then_resume(tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "moth.cli", "sweep", "--out", str(out), "--runs", "4",
           "--groups", ",".join(PAIR), "--duration", "0.03", "--samples", "20",
           "--screen-steps", "4", "--workers", "1", "--seed", "7", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((out / "flights").glob("*/run-*.nc"))) >= 2:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    before = len(list((out / "flights").glob("*/run-*.nc")))
    assert 1 <= before <= 8
    # The kill itself may land while a flight is being saved and leave its temporary file.
    left_by_kill = len(_all_nc(out)) - before
    assert left_by_kill in (0, 1)
    _killed_writer(records.flight_path(out, "fa-regular", 3))  # a flight being saved when killed
    _killed_writer(out / "manifest.json")
    assert len(_all_nc(out)) == before + left_by_kill + 1
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    files = sorted((out / "flights").glob("*/run-*.nc"))
    assert len(files) == 8 and _all_nc(out) == files
    assert sorted(p.name for p in out.iterdir()) == [".sweep.lock", "flights", "manifest.json"] or \
        sorted(p.name for p in out.iterdir()) == ["flights", "manifest.json"]
    for f in files:
        assert load_flight(f).complete
    m = json.loads((out / "manifest.json").read_text())
    assert m["history"][-1]["skipped"] == before and m["status"] == "complete"


@pytest.mark.parametrize("kw, match", [
    ({"groups": "fa-regular,xx-regular"}, "unknown group 'xx-regular'"),
    ({"runs": 0}, "runs"),
    ({"runs": -3}, "runs"),
    ({"duration": 0}, "duration"),
    ({"workers": 0}, "workers"),
    ({"dask": "nonsense"}, "dask"),
])
def test_bad_input(tmp_path, kw, match):
    args = {"runs": 1, "groups": ["fa-regular"], "workers": 1, **TINY, **kw}
    with pytest.raises(ValueError, match=match):
        swept(tmp_path / "out", **args)
    assert not list(tmp_path.glob("out/flights/*/*.nc"))


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    with pytest.raises(ValueError, match=f"out: {blocker / 'study'} is under {blocker}, which is a file"):
        swept(blocker / "study", runs=1, groups=["fa-regular"], workers=1, **TINY)


def test_resume_with_other_settings_refused(serial):
    out, _ = serial
    before = {p: p.stat().st_mtime_ns for p in (out / "flights").glob("*/*.nc")}
    with pytest.raises(ValueError, match=r"every cell \(2\): controller.samples: 21 now, 20 there"):
        swept(out, runs=2, groups=PAIR, workers=1, **{**TINY, "samples": 21})
    assert before == {p: p.stat().st_mtime_ns for p in (out / "flights").glob("*/*.nc")}


def test_cli_bad_input_returns_2(tmp_path, capsys):
    from moth.cli import main

    assert main(["sweep", "--out", str(tmp_path), "--runs", "0", "--no-progress"]) == 2
    assert "runs" in capsys.readouterr().err
    assert main(["sweep", "--out", str(tmp_path), "--groups", "zz", "--no-progress"]) == 2
    assert "unknown group 'zz'" in capsys.readouterr().err


def test_lock_removed_when_done_and_refuses_a_second_sweep(serial, tmp_path):
    import fcntl

    out, _ = serial
    assert not (out / ".sweep.lock").exists()
    held = open(tmp_path / ".sweep.lock", "a")  # noqa: SIM115 - another sweep holds the lock
    fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
    try:
        with pytest.raises(ValueError, match="another sweep is running there"):
            swept(tmp_path, runs=1, groups=["fa-regular"], workers=1, **TINY)
    finally:
        held.close()
    assert (tmp_path / ".sweep.lock").exists()  # not removed by the refused sweep


def test_progress_off_a_terminal_is_plain_lines(tmp_path, capsys):
    kw = dict(TINY, progress=True)
    swept(tmp_path, runs=1, groups=["fa-regular", "fs-regular"], workers=1, **kw)
    err = capsys.readouterr().err
    assert "\r" not in err
    assert err.splitlines()[-1].startswith("sweep: 2/2 flights (100 %)")


def _descendants(pid):
    """Process ids of every live descendant of pid (Linux /proc)."""
    found, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for task in pathlib.Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = [int(c) for c in (task / "children").read_text().split()]
            except OSError:
                continue
            for c in kids:
                if c not in found:
                    found.add(c)
                    todo.append(c)
    return found


def _cmdline(pid) -> bytes:
    try:
        return pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _alive(pid):
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_two_worker_sweep_leaves_no_workers(tmp_path):
    out = tmp_path / "killed2"
    cmd = [sys.executable, "-m", "moth.cli", "sweep", "--out", str(out), "--runs", "4",
           "--groups", ",".join(PAIR), "--duration", "0.02", "--samples", "20",
           "--screen-steps", "4", "--workers", "2", "--seed", "7", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = set()
    deadline = time.monotonic() + 90
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            workers = {c for c in _descendants(proc.pid)
                       if b"spawn_main" in _cmdline(c)}
            if len(workers) >= 2:
                break
            time.sleep(0.05)
        assert len(workers) >= 2, "the pool's workers never started"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, f"workers {left} outlived the killed sweep"


def test_resume_under_another_box_refused(serial):
    out, _ = serial
    before = {p: p.stat().st_mtime_ns for p in (out / "flights").glob("*/*.nc")}
    m = json.loads((out / "manifest.json").read_text())
    assert all(c["configuration"]["box"]["tau_abdo"] == [-1e5, 1e5] for c in m["design"]["cells"])
    with pytest.raises(ValueError, match=r"box.tau_abdo: \[-1000000.0, 1000000.0\] now, "
                                         r"\[-100000.0, 100000.0\] there"):
        swept(out, runs=2, groups=PAIR, workers=1, box="authors-code", **TINY)
    assert before == {p: p.stat().st_mtime_ns for p in (out / "flights").glob("*/*.nc")}


@pytest.mark.parametrize("change, match", [
    ({"samples": 21}, "controller.samples: 20 in the file, 21 in the study"),
    ({"box": "authors-code"}, (r"box.tau_abdo: \[-100000.0, 100000.0\] in the file, "
                               r"\[-1000000.0, 1000000.0\] in the study")),
    ({"duration": 0.025}, "duration 0.02 s, expected 0.025 s"),
])
def test_resume_without_manifest_checks_every_file(serial, tmp_path, change, match):
    out, _ = serial
    work = tmp_path / "study"
    shutil.copytree(out, work)
    (work / "manifest.json").unlink()
    before = {p: p.read_bytes() for p in (work / "flights").glob("*/*.nc")}
    with pytest.raises(ValueError, match=match) as err:
        swept(work, runs=2, groups=PAIR, workers=1, **{**TINY, **change})
    assert str(records.flight_path(work, PAIR[1], 0)) in str(err.value)
    assert before == {p: p.read_bytes() for p in (work / "flights").glob("*/*.nc")}
    assert not (work / "manifest.json").exists()
    res = swept(work, runs=2, groups=PAIR, workers=1, **TINY)  # the same settings: kept
    assert (res.flown, res.skipped) == (0, 4)


def test_check_flight_names_every_difference(serial):
    from moth.configuration import configuration
    from moth.study.design import paper_design

    out, _ = serial
    f = load_flight(records.flight_path(out, "fa-regular", 1))
    base = configuration(samples=20, screen_steps=4)
    d = paper_design(base, runs=2, duration=0.02, seed=7, groups=PAIR)
    cell = d.cell("fa-regular")
    assert records.check_flight(f, cell, 1, d) == []
    assert records.check_flight(f, cell, 0, d)[0].startswith("seed ")
    d2 = paper_design(base.replace(kappa=2300.0, screen_steps=10), runs=2, duration=0.025, seed=7,
                      groups=PAIR)
    problems = records.check_flight(f, d2.cell("fa-regular"), 1, d2)
    assert problems == ["duration 0.02 s, expected 0.025 s",
                        "params.kappa: 23000.0 in the file, 2300.0 in the study"]  # tiers: cost only


def test_an_unreachable_scheduler_or_a_bad_box_writes_nothing(tmp_path, monkeypatch):
    """The backend is connected and every option checked before the folder is made."""
    distributed = pytest.importorskip("distributed")

    def refuse(*args, **kwargs):
        raise OSError("connection refused")

    monkeypatch.setattr(distributed, "Client", refuse)
    with pytest.raises(ValueError, match="dask: cannot connect to scheduler 'tcp://127.0.0.1:9'"):
        swept(tmp_path / "a", runs=1, groups=["fa-regular"], dask="tcp://127.0.0.1:9", **TINY)
    assert not (tmp_path / "a").exists()
    from moth.cli import main

    assert main(["sweep", "--out", str(tmp_path / "b"), "--tau-abdo=-1e308,1e308",
                 "--no-progress"]) == 2
    assert not (tmp_path / "b").exists()


def test_the_parameter_files_group_and_the_flags_must_agree(tmp_path, capsys):
    from moth.cli import main

    toml = tmp_path / "p.toml"
    toml.write_text('treatment = "us"\nkappa = 2300.0\n')
    out = tmp_path / "f.nc"
    assert main(["fly", "--params", str(toml), "--treatment", "fa", "--duration", "0.005",
                 "--samples", "5", "--out", str(out), "--no-progress"]) == 2
    assert "--treatment fa and the parameter file's treatment = 'us' disagree" in \
        capsys.readouterr().err
    assert not out.exists()
    assert main(["fly", "--params", str(toml), "--treatment", "us", "--duration", "0.005",
                 "--samples", "5", "--out", str(out), "--no-progress"]) == 0
    assert load_flight(out).params.treatment == "us"


def test_a_command_line_value_never_silently_overrides_the_designs(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('configuration = "paper-2022"\nruns = 3\nduration = 0.01\n[factors]\n'
                 'treatment = ["fa"]\nabdomen = ["regular"]\n')
    assert design.read_design(f, runs=3).runs == 3  # the same value: fine
    assert design.read_design(f, seed=5).seed == 5  # a value the file leaves out: applied
    with pytest.raises(ValueError, match=r"sets runs = 3, and the command line --runs 10"):
        design.read_design(f, runs=10)


def test_a_resume_mismatch_shared_by_every_cell_is_said_once(tmp_path):
    from moth.study.sweep import _merge

    old = design.paper_design(design.configuration(samples=20), runs=1, duration=0.01)
    new = design.paper_design(design.configuration(samples=20, kappa=2300.0), runs=1,
                              duration=0.01)
    with pytest.raises(ValueError) as info:
        _merge(old, new, tmp_path)
    text = str(info.value)
    assert "every cell (8): params.kappa: 2300.0 now, 23000.0 there" in text
    assert text.count("params.kappa") == 1


def test_a_sweep_that_adds_flights_says_the_report_is_stale(tmp_path, capsys):
    from moth import cli

    out = tmp_path / "s"
    args = ["sweep", "--groups", "fa-regular", "--duration", "0.01", "--samples", "20",
            "--workers", "1", "--no-progress", "--out", str(out)]
    assert cli.main([*args, "--runs", "1"]) == 0
    assert cli.main(["report", str(out)]) == 0
    capsys.readouterr()
    assert cli.main([*args, "--runs", "1"]) == 0  # nothing added: nothing said
    assert "stale" not in capsys.readouterr().err
    assert cli.main([*args, "--runs", "2"]) == 0
    err = capsys.readouterr().err
    assert "was written before these 1 flights were added" in err
    assert f"moth report {out}" in err
