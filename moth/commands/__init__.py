"""The ``moth`` subcommands: one module each (argument parsing and printing only).

The control-box options are shared by ``moth fly`` and ``moth sweep``.
"""


def add_box_arguments(p) -> None:
    """``--box NAME`` and the per-bound overrides ``--tau-abdo``, ``--tau-wing``, ``--force``."""
    p.add_argument("--box", default="paper-text", metavar="NAME",
                   help="control box preset: paper-text (default) or authors-code "
                        "(docs/decisions.md §D7)")
    p.add_argument("--tau-abdo", default=None, metavar="LO,HI",
                   help="override the abdominal torque range [dyn*cm], e.g. --tau-abdo=-2e5,2e5")
    p.add_argument("--tau-wing", default=None, metavar="LO,HI",
                   help="override the wing torque range [dyn*cm]")
    p.add_argument("--force", default=None, metavar="LO,HI",
                   help="override the wing force range [dyn]")


def box_from_arguments(args):
    """The :class:`moth.controller.boxes.ControlBox` the options of :func:`add_box_arguments` name."""
    from moth.controller.boxes import control_box

    return control_box(args.box, tau_abdo=args.tau_abdo, tau_wing=args.tau_wing, F=args.force)
