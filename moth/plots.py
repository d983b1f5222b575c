"""Figures of one flight: the panels of the paper's Fig. A2, and the controls beside them.

The states: x; y with the goal; θ with the goal; φ; and the flexion β = φ − θ − 180°,
all against time, lengths in cm and angles in degrees. The goal is the flight's own,
from its configuration (``flight.config.goal``: the task, its θ, amplitude and clock),
not the paper's: a flight of ``code-2019`` aims at θ = 45°. The controls: the wing
force F [dyn], its angle α from the head-thorax axis [deg] and the abdominal and wing
torques τ_abdo, τ_wing [dyn·cm], each held from its re-plan to the next, with the
flight's control box.

:func:`draw_panels` draws the states on any column of five axes (the study report's
Figs. A2/A3 put one flight per column), :func:`draw_controls` the controls on a column
of four; :func:`flight_panels` makes the figure of one flight with both columns (what
``moth plot`` writes). :func:`configuration_label` names a flight's configuration in
titles (``paper-2022+changes (kappa=46000) · fa-regular``). All use matplotlib's
object API only: no pyplot, no backend switch. Every line, the goals too, has a legend
entry beside its panel (:mod:`moth.figstyle`).
"""

from __future__ import annotations

import math
import typing

import numpy as np

from moth.figstyle import MIN_FONT_PT, legend_beside, plain_ticks, save_figure

__all__ = ["CONTROL_PANELS", "MEAN_WINDOW_S", "PANELS", "Panel", "configuration_label", "draw_controls",
           "draw_panels", "flight_panels", "goal_states", "label_parts"]


class Panel(typing.NamedTuple):
    """One panel: its y-axis label, the values drawn (from states or controls, in the
    label's unit), the line's legend label, and the goal's legend label as a function of the
    configuration's :class:`moth.controller.goal.Goal` (None: the panel has no goal)."""

    label: str
    values: typing.Callable
    name: str
    goal: typing.Callable | None = None


def _goal_y(goal) -> str:
    if goal.task == "hover":
        return "goal y = 0 (hover)"
    if goal.amplitude == 5.0 and goal.f1 == 0.2:
        return "goal y (eq. 2)"
    return f"goal y (eq. 2, A₁ = {goal.amplitude:g} cm, f₁ = {goal.f1:g} Hz)"


#: The Fig. A2 panels, top to bottom (the goal's values are the panel's ``values`` of
#: :func:`goal_states`).
PANELS = (
    Panel("x [cm]", lambda s: s[:, 0], "moth x", lambda g: "goal x = 0"),
    Panel("y [cm]", lambda s: s[:, 1], "moth y", _goal_y),
    Panel("θ [deg]", lambda s: np.degrees(s[:, 2]), "θ (head-thorax)",
          lambda g: f"goal θ = {math.degrees(g.theta):.4g}°"),
    Panel("φ [deg]", lambda s: np.degrees(s[:, 3]), "φ (abdomen)"),
    Panel("φ − θ − 180° [deg]", lambda s: np.degrees(s[:, 3] - s[:, 2] - math.pi),
          "flexion φ − θ − 180°"),
)

#: The control panels, top to bottom: (y-axis label, values from the controls, legend label,
#: the control's name in the box).
CONTROL_PANELS = (
    ("F [dyn]", lambda u: u[:, 0], "F (wing force)", "F"),
    ("α [deg]", lambda u: np.degrees(u[:, 1]), "α (angle of F from the\nhead-thorax axis)",
     "alpha"),
    ("τ_abdo [dyn·cm]", lambda u: u[:, 2], "τ_abdo (abdominal torque)", "tau_abdo"),
    ("τ_wing [dyn·cm]", lambda u: u[:, 3], "τ_wing (wing torque)", "tau_wing"),
)


#: The running mean drawn over each control but α (a flight of random controls is a band) [s].
MEAN_WINDOW_S = 0.1


def goal_states(flight, t) -> np.ndarray:
    """The flight's goal state (..., 8) at flight times ``t`` [s], on the goal's clock.

    The goal is the configuration's (``flight.config.goal``: task, θ, amplitude). On the
    goal's clock the state at re-plan instant k is compared with the goal at k ·
    ``goal.step`` (:func:`moth.metric_table.goal_at_instants`); between instants the clock
    is interpolated. With ``goal.step`` 0 (the paper's goal) it is the goal at ``t`` itself.
    """
    goal = flight.config.goal
    t = np.asarray(t, dtype=np.float64)
    if goal.step:
        times = np.asarray(flight.times, dtype=np.float64)
        t = np.interp(t, times, np.arange(times.size) * goal.step)
    return goal.state(t)


