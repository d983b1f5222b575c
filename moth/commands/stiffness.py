"""Torsional spring constant from a folder of sinusoidal lever trials.

DIR holds ``trials.csv`` (columns ``file``, ``frequency_hz``, optionally
``amplitude``, ``specimen``, ...) and one CSV per trial with columns
``time`` (s), ``angle`` (rad) and ``torque`` (dyn*cm). Per trial
kappa = Re(T/Theta) + I w^2 (and eta = Im(T/Theta)/w); all trials are fitted
by a second-degree polynomial in driving frequency whose value at 0 Hz is
reported with a 95 % confidence interval. With a ``specimen`` column each
specimen is also fitted on its own. ``--out`` writes ``trials.csv``,
``fit.json`` and ``kappa.png``.
"""

from __future__ import annotations

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "stiffness"
HELP = "torsional spring constant kappa from lever recordings"


def add_arguments(parser) -> None:
    parser.add_argument("directory", help="folder with trials.csv and one CSV per trial")
    parser.add_argument("--inertia", type=float, default=None,
                        help="abdomen moment of inertia about the joint, g*cm^2 "
                             "(default: Table A2 spheroid about the joint, about 7.96; "
                             "docs/decisions.md §D12)")
    parser.add_argument("--degree", type=int, default=2, help="polynomial degree (default: 2)")
    parser.add_argument("--out", default=None, help="folder for trials.csv, fit.json, kappa.png")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    import json
    from pathlib import Path

    from moth.experiment.stiffness import ABDOMEN_INERTIA, analyse_directory, plot_fit, summarise
    from moth.io import atomic_output

    inertia = ABDOMEN_INERTIA if args.inertia is None else args.inertia
    if not inertia >= 0:
        raise ValueError(f"--inertia must be non-negative, got {args.inertia}")
    table, fit = analyse_directory(args.directory, inertia=inertia, degree=args.degree)
    result = summarise(table, fit, inertia, args.degree)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with atomic_output(out / "trials.csv") as tmp:
            table.to_csv(tmp, index=False)
        with atomic_output(out / "fit.json") as tmp:
            tmp.write_text(json.dumps(result, indent=2))
        with atomic_output(out / "kappa.png") as tmp:
            plot_fit(table, fit).savefig(tmp, dpi=120)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        lo, hi = fit.ci
        print(f"{len(table)} trials, I = {inertia:.4g} g*cm^2")
        print(f"kappa(0 Hz) = {fit.kappa:.6g} dyn*cm/rad "
              f"({fit.confidence:.0%} CI {lo:.6g} .. {hi:.6g}; degree {fit.degree}, dof {fit.dof})")
        spec = result["per_specimen"]
        if spec and spec["n"]:
            sd = f" +- {spec['sd']:.4g} (sd)" if spec["sd"] is not None else ""
            print(f"per specimen: mean {spec['mean']:.6g}{sd}, n = {spec['n']}")
        print(f"mean eta = {result['eta_mean']:.6g} dyn*cm*s/rad (not estimated in the paper)")
    return 0
