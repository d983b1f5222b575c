"""`make demo`: the toolkit's main jobs on small defaults, in a few minutes.

Writes into --out (default demo-out/):

1. derivation/ — the generated code's provenance and a self-check of the
   runtime against its own energy balance;
2. modes/      — the modal report (paper's 1.99 Hz beside ours);
3. flights/    — one short flight per treatment and abdomen, Fig. A2 panels each,
                 and a summary table (summary.md);
4. study/      — a small sweep of the eight groups and its report (Fig. 3).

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
    from moth.control import ControlBox, draw_controls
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


def flights(out: pathlib.Path, duration: float, samples: int) -> list[str]:
    from moth.control import fly
    from moth.flight import save_flight
    from moth.model import GROUPS, params
    from moth.plots import flight_panels

    out.mkdir(parents=True, exist_ok=True)
    rows = ["| group | re-plans | tracking error mean | median | CoT mean | CoT median | wall [s] |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for group in GROUPS:
        t, a = group.split("-")
        f = fly(params(t, a), duration=duration, samples=samples, seed=0)
        save_flight(f, out / f"{group}.nc")
        flight_panels(f, out / f"{group}.png")
        s = f.summary()
        rows.append(f"| {group} | {s['replans']} | {s['tracking_error_mean']:.4f} | "
                    f"{s['tracking_error_median']:.4f} | {s['cost_of_transport_mean']:.3g} | "
                    f"{s['cost_of_transport_median']:.3g} | {s['wall_time_s']:.1f} |")
        print(rows[-1], flush=True)
    text = [f"# One flight per group ({duration} s, {samples} samples per re-plan, seed 0)", ""] + rows
    (out / "summary.md").write_text("\n".join(text) + "\n")
    return text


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
    summary += ["# Modes (paper's pose, regular abdomen)", "",
                (f"- lowest nonzero undamped frequency: {reg['lowest_nonzero_hz']:.3f} Hz "
                 f"(paper: {reg['paper_hz']} Hz); all: {reg['frequencies_hz']}"),
                "- details and assumptions: modes/", ""]
    print("== one flight per group")
    summary += flights(out / "flights", args.duration, args.samples) + [""]
    study = HERE / "study_demo.py"
    if not args.skip_study and study.exists():
        print("== small study")
        subprocess.run([sys.executable, str(study), "--out", str(out / "study")], check=True)
        summary += ["# Small study", "", "See study/report.md (Fig. 3 boxplots, statistics, claims).", ""]
    summary.append(f"Total wall time: {time.perf_counter() - t0:.0f} s")
    (out / "summary.md").write_text("\n".join(summary) + "\n")
    print(f"wrote {out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
