"""List the named configurations: name, source and what differs from paper-2022.

A configuration is a flight's whole set-up (model, scaling, initial state, goal,
control box, controller; ``moth.configuration``). The named ones are TOML files
shipped in the package, each citing its source by repository, commit and
file:line (docs/decisions.md §D16); ``--show NAME|FILE`` prints one as TOML-like
tables with every value. A user's own TOML file works wherever a name does
(``moth fly --config FILE``, ``moth sweep --config FILE``, a design's
``configuration = "FILE"``); ``base = "NAME"`` in it starts from a named one.
"""

from __future__ import annotations

NAME = "configs"
HELP = "list the named configurations (paper-2022, code-2019, code-2020, ...) and their sources"


def add_arguments(p) -> None:
    p.add_argument("--show", default=None, metavar="NAME|FILE",
                   help="print every value of one configuration")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")


def run(args) -> int:
    import json

    from moth.configuration import configuration, describe, named_configurations

    if args.show is not None:
        c = configuration(args.show)
        print(json.dumps(c.as_dict(), indent=1, sort_keys=True) if args.json else describe(c))
        return 0
    rows = named_configurations()
    if args.json:
        print(json.dumps({n: {"source": c.source, "description": c_desc}
                          for n, (c, c_desc) in rows.items()}, indent=1))
        return 0
    width = max(len(n) for n in rows) + 2
    for name, (c, desc) in rows.items():
        print(f"{name:<{width}}{desc}")
        print(f"{'':<{width}}source: {c.source}")
    return 0