def draw_panels(axes, flight, ylabels: bool = True, legend: bool = True, color: str = "k"):
    """Draw the Fig. A2 panels of one flight on a column of axes.

    The goals (x = 0, y of the configuration's task, its θ) are the flight's own
    (:func:`goal_states`), drawn over the flown times only.

    Parameters
    ----------
    axes : sequence of 5 matplotlib Axes
        Top to bottom as in :data:`PANELS`.
    flight : moth.flight.Flight
    ylabels : bool
        Label the y axes (units: cm, deg); the bottom x axis is always time [s].
    legend : bool
        Put a legend (every line of the panel) beside each panel.
    color : str
        Line colour of the flight.
    """
    if len(axes) != len(PANELS):
        raise ValueError(f"axes: expected {len(PANELS)} axes (one per panel), got {len(axes)}")
    t, s = flight.times, flight.states
    tt = np.linspace(t[0], t[-1], max(400, 20 * len(t)))
    goal, goals = flight.config.goal, goal_states(flight, tt)
    for ax, panel in zip(axes, PANELS):
        ax.plot(t, panel.values(s), lw=0.9, color=color, label=panel.name)
        if panel.goal is not None:
            ax.plot(tt, panel.values(goals), "--", color="C3", lw=0.9, label=panel.goal(goal))
        if ylabels:
            ax.set_ylabel(panel.label)
        plain_ticks(ax, "y")
        ax.grid(alpha=0.3)
        if legend:
            legend_beside(ax)
    axes[-1].set_xlabel("time [s]")


def _box(flight):
    """The flight's control box; files from before the presets flew the default (§D7)."""
    try:
        return flight.box
    except KeyError:
        return flight.config.control_box


def draw_controls(axes, flight, ylabels: bool = True, legend: bool = True, color: str = "C0"):
    """Draw the controls of one flight on a column of four axes (:data:`CONTROL_PANELS`).

    Each control is held from its re-plan to the next (a step line over the flown
    times), with its running mean over :data:`MEAN_WINDOW_S` (F and the torques, for a
    flight at least twice that long; a circular α has none); the flight's control box is
    drawn as dotted lines at its bounds. A wing torque the treatment does not have (ua,
    us: 0) says so in its legend.

    Parameters
    ----------
    axes : sequence of 4 matplotlib Axes
    flight : moth.flight.Flight
    ylabels, legend, color
        As :func:`draw_panels`.
    """
    if len(axes) != len(CONTROL_PANELS):
        raise ValueError(f"axes: expected {len(CONTROL_PANELS)} axes (one per control), got "
                         f"{len(axes)}")
    u = np.asarray(flight.controls, dtype=np.float64)
    n = len(u)
    t = np.asarray(flight.times, dtype=np.float64)[: n + 1]
    box = _box(flight)
    bounds = box.bounds()
    interval = float(np.median(np.diff(t))) if n else 0.0
    window = max(1, round(MEAN_WINDOW_S / interval)) if n else 1
    centres = (t[:n - window + 1] + t[window:]) / 2 if n >= window else t[:0]
    for ax, (label, values, name, key) in zip(axes, CONTROL_PANELS):
        if key == "tau_wing" and not flight.params.wing_torque:
            name = f"{name}: none\n({flight.params.treatment} is underactuated)"
        if n:
            v = values(u)
            ax.plot(t, np.append(v, v[-1]), drawstyle="steps-post", lw=0.5, color=color,
                    alpha=0.55, label=name)
            held = key != "tau_wing" or flight.params.wing_torque
            if key != "alpha" and held and n >= 2 * window:  # α's mean over a turn: nothing
                ax.plot(centres, np.convolve(v, np.ones(window) / window, "valid"), lw=1.2,
                        color="k", label=f"its mean over {window * interval:.2g} s")
        lo, hi = values(np.array([[bounds[k][i] for k in ("F", "alpha", "tau_abdo", "tau_wing")]
                                  for i in (0, 1)]))
        if n:  # both bounds as one line (one legend entry)
            ax.plot([t[0], t[-1], np.nan, t[0], t[-1]], [lo, lo, np.nan, hi, hi], ":",
                    color="0.35", lw=1.0, label=f"control box bounds ({box.name})")
        if ylabels:
            ax.set_ylabel(label)
        plain_ticks(ax, "y")  # 1,000,000 rather than an offset "1e6" above the axis
        ax.grid(alpha=0.3)
        if legend:
            legend_beside(ax)
    axes[-1].set_xlabel("time [s]")


