"""The report of a walk (:mod:`moth.study.walk`): every claim's verdict at every point.

For each point of the walk (A, each step alone, the cumulative path to B) the paper's
claims (:mod:`moth.study.claims`) are evaluated on its eight groups, and four statistics
follow what the claims turn on, each with a 95 % confidence interval:

- ``te_ratio_usr_far``: median tracking error of us-reduced / that of fa-regular (claims
  1a, 1b: about 1 when us-reduced tracks as well as fa-regular); percentile bootstrap
  over flights within each group;
- ``cot_ratio_fa``: median cost of transport of fa-reduced / that of fa-regular (claims
  1c, 3a, 3b: above 1 when reducing the abdomen makes the fully actuated moth costlier);
  the same bootstrap;
- ``spin_share``: the share of ua- and us-regular flights whose abdomen makes a full turn
  (claim 2: at least one half); Wilson score interval;
- ``eta2_te``: Kruskal–Wallis η² of the tracking error across the eight groups (the
  paper: 0.941); the same bootstrap, resampling flights within each group.

The bootstrap draws 2000 resamples from a fixed seed, so the report recomputes to the same
numbers. Statistics are taken over complete flights, as the claims are.

``flights.csv`` of a walk holds every point's flights with a ``point`` column; with it and
``walk.json`` the report recomputes without the flight files (a committed walk).

A walk still flying can be reported: a point is analysed once all its flights are there
(:func:`flown`); the others are listed with their count and left out of the verdicts, the
statistics, the figure and the turns (the path's turns stop at its first point not yet
flown). ``report.json`` then names them under ``pending``.
"""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np

from moth import markdown
from moth.study import claims as paper_claims
from moth.study.records import portable_command
from moth.study.walk_tables import flight_counts, point_designs, point_tables

__all__ = ["STATISTICS", "WALK_FILES", "flown", "is_walk", "point_statistics", "turns",
           "walk_tables", "write_walk_report"]

#: The statistics along the walk: key → (label, short label, what the claims expect, log scale).
STATISTICS = {
    "te_ratio_usr_far": ("tracking error, us-reduced / fa-regular (median ratio)",
                         "tracking error ratio\nus-reduced / fa-regular", "1a, 1b: ≈ 1", True),
    "cot_ratio_fa": ("cost of transport, fa-reduced / fa-regular (median ratio)",
                     "cost of transport ratio\nfa-reduced / fa-regular", "3b: > 1", True),
    "spin_share": ("share of ua/us-regular flights whose abdomen turns fully",
                   "share of ua/us-regular\nflights that spin", "2: ≥ 0.5", False),
    "eta2_te": ("Kruskal–Wallis η², tracking error", "Kruskal–Wallis η²\ntracking error",
                "paper: 0.941", False),
}
#: Every file :func:`write_walk_report` writes; ``report.md`` last.
WALK_FILES = ("flights.csv", "walk.png", "report.json", "report.md")
_TE, _COT = "tracking_error_mean", "cost_of_transport_mean"
_BOOT, _SEED = 2000, 20261219


def is_walk(folder) -> bool:
    """Whether ``folder`` is a walk (holds ``walk.json``)."""
    return (pathlib.Path(folder) / "walk.json").is_file()


def walk_tables(folder) -> tuple:
    """``(record, plan, {label: flight table}, read_table)`` of a walk folder: its
    ``walk.json`` (:func:`moth.study.walk.read_walk`), the plan it records
    (:func:`moth.study.walk.record_plan`) and every point's flights
    (:func:`moth.study.walk_tables.point_tables`, which says where each is read from)."""
    from moth.study.walk import read_walk, record_plan

    record = read_walk(folder)
    plan = record_plan(record)
    tables, read_table = point_tables(folder, plan, point_designs(record, plan))
    return record, plan, tables, read_table


def flown(record, plan, tables) -> dict:
    """Per point label: ``(flights there, flights of its design)``; a point is flown, and
    analysed, when the two are equal."""
    return flight_counts(point_designs(record, plan), tables)


def _complete(df):
    return df[df["complete"].astype(bool)]


def _values(df, group, column) -> np.ndarray:
    v = df.loc[df["cell"].astype(str) == group, column].to_numpy(float)
    return v[np.isfinite(v)]


