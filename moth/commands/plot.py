"""Draw the panels of the paper's Fig. A2 from a flight result file, and the controls beside them.

The states: x; y with the goal; θ with the goal; φ; and the flexion φ − θ − π, all against
time, with the flight's own goal (its configuration's task, θ, amplitude and clock). The
controls: the wing force F [dyn], its angle α [deg] and the torques τ_abdo, τ_wing
[dyn·cm], each held from its re-plan to the next, with the flight's control box. The
title names the configuration (``paper-2022+changes (kappa=46000) · fa-regular``), the
seed, the flight time, the control box and the mean tracking error and cost of transport.
"""

from __future__ import annotations

import pathlib

NAME = "plot"
HELP = "draw a flight file's states (Fig. A2 panels, with its goal) and controls"


def add_arguments(p):
    p.add_argument("file", type=pathlib.Path, help="flight result file from `moth fly --out`")
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="PNG to write (default: FILE with .png)")


def run(args) -> int:
    from moth import validate
    from moth.figstyle import save_figure
    from moth.flight import load_flight
    from moth.io import atomic_write, refuse_overwriting_inputs
    from moth.plots import flight_panels

    validate.input_path("FILE", args.file)
    out = validate.output_file("--out", args.out or args.file.with_suffix(".png"))
    refuse_overwriting_inputs([out], [args.file])
    flight = load_flight(args.file)
    fig = flight_panels(flight)
    atomic_write(out, lambda tmp: save_figure(fig, tmp, 120, "png"))
    print(f"wrote {out}")
    return 0
