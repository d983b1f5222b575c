"""The ``moth`` subcommands: one module each (argument parsing and printing only).

The configuration options (``--config`` and the overrides on top of it) are shared by
``moth fly`` and ``moth sweep``: :func:`add_configuration_arguments` and
:func:`configuration_from_arguments`; ``moth sweep``'s design is
:func:`design_from_arguments`.
"""


def add_configuration_arguments(p, groups: bool = True) -> None:
    """``--config`` and the overrides applied on top of it, in this order: ``--params``,
    ``--treatment``/``--abdomen`` (with ``groups``), the controller options, ``--box`` and the
    per-bound box options. An option left out keeps the configuration's value."""
    g = p.add_argument_group("configuration (docs/decisions.md §D16; `moth configs` lists them)")
    g.add_argument("--config", default=None, metavar="NAME|FILE",
                   help="a named configuration (paper-2022, the default; code-2019; code-2020) "
                        "or a TOML file")
    g.add_argument("--params", default=None, metavar="FILE",
                   help="TOML file of parameter overrides (any moth.model.Params field)")
    if groups:
        g.add_argument("--treatment", default=None,
                       help="fa, fs, ua or us (default: the configuration's, fa; §D5)")
        g.add_argument("--abdomen", default=None,
                       help="regular or reduced (default: the configuration's, regular)")
    g.add_argument("--samples", type=int, default=None,
                   help="controls per re-plan (default: the configuration's, 2500; §D6)")
    g.add_argument("--horizon", type=float, default=None,
                   help="rollout horizon [s] (default: the configuration's, 0.02)")
    g.add_argument("--execute", type=float, default=None,
                   help="fraction of the horizon executed per re-plan (default 0.25)")
    g.add_argument("--screen-steps", type=int, default=None,
                   help="steps per horizon of the selection's first tier (default 10; 0: "
                        "integrate every sample accurately; changes only the cost, §D13)")
    g.add_argument("--mid-steps", type=int, default=None,
                   help="steps per horizon of the selection's last cheap tier; the tiers between "
                        "double the steps (default 80; 0: one cheap tier)")
    g.add_argument("--box", default=None, metavar="NAME",
                   help="control box preset: paper-text or authors-code (default: the "
                        "configuration's; §D7)")
    g.add_argument("--tau-abdo", default=None, metavar="LO,HI",
                   help="override the abdominal torque range [dyn*cm], e.g. --tau-abdo=-2e5,2e5")
    g.add_argument("--tau-wing", default=None, metavar="LO,HI",
                   help="override the wing torque range [dyn*cm]")
    g.add_argument("--force", default=None, metavar="LO,HI",
                   help="override the wing force range [dyn]")


def configuration_from_arguments(args):
    """The :class:`moth.configuration.Configuration` the options of
    :func:`add_configuration_arguments` name (ValueError naming a bad option)."""
    from moth import validate
    from moth.configuration import configuration
    from moth.controller.boxes import control_box
    from moth.model import read_overrides

    config = configuration(args.config)
    fields = {}
    if args.params is not None:
        validate.input_path("--params", args.params)
        fields.update({f"params.{k}": v for k, v in read_overrides(args.params).items()})
    for flag in ("treatment", "abdomen"):
        value = getattr(args, flag, None)
        if value is None:
            continue
        there = fields.get(f"params.{flag}")
        if there is not None and there != value:
            raise ValueError(f"--{flag} {value} and the parameter file's {flag} = {there!r} "
                             "disagree; give one")
        fields[f"params.{flag}"] = value
    for name in ("samples", "horizon", "execute", "screen_steps", "mid_steps"):
        value = getattr(args, name)
        if value is not None:
            fields[f"controller.{name}"] = value
    if fields:
        config = config.with_fields(fields)
    bounds = {"tau_abdo": args.tau_abdo, "tau_wing": args.tau_wing, "F": args.force}
    if args.box is not None or any(v is not None for v in bounds.values()):
        box = control_box(args.box if args.box is not None else config.box, **bounds)
        config = configuration(config, box=box)
    return config


def design_from_arguments(args):
    """The :class:`moth.study.design.Design` the options name."""
    from moth.study.design import paper_design, read_design

    overrides = {k: getattr(args, k) for k in ("runs", "duration", "seed")}
    config_options = [o for o in ("config", "params", "samples", "horizon", "execute",
                                  "screen_steps", "mid_steps", "box", "tau_abdo", "tau_wing",
                                  "force") if getattr(args, o) is not None]
    if args.design is not None:
        if args.groups is not None:
            raise ValueError("--groups: not with --design (the design names its cells)")
        d = read_design(args.design, **overrides)
        if config_options:
            from moth.study.design import design

            base = configuration_from_arguments(_with_base(args, d.base))
            fields = [dict(c.fields) for c in d.cells]
            d = design(base, runs=d.runs, duration=d.duration, seed=d.seed, cells=[
                {"name": c.name, **f} for c, f in zip(d.cells, fields)])
        return d
    base = configuration_from_arguments(args)
    return paper_design(base, runs=args.runs if args.runs is not None else 40,
                        duration=args.duration if args.duration is not None else 10.0,
                        seed=args.seed if args.seed is not None else 0, groups=args.groups)


def _with_base(args, base):
    """``args`` with ``--config`` defaulting to the design's base configuration."""
    import argparse

    ns = argparse.Namespace(**vars(args))
    if ns.config is None:
        ns.config = base
    return ns
