"""Progress reporting for long loops (flights, sweeps) that suits both terminals and logs.

On a terminal :func:`progress` shows a tqdm bar with the rate and the ETA and
leaves it visible when done. Off a terminal (a log file, a pipe, CI) it writes
plain lines instead, never a carriage return: at most one every
:data:`LINE_EVERY_S` (10 s), and only if something was done since the previous
line, whatever the fraction done, plus a last line on :meth:`LineProgress.close`. A loop
shorter than 10 s writes only that last line::

    sweep: 12/40 flights (30 %), 95 s elapsed, ETA 222 s

>>> import io
>>> log = io.StringIO()
>>> bar = progress(4, "demo", unit="flight", stream=log)
>>> for _ in range(4):
...     bar.update()
>>> bar.close()
>>> "\\r" in log.getvalue(), log.getvalue().splitlines()[-1].startswith("demo: 4/4 flights (100 %)")
(False, True)
"""

from __future__ import annotations

import sys
import time

__all__ = ["LINE_EVERY_S", "LineProgress", "NullProgress", "progress"]

#: Off a terminal: at most one line per this many seconds [s] (plus the last one).
LINE_EVERY_S = 10.0


class NullProgress:
    """Progress that shows nothing (``enabled=False``)."""

    def update(self, n: int = 1) -> None:
        """Count ``n`` more items done (ignored)."""

    def close(self) -> None:
        """Finish (nothing to do)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class LineProgress(NullProgress):
    """Plain progress lines for logs: see the module docstring for when a line is written.

    Parameters
    ----------
    total : int
        Items to do.
    desc : str
        Name at the start of each line.
    unit : str
        Item name, pluralised with "s" in the lines.
    initial : int
        Items already done (e.g. kept by a resumed sweep).
    stream : file-like
        Where the lines go.
    clock : callable
        Seconds (default :func:`time.monotonic`); tests pass a fake clock.
    """

    def __init__(self, total: int, desc: str, unit: str = "it", initial: int = 0,
                 stream=None, clock=time.monotonic):
        self.total, self.desc, self.unit = max(int(total), 0), desc, unit
        self.n = self._initial = int(initial)
        self.stream = sys.stderr if stream is None else stream
        self._clock = clock
        self._t0 = self._last_t = clock()
        self._last_n = self.n
        self._closed = False

    def _line(self) -> str:
        el = self._clock() - self._t0
        # rounded down, so "100 %" means done
        pct = f" ({100 * self.n // self.total} %)" if self.total else ""
        done_now = self.n - self._initial
        left = self.total - self.n
        if 0 < done_now and left > 0:
            eta = f", ETA {el / done_now * left:.0f} s"
        else:
            eta = ""
        units = self.unit if self.total == 1 else self.unit + "s"
        return f"{self.desc}: {self.n}/{self.total} {units}{pct}, {el:.0f} s elapsed{eta}"

    def _emit(self) -> None:
        print(self._line(), file=self.stream, flush=True)
        self._last_t, self._last_n = self._clock(), self.n

    def update(self, n: int = 1) -> None:
        """Count ``n`` more items done; write a line if one is due."""
        self.n += int(n)
        due = self.n != self._last_n and self._clock() - self._last_t >= LINE_EVERY_S
        if due and self.n < self.total:
            self._emit()

    def close(self) -> None:
        """Write the last line (once)."""
        if not self._closed:
            self._closed = True
            self._emit()


def _is_tty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def progress(total: int, desc: str, unit: str = "it", initial: int = 0, enabled: bool = True,
             stream=None):
    """A progress reporter with ``.update(n=1)`` and ``.close()`` (also a context manager).

    Parameters
    ----------
    total : int
        Items to do (re-plans of a flight, flights of a sweep).
    desc : str
        Label, e.g. the group or "sweep".
    unit : str
        Item name ("replan", "flight").
    initial : int
        Items already done.
    enabled : bool
        False: a reporter that shows nothing.
    stream : file-like, optional
        Default ``sys.stderr``. A terminal gets a tqdm bar (rate, ETA, left visible when
        done); anything else gets plain lines, at most one per 10 s and a last one
        (:class:`LineProgress`).

    Returns
    -------
    NullProgress, LineProgress or tqdm.tqdm
    """
    if not enabled:
        return NullProgress()
    stream = sys.stderr if stream is None else stream
    if _is_tty(stream):
        from tqdm import tqdm

        return tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=True, file=stream,
                    dynamic_ncols=True, smoothing=0.05)
    return LineProgress(total, desc, unit=unit, initial=initial, stream=stream)
