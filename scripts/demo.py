"""`make demo`: the toolkit's main jobs on small defaults, in a few minutes.

Writes into --out (default demo-out/):

1. derivation/ — the generated code's provenance and a self-check of the
   runtime against its own energy balance;
2. modes/      — the modal report (paper's 1.99 Hz beside ours);
3. flights/    — one short flight per treatment and abdomen, Fig. A2 panels each,
                 a summary table (summary.md) and one animation (fa-regular.gif);
4. study/      — a small sweep of the eight groups and its report (Fig. 3).

summary.md says first what flights this short can and cannot show and points to
the committed paper-scale result (docs/results/).

Usage: python scripts/demo.py [--out DIR] [--duration S] [--samples N] [--skip-study]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent


def derivation_checks(out: pathlib.Path) -> list[str]:
    """Provenance of generated/ and an energy-balance check at random states."""
    from moth import dynamics, generated
    from moth.controller.boxes import ControlBox
    from moth.controller.random_sampling import draw_controls
    from moth.model import params

    p = params()
    rng = np.random.default_rng(0)
    y = np.column_stack([rng.normal(0, 1, (200, 2)), rng.uniform(0, 2 * math.pi, (200, 2)),
                         rng.normal(0, 50, (200, 2)), rng.normal(0, 100, (200, 2))])
    u = draw_controls(rng, 200, ControlBox(), True)
    ydot = dynamics.rhs(y, u, p)
    # dE/dt by the chain rule with central differences of E, against the generated powers
    h = 1e-6
    dE = np.zeros(200)
    for k in range(8):
        e = np.zeros(8)
        e[k] = h * max(1.0, float(np.max(np.abs(y[:, k]))))
        Tp, Vp = dynamics.energy(y + e, p)
        Tm, Vm = dynamics.energy(y - e, p)
        dE += (Tp + Vp - Tm - Vm) / (2 * e[k]) * ydot[:, k]
    pc, pd, pdamp = dynamics.power(y, u, p)
    rel = np.abs(dE - (pc + pd - pdamp)) / np.maximum(1.0, np.abs(pc) + np.abs(pdamp))
    lines = [
        "# Derivation",
        "",
        f"- generated code hash (derive/ sources): `{generated.SOURCE_HASH}`",
        f"- SymPy version that generated it: {generated.SYMPY_VERSION}",
        (f"- energy balance dE/dt = P_controls + P_drag − P_damping at 200 random states: "
         f"max relative residual {rel.max():.1e} (finite differences of E)"),
        (f"- fast joint eigenvalue at rest (regular): "
         f"{np.min(np.linalg.eigvals(dynamics.jacobian(np.array([0, 0, math.pi/2, 3*math.pi/2, 0, 0, 0, 0.]), np.zeros(4), p)).real):.4g} s⁻¹"),
    ]
    (out / "derivation.md").write_text("\n".join(lines) + "\n")
    return lines


RESULTS = HERE.parent / "docs" / "results"
#: Playback speed of the demo's animation: its flights are short, so slow motion.
ANIMATION_SPEED = 0.1
HEADER = [("| group | re-plans | tracking error, mean [body lengths] | tracking error, median "
           "[body lengths] | cost of transport, mean (dimensionless) | cost of transport, median "
           "(dimensionless) | wall time [s] |"),
          "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]


def flights(out: pathlib.Path, duration: float, samples: int) -> list[str]:
    """One flight per group: result file, Fig. A2 panels, and a table (printed as it goes);
    the first group's flight also as an animation."""
    from moth.animation import animate
    from moth.configuration import configuration
    from moth.controller.tracker import fly
    from moth.flight import save_flight
    from moth.model import GROUPS
    from moth.plots import flight_panels

    out.mkdir(parents=True, exist_ok=True)
    rows = list(HEADER)
    print("\n".join(rows), flush=True)
    for group in GROUPS:
        t, a = group.split("-")
        f = fly(configuration("paper-2022", treatment=t, abdomen=a, samples=samples),
                duration=duration, seed=0, progress=True)
        save_flight(f, out / f"{group}.nc")
        flight_panels(f, out / f"{group}.png")
        s = f.summary()
        rows.append(f"| {group} | {s['replans']} | {s['tracking_error_mean']:.4f} | "
                    f"{s['tracking_error_median']:.4f} | {s['cost_of_transport_mean']:.3g} | "
                    f"{s['cost_of_transport_median']:.3g} | {s['wall_time_s']:.1f} |")
        print(rows[-1], flush=True)
        if group == GROUPS[0]:
            anim = animate(f, out / f"{group}.gif", speed=ANIMATION_SPEED, progress=False)
    text = [f"# One flight per group ({duration:g} s, {samples} samples per re-plan, seed 0)", "",
            *caveat(duration), "", *rows, "",
            (f"`{anim.path.name}`: the {GROUPS[0]} flight animated at ×{ANIMATION_SPEED:g} speed "
             f"({anim.frames} frames; `moth animate {GROUPS[0]}.nc --speed {ANIMATION_SPEED:g}`).")]
    (out / "summary.md").write_text("\n".join(text) + "\n")
    return text


