"""Property-based test of the command-line and file validators (Hypothesis).

Any generated argument or small file gives a result (exit 0; 1 for a failed flight) or
one line on stderr with exit 2: never exit 70 (an internal error), a traceback or a
crash. Few examples per command and flights of two re-plans keep it well under a
minute; the examples are derandomized (the same on every run) and no database is kept.
``MOTH_HYPOTHESIS_EXAMPLES=500`` explores that many random examples per test instead.
"""

from __future__ import annotations

import contextlib
import io as _io
import json
import os
import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_stiffness import write_trials
from test_tracks import random_walk, write_dlc

from moth import cli

SETTINGS = settings(max_examples=int(os.environ.get("MOTH_HYPOTHESIS_EXAMPLES", "25")),
                    deadline=None, derandomize=not os.environ.get("MOTH_HYPOTHESIS_EXAMPLES"),
                    database=None, suppress_health_check=list(HealthCheck))

WORDS = ["", " ", "nan", "inf", "-inf", "1e308", "-1e308", "1e-300", "0", "-0", "-1", "1",
         "2.5", "abc", "1,2", "-1,1", "0,0", "nan,1", "1e9,1e10", "0,6.3", "45deg", "1e300rad",
         "3/5", "0/0", "5/3", "fa", "us", "regular", "reduced", "paper", "authors-code", "\ufeff"]
