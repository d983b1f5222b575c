"""A small simulation study and its report, for ``make demo``.

Flies every group × 3 runs of 1 s flights with 200 samples on 2 workers, then
writes the report (report.md, Fig. 3, Figs. A2/A3, flights.csv) into ``--out``.
Takes a few minutes; rerunning resumes (finished flights are kept).

    python scripts/study_demo.py --out demo-out/study

From Python: ``run_demo(out)`` (scripts/demo.py calls it).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

DEFAULTS = {"runs": 3, "duration": 1.0, "samples": 200, "workers": 2, "seed": 0}


def run_demo(out, runs=3, duration=1.0, samples=200, workers=2, seed=0, progress=True) -> dict:
    """Run the small sweep and its report into ``out``; returns paths and timings [s]."""
    from moth.study.design import paper_design
    from moth.study.report import write_report
    from moth.study.sweep import run_sweep

    out = pathlib.Path(out)
    t0 = time.perf_counter()
    plan = paper_design("paper-2022", runs=runs, duration=duration, seed=seed, samples=samples)
    res = run_sweep(out, plan, workers=workers, progress=progress,
                    command=f"scripts/study_demo.py --out {out} (run_demo: runs={runs}, "
                            f"duration={duration}, samples={samples}, workers={workers})")
    t1 = time.perf_counter()
    report = write_report(out)
    t2 = time.perf_counter()
    return {"report": report, "sweep_s": t1 - t0, "report_s": t2 - t1, "flown": res.flown,
            "total": res.total, "failed": res.failed}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="study folder")
    for k, v in DEFAULTS.items():
        ap.add_argument(f"--{k}", type=type(v), default=v, help=f"default {v}")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    try:
        r = run_demo(a.out, a.runs, a.duration, a.samples, a.workers, a.seed, not a.no_progress)
    except (ValueError, FileNotFoundError) as exc:
        print(f"study_demo: error: {exc}", file=sys.stderr)
        return 2
    print(f"study: {r['flown']} of {r['total']} flights flown ({r['failed']} failed) in "
          f"{r['sweep_s']:.1f} s; report in {r['report_s']:.1f} s: {r['report']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
