"""Chi-squared test of equal incidence, e.g. of flight, across groups.

Each COUNT is YES/TOTAL for one group; --names names the groups in the same
order (default: group 1, group 2, ...). The paper's flight incidence,
``moth incidence 7/40 18/37 --names experimental sham``, gives
chi2(1, N=77) = 8.5053, P = 0.003541 (no continuity correction;
docs/decisions.md §D12).
"""

from __future__ import annotations

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "incidence"
HELP = "chi-squared (and Fisher's exact) test on YES/TOTAL counts"


def add_arguments(parser) -> None:
    parser.add_argument("counts", nargs="+", metavar="YES/TOTAL", help="one per group, e.g. 7/40")
    parser.add_argument("--names", nargs="+", default=None, metavar="NAME",
                        help="one name per group, in the order of the counts, e.g. "
                             "--names experimental sham (default: group 1, group 2, ...)")
    parser.add_argument("--yates", action="store_true", help="apply Yates' continuity correction")
    parser.add_argument("--fisher", action="store_true", help="add Fisher's exact test (2 groups)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    import json

    from moth.experiment.incidence import incidence, parse_count

    result = incidence([parse_count(c) for c in args.counts], yates=args.yates, fisher=args.fisher,
                       names=args.names)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        print("\n".join(result.proportion_lines()))
        print(result)
    return 0