def committed_results():
    """The committed studies in docs/results: a list of (folder name, what it flew (its
    configuration or control box), cell → median of the per-flight mean tracking error
    [body lengths], flights per cell, flight time [s])."""
    import pandas as pd

    found = []
    for d in sorted(RESULTS.glob("*/flights.csv")):
        df = pd.read_csv(d)
        if "tracking_error_mean" in df and len(df):
            ok = df[df["complete"]]
            by = "cell" if "cell" in ok else "group"
            med = ok.groupby(by)["tracking_error_mean"].median()
            runs = int(ok.groupby(by).size().min())
            secs = float(ok["flight_time_s"].median())
            box = str(ok["box"].iloc[0]) if "box" in ok else "paper-text"
            what = f"control box `{box}`"
            manifest = d.parent / "manifest.json"
            if manifest.exists():
                base = json.loads(manifest.read_text()).get("design", {}).get("base", {})
                if base.get("name"):
                    what = f"configuration `{base['name']}`, {what}"
            found.append((d.parent.name, what, {str(g): float(v) for g, v in med.items()}, runs,
                          secs))
    return found


def caveat(duration: float) -> list[str]:
    """What flights of ``duration`` seconds can and cannot show, and where the real result is."""
    replans = round(duration / 0.005)
    lines = [
        (f"**Read this before the table.** Each demo flight is {duration:g} s ({replans} re-plans "
        "of 5 ms); the paper's flights are 10 s (2000 re-plans), 40 per group."),
        "",
        ("- *What these short flights can show*: that the derived model, the integrator and the "
        "tracker run end to end; how each treatment starts to follow the flower (the panels, "
        "`flights/<group>.png`); the result-file format; the cost of a flight."),
        ("- *What they cannot show*: which treatment tracks best. The underactuated (ua, us) "
        "moths fail slowly: the abdomen drifts and then spins over seconds, so in the first "
        "half second they can even look better than the fully actuated ones; the ranking "
        "below can be the opposite of the 10 s result. One flight per group has no spread, so "
        "there are no statistics; and the abdomen-spin claim needs seconds of flight."),
    ]
    res = committed_results()
    for name, what, med, runs, secs in res:
        best = sorted(med, key=med.get)
        lines += [
            (f"- *A committed study* ({what}): `docs/results/{name}/report.md` "
            f"({secs:g} s flights at the paper's settings, {runs} per group, with Fig. 3, the "
            f"statistics and the paper's claims). There the "
            f"median tracking error is lowest for {best[0]} ({med[best[0]]:.3g} body lengths) "
            f"and {best[1]} ({med[best[1]]:.3g}), and highest for {best[-1]} "
            f"({med[best[-1]]:.3g} body lengths)."),
        ]
    if not res:
        lines.append("- *The paper-scale result*: `moth sweep --runs 40 --duration 10 --samples "
                     "2500 --out study/` then `moth report study/`.")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("demo-out"))
    ap.add_argument("--duration", type=float, default=0.5, help="seconds per demo flight (default 0.5)")
    ap.add_argument("--samples", type=int, default=500, help="samples per re-plan (default 500)")
    ap.add_argument("--skip-study", action="store_true")
    args = ap.parse_args(argv)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary = ["# moth demo", ""]
    print("== derivation checks")
    summary += derivation_checks(out) + [""]
    print("== modal report")
    subprocess.run([sys.executable, str(HERE / "modal_report.py"), "--out", str(out / "modes")], check=True)
    modes = json.loads((out / "modes" / "modes.json").read_text())
    reg = modes["regular"]
    red = modes["reduced"]
    summary += ["# Modes (paper's pose)", "",
                (f"- regular abdomen: lowest nonzero undamped frequency "
                 f"{reg['lowest_nonzero_text']} (paper: {reg['paper_hz']} Hz); all: "
                 f"{', '.join(reg['frequencies_text'])}"),
                (f"- reduced abdomen: lowest nonzero {red['lowest_nonzero_text']}; all: "
                 f"{', '.join(red['frequencies_text'])}"),
                "- details, figures and assumptions: modes/", ""]
    print("== one flight per group")
    summary += flights(out / "flights", args.duration, args.samples) + [""]
    study = HERE / "study_demo.py"
    if not args.skip_study and study.exists():
        print("== small study")
        subprocess.run([sys.executable, str(study), "--out", str(out / "study")], check=True)
        summary += ["# Small study", "",
                    ("study/report.md: the study pipeline (sweep → report with Fig. 3, the "
                     "statistics and the paper's claims) on 3 flights of 1 s per group. Like the "
                     "flights above it is too short and too small to test the paper's claims: "
                     "read its verdicts as a demonstration of the report, not as evidence for "
                     "or against the paper. The 10 s study is in docs/results/."), ""]
    summary.append(f"Total wall time: {time.perf_counter() - t0:.0f} s")
    (out / "summary.md").write_text("\n".join(summary) + "\n")
    print(f"wrote {out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
