"""Quantities with their units on the command line.

An angle is given as ``45deg``, ``45°`` or ``0.785rad`` (:func:`parse_angle`); a
bare number is refused, because 45 would otherwise silently be 45 rad.
"""

from __future__ import annotations

import math
import re

__all__ = ["parse_angle"]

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
