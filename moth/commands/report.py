"""Write the study report: DIR/report.md with Fig. 3 boxplots, Fig. A2/A3 time series,
the statistics (Kruskal–Wallis, Dunn with Bonferroni, letter groupings, Mann–Whitney)
and the paper's computational claims beside what the study found.

DIR is a folder written by ``moth sweep``. Also writes DIR/flights.csv (per-flight
summaries) and DIR/report.json (every number of the report).
"""

from __future__ import annotations

NAME = "report"
HELP = "statistics, figures and the paper's claims for a study folder (DIR/report.md)"


def add_arguments(parser) -> None:
    parser.add_argument("dir", metavar="DIR", help="study folder written by `moth sweep`")
    parser.add_argument("--alpha", type=float, default=0.05,
                        help="significance level (default 0.05)")


def run(args) -> int:
    from moth.study.report import write_report

    path = write_report(args.dir, alpha=args.alpha)
    print(f"wrote {path}")
    return 0
