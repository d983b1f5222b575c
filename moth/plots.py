"""Figures of one flight: the panels of the paper's Fig. A2.

x; y with the goal; θ; φ; and the flexion β = φ − θ − π, all against time,
lengths in cm and angles in degrees. :func:`draw_panels` draws them on any
column of five axes (the study report's Figs. A2/A3 put one flight per column);
:func:`flight_panels` makes the figure of one flight. Both use matplotlib's
object API only: no pyplot, no backend switch.
"""

from __future__ import annotations

import math

import numpy as np

from moth.goal import y_goal

__all__ = ["PANELS", "draw_panels", "flight_panels"]

#: The Fig. A2 panels, top to bottom: (y-axis label, values from the states, reference line).
PANELS = (
    ("x [cm]", lambda s: s[:, 0], 0.0),
    ("y [cm]", lambda s: s[:, 1], None),
    ("θ [deg]", lambda s: np.degrees(s[:, 2]), 90.0),
    ("φ [deg]", lambda s: np.degrees(s[:, 3]), None),
    ("φ − θ − π [deg]", lambda s: np.degrees(s[:, 3] - s[:, 2] - math.pi), None),
)


def draw_panels(axes, flight, ylabels: bool = True, legend: bool = True, color: str = "k"):
    """Draw the Fig. A2 panels of one flight on a column of axes.

    Parameters
    ----------
    axes : sequence of 5 matplotlib Axes
        Top to bottom as in :data:`PANELS`.
    flight : moth.flight.Flight
    ylabels : bool
        Label the y axes (units: cm, deg); the bottom x axis is always time [s].
    legend : bool
        Add the moth/goal legend to the y panel.
    color : str
        Line colour of the flight.
    """
    if len(axes) != len(PANELS):
        raise ValueError(f"axes: expected {len(PANELS)} axes (one per panel), got {len(axes)}")
    t, s = flight.times, flight.states
    tt = np.linspace(t[0], t[-1], max(400, 20 * len(t)))
    for ax, (label, values, ref) in zip(axes, PANELS):
        ax.plot(t, values(s), lw=0.9, color=color, label="moth")
        if ref is not None:
            ax.axhline(ref, color="0.5", ls="--", lw=0.8)
        if ylabels:
            ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].plot(tt, y_goal(tt), "--", color="C3", lw=0.9, label="goal (eq. 2)")
    if legend:
        axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")


def flight_panels(flight, path=None, title=None):
    """The Fig. A2 panels of one flight; saved to ``path`` (PNG) if given.

    Parameters
    ----------
    flight : moth.flight.Flight
    path : path, optional
    title : str, optional
        Default: group, seed, mean tracking error and median cost of transport.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 9), layout="constrained")
    axes = fig.subplots(len(PANELS), 1, sharex=True)
    draw_panels(axes, flight, color="C0")
    summ = flight.summary()
    fig.suptitle(title or f"{flight.params.group}, seed {flight.seed}: tracking error "
                 f"{summ['tracking_error_mean']:.3g} (mean), CoT {summ['cost_of_transport_median']:.3g} "
                 "(median)", fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
