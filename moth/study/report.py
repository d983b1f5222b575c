"""The study report: statistics, figures and the paper's computational claims.

:func:`write_report` reads a study folder written by :mod:`moth.study.sweep` and writes
``report.md``, ``flights.csv``, ``report.json`` and PNG figures into it.

Verdicts
--------
Every claim is turned into pairwise statements, each checked at α (Dunn with
Bonferroni across the groups, or Mann–Whitney with Bonferroni across the four
treatments):

- "a is higher than b": *found* if P < α and median a > median b;
  *contradicted* if P < α and median a < median b; otherwise *not shown*.
- "a and b do not differ": *found* if P ≥ α, *contradicted* if P < α.

A claim **agrees** if every statement is found, **disagrees** if any statement is
contradicted, and is **inconclusive** otherwise (too few flights to show it, or a
group missing). The rule is fixed in advance; nothing is tuned to the data.

Failed flights (``complete = False``: every sample of a re-plan diverged) are
listed but left out of the statistics: their metrics cover a shorter flight.
"""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np

from moth.io import json_safe
from moth.model import ABDOMENS, GROUPS, TREATMENTS
from moth.study import stats

__all__ = ["PAPER", "analyse", "claims", "pairs_verdict", "write_report"]

TE, COT = "tracking_error_mean", "cost_of_transport_mean"
_RES_TE = "Results, “Simulated flight: non-dimensional tracking error”"
_RES_COT = "Results, “Simulated flight: cost of transport”"
_DISC = "Discussion, “Fully actuated and underactuated controls”"

#: The paper's Kruskal–Wallis results (Results).
PAPER = {
    TE: {"H": 294.14, "df": 7, "p": "2.2e-16 (R's floor: < 2.2e-16)", "eta2": 0.941},
    COT: {"H": 295.27, "df": 7, "p": "2.2e-16 (R's floor: < 2.2e-16)", "eta2": 0.935},
}


def _fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, (int, np.integer)):
        return str(v)
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}"


def pairs_verdict(pval, median, higher=(), same=(), alpha=0.05) -> dict:
    """Verdict of a claim made of pairwise statements (module docstring).

    Parameters
    ----------
    pval : callable (a, b) → P (NaN if untestable)
    median : dict group → median
    higher : pairs (a, b) claimed "a significantly higher than b"
    same : pairs (a, b) claimed "not significantly different"
    """
    found = contra = missing = 0
    details = []
    for kind, pairs in (("higher", higher), ("same", same)):
        for a, b in pairs:
            if a not in median or b not in median:
                missing += 1
                details.append(f"{a} vs {b}: no data")
                continue
            p = pval(a, b)
            sig = bool(np.isfinite(p) and p < alpha)
            if kind == "higher":
                ok = sig and median[a] > median[b]
                bad = sig and median[a] < median[b]
            else:
                ok, bad = not sig, sig
            found += ok
            contra += bad
            if bad:
                details.append(f"{a} vs {b}: P = {_fmt(p)} contradicts")
    n = len(higher) + len(same)
    verdict = "disagree" if contra else ("agree" if found == n and not missing else "inconclusive")
    return {"verdict": verdict, "found": found, "contradicted": contra, "missing": missing,
            "statements": n, "details": details}


def _medians(df, value):
    med = {}
    for g in GROUPS:
        x = np.asarray(df.loc[df["group"] == g, value], float)
        x = x[np.isfinite(x)]
        if x.size:
            med[g] = float(np.median(x))
    return med


