"""Input checks shared by the command line and the Python API.

Every check raises :class:`ValueError` with a one-line message that names the
field (or file) and the expected form, e.g. ``"horizon: expected a number of
seconds in (0, 1], got inf"``. The commands in :mod:`moth.commands` call the
library, and the library calls these checks before any work starts, so a bad
value is refused the same way from Python and from the shell.

Examples
--------
>>> from moth import validate
>>> validate.number("duration", 0.5, low=0, low_open=True)
0.5
>>> validate.seed("seed", 1.5)
Traceback (most recent call last):
...
ValueError: seed: expected an integer in [0, 2^64), got 1.5
"""

from __future__ import annotations

import math
import numbers
import os
import pathlib

import numpy as np

__all__ = [
    "BYTES_PER_REPLAN",
    "BYTES_PER_SAMPLE",
    "HORIZON_MAX",
    "SEED_MAX",
    "available_memory",
    "choice",
    "count",
    "dynamics",
    "flight_arguments",
    "input_path",
    "integer",
    "memory",
    "number",
    "output_dir",
    "output_file",
    "seed",
    "weights",
]

#: Seeds are integers in [0, SEED_MAX): what numpy's SeedSequence and the flight file (uint64) hold.
SEED_MAX = 2**64


def _interval(low, high, low_open, high_open) -> str:
    lo = "-inf" if low is None else f"{low:g}"
    hi = "inf" if high is None else f"{high:g}"
    return f"{'(' if low_open or low is None else '['}{lo}, {hi}{')' if high_open or high is None else ']'}"


def number(name, value, *, low=None, high=None, low_open=False, high_open=False,
           unit: str = "") -> float:
    """A finite real number in a range.

    Parameters
    ----------
    name : str
        The field, as the user wrote it (``"--horizon"`` or ``"horizon"``).
    value : object
        Must be a real number (not a bool or a string).
    low, high : float, optional
        Bounds; None is unbounded.
    low_open, high_open : bool
        Exclude the bound.
    unit : str
        Unit named in the message, e.g. ``"seconds"``.

    Returns
    -------
    float
    """
    what = f"a number{' of ' + unit if unit else ''} in {_interval(low, high, low_open, high_open)}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: expected {what}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (low is not None and (v < low or (low_open and v == low))) or (
            high is not None and (v > high or (high_open and v == high))):
        raise ValueError(f"{name}: expected {what}, got {value!r}")
    return v


def integer(name, value, *, low=None, high=None) -> int:
    """An integer (Python or numpy, not a bool or a float) in ``[low, high]``."""
    what = f"an integer in {_interval(low, high, False, False)}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}: expected {what}, got {value!r}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(f"{name}: expected {what}, got {value!r}")
    return v


