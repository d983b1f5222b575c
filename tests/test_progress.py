"""Progress output: tqdm on a terminal, plain rate-limited lines (no carriage returns) elsewhere."""

import io

import pytest

from moth import progress as pr


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_non_tty_lines_every_5_percent_no_carriage_returns():
    log = io.StringIO()
    bar = pr.progress(200, "sweep", unit="flight", stream=log)
    assert isinstance(bar, pr.LineProgress)
    for _ in range(200):
        bar.update(1)
    bar.close()
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    # one line per 10 flights (5 % of 200) before the end, and one closing line
    assert len(lines) == 20
    assert lines[0].startswith("sweep: 10/200 flights (5 %)")
    assert lines[-1].startswith("sweep: 200/200 flights (100 %)")
    assert "ETA" in lines[0] and "ETA" not in lines[-1]


def test_non_tty_line_after_10_s_even_below_5_percent():
    log, clock = io.StringIO(), Clock()
    bar = pr.LineProgress(1000, "fa-regular", unit="replan", stream=log, clock=clock)
    bar.update(1)
    assert log.getvalue() == ""           # 0.1 % and no time passed: quiet
    clock.t = 9.9
    bar.update(1)
    assert log.getvalue() == ""
    clock.t = 10.0
    bar.update(1)
    line = log.getvalue().splitlines()
    assert line == ["fa-regular: 3/1000 replans (0 %), 10 s elapsed, ETA 3323 s"]
    clock.t = 30.0                        # time passes with no progress: no line
    bar.update(0)
    assert len(log.getvalue().splitlines()) == 1


def test_resumed_total_counts_initial_but_eta_uses_new_work_only():
    log, clock = io.StringIO(), Clock()
    bar = pr.LineProgress(20, "sweep", unit="flight", initial=10, stream=log, clock=clock)
    clock.t = 5.0
    bar.update(1)                         # 1 new flight in 5 s, 9 left
    assert log.getvalue().splitlines() == ["sweep: 11/20 flights (55 %), 5 s elapsed, ETA 45 s"]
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
