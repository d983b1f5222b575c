"""Write the modal report (issue 4) into a folder: table text, JSON and figures.

Used by ``make demo``::

    python scripts/modal_report.py --out DIR

For each abdomen (regular, reduced) and thrust setting (off, on) it writes
``modes-<abdomen>[-thrust].txt`` (the ``moth modes`` table), one combined
``modes.json`` ({"<abdomen>[-thrust]": report}) and the figures
``<abdomen>[-thrust]-modes.png``, ``-poles.png`` and ``-bode.png``. The paper's
pose and the recipe's K are used throughout; see the report's "assumptions".
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output folder (created if missing)")
    ap.add_argument("--treatment", default="fa", help="fa, fs, ua or us (default fa)")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    args = ap.parse_args(argv)

    from moth.modal import analysis as modal
    from moth.modal.figures import write_figures
    from moth.modal.text import format_report
    from moth.model import params

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    reports = {}
    summary = []
    for abdomen in ("regular", "reduced"):
        p = params(args.treatment, abdomen)
        for thrust in (False, True):
            tag = abdomen + ("-thrust" if thrust else "")
            rep = modal.report(p, thrust=thrust)
            reports[tag] = rep
            (out / f"modes-{tag}.txt").write_text(format_report(rep))
            if not args.no_figures:
                lm = modal.linear_model(p, thrust=thrust)
                rep["figures"] = [str(x) for x in write_figures(lm, out, prefix=f"{tag}-")]
            f = ", ".join(rep["frequencies_text"])
            summary.append(f"{tag:<16} lowest nonzero {rep['lowest_nonzero_text']}; "
                           f"all: {f}; paper {rep['paper_hz']} Hz")
    (out / "modes.json").write_text(json.dumps(reports, indent=1, allow_nan=False))
    text = "\n".join(summary) + "\n(an unstable mode, omega^2 < 0, is written as an imaginary frequency)\n"
    (out / "modes-summary.txt").write_text(text)
    print(text, end="")
    print(f"wrote the modal report to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
