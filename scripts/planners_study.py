"""The planners study's per-re-plan part: every planner re-planned from the same states.

States: every ``--every``-th re-plan of random-sampling flights (``paper-2022``, runs 0 to
``--runs`` − 1 of each of the eight groups, flown with the committed study's seeds: that
study's flights on the platform it was flown on, tests/test_refly.py). At each state every planner re-plans,
warm-started from the flight's previous control (:mod:`moth.study.planner_states`), and
its control is integrated accurately: random sampling, cem, mppi at the paper's budget of
2500 rollouts, and two references at ten times it, ``cem`` (25 000 rollouts, 10
iterations) and random sampling (25 000 samples, certified). The best accurate loss any of
them found at a state is that state's best known loss.

Also reads the arms' flight files (``--arm NAME=FOLDER``) for the per-flight median of the
accurate loss, beside the per-flight tracking error and cost of transport (does a lower
loss mean better tracking?); the random-sampling rows are the flights the states come from.

Writes into ``--out``: ``replan_losses.csv`` (one row per state and planner),
``replan_losses.md`` (the table), ``replan_losses.png`` (the figure), ``replan_flights.csv``
(the random-sampling flights the states come from), and with ``--arm``,
``loss_vs_tracking.csv`` and ``loss_vs_tracking.md``; ``--arms-only`` skips the re-plans
and reads ``replan_losses.csv`` and ``replan_flights.csv`` back (the table and the figure
drawn again from them).

    .venv/bin/python scripts/planners_study.py --out docs/results/planners-paper-2022 \
        --arm cem=/work/runs/planners-cem --arm mppi=/work/runs/planners-mppi
"""

from __future__ import annotations

import argparse
import io
import pathlib

import numpy as np
import pandas as pd

from moth.configuration import configuration
from moth.controller.tracker import fly
from moth.io import atomic_write
from moth.model import GROUPS
from moth.study.design import flight_seed
from moth.study.planner_states import compare, states_of

PLANNERS = {
    "random-sampling": {"planner": "random-sampling"},
    "cem": {"planner": "cem"},
    "mppi": {"planner": "mppi"},
    "cem ×10 (reference)": {"planner": "cem", "samples": 25000,
                            "planner_options": {"iterations": 10}},
    "random-sampling ×10 (reference)": {"planner": "random-sampling", "samples": 25000},
}
AT_BUDGET = ["random-sampling", "cem", "mppi"]


def _configs(group):
    t, a = group.split("-")
    base = configuration("paper-2022", treatment=t, abdomen=a)
    return {name: base.replace(**fields) for name, fields in PLANNERS.items()}


def _flight_row(planner: str, run: int, f) -> dict:
    s = f.summary()
    return {"planner": planner, "group": f.params.group, "run": run,
            "loss_median": float(np.median(f.loss)),
            "planner_loss_median": float(np.median(f.planner_loss)),
            "tracking_error_mean": s["tracking_error_mean"],
            "cost_of_transport_mean": s["cost_of_transport_mean"]}


def replan_table(runs: int, every: int, duration: float):
    """The per-state table, and the random-sampling flights' rows (:func:`_flight_row`)."""
    frames, flights = [], []
    for g in GROUPS:
        states = []
        for run in range(runs):
            seed = flight_seed(0, g, run)
            f = fly(_configs(g)["random-sampling"], duration=duration, seed=seed)
            flights.append(_flight_row("random-sampling", run, f))
            states += states_of(f, every=every, label=g)
        df = compare(states, _configs(g), seed=500)
        df["label"] = g
        frames.append(df)
    return pd.concat(frames, ignore_index=True), pd.DataFrame(flights)


def _figure(df: pd.DataFrame, path: pathlib.Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from moth.figstyle import save_figure

    wide = df.pivot_table(index=["label", "state"], columns="planner", values="loss")
    best = wide.min(axis=1)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    colors = {"cem": "C0", "mppi": "C1", "cem ×10 (reference)": "C2",
              "random-sampling ×10 (reference)": "C3"}
    x = np.arange(len(GROUPS))
    for i, name in enumerate(colors):
        r = np.log10(wide[name] / wide["random-sampling"])
        med = [np.median(r.loc[g]) for g in GROUPS]
        lo = [np.percentile(r.loc[g], 25) for g in GROUPS]
        hi = [np.percentile(r.loc[g], 75) for g in GROUPS]
        off = (i - 1.5) * 0.18
        axes[0].errorbar(x + off, med, yerr=[np.subtract(med, lo), np.subtract(hi, med)],
                         fmt="o", color=colors[name], label=name, capsize=3)
    axes[0].axhline(0, color="0.4", lw=1)
    axes[0].set_xticks(x, GROUPS, rotation=30)
    axes[0].set_ylabel("log10(accurate loss / random sampling's)\nat the same state")
    axes[0].set_title("Each planner against random sampling (2500 rollouts)\n"
                      "median and interquartile range over the states")
    for i, name in enumerate(["random-sampling", *colors]):
        gap = np.log10(wide[name] / best)
        med = [np.median(gap.loc[g]) for g in GROUPS]
        axes[1].plot(x, med, "o-", color=colors.get(name, "k"), label=name)
    axes[1].set_xticks(x, GROUPS, rotation=30)
    axes[1].set_ylabel("log10(accurate loss / best known loss)")
    axes[1].set_title("Distance from the best control any planner found\n(median over the states)")
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=9)
    save_figure(fig, path, dpi=150)
    plt.close(fig)


