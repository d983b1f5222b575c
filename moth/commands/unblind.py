"""Unblind yes/no scores: tally per treatment and test the difference.

SCORES is a CSV with a ``clip`` column and either a ``score`` column (one
row per scorer and clip) or one column per scorer; KEY is the key written
by ``moth blind``. Prints yes/total per treatment, a chi-squared test (and
Fisher's exact test for two treatments) on the scores, and an exact
Wilcoxon rank-sum test on the per-clip yes fractions.
"""

from __future__ import annotations

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "unblind"
HELP = "tally blinded yes/no scores per treatment and test the difference"


def add_arguments(parser) -> None:
    parser.add_argument("scores", help="scores CSV (clip + score, or one column per scorer)")
    parser.add_argument("key", help="key CSV written by 'moth blind'")
    parser.add_argument("--yates", action="store_true", help="Yates' continuity correction")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    import json

    from moth.experiment.blinding import unblind

    res = unblind(args.scores, args.key, yates=args.yates)
    tally = {t: {"yes": int(r.yes), "total": int(r.total), "clips": int(r.clips)}
             for t, r in res.tally.iterrows()}
    if args.json:
        print(json.dumps({"tally": tally, "test": res.test.as_dict(), "rank_sum": res.rank_sum,
                          "unscored": res.unscored, "blinding": res.blinding}, indent=2))
        return 0
    print(f"blinding {res.blinding}" if res.blinding else
          "key without a blinding identifier: scores matched on clip names only")
    for t, r in tally.items():
        print(f"{t}: {r['yes']} of {r['total']} ({r['yes'] / r['total']:.1%}), {r['clips']} clips")
    print(res.test)
    if res.rank_sum:
        rs = res.rank_sum
        print(f"per-clip rank-sum ({rs['method']}): U = {rs['U']:g} ({rs['first']}), P = {rs['p']:.4g}")
    if res.unscored:
        print(f"unscored clips: {', '.join(res.unscored)}")
    return 0
