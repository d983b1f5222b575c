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
                             "(default: Table A2 spheroid, about 7.96)")
    parser.add_argument("--degree", type=int, default=2, help="polynomial degree (default: 2)")
    parser.add_argument("--out", default=None, help="folder for trials.csv, fit.json, kappa.png")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _per_specimen(table, degree):
    import numpy as np

    from moth.stiffness import fit_kappa

    if "specimen" not in table.columns:
        return None
    fits = {}
    for spec, sub in table.groupby("specimen"):
        try:
            fits[str(spec)] = fit_kappa(sub["frequency_hz"], sub["kappa"], degree=degree).kappa
        except ValueError:
            continue  # too few trials or frequencies for this specimen
    vals = np.array(list(fits.values()))
    return {
        "kappa": fits,
        "mean": float(vals.mean()) if vals.size else None,
        "sd": float(vals.std(ddof=1)) if vals.size > 1 else None,
        "n": int(vals.size),
    }


def run(args) -> int:
    import json
    from pathlib import Path

    from moth.io import atomic_output
    from moth.stiffness import ABDOMEN_INERTIA, analyse_directory, plot_fit

    inertia = ABDOMEN_INERTIA if args.inertia is None else args.inertia
    if not inertia >= 0:
        raise ValueError(f"--inertia must be non-negative, got {args.inertia}")
    table, fit = analyse_directory(args.directory, inertia=inertia, degree=args.degree)
    result = {"inertia": inertia, "units": "CGS: dyn*cm/rad, dyn*cm*s/rad",
              "trials": len(table), "fit": fit.as_dict(),
              "per_specimen": _per_specimen(table, args.degree),
              "eta_mean": float(table["eta"].mean())}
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