def analyse(df, alpha: float = 0.05) -> dict:
    """Every statistic of the report for a flight table (complete flights only)."""
    ok = df[df["complete"]] if len(df) else df
    groups = [g for g in GROUPS if (ok["group"] == g).any()] if len(ok) else []
    out = {"alpha": alpha, "groups": groups, "metrics": {}}
    for value in stats.METRICS:
        kw = stats.kruskal(ok, value, groups)
        p = stats.dunn(ok, value, groups) if groups else None
        med = _medians(ok, value)
        order = sorted(med, key=med.get)
        let = stats.letters(p.loc[order, order], alpha, order) if len(order) else {}
        out["metrics"][value] = {"kruskal": kw, "dunn": p, "letters": let, "medians": med,
                                 "best": stats.best_set(ok, value, p, alpha, groups)
                                 if groups else {"best": None, "set": [], "medians": {}}}
    mw = {}
    for value in (TE, COT):
        for t in TREATMENTS:
            a, b = f"{t}-regular", f"{t}-reduced"
            r = stats.mannwhitney(ok.loc[ok["group"] == a, value], ok.loc[ok["group"] == b, value])
            r["p_bonferroni"] = min(1.0, r["p"] * len(TREATMENTS)) if np.isfinite(r["p"]) else math.nan
            mw[(value, t)] = r
    out["mannwhitney"] = mw
    sp = {}
    for g in GROUPS:
        d = ok[ok["group"] == g]
        if len(d):
            sp[g] = {"n": len(d), "full_turn": int(d["abdomen_full_turn"].sum()),
                     "turns_median": float(np.median(d["abdomen_turns"])),
                     "rate_median": float(np.median(d["abdomen_rate_rad_s"]))}
    out["spin"] = sp
    return out


def _spin_claim(sp, duration):
    from scipy import stats

    from moth.study.sweep import PAPER_SCALE

    under = [g for g in ("ua-regular", "us-regular")]
    frac = {g: sp[g]["full_turn"] / sp[g]["n"] for g in sp}
    if any(g not in frac for g in under):
        verdict = "inconclusive"
    elif all(frac[g] >= 0.5 for g in under):
        verdict = "agree"
    elif all(frac[g] < 0.5 for g in under) and duration is not None \
            and duration >= PAPER_SCALE["duration"]:
        verdict = "disagree"
    else:
        verdict = "inconclusive"
    fa = [g for g in ("fa-regular", "fs-regular") if g in sp]
    fisher = None
    if fa and all(g in sp for g in under):
        u_yes = sum(sp[g]["full_turn"] for g in under)
        u_n = sum(sp[g]["n"] for g in under)
        f_yes = sum(sp[g]["full_turn"] for g in fa)
        f_n = sum(sp[g]["n"] for g in fa)
        fisher = float(stats.fisher_exact([[u_yes, u_n - u_yes], [f_yes, f_n - f_yes]])[1])
    found = "; ".join(f"{g}: {sp[g]['full_turn']}/{sp[g]['n']} flights make a full turn "
                      f"(median {_fmt(sp[g]['turns_median'])} turns)" for g in under if g in sp)
    if fisher is not None:
        found += (f"; fa/fs-regular: {sum(sp[g]['full_turn'] for g in fa)}/"
                  f"{sum(sp[g]['n'] for g in fa)}; Fisher exact ua+us vs fa+fs (regular) "
                  f"P = {_fmt(fisher)}")
    return {"verdict": verdict, "found": found or "no underactuated regular flights",
            "rule": "agree if ≥ half the flights of both ua-regular and us-regular make a full turn "
                    "(max |φ − φ₀| ≥ 2π); disagree if fewer than half in both in flights of the paper's "
                    "10 s (shorter flights may end before a turn); else inconclusive"}


