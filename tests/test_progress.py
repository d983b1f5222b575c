"""Progress output: tqdm on a terminal, plain rate-limited lines (no carriage returns) elsewhere."""

import io

import pytest

from moth import progress as pr


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_non_tty_fast_loop_writes_only_the_last_line():
    """A loop shorter than 10 s (e.g. a 0.5 s demo flight) writes one line, whatever its length."""
    log = io.StringIO()
    bar = pr.progress(200, "sweep", unit="flight", stream=log)
    assert isinstance(bar, pr.LineProgress)
    for _ in range(200):
        bar.update(1)
    bar.close()
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("sweep: 200/200 flights (100 %)")
    assert "ETA" not in lines[0]


def test_non_tty_at_most_one_line_per_10_s_whatever_the_fraction():
    log, clock = io.StringIO(), Clock()
    bar = pr.LineProgress(1000, "fa-regular", unit="replan", stream=log, clock=clock)
    bar.update(1)
    assert log.getvalue() == ""           # 0.1 % and no time passed: quiet
    bar.update(500)
    assert log.getvalue() == ""           # half done but under 10 s: still quiet
    clock.t = 9.9
    bar.update(1)
    assert log.getvalue() == ""
    clock.t = 10.0
    bar.update(1)
    line = log.getvalue().splitlines()
    assert line == ["fa-regular: 503/1000 replans (50 %), 10 s elapsed, ETA 10 s"]
    clock.t = 30.0                        # time passes with no progress: no line
    bar.update(0)
    assert len(log.getvalue().splitlines()) == 1
    clock.t = 35.0                        # progress 25 s after the last line: one line
    bar.update(400)
    clock.t = 36.0                        # 1 s after it: none, however much is done
    bar.update(96)
    assert log.getvalue().splitlines()[-1] == "fa-regular: 903/1000 replans (90 %), 35 s elapsed, ETA 4 s"
    bar.update(1)                         # the last item: no line until close()
    assert len(log.getvalue().splitlines()) == 2
    bar.close()
    lines = log.getvalue().splitlines()
    assert len(lines) == 3 and lines[-1] == "fa-regular: 1000/1000 replans (100 %), 36 s elapsed"


def test_non_tty_percent_is_rounded_down():
    log = io.StringIO()
    bar = pr.LineProgress(1000, "x", stream=log)
    bar.n = 999
    bar.close()
    assert log.getvalue().startswith("x: 999/1000 its (99 %)")  # 100 % means done


def test_non_tty_lines_over_a_long_loop_are_10_s_apart():
    log, clock = io.StringIO(), Clock()
    bar = pr.LineProgress(2000, "fs-regular", unit="replan", stream=log, clock=clock)
    for _ in range(2000):                 # 2000 re-plans, 0.03 s each: 60 s
        clock.t += 0.03
        bar.update(1)
    bar.close()
    lines = log.getvalue().splitlines()
    # lines at 10, 20, 30, 40, 50 s and the last one (at 60 s)
    assert len(lines) == 6, lines
    assert [line.split(", ")[1] for line in lines] == [
        "10 s elapsed", "20 s elapsed", "30 s elapsed", "40 s elapsed", "50 s elapsed",
        "60 s elapsed"]


def test_resumed_total_counts_initial_but_eta_uses_new_work_only():
    log, clock = io.StringIO(), Clock()
    bar = pr.LineProgress(20, "sweep", unit="flight", initial=10, stream=log, clock=clock)
    clock.t = 10.0
    bar.update(1)                         # 1 new flight in 10 s, 9 left
    assert log.getvalue().splitlines() == ["sweep: 11/20 flights (55 %), 10 s elapsed, ETA 90 s"]
    bar.close()
    bar.close()                           # closing twice writes one last line
    assert len(log.getvalue().splitlines()) == 2


def test_tty_gets_a_tqdm_bar_left_visible():
    tqdm = pytest.importorskip("tqdm")

    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    with pr.progress(3, "sweep", unit="flight", stream=stream) as bar:
        assert isinstance(bar, tqdm.tqdm)
        assert bar.leave
        for _ in range(3):
            bar.update(1)
    assert "3/3" in stream.getvalue().split("\r")[-1]  # the last state stays on screen


def test_disabled_prints_nothing(capsys):
    bar = pr.progress(5, "x", enabled=False)
    bar.update(5)
    bar.close()
    assert capsys.readouterr().err == ""


def test_the_first_flight_says_it_compiles_and_starts_its_eta_after():
    """The first flight of a process says once that it prepares the kernels, and its progress
    starts after the first re-plan (so the compile time is not in its ETA); the second says
    nothing of it."""
    import subprocess
    import sys

    code = ("from moth.configuration import configuration; from moth.controller.tracker import fly; "
            "c = configuration(samples=30); fly(c, duration=0.02, progress=True); "
            "fly(c, duration=0.02, progress=True)")
    err = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stderr
    assert err.count("compiling the flight kernels (first run only") == 1
    lines = [ln for ln in err.splitlines() if ln.startswith("fa-regular:")]
    assert len(lines) == 2 and all("4/4 replans" in ln for ln in lines)
    assert err.index("compiling") < err.index("fa-regular:")
