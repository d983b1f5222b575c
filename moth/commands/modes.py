"""Modal analysis at the paper's hovering pose (appendix, eqs. A.34–A.37).

Linearises the two-body model about x = y = 0, θ = π/4, φ = 5π/4 at rest,
solves the undamped eigenproblem K v = ω² M v and prints the project's lowest
nonzero undamped frequency next to the paper's 1.99 Hz, with the damped poles,
the matrices, every assumption and a sensitivity table (κ, abdomen size,
inertia formula, hover thrust). Frequencies are signed: a negative value is
an unstable mode (ω² < 0), printed as "2.290i Hz (unstable)".

Angles take an explicit unit: ``--theta 45deg`` (or ``45°``) or ``--theta 0.785rad``;
a bare number is refused.

``--recipe notebook-2022`` instead redoes the authors' Mathematica notebook
(MultibodyModes.nb) from its own parameter cell and equations, step by step,
prints its numbers (the eigenvalues of its M, its λ pair, 1.99274 Hz) and the
walk from this project's recipe to it, one deviation at a time. That recipe
takes its pose and parameters from the notebook, so it refuses the pose,
parameter and plot options.

The recipe and why it is read this way: docs/decisions.md §D10 (inertia §D2,
drag §D3).
"""

from __future__ import annotations

import math

NAME = "modes"
HELP = "modal analysis: undamped frequencies at the paper's pose vs the paper's 1.99 Hz (§D10)"


def add_arguments(parser) -> None:
    parser.add_argument("--recipe", default="project", choices=("project", "notebook-2022"),
                        help="project (default): the appendix recipe on this project's model; "
                             "notebook-2022: the authors' notebook, step by step, and the walk "
                             "from the project's recipe to it (docs/decisions.md §D10)")
    parser.add_argument("--theta", default=None, metavar="ANGLE",
                        help="head-thorax angle from +x with a unit, e.g. 45deg or 0.785rad "
                             "(default 45deg)")
    parser.add_argument("--phi", default=None, metavar="ANGLE",
                        help="abdomen angle from +x with a unit, e.g. 225deg or 3.927rad "
                             "(default 225deg)")
    parser.add_argument("--treatment", default=None, help="fa, fs, ua or us (default fa)")
    parser.add_argument("--abdomen", default=None, help="regular or reduced (default regular)")
    parser.add_argument("--inertia", default=None,
                        help="moment of inertia: spheroid (default, (a^2+b^2)/5 M) or paper "
                             "(A.27 as printed); docs/decisions.md §D2")
    parser.add_argument("--thrust", action="store_true",
                        help="add a body-fixed hover thrust F = (m1+m2) g, vertical at the pose")
    parser.add_argument("--consistent-k", action="store_true",
                        help="add the (dM/dq . qdd0) term to K (linearise about the falling "
                             "trajectory) instead of the recipe's K = -df/dq")
    parser.add_argument("--json", action="store_true", help="print one JSON object (the report)")
    parser.add_argument("--plot", metavar="DIR", default=None,
                        help="write modes.png, poles.png and bode.png into DIR")


def run(args) -> int:
    import json

    from moth import validate
    from moth.modal import analysis as modal
    from moth.modal.figures import write_figures
    from moth.modal.text import format_notebook, format_report
    from moth.model import params
    from moth.units import parse_angle

    if args.recipe == "notebook-2022":
        from moth.modal import notebook

        given = [name for name, value in (
            ("--theta", args.theta), ("--phi", args.phi), ("--treatment", args.treatment),
            ("--abdomen", args.abdomen), ("--inertia", args.inertia),
            ("--thrust", args.thrust or None), ("--consistent-k", args.consistent_k or None),
            ("--plot", args.plot)) if value is not None]
        if given:
            raise ValueError(f"{given[0]}: not with --recipe notebook-2022, which takes its pose "
                             f"and parameters from the notebook's own cells")
        rep = notebook.report()
        if args.json:
            print(json.dumps(rep, allow_nan=False))
        else:
            print(format_notebook(rep), end="")
        return 0
    theta = parse_angle("theta", math.pi / 4 if args.theta is None else args.theta)
    phi = parse_angle("phi", 5 * math.pi / 4 if args.phi is None else args.phi)
    if args.plot is not None:
        validate.output_dir("--plot", args.plot)
    p = params(args.treatment or "fa", args.abdomen if args.abdomen is not None else "regular",
               inertia_formula=args.inertia if args.inertia is not None else "spheroid")
    k_conv = "consistent" if args.consistent_k else "partial"
    rep = {"recipe": "project",
           **modal.report(p, theta, phi, thrust=args.thrust, k_convention=k_conv)}
    if args.plot:
        lm = modal.linear_model(p, theta, phi, args.thrust, k_conv)
        paths = write_figures(lm, args.plot)
        rep["figures"] = [str(x) for x in paths]
    if args.json:
        print(json.dumps(rep, allow_nan=False))
    else:
        print(format_report(rep), end="")
        for path in rep.get("figures", []):
            print(f"wrote {path}")
    return 0