def claims(an: dict, alpha: float = 0.05, duration: float | None = None) -> list:
    """The paper's computational claims with what the study found and a verdict each."""
    out = []
    te, cot = an["metrics"][TE], an["metrics"][COT]

    def dunn_p(m):
        return lambda a, b: float(m["dunn"].loc[a, b])

    for key, m, sec in ((TE, te, _RES_TE), (COT, cot, _RES_COT)):
        kw, pp = m["kruskal"], PAPER[key]
        v = "agree" if np.isfinite(kw["p"]) and kw["p"] < alpha else "inconclusive"
        out.append({"claim": f"Kruskal–Wallis across the groups ({stats.METRICS[key].split(' (')[0]})",
                    "section": sec,
                    "quote": f"χ² = {pp['H']}, df = {pp['df']}, P = 2.2e-16, η² = {pp['eta2']}",
                    "found": f"χ² = {_fmt(kw['H'])}, df = {kw['df']}, P = {_fmt(kw['p'])}, "
                             f"η² = {_fmt(kw['eta2'])} (n = {kw['n']}, k = {kw['k']})",
                    "verdict": v, "rule": "agree if P < α (at least one group differs)"})

    def lowest(m, best, sec, quote, what):
        others = [g for g in GROUPS if g not in best]
        higher = [(o, b) for o in others for b in best]
        same = [(a, b) for i, a in enumerate(best) for b in best[i + 1:]]
        r = pairs_verdict(dunn_p(m), m["medians"], higher, same, alpha) if m["medians"] else \
            {"verdict": "inconclusive", "found": 0, "statements": 0, "contradicted": 0, "details": []}
        found = (f"lowest median: {m['best']['best']}; not significantly different from it: "
                 f"{', '.join(m['best']['set']) or 'n/a'}; {r['found']} of {r['statements']} "
                 f"pairwise statements shown, {r['contradicted']} contradicted")
        if r["details"]:
            found += " (" + "; ".join(r["details"][:4]) + ("; …" if len(r["details"]) > 4 else "") + ")"
        return {"claim": what, "section": sec, "quote": quote, "found": found,
                "verdict": r["verdict"], "rule": "Dunn–Bonferroni pairs (module docstring)"}

    out.append(lowest(te, ["fa-regular", "fs-regular", "us-reduced"], _RES_TE + " and Fig. 3 caption",
                      "the treatments which had the lowest non-dimensionalized tracking error were "
                      "the two fully actuated treatments for the regular-sized abdomen, and one "
                      "underactuated treatment for the reduced mass abdomen",
                      "(1a) lowest tracking error: fa-regular, fs-regular and us-reduced; all other "
                      "groups significantly higher"))
    r = pairs_verdict(dunn_p(te), te["medians"], (),
                      [("us-reduced", "fa-regular"), ("us-reduced", "fs-regular")], alpha)
    p1 = [(b, te["dunn"].loc["us-reduced", b]) for b in ("fa-regular", "fs-regular")
          if "us-reduced" in te["medians"] and b in te["medians"]]
    out.append({"claim": "(1b) us-reduced not significantly higher in tracking error than "
                         "fa-regular and fs-regular",
                "section": "Fig. 3 caption",
                "quote": "all model modifications except both fully actuated regular-sized abdomen "
                         "treatments […], and the reduced mass \"us\" treatment had significantly "
                         "higher non-dimensionalized tracking error",
                "found": (", ".join(f"vs {b}: P = {_fmt(p)}" for b, p in p1)
                          + " (absence of a difference: weak evidence with few flights)")
                if p1 else "no data",
                "verdict": r["verdict"], "rule": "agree if P ≥ α for both pairs"})
    out.append(lowest(cot, ["fa-regular", "fs-regular"], _RES_COT,
                      "Cost of transport was lowest for the regular-sized abdomen fully-actuated "
                      "simulations […] and were significantly different from the other "
                      "statistical groupings",
                      "(1c) lowest cost of transport: fa-regular and fs-regular; all other groups "
                      "significantly higher"))
    s = _spin_claim(an["spin"], duration)
    out.append({"claim": "(2) the abdomen spins in both underactuated regular-abdomen groups",
                "section": _DISC,
                "quote": "the abdominal motions spin indefinitely for both underactuated "
                         "configurations (\"ua\" and \"us\")", **s})
    higher = [(f"{t}-reduced", b) for t in TREATMENTS for b in ("fa-regular", "fs-regular")]
    r = pairs_verdict(dunn_p(cot), cot["medians"], higher, (), alpha)
    out.append({"claim": "(3a) every reduced-abdomen group has a higher cost of transport than "
                         "fa-regular and fs-regular",
                "section": _RES_COT,
                "quote": "the cost of transport is higher for all reduced abdomen size treatments "
                         "than the fully actuated, regular-sized abdomen treatments",
                "found": f"{r['found']} of {r['statements']} pairs significantly higher, "
                         f"{r['contradicted']} significantly lower",
                "verdict": r["verdict"], "rule": "Dunn–Bonferroni pairs (module docstring)"})
    mw = an["mannwhitney"]
    med = {}
    for t in ("fa", "fs"):
        res = mw[(COT, t)]
        if res["n_x"] and res["n_y"]:
            med[f"{t}-regular"], med[f"{t}-reduced"] = res["median_x"], res["median_y"]

    def mw_p(a, b):
        return mw[(COT, a.split("-")[0])]["p_bonferroni"]

    r = pairs_verdict(mw_p, med, [("fa-reduced", "fa-regular"), ("fs-reduced", "fs-regular")], (),
                      alpha)
    out.append({"claim": "(3b) reducing the abdomen raises the cost of transport of the fully "
                         "actuated treatments (Mann–Whitney, regular vs reduced)",
                "section": _DISC,
                "quote": "if the abdominal mass is drastically smaller, as in our reduced mass "
                         "abdomen models, the cost of transport is actually greater for the fully "
                         "actuated system",
                "found": "; ".join(f"{t}: median {_fmt(mw[(COT, t)]['median_x'])} → "
                                   f"{_fmt(mw[(COT, t)]['median_y'])}, P(Bonf.) = "
                                   f"{_fmt(mw[(COT, t)]['p_bonferroni'])}" for t in ("fa", "fs")),
                "verdict": r["verdict"], "rule": "Mann–Whitney, Bonferroni × 4 treatments"})
    return out