def _table(df: pd.DataFrame) -> str:
    wide = df.pivot_table(index=["label", "state"], columns="planner", values="loss")
    best = wide.min(axis=1)
    lines = [("| group | planner | median log10(loss / random sampling's) | wins vs random "
              "sampling | median log10(loss / best known) |"), "|---|---|---|---|---|"]
    for g in GROUPS:
        for name in PLANNERS:
            r = np.log10(wide.loc[g, name] / wide.loc[g, "random-sampling"])
            gap = np.log10(wide.loc[g, name] / best.loc[g])
            wins = "—" if name == "random-sampling" else \
                f"{(wide.loc[g, name] < wide.loc[g, 'random-sampling']).mean():.0%}"
            lines.append(f"| {g} | {name} | {np.median(r):+.2f} | {wins} | {np.median(gap):.2f} |")
    return "\n".join(lines)


def loss_vs_tracking(arms: dict) -> pd.DataFrame:
    from moth.flight import load_flight

    rows = []
    for name, folder in arms.items():
        for path in sorted(pathlib.Path(folder).glob("flights/*/run-*.nc")):
            rows.append(_flight_row(name, int(path.stem.split("-")[1]), load_flight(path)))
    return pd.DataFrame(rows)


def _loss_tracking_md(lt: pd.DataFrame) -> str:
    from scipy import stats

    lines = [("| group | planner | flights | median per-flight median loss | median tracking "
              "error [body lengths] | median cost of transport | Spearman ρ (loss, tracking "
              "error) across flights |"), "|---|---|---|---|---|---|---|"]
    for g in GROUPS:
        for name in sorted(lt.planner.unique()):
            sub = lt[(lt.group == g) & (lt.planner == name)]
            if sub.empty:
                continue
            rho = stats.spearmanr(sub.loss_median, sub.tracking_error_mean).statistic \
                if len(sub) > 2 else float("nan")
            lines.append(f"| {g} | {name} | {len(sub)} | {sub.loss_median.median():.3g} | "
                         f"{sub.tracking_error_mean.median():.4f} | "
                         f"{sub.cost_of_transport_mean.median():.3g} | {rho:+.2f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/results/planners-paper-2022")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--arm", action="append", default=[], metavar="NAME=FOLDER")
    ap.add_argument("--arms-only", action="store_true")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.arms_only:
        _states_md(pd.read_csv(out / "replan_losses.csv"), a, out)  # from the table written
    else:
        _states_part(a, out)
    rs_flights = pd.read_csv(out / "replan_flights.csv")
    if a.arm:
        arms = dict(x.split("=", 1) for x in a.arm)
        lt = pd.concat([rs_flights, loss_vs_tracking(arms)], ignore_index=True)
        buf = io.StringIO()
        lt.to_csv(buf, index=False)
        atomic_write(out / "loss_vs_tracking.csv", buf.getvalue().encode())
        atomic_write(out / "loss_vs_tracking.md",
                     ("# Does a lower loss mean better tracking?\n\nPer flight: the median over its "
                      "re-plans of the accurate loss (eq. 3) of the executed controls, its mean "
                      "tracking error and cost of transport; per group and planner the medians "
                      "over the flights. Generated by `scripts/planners_study.py`.\n\n"
                      + _loss_tracking_md(lt) + "\n").encode())
        print((out / "loss_vs_tracking.md").read_text())


def _states_part(a, out):
    df, rs_flights = replan_table(a.runs, a.every, a.duration)
    buf = io.StringIO()
    rs_flights.to_csv(buf, index=False)
    atomic_write(out / "replan_flights.csv", buf.getvalue().encode())
    buf = io.StringIO()
    df.to_csv(buf, index=False)
    atomic_write(out / "replan_losses.csv", buf.getvalue().encode())
    _states_md(df, a, out)


def _states_md(df, a, out):
    n = df.state.nunique()
    md = [f"# Re-plans from the same states ({len(df) // len(PLANNERS)} states)", "",
          (f"Every {a.every}th re-plan of random-sampling flights (`paper-2022`, runs 0–"
           f"{a.runs - 1} of each group, with the seeds of `paper-2022-40x10s`, "
           f"{a.duration:g} s; {n} states per group at most). At each state every planner "
           "re-plans, warm-started from the flight's previous control, and its control is "
           "integrated at the accurate setting; the losses are those accurate losses (eq. 3). "
           "Best known: the lowest any planner found at that state. In the underactuated groups "
           "the flights have lost the flower (tracking error of many body lengths), the loss is "
           "the distance no 20 ms control can undo, and every planner's is the same to two "
           "digits: only the fully actuated groups tell the planners apart. Generated by "
           "`scripts/planners_study.py`."), "", _table(df), "",
          "![per-re-plan losses](replan_losses.png)", ""]
    atomic_write(out / "replan_losses.md", "\n".join(md).encode())
    _figure(df, out / "replan_losses.png")
    print((out / "replan_losses.md").read_text())


if __name__ == "__main__":
    main()
