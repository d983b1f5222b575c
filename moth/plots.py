"""Figures of one flight: the panels of the paper's Fig. A2.

x; y with the goal; θ; φ; and the flexion β = φ − θ − π, all against time.
"""

from __future__ import annotations

import math

import numpy as np

from moth.goal import y_goal

__all__ = ["flight_panels"]


def flight_panels(flight, path=None, title=None):
    """Draw the Fig. A2 panels of a :class:`moth.control.Flight`; save to ``path`` if given.

    Returns the matplotlib Figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = flight.times
    s = flight.states
    tt = np.linspace(0.0, t[-1] + flight.settings["horizon"], 400)
    fig, axes = plt.subplots(5, 1, figsize=(7, 9), sharex=True)
    axes[0].plot(t, s[:, 0], color="C0")
    axes[0].axhline(0.0, color="0.5", ls="--", lw=0.8)
    axes[0].set_ylabel("x [cm]")
    axes[1].plot(t, s[:, 1], color="C0", label="moth")
    axes[1].plot(tt, y_goal(tt), color="C3", ls="--", lw=1, label="goal (eq. 2)")
    axes[1].set_ylabel("y [cm]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(t, s[:, 2], color="C0")
    axes[2].axhline(math.pi / 2, color="0.5", ls="--", lw=0.8)
    axes[2].set_ylabel("θ [rad]")
    axes[3].plot(t, s[:, 3], color="C1")
    axes[3].set_ylabel("φ [rad]")
    axes[4].plot(t, s[:, 3] - s[:, 2] - math.pi, color="C2")
    axes[4].set_ylabel("φ − θ − π [rad]")
    axes[4].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    summ = flight.summary()
    fig.suptitle(title or f"{flight.params.group}, seed {flight.seed}: tracking error "
                 f"{summ['tracking_error_mean']:.3g} (mean), CoT {summ['cost_of_transport_median']:.3g} "
                 "(median)", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