def _scale(manifest: dict, df) -> dict:
    opt = manifest.get("options", {})
    runs = opt.get("runs")
    got = df.groupby("group", observed=False).size().to_dict() if len(df) else {}
    from moth.study.sweep import PAPER_SCALE

    below = [f"{k} {opt.get(k)} < {v}" for k, v in PAPER_SCALE.items()
             if opt.get(k) is not None and opt.get(k) < v]
    return {"runs": runs, "duration": opt.get("duration"), "samples": opt.get("samples"),
            "screen_steps": opt.get("screen_steps"), "seed": opt.get("seed"),
            "flights_per_group": {g: int(got.get(g, 0)) for g in GROUPS}, "below": below}


def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _representatives(df, study_dir):
    """Per group, the complete flight with the median mean tracking error (lower median)."""
    from moth.flight import load_flight

    reps = {}
    for g in GROUPS:
        d = df[(df["group"] == g) & df["complete"] & np.isfinite(df[TE].astype(float))]
        if len(d):
            d = d.sort_values(TE)
            row = d.iloc[(len(d) - 1) // 2]
            reps[g] = (load_flight(pathlib.Path(study_dir) / row["path"]), int(row["run"]))
    return reps


def write_report(study_dir, alpha: float = 0.05) -> pathlib.Path:
    """Write ``report.md`` (with figures, ``flights.csv`` and ``report.json``) into ``study_dir``.

    Raises
    ------
    FileNotFoundError
        Not a study folder.
    ValueError
        A bad α, or a corrupt result file (named; rerun ``moth sweep`` to fly it again).
    """
    from moth.io import atomic_write
    from moth.study import figures
    from moth.study.sweep import read_manifest

    if not (isinstance(alpha, (int, float)) and 0 < alpha < 1):
        raise ValueError(f"alpha: expected a number in (0, 1), got {alpha!r}")
    d = pathlib.Path(study_dir)
    manifest = read_manifest(d)
    df = stats.flight_table(d)
    if df.empty:
        raise ValueError(f"{d}: no result files under {d / 'flights'} yet")
    atomic_write(d / "flights.csv", lambda tmp: df.to_csv(tmp, index=False))
    an = analyse(df, alpha)
    sc = _scale(manifest, df)
    cl = claims(an, alpha, sc["duration"])
    te, cot = an["metrics"][TE], an["metrics"][COT]
    figs = {"fig3": figures.fig3(df[df["complete"]], te["letters"], cot["letters"],
                                         d / "fig3.png")}
    reps = _representatives(df, d)
    for ab, name in zip(ABDOMENS, ("figA2_regular.png", "figA3_reduced.png")):
        fl = {g.split("-")[0]: f for g, (f, _) in reps.items() if g.endswith(ab)}
        figs[ab] = figures.timeseries(fl, ab, d / name)

    md = [f"# Simulation study report: {d.name}", ""]
    md += [("Generated by `moth report` from the result files of `moth sweep` "
           f"(`{manifest.get('command', '')}`)."), ""]
    md += ["## Settings", "",
           _table(["runs per group", "duration [s]", "samples", "screen steps", "study seed",
                   "moth", "generated hash"],
                  [[sc["runs"], sc["duration"], sc["samples"], sc["screen_steps"], sc["seed"],
                    manifest.get("versions", {}).get("moth"),
                    str(manifest.get("generated_hash", ""))[:12]]]), ""]
    if sc["below"]:
        md += [(f"> **Warning: below the paper's scale** ({'; '.join(sc['below'])}; paper: 40 runs "
               "× 10 s × 2500 samples). Verdicts reflect these settings only; with few or short "
               "flights many statements cannot be shown and come out *inconclusive*."), ""]
    missing = {g: n for g, n in sc["flights_per_group"].items() if sc["runs"] and n < sc["runs"]}
    if missing:
        md += ["Flights present below the planned runs: " + ", ".join(
            f"{g} {n}/{sc['runs']}" for g, n in missing.items()) + " (study incomplete; resume "
               "with the same `moth sweep` command).", ""]
    nfail = int((~df["complete"]).sum())
    if nfail:
        md += [f"{nfail} failed flight(s) (every sample of a re-plan diverged) are left out of the "
               "statistics: " + ", ".join(f"{r.group} run {r.run}" for r in
                                          df[~df['complete']].itertuples()), ""]

    md += ["## Per group", "",
           ("Per-flight means over the flight's 20 ms intervals; median [IQR] across flights; letters "
           f"from Dunn's test with Bonferroni correction at α = {alpha} (shared letter: not "
           "significantly different)."), ""]
    rows = []
    for g in GROUPS:
        dd = df[(df["group"] == g) & df["complete"]]
        if not len(dd):
            rows.append([g, 0, "", "", "", "", "", ""])
            continue

        def miqr(c, dd=dd):
            x = np.asarray(dd[c], float)
            x = x[np.isfinite(x)]
            if not x.size:
                return "n/a"
            q = np.percentile(x, [25, 50, 75])
            return f"{_fmt(q[1])} [{_fmt(q[0])}, {_fmt(q[2])}]"

        s = an["spin"].get(g, {})
        rows.append([g, len(dd), miqr(TE), te["letters"].get(g, ""), miqr(COT),
                     cot["letters"].get(g, ""), f"{s.get('full_turn', 0)}/{s.get('n', 0)}",
                     _fmt(s.get("rate_median", math.nan))])
    md += [_table(["group", "flights", "tracking error", "letters", "cost of transport", "letters",
                   "abdomen full turn", "abdomen rate [rad/s]"], rows), ""]

    md += ["## Kruskal–Wallis", "", _table(
        ["per-flight metric", "χ² (H)", "df", "P", "η²", "n", "paper"],
        [[stats.METRICS[k], _fmt(m["kruskal"]["H"]), m["kruskal"]["df"], _fmt(m["kruskal"]["p"]),
          _fmt(m["kruskal"]["eta2"]), m["kruskal"]["n"],
          (f"χ² = {PAPER[k]['H']}, η² = {PAPER[k]['eta2']}" if k in PAPER else "")]
         for k, m in an["metrics"].items()]), "",
           ("η² = (H − k + 1)/(n − k). From its χ² and η² the paper's n is about "
           f"{(294.14 - 7) / 0.941 + 8:.0f} (tracking error) and {(295.27 - 7) / 0.935 + 8:.0f} "
           "(cost of transport) flights, consistent with 40 per group minus some regular-abdomen "
           "underactuated flights (Fig. 3 caption)."), ""]

    md += ["## Figures", "", "![Fig. 3](fig3.png)", "",
           ("Fig. 3 (this study): per-flight mean tracking error (a) and cost of transport (b; "
           "a log axis where the values spread over more than a decade), regular abdomen left, "
           "reduced right; letters above each box."), "",
           *[f"![Fig. {n}]({figs[ab].name})\n" for ab, n in zip(ABDOMENS, ("A2", "A3"))
             if figs[ab] is not None],
           "Figs. A2/A3 (this study): per group the flight with the median mean tracking error "
           "(" + ", ".join(f"{g} run {r}" for g, (_, r) in reps.items()) + ").", ""]

    md += ["## The paper's computational claims", "",
           ("Verdict rule: see `moth.study.report` (agree: every pairwise statement shown at α; "
           "disagree: one contradicted; inconclusive: otherwise)."), ""]
    md += [_table(["claim", "paper (section: quote)", "this study", "verdict"],
                  [[c["claim"], f"{c['section']}: “{c['quote']}”", c["found"], f"**{c['verdict']}**"]
                   for c in cl]), ""]

    md += ["## Regular vs reduced abdomen (Mann–Whitney, two-sided)", "", _table(
        ["metric", "treatment", "median regular", "median reduced", "U", "P", "P × 4 (Bonferroni)"],
        [[stats.METRICS[v].split(" (")[0], t, _fmt(r["median_x"]), _fmt(r["median_y"]),
          _fmt(r["U"]), _fmt(r["p"]), _fmt(r["p_bonferroni"])]
         for (v, t), r in an["mannwhitney"].items()]), ""]

    md += ["## Dunn's test, Bonferroni-adjusted P", ""]
    for k in (TE, COT):
        p = te["dunn"] if k == TE else cot["dunn"]
        gs = an["groups"]
        md += [f"**{stats.METRICS[k]}**", "",
               _table([""] + gs, [[a] + [_fmt(p.loc[a, b]) for b in gs] for a in gs]), ""]

    md += ["## Definitions", "",
           ("- Tracking error: eq. 4 per 20 ms interval; cost of transport: eq. 6 per interval "
           "(intervals with |Δr| = 0 are infinite and left out of the per-flight mean and median; "
           "the CoT mean is sensitive to near-zero displacements, hence the medians in "
           "`flights.csv` and the tables above)."),
           ("- Abdomen spin: turns = max |φ(t) − φ(0)| / 2π over the flight; a *full turn* is "
           "turns ≥ 1; the rate is Σ|Δφ| / flight time."),
           "- Files: `flights.csv` (one row per flight), `report.json` (every number here).", ""]
    text = "\n".join(md)
    atomic_write(d / "report.md", lambda tmp: tmp.write_text(text))
    js = {"settings": sc, "claims": cl,
          "metrics": {k: {kk: vv for kk, vv in m.items()} for k, m in an["metrics"].items()},
          "mannwhitney": {f"{v}/{t}": r for (v, t), r in an["mannwhitney"].items()},
          "spin": an["spin"], "figures": {k: str(v) for k, v in figs.items()}}
    atomic_write(d / "report.json",
                 lambda tmp: tmp.write_text(json.dumps(json_safe(js), indent=1, allow_nan=False)))
    return d / "report.md"