def seed(name, value) -> int:
    """A seed: an integer in [0, 2^64)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not (
            0 <= int(value) < SEED_MAX):
        raise ValueError(f"{name}: expected an integer in [0, 2^64), got {value!r}")
    return int(value)


def count(name, value, high=10**15) -> int:
    """A count: an integer in [0, high] (default 1e15, where float statistics stay exact)."""
    return integer(name, value, low=0, high=high)


def choice(name, value, options):
    """One of ``options`` (the message lists them)."""
    if value not in options:
        raise ValueError(f"{name}: expected one of {', '.join(map(str, options))}, got {value!r}")
    return value


def weights(name, values: dict, known) -> dict:
    """Loss weights: a mapping of known names to finite numbers ≥ 0."""
    if not isinstance(values, dict):
        raise ValueError(f"{name}: expected a dict of name -> weight, got {values!r}")
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"{name}: unknown names {unknown}; expected {sorted(known)}")
    return {k: number(f"{name}[{k!r}]", v, low=0) for k, v in values.items()}


# --------------------------------------------------------------------------- paths


def input_path(name, path, kind: str = "file") -> pathlib.Path:
    """An existing file (``kind="file"``), folder (``"folder"``) or either (``"file or folder"``).

    "File" means a regular file (or a link to one): a FIFO, a device or a socket is
    refused, named as what it is, before anything opens it.
    """
    from moth.io import kind_of

    if path is None or str(path) == "":
        raise ValueError(f"{name}: expected a path to an existing {kind}, got an empty path")
    p = pathlib.Path(path)
    what = kind_of(p, follow=True)
    if what is None:
        raise FileNotFoundError(f"{name}: {p} does not exist; expected an existing {kind}")
    wanted = {"file": ("a file",), "folder": ("a folder",)}.get(kind, ("a file", "a folder"))
    if what not in wanted:
        raise ValueError(f"{name}: {p} is {what}; expected a {kind}")
    return p


def _writable_parent(name, p: pathlib.Path) -> None:
    """The nearest existing ancestor of ``p`` must be a writable folder."""
    anc = p.parent
    while not anc.exists():
        if anc == anc.parent:
            break
        anc = anc.parent
    if anc.exists() and not anc.is_dir():
        raise ValueError(f"{name}: {p} is under {anc}, which is a file; expected a path in a folder")
    if anc.exists() and not os.access(anc, os.W_OK | os.X_OK):
        raise ValueError(f"{name}: {anc} is not writable; expected a writable location for {p}")


def output_file(name, path) -> pathlib.Path:
    """A file to write: a regular file or a new name (never a link, a device or a FIFO), not a
    folder, not under a file, in a writable place (:func:`moth.io.check_output`)."""
    from moth.io import check_output, kind_of

    if path is None or str(path) == "":
        raise ValueError(f"{name}: expected a file name such as result.nc, got an empty path")
    p = pathlib.Path(path)
    if kind_of(p) == "a folder":
        raise ValueError(f"{name}: {p} is a folder; expected a file name such as {p / 'result'}")
    check_output(p, name)
    _writable_parent(name, p)
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{name}: {p} is not writable")
    return p


def output_dir(name, path) -> pathlib.Path:
    """A folder to write into: not an existing file (or FIFO, device...), not under a file, in a
    writable place."""
    from moth.io import kind_of

    if path is None or str(path) == "":
        raise ValueError(f"{name}: expected a folder name, got an empty path")
    p = pathlib.Path(path)
    what = kind_of(p, follow=True)
    if what is not None and what != "a folder":
        article = "an existing file" if what == "a file" else what
        raise ValueError(f"{name}: {p} is {article}; expected a folder")
    if what == "a folder":
        if not os.access(p, os.W_OK | os.X_OK):
            raise ValueError(f"{name}: {p} is not writable; expected a writable folder")
    else:
        _writable_parent(name, p)
    return p


# --------------------------------------------------------------------------- memory


def available_memory() -> int:
    """Memory available to a new allocation [bytes]: MemAvailable, else free physical pages."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - unknown platform
        return 2**62


def _count_text(n: int) -> str:
    return str(n) if n < 10**12 else f"{float(n):.3g}"


def memory(name, needed: float, what: str) -> None:
    """Refuse work whose estimated memory ``needed`` [bytes] exceeds what is available."""
    avail = available_memory()
    if needed > avail:
        raise ValueError(f"{name}: {what} needs about {needed / 2**30:.3g} GiB of memory, "
                         f"{avail / 2**30:.3g} GiB is available; expected a smaller value")


# --------------------------------------------------------------------------- flights

#: Estimated memory of a flight: per sample drawn in a re-plan, and per re-plan kept [bytes].
BYTES_PER_SAMPLE = 512
BYTES_PER_REPLAN = 1024
#: Longest rollout horizon [s] accepted (50 times the paper's 20 ms).
HORIZON_MAX = 1.0