def configuration_label(config, limit: int = 3) -> str:
    """A configuration's name for a title: ``name · cell``.

    ``cell`` is the study cell (a design names its cells' configurations ``base/cell``) or
    the group. A name derived from a shipped configuration (``paper-2022+changes``) lists
    the fields changed from it (at most ``limit``, then how many more), so two variants of
    the same group read differently.

    >>> from moth.configuration import configuration
    >>> configuration_label(configuration("paper-2022", kappa=46000.0))
    'paper-2022+changes (kappa=46000) · fa-regular'
    >>> configuration_label(configuration("code-2019", treatment="fs"))
    'code-2019+changes · fs-regular'
    """
    return " · ".join(label_parts(config, limit))


def label_parts(config, limit: int = 3) -> tuple:
    """``(name, cell)`` of :func:`configuration_label`: the configuration's name with the
    fields changed from its shipped base, and the study cell or the group."""
    base, _, cell = config.name.partition("/")
    cell = cell or config.params.group
    head = base
    if base.endswith("+changes"):
        changed = _changed_fields(config, base.removesuffix("+changes"), cell)
        if changed:
            shown = ", ".join(changed[:limit])
            more = f", {len(changed) - limit} more" if len(changed) > limit else ""
            head = f"{base} ({shown}{more})"
    return head, cell


def _changed_fields(config, base: str, cell: str) -> list:
    """``field=value`` for every field of ``config`` that differs from the shipped ``base``,
    except the group's (the cell shows them) and those the cell's name already gives."""
    from moth.configuration import configuration, named_configurations, resolve_field
    from moth.model import ABDOMENS

    if base not in named_configurations():
        return []
    in_name = {resolve_field(part.split("=", 1)[0]) for part in cell.split("+")[1:]
               if "=" in part and _is_field(part.split("=", 1)[0])}
    out = []
    for dotted, (here, _there) in config.changes(configuration(base)).items():
        section, field = dotted.split(".", 1) if "." in dotted else (None, dotted)
        if (section, field) in in_name or dotted in ("params.treatment", "params.abdomen"):
            continue
        if dotted == "params.abdomen_scale" and here == ABDOMENS.get(config.params.abdomen):
            continue
        short = field if _is_field(field) and resolve_field(field) == (section, field) else dotted
        out.append(f"{short}={_short(here)}")
    return out


def _is_field(name: str) -> bool:
    from moth.configuration import resolve_field

    try:
        resolve_field(name)
    except ValueError:
        return False
    return True


def _short(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return str(value)


def _number(value) -> str:
    """3 significant digits, thousands written out: 0.0906, 26.1, 3,361."""
    return f"{value:,.0f}" if math.isfinite(value) and abs(value) >= 1000 else f"{value:.3g}"


def flight_panels(flight, path=None, title=None):
    """The states (Fig. A2 panels) and the controls of one flight; saved to ``path`` (PNG) if given.

    Parameters
    ----------
    flight : moth.flight.Flight
    path : path, optional
    title : str, optional
        Default: the configuration (:func:`configuration_label`), seed, flight time [s]
        and control box; then the mean tracking error [body lengths] and the mean cost of
        transport (dimensionless).

    Returns
    -------
    matplotlib.figure.Figure
        Its axes: the five state panels (:data:`PANELS`), then the four controls
        (:data:`CONTROL_PANELS`).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 9), layout="constrained")
    left, right = fig.subfigures(1, 2, width_ratios=(1, 1))
    states = left.subplots(len(PANELS), 1, sharex=True)
    controls = right.subplots(len(CONTROL_PANELS), 1, sharex=True)
    draw_panels(states, flight, color="C0")
    draw_controls(controls, flight)
    left.suptitle("states and the flight's goal", fontsize=MIN_FONT_PT + 1)
    right.suptitle("controls (each held until the next re-plan)", fontsize=MIN_FONT_PT + 1)
    summ = flight.summary()
    t = flight.times
    fig.suptitle(title or f"{configuration_label(flight.config)}, seed {flight.seed}, "
                 f"{t[-1] - t[0]:.3g} s, control box {_box(flight).name}\n"
                 f"mean tracking error {_number(summ['tracking_error_mean'])} body lengths, "
                 f"mean cost of transport {_number(summ['cost_of_transport_mean'])} "
                 "(dimensionless)",
                 fontsize=MIN_FONT_PT + 2)
    if path is not None:
        save_figure(fig, path, 120)
    return fig
