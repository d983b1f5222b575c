"""Figures of the modal analysis: mode shapes, pole map and Bode plot.

:func:`plot_modes` draws both bodies at the pose and at ± each undamped mode
shape, :func:`plot_poles` the poles of the damped model, and
:func:`write_figures` writes those two and the Bode figure of
:func:`moth.modal.analysis.bode` (:func:`plot_bode`) as PNG files. Every figure is a
:class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot state).
Lengths are in cm, angles in rad, frequencies in Hz.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from moth.modal.analysis import (
    PAPER_HZ,
    BodeResult,
    DampedModes,
    LinearModel,
    UndampedModes,
    bode,
    damped_modes,
    undamped_modes,
)
from moth.modal.text import _fmt_hz
from moth.model import Params

__all__ = ["plot_bode", "plot_modes", "plot_poles", "write_figures"]


def _new_figure(**kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def _draw_moth(ax, p: Params, q, **style):
    from matplotlib.patches import Ellipse

    x, y, th, ph = q
    c1 = (x + p.L1 * math.cos(th), y + p.L1 * math.sin(th))
    c2 = (x + p.L2 * math.cos(ph), y + p.L2 * math.sin(ph))
    for c, a, b, ang in ((c1, p.a1, p.b1, th), (c2, p.a2, p.b2, ph)):
        ax.add_patch(Ellipse(c, 2 * a, 2 * b, angle=math.degrees(ang), fill=False, **style))
    ax.plot([c1[0], x, c2[0]], [c1[1], y, c2[1]], marker="o", ms=2.5, lw=1.0,
            color=style.get("edgecolor", "k"), alpha=style.get("alpha", 1.0))


def plot_modes(lm: LinearModel, modes: UndampedModes | None = None, amplitude: float = 0.35):
    """Mode shapes: both bodies drawn at the pose and at ± the scaled mode shape.

    Parameters
    ----------
    lm : LinearModel
    modes : UndampedModes, optional
        Default ``undamped_modes(lm)``.
    amplitude : float
        Each shape is scaled so that its largest entry, with translations divided
        by the body length L1 + L2 [cm], equals ``amplitude`` [rad].

    Returns
    -------
    matplotlib.figure.Figure
    """
    modes = undamped_modes(lm) if modes is None else modes
    p, q0 = lm.params, lm.op.state[:4]
    n = modes.shapes.shape[1]
    fig = _new_figure(figsize=(3.2 * n, 3.6), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    ref = p.L1 + p.L2
    for k, ax in enumerate(axes):
        v = np.real(modes.shapes[:, k])
        w = v.copy()
        w[:2] = w[:2] / ref
        s = amplitude / max(float(np.max(np.abs(w))), 1e-300)
        _draw_moth(ax, p, q0, edgecolor="0.6", lw=1.0)
        _draw_moth(ax, p, q0 + s * v, edgecolor="tab:blue", lw=1.3)
        _draw_moth(ax, p, q0 - s * v, edgecolor="tab:red", lw=1.3, ls="--")
        ax.set_aspect("equal")
        ax.autoscale_view()
        lim = 1.2 * (p.L2 + p.a2)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        gen = " (generalized)" if modes.generalized and modes.generalized[k] else ""
        ax.set_title(f"mode {k}: {_fmt_hz(modes.frequencies_hz[k], modes.kinds[k])} Hz{gen}",
                     fontsize=9)
        ax.set_xlabel("x [cm]")
        ax.text(0.02, 0.02, "v = (" + ", ".join(f"{c:+.2f}" for c in v) + ")",
                transform=ax.transAxes, fontsize=6)
    axes[0].set_ylabel("y [cm]")
    fig.suptitle(f"undamped modes, {p.group}, theta = {lm.op.theta:.3f}, phi = "
                 f"{lm.op.phi:.3f} rad, thrust {'on' if lm.op.thrust else 'off'} "
                 f"(grey: pose; blue/red: +/- shape)", fontsize=9)
    return fig


def plot_poles(damped: DampedModes, title: str = ""):
    """Pole map of the damped model (symmetric-log real axis: the joint pole is fast).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _new_figure(figsize=(6, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.axvline(0, color="0.7", lw=0.8)
    ax.axhline(0, color="0.7", lw=0.8)
    ax.plot(damped.poles.real, damped.poles.imag, "x", ms=8, mew=1.5, color="tab:red")
    for z, wn in zip(damped.poles, damped.wn_hz):
        ax.annotate(f"{wn:.3g} Hz", (z.real, z.imag), textcoords="offset points",
                    xytext=(4, 4), fontsize=7)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.set_title(title or "poles of the linearised model", fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    return fig


def plot_bode(res: BodeResult, lm: LinearModel):
    """Magnitude (log-log) and phase figure of one frequency response.

    Parameters
    ----------
    res : BodeResult
        From :func:`moth.modal.analysis.bode`: angular frequencies [rad/s], |G| and
        unwrapped phase [rad], and the input and output names for the labels.
    lm : LinearModel
        For the title (group, thrust).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _new_figure(figsize=(6, 5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    input, output = res.input, res.output
    f = res.freq_hz
    ax1.loglog(f, res.magnitude, color="tab:blue")
    ax1.set_ylabel(f"|G| [{output} / {input}]")
    ax1.grid(True, which="both", lw=0.3)
    ax1.axvline(PAPER_HZ, color="tab:red", ls=":", lw=1, label=f"paper {PAPER_HZ} Hz")
    ax1.legend(fontsize=8)
    ax2.semilogx(f, np.degrees(res.phase), color="tab:blue")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax2.grid(True, which="both", lw=0.3)
    ax1.set_title(f"{input} -> {output}, {lm.params.group}, thrust "
                  f"{'on' if lm.op.thrust else 'off'}", fontsize=9)
    return fig


def write_figures(lm: LinearModel, outdir, prefix: str = "", input: str = "tau_abdo",
                  output: str = "theta") -> list[pathlib.Path]:
    """Write ``{prefix}modes.png``, ``{prefix}poles.png`` and ``{prefix}bode.png``.

    Parameters
    ----------
    lm : LinearModel
    outdir : path
        Created if missing.
    prefix : str
    input, output : str
        The Bode pair (see :func:`bode`).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    figs = {
        "modes": plot_modes(lm),
        "poles": plot_poles(damped_modes(lm), f"poles, {lm.params.group}, thrust "
                            f"{'on' if lm.op.thrust else 'off'}"),
        "bode": plot_bode(bode(lm, input, output), lm),
    }
    paths = []
    for name, fig in figs.items():
        path = out / f"{prefix}{name}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
