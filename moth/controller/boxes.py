"""The control box of the sampling tracker: ranges of the drawn controls and the named presets.

Control authority is not settled by the paper, so it is a study factor with two named
boxes (docs/decisions.md §D7): ``paper-text`` (the default) and ``authors-code``.
:func:`control_box` builds a box from a preset name or a box with per-bound overrides;
a box is named by its bounds (a preset's name, else ``"custom"``). Re-exported by
:mod:`moth.controller.tracker`.
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["ALPHA_SPAN_MAX", "BOUND_RANGES", "PRESETS", "ControlBox", "control_box"]

#: Bounds of the named control boxes (docs/decisions.md §D7): F [dyn], α [rad], torques [dyn·cm].
_PRESET_BOUNDS = {
    "paper-text": {"F": (0.0, 44300.0), "alpha": (0.0, 2 * math.pi),
                   "tau_abdo": (-1e5, 1e5), "tau_wing": (-1e5, 1e5)},
    "authors-code": {"F": (0.0, 44300.0), "alpha": (0.0, 2 * math.pi),
                     "tau_abdo": (-1e6, 1e6), "tau_wing": (-1e5, 1e5)},
}
_BOUNDS = ("F", "alpha", "tau_abdo", "tau_wing")

#: The physical range every bound of a box must lie in, by control, with its unit: the wing
#: force is a magnitude (≥ 0) of at most 1e6 dyn (10 N, about 600 times the moth's weight and
#: 22 times the presets' 44 300 dyn); α an angle within one turn either side of the
#: head-thorax axis; each torque at most 1e8 dyn·cm (100 times the largest preset's) either way.
BOUND_RANGES = {"F": (0.0, 1e6, "dyn"), "alpha": (-2 * math.pi, 2 * math.pi, "rad"),
                "tau_abdo": (-1e8, 1e8, "dyn cm"), "tau_wing": (-1e8, 1e8, "dyn cm")}
#: Widest α range [rad]: one full turn (a wider one draws some directions twice as often).
ALPHA_SPAN_MAX = 2 * math.pi


@dataclasses.dataclass(frozen=True)
class ControlBox:
    """Ranges of the uniformly drawn controls (docs/decisions.md §D7).

    F in dyn (44 300 dyn = 0.443 N), α in rad, torques in dyn·cm (1e5 dyn·cm = 0.01 N·m).
    The torque ranges are symmetric: a one-signed torque cannot correct both ways.
    The default is the ``paper-text`` preset; :data:`PRESETS` names the two presets and
    :func:`control_box` builds a box from a preset name with per-bound overrides.
    """

    F: tuple = (0.0, 44300.0)
    alpha: tuple = (0.0, 2 * math.pi)
    tau_abdo: tuple = (-1e5, 1e5)
    tau_wing: tuple = (-1e5, 1e5)

    def __post_init__(self):
        self._check()

    @property
    def name(self) -> str:
        """``"paper-text"`` or ``"authors-code"`` if the bounds are that preset's, else ``"custom"``."""
        try:
            bounds = self.bounds()
        except (TypeError, ValueError):
            return "custom"
        for name, preset in _PRESET_BOUNDS.items():
            if bounds == {k: (float(lo), float(hi)) for k, (lo, hi) in preset.items()}:
                return name
        return "custom"

    def bounds(self) -> dict:
        """The four (low, high) pairs as floats, by control name."""
        return {k: tuple(float(v) for v in getattr(self, k)) for k in _BOUNDS}

    def as_dict(self) -> dict:
        """``{"name": ..., "F": [lo, hi], "alpha": ..., "tau_abdo": ..., "tau_wing": ...}`` (JSON-ready)."""
        return {"name": self.name, **{k: list(v) for k, v in self.bounds().items()}}

    def describe(self) -> str:
        """One line: the name and the bounds with units."""
        b = self.bounds()
        return (f"{self.name} (F [{b['F'][0]:g}, {b['F'][1]:g}] dyn, α [{b['alpha'][0]:g}, "
                f"{b['alpha'][1]:g}) rad, τ_abdo [{b['tau_abdo'][0]:g}, {b['tau_abdo'][1]:g}] dyn·cm, "
                f"τ_wing [{b['tau_wing'][0]:g}, {b['tau_wing'][1]:g}] dyn·cm)")

    def validated(self) -> ControlBox:
        """This box (a box checks its bounds when it is made, so every box is valid)."""
        return self

    def _check(self) -> None:
        """Every bound a finite (low, high) pair with low < high within its physical range
        (:data:`BOUND_RANGES`, α spanning at most :data:`ALPHA_SPAN_MAX`), and both torque
        ranges symmetric, (−h, h).

        Raises
        ------
        ValueError
            Naming the bound: ``"box.F: expected bounds within [0, 1e+06] dyn, got (-5, 100)"``.
        """
        for name in _BOUNDS:
            lo_hi = getattr(self, name)
            try:
                lo, hi = (float(v) for v in lo_hi)
            except (TypeError, ValueError):
                raise ValueError(f"box.{name}: expected a (low, high) pair, got {lo_hi!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"box.{name}: expected finite bounds, got {lo_hi!r}")
            if not hi > lo:
                raise ValueError(f"box.{name}: empty range ({lo}, {hi}); expected low < high")
            low, high, unit = BOUND_RANGES[name]
            if lo < low or hi > high:
                raise ValueError(f"box.{name}: expected bounds within [{low:g}, {high:g}] {unit}, "
                                 f"got ({lo:g}, {hi:g})")
        lo, hi = (float(v) for v in self.alpha)
        if hi - lo > ALPHA_SPAN_MAX * (1 + 1e-12):
            raise ValueError(f"box.alpha: the range ({lo:g}, {hi:g}) spans {hi - lo:g} rad; expected "
                             "at most one turn (2π rad)")
        for name in ("tau_abdo", "tau_wing"):
            lo, hi = (float(v) for v in getattr(self, name))
            if lo != -hi:
                raise ValueError(f"box.{name}: expected a symmetric range (-h, h) (a one-signed "
                                 f"torque cannot correct both ways; docs/decisions.md §D7), got "
                                 f"({lo:g}, {hi:g})")


#: The named control boxes (docs/decisions.md §D7): ``paper-text`` (the default) and ``authors-code``.
PRESETS = {name: ControlBox(**b) for name, b in _PRESET_BOUNDS.items()}


def control_box(spec: str | ControlBox | dict | None = None, **overrides) -> ControlBox:
    """A validated :class:`ControlBox` from a preset name or a box, with per-bound overrides.

    Parameters
    ----------
    spec : str, ControlBox, dict or None
        A name in :data:`PRESETS` (``"paper-text"``, ``"authors-code"``), a box, a dict as
        written by :meth:`ControlBox.as_dict` (its ``name`` is ignored: the bounds decide),
        or None for ``paper-text``.
    **overrides : (low, high) or str
        Replacement bounds for ``F`` [dyn], ``alpha`` [rad], ``tau_abdo`` or ``tau_wing``
        [dyn·cm], as a pair or a ``"LO,HI"`` string (the command line's form); None leaves
        a bound as it is. A box whose bounds match no preset is named ``"custom"``.

    Returns
    -------
    ControlBox

    Raises
    ------
    ValueError
        An unknown preset name or bound, or an empty or non-finite range (named).

    Examples
    --------
    >>> control_box("authors-code").tau_abdo
    (-1000000.0, 1000000.0)
    >>> control_box("paper-text", tau_abdo=(-2e5, 2e5)).name
    'custom'
    """
    if spec is None:
        spec = "paper-text"
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"box: unknown preset {spec!r}; expected one of {', '.join(PRESETS)} "
                             "or a ControlBox")
        box = PRESETS[spec]
    elif isinstance(spec, ControlBox):
        box = spec
    elif isinstance(spec, dict):
        unknown = set(spec) - set(_BOUNDS) - {"name"}
        if unknown:
            raise ValueError(f"box: unknown bounds {sorted(unknown)}; expected {', '.join(_BOUNDS)}")
        box = ControlBox(**{k: tuple(v) for k, v in spec.items() if k in _BOUNDS})
    else:
        raise ValueError(f"box: expected a preset name ({', '.join(PRESETS)}) or a ControlBox, "
                         f"got {spec!r}")
    unknown = set(overrides) - set(_BOUNDS)
    if unknown:
        raise ValueError(f"box: unknown bounds {sorted(unknown)}; expected {', '.join(_BOUNDS)}")
    changes = {k: _pair(k, v) for k, v in overrides.items() if v is not None}
    if changes:
        box = dataclasses.replace(box, **changes)
    return box.validated()


def _pair(name, value) -> tuple:
    if isinstance(value, str):
        try:
            lo, hi = (float(v) for v in value.split(","))
        except ValueError:
            raise ValueError(f"box.{name}: expected LO,HI (two numbers), got {value!r}") from None
        return lo, hi
    return tuple(value)