TEXT = st.text(st.characters(exclude_categories=("Cs",), exclude_characters="\x00"), max_size=10)
NUMBER = st.one_of(st.integers(-10**20, 10**20).map(str), st.floats().map(repr))
VALUE = st.one_of(st.sampled_from(WORDS), NUMBER, TEXT)


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A working folder with paths of every kind: new, file, folder, FIFO, dangling link."""
    root = tmp_path_factory.mktemp("prop")
    (root / "folder").mkdir()
    (root / "text.txt").write_text("plain\n")
    (root / "garbage.bin").write_bytes(bytes(range(256)))
    os.mkfifo(root / "fifo")
    (root / "dangling").symlink_to(root / "nowhere" / "x")
    (root / "kappa.toml").write_text("kappa = 23000.0\n")
    write_trials(root / "lever", [1, 5, 10, 20], duration=2.0)
    return root


def paths(root):
    return st.sampled_from([str(root / n) for n in (
        "new.out", "text.txt", "folder", "fifo", "dangling", "garbage.bin", "kappa.toml",
        "missing/dir/x", "text.txt/under")] + [""])


def outcome(argv, cwd, allowed=(0, 2)):
    """Run ``moth argv`` in ``cwd``; assert the property; return the exit status."""
    err, out = _io.StringIO(), _io.StringIO()
    here = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                rc = cli.main(argv)
            except SystemExit as exc:  # argparse's own errors
                rc = exc.code
    finally:
        os.chdir(here)
    text = err.getvalue()
    assert rc in allowed, (argv, rc, text)
    assert "Traceback" not in text and "internal error" not in text, (argv, text)
    if rc == 2:
        assert text.count("\n") == 1 and text.startswith("moth"), (argv, text)
    return rc


def options(names, root):
    return st.lists(st.tuples(st.sampled_from(names), st.one_of(VALUE, paths(root))), max_size=4)


def flat(pairs):
    return [x for pair in pairs for x in pair]


@pytest.fixture(scope="module")
def fly_short():
    """Whatever was generated, a flight stays two re-plans of four samples."""
    return ["--duration", "0.01", "--samples", "4", "--horizon", "0.02", "--execute", "0.25",
            "--no-progress"]


@given(data=st.data())
@SETTINGS
def test_fly_arguments(data, place, fly_short):
    opts = data.draw(options(["--treatment", "--abdomen", "--seed", "--screen-steps",
                              "--mid-steps", "--box", "--tau-abdo", "--tau-wing", "--force",
                              "--params", "--threads", "--out"], place))
    outcome(["fly", *[f"{k}={v}" for k, v in opts], *fly_short], place, allowed=(0, 1, 2))


@given(data=st.data())
@SETTINGS
def test_small_commands(data, place):
    command = data.draw(st.sampled_from(["incidence", "modes", "plot", "report", "unblind",
                                         "stiffness", "blind"]))
    if command == "incidence":
        counts = data.draw(st.lists(st.one_of(VALUE, st.tuples(NUMBER, NUMBER).map("/".join)),
                                    min_size=1, max_size=4))
        flags = data.draw(st.lists(st.sampled_from(["--yates", "--fisher", "--json"]), max_size=2))
        argv = ["incidence", *counts, *flags]
    elif command == "modes":
        opts = data.draw(options(["--theta", "--phi", "--treatment", "--abdomen", "--inertia"],
                                 place))
        argv = ["modes", *[f"{k}={v}" for k, v in opts], "--json"]
    else:
        first = data.draw(paths(place) | st.just(str(place / "lever")))
        rest = data.draw(options(["--out", "--alpha", "--inertia", "--degree", "--seed", "--key"],
                                 place))
        argv = [command, first, *([str(place / "text.txt")] if command == "unblind" else []),
                *[f"{k}={v}" for k, v in rest]]
        if command == "blind" and not any(k == "--out" for k, _ in rest):
            argv.append(f"--out={place / 'new.out'}")
    outcome(argv, place)


def _csv(header, rows) -> str:
    return "\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n"


CELL = st.one_of(st.sampled_from(WORDS + ["t.csv", "t.h5", "../t.csv", "a", "b"]), NUMBER, TEXT)


@given(data=st.data())
@SETTINGS
def test_track_manifests_and_files(data, tmp_path_factory):
    root = tmp_path_factory.mktemp("tracks")
    write_dlc(root / "t.csv", {"head": (random_walk(60, 1), np.ones(60))})
    header = data.draw(st.lists(st.sampled_from(["file", "treatment", "fps", "scale", "x"]),
                                min_size=1, max_size=5, unique=True))
    rows = data.draw(st.lists(st.lists(CELL, min_size=len(header), max_size=len(header)),
                              max_size=5))
    bom = data.draw(st.booleans())
    (root / "m.csv").write_text(("\ufeff" if bom else "") + _csv(header, rows))
    if data.draw(st.booleans()):  # a messy DeepLabCut file too
        lines = (root / "t.csv").read_text().splitlines()
        n = data.draw(st.integers(0, len(lines) - 1))
        lines[n] = ",".join(data.draw(st.lists(CELL, min_size=1, max_size=5)))
        (root / "t.csv").write_text("\n".join(lines) + "\n")
    fps = data.draw(st.one_of(st.none(), VALUE))
    argv = ["tracks", str(root / "m.csv"), "--out", str(root / "out")]
    outcome(argv + ([f"--fps={fps}"] if fps is not None else []), root)


@given(data=st.data())
@SETTINGS
def test_lever_listings_scores_and_manifests(data, tmp_path_factory):
    root = tmp_path_factory.mktemp("files")
    kind = data.draw(st.sampled_from(["stiffness", "unblind", "report"]))
    if kind == "stiffness":
        write_trials(root / "lever", [1, 5, 10, 20], duration=2.0)
        header = data.draw(st.lists(st.sampled_from(["file", "frequency_hz", "specimen",
                                                     "sampling_hz", "amplitude"]),
                                    min_size=1, max_size=5, unique=True))
        cells = st.one_of(st.sampled_from([f"trial_0{i}.csv" for i in range(4)]), CELL)
        rows = data.draw(st.lists(st.lists(cells, min_size=len(header), max_size=len(header)),
                                  max_size=5))
        (root / "lever" / "trials.csv").write_text(_csv(header, rows))
        argv = ["stiffness", str(root / "lever")]
    elif kind == "unblind":
        (root / "key.csv").write_text(
            "clip,original,treatment,seed,blinding\nclip_001.mp4,a/x.mp4,a,1,abc\n"
            "clip_002.mp4,b/y.mp4,b,1,abc\n")
        header = data.draw(st.lists(st.sampled_from(["clip", "scorer", "score", "blinding", "v2"]),
                                    min_size=1, max_size=5, unique=True))
        cells = st.one_of(st.sampled_from(["clip_001.mp4", "clip_002.mp4", "yes", "no", "abc"]),
                          CELL)
        rows = data.draw(st.lists(st.lists(cells, min_size=len(header), max_size=len(header)),
                                  max_size=5))
        (root / "scores.csv").write_text(_csv(header, rows))
        argv = ["unblind", str(root / "scores.csv"), str(root / "key.csv")]
    else:
        (root / "study" / "flights").mkdir(parents=True)
        json_value = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(),
                                            TEXT), lambda c: st.lists(c, max_size=3)
                                  | st.dictionaries(TEXT, c, max_size=3), max_leaves=6)
        section = st.dictionaries(st.sampled_from(["runs", "duration", "samples", "seed", "box",
                                                   "workers", "wall_time_s", "flown", "rerun"]),
                                  json_value, max_size=4)
        manifest = {"format": "moth-sweep/1",
                    **data.draw(st.dictionaries(st.sampled_from(["options", "study", "history",
                                                                 "command"]),
                                                st.one_of(section, json_value,
                                                          st.lists(section, max_size=2)),
                                                max_size=4))}
        (root / "study" / "manifest.json").write_text(json.dumps(manifest))
        argv = ["report", str(root / "study")]
    outcome(argv, root)


def test_the_strategies_reach_both_outcomes(place, fly_short):
    """The property is not vacuous: a good argument passes and a bad one is refused."""
    assert outcome(["incidence", "7/40", "18/37"], place) == 0
    assert outcome(["incidence", "7/40", "18/37", "5/9", "--yates"], place) == 2
    assert outcome(["fly", f"--out={pathlib.Path(place) / 'ok.nc'}", *fly_short], place) == 0
    assert outcome(["fly", f"--out={place / 'fifo'}", *fly_short], place) == 2


def test_hypothesis_keeps_nothing_in_the_checkout():
    """Hypothesis's caches (examples, unicode_data, constants) go to a temporary folder
    (tests/conftest.py), not to ``.hypothesis/`` in the working folder or the checkout."""
    from hypothesis import configuration

    try:
        where = configuration.storage_directory("constants", intent_to_write=False)
    except TypeError:  # an older Hypothesis
        where = configuration.storage_directory("constants")
    home = pathlib.Path(getattr(where, "path", where)).resolve()
    root = pathlib.Path(__file__).resolve().parent.parent
    for folder in (root, pathlib.Path.cwd().resolve()):
        assert folder != home and folder not in home.parents, (home, folder)
