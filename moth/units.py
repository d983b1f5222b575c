"""Quantities on the command line: their units and what they amount to.

An angle is given as ``45deg``, ``45°`` or ``0.785rad`` (:func:`parse_angle`); a
bare number is refused, because 45 would otherwise silently be 45 rad. A flight
duration is flown in whole re-plans; :func:`duration_warnings` says when that
differs from what was asked, or is too short to show tracking.
"""

from __future__ import annotations

import math
import re

from moth.controller.settings import replan_count

__all__ = ["SHORT_REPLANS", "duration_warnings", "parse_angle"]

#: Flights of fewer re-plans than this get a warning: they show little tracking.
SHORT_REPLANS = 20


def duration_warnings(duration, horizon: float = 0.02, execute: float = 0.25) -> list:
    """Warnings for a flight of ``duration`` [s] re-planned every ``execute × horizon`` [s].

    The flight is flown in whole re-plans (the number rounded up); a warning says so
    when that is longer than asked, and another when there are fewer than
    :data:`SHORT_REPLANS` re-plans. Bad values give no warning (the flight names them).

    >>> duration_warnings(0.001)[0]
    'duration 0.001 s is not a whole number of 5 ms re-plans; flying 1 re-plan = 0.005 s'
    >>> duration_warnings(10.0)
    []
    """
    try:
        dt = float(execute) * float(horizon)
        n = replan_count(float(duration), dt)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return []
    if not (n >= 1 and dt > 0):
        return []
    out, flown, s = [], n * dt, "s" * (n != 1)
    if flown > float(duration) * (1 + 1e-9):
        out.append(f"duration {float(duration):g} s is not a whole number of {dt * 1e3:g} ms "
                   f"re-plans; flying {n} re-plan{s} = {flown:g} s")
    if n < SHORT_REPLANS:
        out.append(f"{n} re-plan{s} ({flown:g} s) is too short to show tracking; the paper "
                   "flies 10 s (2000 re-plans)")
    return out

_ANGLE = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|°|rad)\s*")


def parse_angle(name: str, text) -> float:
    """An angle with its unit, "45deg", "45°" or "0.785rad", in rad.

    Parameters
    ----------
    name : str
        The option's name, for the message (``theta`` → "--theta").
    text : str or float
        The value as typed; a float is taken as already in rad (an argparse default).

    Returns
    -------
    float
        The angle [rad].

    >>> parse_angle("theta", "45deg") == math.pi / 4, parse_angle("phi", "-0.5rad")
    (True, -0.5)

    Raises
    ------
    ValueError
        No unit or not a number; the message says to add a unit.
    """
    if isinstance(text, (int, float)):
        return float(text)  # a default, already in rad
    m = _ANGLE.fullmatch(str(text))
    if not m:
        raise ValueError(f"--{name}: expected an angle with a unit, e.g. --{name} 45deg or "
                         f"--{name} 0.785rad; got {text!r} (add a unit: deg or rad)")
    value = float(m.group(1))
    return math.radians(value) if m.group(2) in ("deg", "°") else value