def flight_arguments(params, duration, samples, horizon, execute, seed_value, weight_values,
                     screen_steps, y0=None, known_weights=()) -> None:
    """Check the arguments of :func:`moth.controller.tracker.fly` before anything is allocated.

    Parameters
    ----------
    params : moth.model.Params
    duration : float
        Flight time [s], > 0; at least one re-plan: ``execute × horizon ≤ duration``.
    samples : int
        Controls per re-plan, ≥ 1, within the memory available.
    horizon : float
        Rollout horizon [s], in (0, :data:`HORIZON_MAX`].
    execute : float
        Fraction of the horizon executed, in (0, 1].
    seed_value : int
        In [0, 2^64).
    weight_values : dict or None
        Loss weights, each finite and ≥ 0, named in ``known_weights``.
    screen_steps : int or None
        Screening steps per horizon, ≥ 1.
    y0 : array (8,), optional
        Initial state, finite; default at rest with θ₀, φ₀ of ``params``.
    known_weights : collection of str
        The loss-weight names (:data:`moth.controller.settings.WEIGHTS`).

    Raises
    ------
    ValueError
        Naming the argument and the expected form; parameters that make the
        dynamics non-finite at the initial state are named (:func:`dynamics`).
    """
    from moth.model import Params

    if not isinstance(params, Params):
        raise ValueError("params: expected a moth.model.Params from moth.model.params()")
    duration = number("duration", duration, low=0, low_open=True, unit="seconds")
    samples = integer("samples", samples, low=1)
    horizon = number("horizon", horizon, low=0, high=HORIZON_MAX, low_open=True, unit="seconds")
    execute = number("execute", execute, low=0, high=1, low_open=True)
    seed("seed", seed_value)
    if weight_values is not None:
        weights("weights", weight_values, known_weights)
    if screen_steps is not None:
        integer("screen_steps", screen_steps, low=1)
    if execute * horizon > duration * (1 + 1e-9):
        raise ValueError(f"horizon: execute × horizon = {execute * horizon:g} s is longer than the "
                         f"duration {duration:g} s; expected at least one re-plan")
    if y0 is None:
        y0 = np.array([0.0, 0.0, params.theta0, params.phi0, 0.0, 0.0, 0.0, 0.0])
    try:
        y = np.asarray(y0, dtype=float)
    except (TypeError, ValueError):
        y = None
    if y is None or y.shape != (8,) or not np.isfinite(y).all():
        raise ValueError(f"y0: expected 8 finite numbers, got {y0!r}")
    replans = math.ceil(duration / (execute * horizon) - 1e-9)
    memory("samples" if samples * BYTES_PER_SAMPLE > replans * BYTES_PER_REPLAN else "duration",
           samples * BYTES_PER_SAMPLE + replans * BYTES_PER_REPLAN,
           f"a flight of {_count_text(replans)} re-plans × {_count_text(samples)} samples")
    dynamics(params, y, 20e-6)  # one short step


def dynamics(params, y0, step: float) -> None:
    """Refuse parameters that make the dynamics non-finite at the initial state.

    The right-hand side and the Jacobian at ``y0`` and one integration step of
    ``step`` seconds are evaluated with zero controls (the controls are the
    controller's business: a sample that diverges is discarded). If any is not
    finite, each parameter that differs from the
    default of its treatment and abdomen is reset in turn; the message names
    those whose reset makes the dynamics finite (or all that differ).

    Parameters
    ----------
    params : moth.model.Params
    y0 : array (8,)
        Initial state [cm, rad, cm/s, rad/s].
    step : float
        One step of the accurate setting [s].

    Raises
    ------
    ValueError
        ``"parameters: the dynamics are not finite at the initial state with kappa = 1e+100;
        expected ..."``.
    """
    import dataclasses

    from moth.model import Params

    y = np.asarray(y0, dtype=float)
    u = np.zeros((1, 4))
    if finite_dynamics(params, y, u, step):
        return
    base = dataclasses.replace(Params(treatment=params.treatment, abdomen=params.abdomen),
                               abdomen_scale=params.abdomen_scale)
    changed = [f.name for f in dataclasses.fields(Params)
               if getattr(params, f.name) != getattr(base, f.name)]
    culprits = [n for n in changed
                if finite_dynamics(dataclasses.replace(params, **{n: getattr(base, n)}), y, u, step)]
    named = culprits or changed
    if not named:
        raise ValueError("y0: the dynamics are not finite at this initial state; expected a "
                         "state where the model's right-hand side is finite")
    values = ", ".join(f"{n.removesuffix('_override')} = {getattr(params, n)!r}" for n in named)
    raise ValueError(f"parameters: the dynamics are not finite at the initial state with {values}; "
                     "expected values of physical size (Table A2)")


def finite_dynamics(params, y, u, step: float) -> bool:
    """Whether rhs, Jacobian and one integration step are finite for every control in ``u``."""
    from moth.dynamics import jacobian, rhs
    from moth.engine.integrate import rollout

    try:
        with np.errstate(all="ignore"):
            if not (np.isfinite(rhs(y, u, params)).all() and np.isfinite(jacobian(y, u, params)).all()):
                return False
            return bool(np.isfinite(rollout(y, u, step, params, steps=1)).all())
    except (ArithmeticError, SystemError, ValueError):  # the compiled batch raises on 0/0 pivots
        return False
