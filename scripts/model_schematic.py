"""Draw the schematic of the two-body model for the documentation (docs/model.md).

    python scripts/model_schematic.py [--out docs/_static/model-schematic.png]

The bodies are drawn to scale (Table A2: head-thorax semi-axes a1 = 0.908 cm, b1 = 0.5 cm;
abdomen a2 = 1.9 cm, b2 = 0.75 cm) at a pose chosen to show every angle apart: θ = 55°,
φ = 215° (so the flexion β = φ − θ − π = −20°), the wing force at α = 35° from the
head-thorax axis. The conventions are those of derive/model.py and docs/decisions.md §D4:
(x, y) is the thorax–abdomen joint, θ and φ are measured counter-clockwise from +x, the wing
force F acts at L3 from the joint along the head-thorax axis at the angle α to that axis,
τ_abdo acts +τ on the head-thorax and −τ on the abdomen, τ_wing on the head-thorax only.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent

#: Table A2 [cm].
A1, B1, A2, B2 = 0.908, 0.5, 1.9, 0.75
L1, L2, L3 = 0.908, 1.9, 0.75
#: The pose drawn [deg].
THETA, PHI, ALPHA = 55.0, 215.0, 35.0


def _unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


def _arc(ax, centre, radius, start, stop, label, label_radius=None, color="k", arrow=True,
         label_at=0.5, **text):
    """An angle arc from ``start`` to ``stop`` [deg] (counter-clockwise when stop > start)."""
    from matplotlib.patches import FancyArrowPatch

    t = np.radians(np.linspace(start, stop, 80))
    pts = np.asarray(centre) + radius * np.column_stack([np.cos(t), np.sin(t)])
    ax.plot(pts[:-3, 0], pts[:-3, 1], color=color, lw=1.2)
    if arrow:
        ax.add_patch(FancyArrowPatch(pts[-4], pts[-1], arrowstyle="-|>", mutation_scale=11,
                                     color=color, lw=1.2))
    mid = math.radians(start + label_at * (stop - start))
    r = label_radius or radius * 1.18
    ax.text(centre[0] + r * math.cos(mid), centre[1] + r * math.sin(mid), label, color=color,
            ha="center", va="center", **text)


def _dimension(ax, p0, p1, offset, label, color="0.25"):
    """A dimension line from p0 to p1, shifted by ``offset`` (a vector), with its label."""
    from matplotlib.patches import FancyArrowPatch

    p0, p1, off = np.asarray(p0), np.asarray(p1), np.asarray(offset)
    side = off / np.linalg.norm(off)
    for p in (p0, p1):
        ax.plot(*np.column_stack([p + 0.1 * side, p + off + 0.08 * side]), color=color, lw=0.6)
    ax.add_patch(FancyArrowPatch(p0 + off, p1 + off, arrowstyle="<|-|>", mutation_scale=9,
                                 color=color, lw=0.9, shrinkA=0, shrinkB=0))
    ax.text(*((p0 + p1) / 2 + off + 0.2 * side), label, color=color, ha="center", va="center",
            fontsize=13)


def draw():
    """The schematic as a matplotlib Figure (object API, no pyplot)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, FancyArrowPatch

    fig = Figure(figsize=(9.0, 7.2), layout="constrained")
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    joint = np.zeros(2)
    eth, eph = _unit(THETA), _unit(PHI)
    c1, c2, r3 = joint + L1 * eth, joint + L2 * eph, joint + L3 * eth

    ax.add_patch(Ellipse(c1, 2 * A1, 2 * B1, angle=THETA, fc="#f4a261", ec="#9c5a1f", lw=1.5,
                         alpha=0.45, zorder=1))
    ax.add_patch(Ellipse(c2, 2 * A2, 2 * B2, angle=PHI, fc="#8ab6d6", ec="#2f5d80", lw=1.5,
                         alpha=0.45, zorder=1))
    ax.text(*(c1 + 0.95 * _unit(THETA - 90) + 0.75 * eth), "head-thorax\nm₁, I₁; a₁, b₁",
            ha="center", va="center", fontsize=11, color="#7a4212")
    ax.text(*(c2 + 0.05 * _unit(PHI + 90) + 0.95 * eph), "abdomen\nm₂, I₂; a₂, b₂",
            ha="center", va="center", fontsize=11, color="#234a66")

    # the body axes (dash-dot), +x (dashed) and the head-thorax axis behind the joint (dotted)
    ax.plot(*np.column_stack([joint, joint + 2.5 * eth]), color="#9c5a1f", lw=0.9, ls="-.")
    ax.plot(*np.column_stack([joint, joint + 4.0 * eph]), color="#2f5d80", lw=0.9, ls="-.")
    ax.plot([0, 2.55], [0, 0], color="0.45", lw=0.9, ls="--")
    ax.text(2.6, 0.0, "+x", va="center", fontsize=12, color="0.35")
    ax.plot(*np.column_stack([joint, joint - 1.55 * eth]), color="0.45", lw=0.9, ls=":")

    # the centres and the force point, with their distances from the joint
    ax.plot(*c1, "k+", ms=10, mew=1.4, zorder=5)
    ax.plot(*c2, "k+", ms=10, mew=1.4, zorder=5)
    ax.text(*(c1 + 0.13 * _unit(THETA - 90) + 0.12 * eth), "r₁", fontsize=11, va="top")
    ax.text(*(c2 + 0.2 * _unit(PHI - 90)), "r₂", fontsize=11, va="bottom", ha="left")
    _dimension(ax, joint, c1, 0.85 * _unit(THETA - 90), "L₁")
    _dimension(ax, joint, r3, 0.55 * _unit(THETA - 90), "L₃")
    _dimension(ax, joint, c2, 0.55 * _unit(PHI + 90), "L₂")
    ax.plot(*r3, "o", ms=6, color="#c1121f", zorder=6)
    ax.text(*(r3 + 0.16 * _unit(THETA + 90) - 0.05 * eth), "r₃", fontsize=11, color="#c1121f",
            ha="right", va="bottom")

    # the wing force F at α from the head-thorax axis
    ef = _unit(THETA + ALPHA)
    ax.add_patch(FancyArrowPatch(r3, r3 + 1.75 * ef, arrowstyle="-|>", mutation_scale=18,
                                 color="#c1121f", lw=2.2, zorder=6))
    ax.text(*(r3 + 1.9 * ef), "F", color="#c1121f", fontsize=15, ha="center", va="center")
    _arc(ax, r3, 1.2, THETA, THETA + ALPHA, "α", color="#c1121f", fontsize=15,
         label_radius=1.38)

    # the angles from +x, and the flexion β
    _arc(ax, joint, 0.5, 0, THETA, "θ", fontsize=15, label_radius=0.68)
    _arc(ax, joint, 2.3, 0, PHI, "φ", fontsize=15, label_at=0.55, label_radius=2.5)
    _arc(ax, joint, 0.8, THETA + 180, PHI, "β", fontsize=15, color="0.3", label_radius=1.0)

    # the joint, its spring and damper
    ax.plot(*joint, "o", ms=9, mfc="white", mec="k", mew=1.6, zorder=7)
    ax.annotate("joint (x, y):\nspring κ, damper η", joint, xytext=(0.25, -1.45), fontsize=11,
                arrowprops={"arrowstyle": "-", "color": "0.3", "lw": 0.8}, ha="left",
                va="center")

    # the torques, positive counter-clockwise
    _arc(ax, c1, 0.32, THETA - 90, THETA + 110, "", color="#2a9d8f")
    ax.text(*(c1 + 0.72 * _unit(THETA + 150)), "+τ_abdo + τ_wing", color="#2a9d8f", fontsize=11,
            ha="right", va="center")
    _arc(ax, c2, 0.42, PHI + 90, PHI - 110, "", color="#2a9d8f")
    ax.text(*(c2 + 0.62 * _unit(PHI - 100)), "−τ_abdo", color="#2a9d8f", fontsize=11,
            ha="left", va="top")

    # the inertial frame and gravity
    o = np.array([-3.4, 1.6])
    for d, name in ((np.array([1, 0]), "x"), (np.array([0, 1]), "y")):
        ax.add_patch(FancyArrowPatch(o, o + 0.75 * d, arrowstyle="-|>", mutation_scale=13,
                                     color="k", lw=1.3))
        ax.text(*(o + 0.92 * d), name, fontsize=12, ha="center", va="center")
    ax.add_patch(FancyArrowPatch(o + [1.4, 0.75], o + [1.4, 0.0], arrowstyle="-|>",
                                 mutation_scale=13, color="k", lw=1.3))
    ax.text(*(o + [1.55, 0.37]), "g", fontsize=13, va="center")

    ax.text(0.99, 0.01, "Angles counter-clockwise from +x; y up, gravity along −y.\n"
                        "β = φ − θ − π: 0 when the abdomen is in line with the head-thorax.\n"
                        "F acts at r₃, L₃ from the joint on the head-thorax axis\n"
                        "(L₃ = L₁ in fa and ua, 0.75 cm in fs and us), at α to that axis.\n"
                        "Torques counter-clockwise: τ_abdo is +τ on the head-thorax and\n"
                        "−τ on the abdomen; τ_wing acts on the head-thorax only.",
            transform=ax.transAxes, fontsize=10.5, va="bottom", ha="right", multialignment="left",
            linespacing=1.45,
            bbox={"boxstyle": "round,pad=0.5", "fc": "white", "ec": "0.7"})
    ax.set_xlim(-3.6, 3.3)
    ax.set_ylim(-3.3, 2.7)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "_static" / "model-schematic.png"))
    ap.add_argument("--dpi", type=int, default=100)
    args = ap.parse_args(argv)
    from moth.figstyle import save_figure

    save_figure(draw(), pathlib.Path(args.out), args.dpi)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