def _ratio_ci(x, y, rng) -> tuple:
    """Median(x) / median(y) with a percentile-bootstrap 95 % interval (resampling each)."""
    if x.size == 0 or y.size == 0 or np.median(y) == 0:
        return (math.nan, math.nan, math.nan)
    est = float(np.median(x) / np.median(y))
    bx = np.median(x[rng.integers(0, x.size, (_BOOT, x.size))], axis=1)
    by = np.median(y[rng.integers(0, y.size, (_BOOT, y.size))], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = bx / by
    r = r[np.isfinite(r)]
    lo, hi = np.percentile(r, [2.5, 97.5]) if r.size else (math.nan, math.nan)
    return (est, float(lo), float(hi))


def _wilson(k: int, n: int) -> tuple:
    """k/n with its Wilson score 95 % interval."""
    if n == 0:
        return (math.nan, math.nan, math.nan)
    z, p = 1.959963984540054, k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (p, max(0.0, mid - half), min(1.0, mid + half))


def _eta2(samples) -> float:
    from scipy import stats as sstats

    samples = [s for s in samples if s.size]
    n, k = sum(s.size for s in samples), len(samples)
    if k < 2 or n <= k:
        return math.nan
    h = sstats.kruskal(*samples).statistic
    return float((h - k + 1) / (n - k))


def _eta2_ci(df, rng) -> tuple:
    from moth.model import GROUPS

    groups = [_values(df, g, _TE) for g in GROUPS]
    est = _eta2(groups)
    if not np.isfinite(est):
        return (est, math.nan, math.nan)
    boot = [_eta2([g[rng.integers(0, g.size, g.size)] for g in groups]) for _ in range(_BOOT // 4)]
    lo, hi = np.nanpercentile(boot, [2.5, 97.5])
    return (est, float(lo), float(hi))


def point_statistics(df) -> dict:
    """The four statistics of :data:`STATISTICS` of one point's flight table, each
    ``(estimate, low, high)`` (95 %; NaN where a group has no complete flight)."""
    ok = _complete(df)
    rng = np.random.default_rng(_SEED)
    spun = ok[ok["cell"].astype(str).isin(["ua-regular", "us-regular"])]
    return {
        "te_ratio_usr_far": _ratio_ci(_values(ok, "us-reduced", _TE), _values(ok, "fa-regular", _TE),
                                      rng),
        "cot_ratio_fa": _ratio_ci(_values(ok, "fa-reduced", _COT), _values(ok, "fa-regular", _COT),
                                  rng),
        "spin_share": _wilson(int(spun["abdomen_full_turn"].astype(bool).sum()), len(spun)),
        "eta2_te": _eta2_ci(ok, rng),
    }


def _short(row) -> str:
    return row["claim"].split(")")[0].lstrip("(") if row["claim"].startswith("(") else (
        "KW " + ("TE" if "tracking" in row["claim"] else "CoT"))


def _analyse(plan, tables, record, alpha, count) -> dict:
    """The claims and statistics of every flown point (``count``: :func:`flown`)."""
    duration = float(record["scale"]["duration"])
    out = {}
    for p in plan.points:
        if count[p.label][0] != count[p.label][1]:
            continue
        df = tables[p.label]
        an = paper_claims.paper_analysis(df, alpha)
        rows = paper_claims.claims(an, alpha, duration)
        out[p.label] = {"claims": [{"key": _short(r), "claim": r["claim"], "verdict": r["verdict"],
                                    "found": r["found"]} for r in rows],
                        "statistics": point_statistics(df),
                        "flights": len(df), "complete": int(df["complete"].astype(bool).sum())}
    return out


def _fmt(v) -> str:
    return paper_claims.fmt(v)


def _ci(t) -> str:
    est, lo, hi = t
    return "n/a" if not np.isfinite(est) else f"{_fmt(est)} [{_fmt(lo)}, {_fmt(hi)}]"


def _figure(plan, res, path) -> pathlib.Path:
    """Draw :func:`_draw` and save it as ``path``."""
    from moth.figstyle import save_figure

    return save_figure(_draw(plan, res), path, dpi=100)


def _draw(plan, res):
    """Each statistic (rows) at each step alone and along the cumulative path (columns)."""
    from matplotlib.figure import Figure

    from moth.figstyle import plain_ticks

    columns = ((["start", *plan.alone], f"each step alone from {plan.a.name}",
                {"start": plan.a.name, **{lab: f"{s.name} alone" for lab, s in
                                          zip(plan.alone, plan.steps)}}),
               (list(plan.path), f"cumulative path {plan.a.name} → {plan.b.name}",
                {"start": plan.a.name, **{lab: f"+ {plan.steps[i - 1].name}"
                                          for i, lab in enumerate(plan.path) if i > 0},
                 "end": f"+ {plan.steps[-1].name} (= {plan.b.name})"}))
    refs = {"te_ratio_usr_far": (1.0, "ratio 1"), "cot_ratio_fa": (1.0, "ratio 1"),
            "spin_share": (0.5, "one half"), "eta2_te": (0.941, "the paper's 0.941")}
    fig = Figure(figsize=(12, 2.9 * len(STATISTICS)), layout="constrained")
    axes = fig.subplots(len(STATISTICS), 2, sharey="row", squeeze=False)
    for r, (key, (_, label, expect, log)) in enumerate(STATISTICS.items()):
        for c, (pts, title, names) in enumerate(columns):
            ax = axes[r, c]
            st = np.array([res[p]["statistics"][key] if p in res else (math.nan,) * 3
                           for p in pts], float).reshape(-1, 3)
            est, lo, hi = st.T
            x = np.arange(len(pts))
            ok = np.isfinite(est)
            if not ok.any():
                why = ("not yet flown" if not any(p in res for p in pts)
                       else "no value: too few flights")
                ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center",
                        fontsize=8, wrap=True)
            ax.errorbar(x[ok], est[ok], yerr=[est[ok] - lo[ok], hi[ok] - est[ok]], fmt="o",
                        color="C0", capsize=3, label="estimate, 95 % CI")
            if c == 1:  # the path's line breaks at a point not flown, never bridges it
                ax.plot(x, est, color="C0", lw=0.8, alpha=0.5)
            ref, ref_label = refs[key]
            ax.axhline(ref, color="0.4", lw=0.8, ls="--", label=ref_label)
            if log and ok.any() and (lo[ok] > 0).all():
                ax.set_yscale("log")
            if key == "spin_share":
                ax.set_ylim(-0.05, 1.05)
            ax.set_xticks(x)
            ax.set_xticklabels([names[p] + ("" if p in res else "\n(not yet flown)") for p in pts],
                               rotation=30, ha="right", fontsize=8)
            ax.set_xlim(-0.5, len(pts) - 0.5)
            plain_ticks(ax)
            if c == 0:
                ax.set_ylabel(f"{label}\n({expect})", fontsize=8)
            else:
                ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
            if r == 0:
                ax.set_title(title, fontsize=10)
    fig.suptitle(f"Walk {plan.a.name} → {plan.b.name}: what each claim turns on, per step "
                 "(all dimensionless)", fontsize=11)
    return fig


def turns(plan, res) -> dict:
    """Per claim: its verdict at A and at B, the steps that change it alone
    (``"step: verdict"``) and the steps of the path at which it changes."""
    def verdicts(label):
        return {c["key"]: c["verdict"] for c in res[label]["claims"]}

    if "start" not in res:
        return {}
    start = verdicts("start")
    # the path as far as it is flown
    path = list(plan.path[:next((k for k, lab in enumerate(plan.path) if lab not in res),
                                len(plan.path))])
    out = {}
    for key in start:
        alone = [f"{s.name}: {verdicts(lab)[key]}" for lab, s in zip(plan.alone, plan.steps)
                 if lab in res and verdicts(lab)[key] != start[key]]
        changes = [f"{plan.steps[k - 1].name}: {verdicts(path[k - 1])[key]} → "
                   f"{verdicts(path[k])[key]}" for k in range(1, len(path))
                   if verdicts(path[k])[key] != verdicts(path[k - 1])[key]]
        out[key] = {"a": start[key], "b": verdicts("end")[key] if "end" in res else None,
                    "alone": alone, "path": changes}
    return out


def _markdown(record, plan, res, count) -> str:
    sc = record["scale"]
    pending = [p.label for p in plan.points if p.label not in res]
    lines = [f"# Walk from {markdown.code(plan.a.name)} to {markdown.code(plan.b.name)}"
             + (" (in progress)" if pending else ""), "",
             (f"The paper's eight groups flown at every point of the walk from {markdown.code(plan.a.name)} to "
             f"{markdown.code(plan.b.name)} (`moth walk`, docs/decisions.md §D19): {sc['runs']} runs per group "
             f"× {sc['duration']} s × {sc['samples']} samples, study seed {sc['seed']}; every "
             "point with the same seeds, so its endpoints are the studies of the two "
             "configurations flown directly, flight for flight."), ""]
    if pending:
        there = sum(n for n, _ in count.values())
        total = sum(m for _, m in count.values())
        lines += [(f"**In progress:** {len(plan.points) - len(pending)} of {len(plan.points)} "
                   f"points flown, {there} of {total} flights. A point is analysed once all its "
                   "flights are there; the others (" + ", ".join(markdown.code(x) for x in pending)
                   + ") are listed, not analysed, and the path's turns stop at its first point "
                   "not yet flown. The walk's command resumes it; report it again then."), ""]
    lines += ["## Steps", "", "| step | name | fields (A → B) |", "| --- | --- | --- |"]
    lines += [f"| {i} | {s.name} | {markdown.text(s.describe())} |"
              for i, s in enumerate(plan.steps, 1)]
    lines += ["", "## Points", "", "| point | kind | steps set as in B | flights (complete) |",
              "| --- | --- | --- | --- |"]
    for p in plan.points:
        n, m = count[p.label]
        there = (f"{res[p.label]['flights']} ({res[p.label]['complete']})" if p.label in res
                 else f"{n} of {m}: not yet flown")
        lines.append(f"| `{p.label}` | {p.kind} | {', '.join(p.steps) or '—'} | {there} |")
    if not res:
        return "\n".join(lines + [""])
    keys = [c["key"] for c in next(iter(res.values()))["claims"]]
    for title, pts in (("each step alone", ["start", *plan.alone]),
                       ("the cumulative path", list(plan.path))):
        lines += ["", f"## Verdicts: {title}", "",
                  "| point | " + " | ".join(keys) + " |", "| --- |" + " --- |" * len(keys)]
        for p in pts:
            if p not in res:
                lines.append(f"| `{p}` (not yet flown) |" + " — |" * len(keys))
                continue
            v = {c["key"]: c["verdict"] for c in res[p]["claims"]}
            lines.append(f"| `{p}` | " + " | ".join(v[k] for k in keys) + " |")
    lines += ["", "## The statistics along the walk (95 % confidence intervals)", "",
              "| point | " + " | ".join(v[0] for v in STATISTICS.values()) + " |",
              "| --- |" + " --- |" * len(STATISTICS)]
    for p in ["start", *plan.alone, *[x for x in plan.path if x not in plan.alone
                                      and x != "start"]]:
        if p not in res:
            lines.append(f"| `{p}` (not yet flown) |" + " — |" * len(STATISTICS))
            continue
        lines.append(f"| `{p}` | " + " | ".join(_ci(res[p]["statistics"][k]) for k in STATISTICS)
                     + " |")
    lines += ["", "![The claims' statistics along the walk](walk.png)", "",
              "## Where each claim turns", "",
              (f"A step turns a claim alone when the claim's verdict with that step alone differs "
              f"from its verdict at {markdown.code(plan.a.name)}; on the path when the verdict changes at "
              "that step of the cumulative path. Steps can interact: the two lists need not "
              "agree.")
              + (" Only flown points count: a step whose point is not yet flown turns nothing "
                 "here." if pending else ""), ""]
    rows = turns(plan, res)
    if not rows:
        lines += [f"Not yet known: `start` ({markdown.code(plan.a.name)}) is not flown yet.", ""]
    else:
        lines += [("| claim | verdict at A → at B | turned by a step alone | turned "
                   "on the path |"), "| --- | --- | --- | --- |"]
    for key, row in rows.items():
        lines.append(f"| {key} | {row['a']} → {row['b'] or 'not yet flown'} | "
                     f"{'; '.join(row['alone']) or 'none'} | {'; '.join(row['path']) or 'none'} |")
    lines += ["",
              "## What each point found", ""]
    for p in plan.points:
        lines += [f"### `{p.label}`", ""]
        if p.label not in res:
            n, m = count[p.label]
            lines += [f"Not yet flown: {n} of {m} flights.", ""]
            continue
        lines += [f"- {c['claim']}: **{c['verdict']}** — {markdown.text(c['found'])}"
                  for c in res[p.label]["claims"]]
        lines.append("")
    lines += ["## Definitions", "",
              ("Claims and verdict rules as in every study's report (moth.study.claims); "
              "statistics as moth.study.walk_report: median ratios with a percentile bootstrap "
              f"({_BOOT} resamples, seed {_SEED}), the spin share with a Wilson interval, η² "
              f"with a bootstrap of {_BOOT // 4} resamples; complete flights only."), ""]
    return "\n".join(lines)


def _json(plan, res, count, alpha) -> dict:
    out = {"alpha": alpha, "points": res, "turns": turns(plan, res)}
    pending = {p.label: {"flights": count[p.label][0], "expected": count[p.label][1]}
               for p in plan.points if p.label not in res}
    if pending:  # a walk in progress (a finished walk's file has no such key)
        out["pending"] = pending
    return out


def write_walk_report(folder, alpha: float = 0.05, out=None, replace: bool = False) -> pathlib.Path:
    """Write a walk's ``report.md``, ``walk.png``, ``report.json`` and ``flights.csv``.

    A walk in progress gets the report of its flown points (module docstring); the points
    not yet flown are listed with their counts, and ``report.json`` names them under
    ``pending``.

    Parameters
    ----------
    folder : path
        A walk folder (``walk.json``; each point's flight files, or the walk's flights.csv).
    alpha : float
    out : path, optional
        Where to write (default ``folder``); elsewhere, ``walk.json`` is copied beside the
        report, so the output is a walk that recomputes from its ``flights.csv``.
    replace : bool
        Replace an input: the walk's ``flights.csv`` when the report was read from it (a
        committed walk reported in place), or a ``walk.json`` at ``out``
        (:func:`moth.io.refuse_replacing`).
    """
    import pandas as pd

    from moth.io import atomic_write, output_folder

    folder = pathlib.Path(folder)
    record, plan, tables, from_table = walk_tables(folder)
    count = flown(record, plan, tables)
    res = _analyse(plan, tables, record, alpha, count)
    target = pathlib.Path(out) if out is not None else folder
    elsewhere = target.resolve() != folder.resolve()
    inputs = [folder / "walk.json"] + ([folder / "flights.csv"] if from_table else [])
    if not res and not any(n for n, _ in count.values()):
        raise FileNotFoundError(f"{folder}: no point of this walk has a flight yet; "
                                "`moth walk` with its command flies them")
    combined = pd.concat([t.assign(point=label) for label, t in tables.items() if len(t)],
                         ignore_index=True)
    combined["cell"] = combined["cell"].astype(str)
    names = WALK_FILES + (("walk.json",) if elsewhere else ())
    with output_folder(target, "walk report", names, last="report.md", inputs=inputs,
                       replace=replace, option="--replace") as stage:
        if elsewhere:  # its command with no path of the machine (walks before it was so)
            raw = json.loads((folder / "walk.json").read_text(encoding="utf-8"))
            if isinstance(raw.get("command"), str):
                raw["command"] = portable_command(raw["command"], folder, cwd=folder)
            atomic_write(stage / "walk.json", json.dumps(raw, indent=2, sort_keys=True) + "\n")
        atomic_write(stage / "flights.csv", lambda tmp: combined.to_csv(tmp, index=False))
        _figure(plan, res, stage / "walk.png")
        atomic_write(stage / "report.json", lambda tmp: pathlib.Path(tmp).write_text(
            json.dumps(_json(plan, res, count, alpha), indent=2, sort_keys=True, default=float)
            + "\n", encoding="utf-8"))
        atomic_write(stage / "report.md", lambda tmp: pathlib.Path(tmp).write_text(
            _markdown(record, plan, res, count), encoding="utf-8"))
    return target / "report.md"
