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
from moth.metrics import TRACKING_ERROR_DEFINITIONS
from moth.model import ABDOMENS, GROUPS, TREATMENTS
from moth.study import stats

__all__ = ["PAPER", "TE_COLUMNS", "analyse", "claim_rows", "claims", "pairs_verdict",
           "write_comparison", "write_report"]

TE, COT = "tracking_error_mean", "cost_of_transport_mean"
#: Per-flight tracking-error column by definition (moth.metrics.TRACKING_ERROR_DEFINITIONS, §D14).
TE_COLUMNS = {"horizon-end": TE, "authors-matlab": "tracking_error_authors_mean"}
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
    for value in (v for v in stats.METRICS if v in df.columns):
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

    from moth.study.design import PAPER_SCALE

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


def claims(an: dict, alpha: float = 0.05, duration: float | None = None,
           tracking_error_definition: str = "horizon-end") -> list:
    """The paper's computational claims with what the study found and a verdict each.

    ``tracking_error_definition`` (a key of :data:`TE_COLUMNS`) picks the per-flight tracking
    error of the tracking-error claims; each claim's ``definition`` names it (None for the
    claims about cost of transport or the abdomen).
    """
    if tracking_error_definition not in TE_COLUMNS:
        raise ValueError(f"tracking_error_definition: unknown {tracking_error_definition!r}; "
                         f"expected one of {', '.join(TE_COLUMNS)}")
    out = []
    te_key = TE_COLUMNS[tracking_error_definition]
    te, cot = an["metrics"][te_key], an["metrics"][COT]

    def dunn_p(m):
        return lambda a, b: float(m["dunn"].loc[a, b])

    for key, m, sec in ((te_key, te, _RES_TE), (COT, cot, _RES_COT)):
        kw, pp = m["kruskal"], PAPER[TE if key == te_key else key]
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
    for c in out:
        c["definition"] = tracking_error_definition if "tracking error" in c["claim"] else None
    return out


def claim_rows(an: dict, alpha: float = 0.05, duration: float | None = None,
               tracking_error_definition: str = "horizon-end") -> list:
    """Every claim under the chosen tracking-error definition, then the tracking-error claims
    again under each other definition the analysis has (docs/decisions.md §D14)."""
    rows = claims(an, alpha, duration, tracking_error_definition)
    for name, column in TE_COLUMNS.items():
        if name != tracking_error_definition and column in an["metrics"]:
            rows += [c for c in claims(an, alpha, duration, name) if c["definition"]]
    return rows


def _options(manifest: dict) -> dict:
    """The study's options as the first manifests recorded them, from its design."""
    from moth.study.records import manifest_design

    d = manifest_design(manifest)
    s = d.base.controller
    return {"runs": d.runs, "duration": d.duration, "seed": d.seed, "samples": s.samples,
            "screen_steps": s.screen_steps, "horizon": s.horizon, "execute": s.execute,
            "mid_steps": s.mid_steps, "tol": s.tol, "workers": manifest.get("options", {}).get(
                "workers"), "configuration": d.base.name}


def _scale(manifest: dict, df) -> dict:
    opt = _options(manifest)
    runs = opt.get("runs")
    got = df.groupby("group", observed=False).size().to_dict() if len(df) else {}
    from moth.study.design import PAPER_SCALE

    below = [f"{k} {opt.get(k)} < {v}" for k, v in PAPER_SCALE.items()
             if opt.get(k) is not None and opt.get(k) < v]
    from moth.controller.boxes import control_box
    from moth.study.records import manifest_design

    boxes = {c.config.control_box.describe() for c in manifest_design(manifest).cells}
    if len(boxes) == 1:
        box = control_box(manifest_design(manifest).cells[0].config.control_box)
        name, bounds = box.name, box.describe()
    else:
        name = bounds = "per cell: " + "; ".join(sorted(boxes))
    return {"cost": _cost(manifest, df), "runs": runs, "duration": opt.get("duration"),
            "samples": opt.get("samples"),
            "screen_steps": opt.get("screen_steps"), "seed": opt.get("seed"),
            "horizon": opt.get("horizon"), "execute": opt.get("execute"),
            "mid_steps": opt.get("mid_steps"), "tol": opt.get("tol"), "box": name, "box_bounds": bounds,
            "flights_per_group": {g: int(got.get(g, 0)) for g in GROUPS}, "below": below}


def _cost(manifest: dict, df) -> str:
    """What the study cost: the sweeps' wall time (manifest history) and the flights' own."""
    history = manifest.get("history", [])
    sweep = sum(float(h.get("wall_time_s", 0.0)) for h in history)
    flown = sum(int(h.get("flown", 0)) + len(h.get("rerun", [])) for h in history)
    workers = _options(manifest).get("workers")
    parts = [f"{len(df)} flights"]
    if history:
        parts.append(f"{sweep:.0f} s of sweep wall time for the {flown} flown "
                     f"({len(history)} run(s) of `moth sweep`, {workers} workers of one thread)")
    if len(df) and "wall_time_s" in df:
        w = df["wall_time_s"].astype(float)
        parts.append(f"per flight {w.median():.1f} s median, {w.max():.1f} s max "
                     f"({w.sum() / 3600:.2f} h of flight time in all)")
    return "; ".join(parts)


def _code(text) -> str:
    """``text`` as one inline code span: nothing in it is read as markdown or HTML.

    The fence is one backtick longer than the longest run of backticks inside (so the
    text cannot close it), line breaks and other control characters become spaces, and
    a space pads text that starts or ends with a backtick (CommonMark's rule).

    Examples
    --------
    >>> _code("moth sweep --out a`b <b>")
    '``moth sweep --out a`b <b>``'
    """
    import re

    text = re.sub(r"[\x00-\x1f\x7f]", " ", str(text))
    fence = "`" * (max((len(r) for r in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") or not text.strip() else ""
    return f"{fence}{pad}{text}{pad}{fence}"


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


def _check_alpha(alpha, tracking_error_definition):
    from moth import validate

    validate.number("alpha", alpha, low=0, high=1, low_open=True, high_open=True)
    if tracking_error_definition not in TE_COLUMNS:
        raise ValueError(f"tracking_error_definition: unknown {tracking_error_definition!r}; "
                         f"expected one of {', '.join(TE_COLUMNS)}")


def _load_study(d: pathlib.Path):
    """(manifest, flight table) of a study folder; every file checked to be its flight
    (:func:`moth.study.records.check_flight`)."""
    from moth.study.records import manifest_design, read_manifest

    manifest = read_manifest(d)
    df = stats.flight_table(d, manifest_design(manifest, d / "manifest.json"))
    if df.empty:
        raise ValueError(f"{d}: no result files under {d / 'flights'} yet")
    return manifest, df


def write_report(study_dir, alpha: float = 0.05, out=None,
                 tracking_error_definition: str = "horizon-end") -> pathlib.Path:
    """Write ``report.md`` (with figures, ``flights.csv`` and ``report.json``) for one study.

    Parameters
    ----------
    study_dir : path
        A folder written by ``moth sweep``.
    alpha : float
        Significance level, in (0, 1).
    out : path, optional
        Where to write; default ``study_dir``.
    tracking_error_definition : {"horizon-end", "authors-matlab"}
        The tracking error of Fig. 3 and the per-group table (docs/decisions.md §D14); the
        claims are given under both definitions whatever this is.

    Raises
    ------
    FileNotFoundError
        Not a study folder.
    ValueError
        A bad α or definition, or a corrupt or misplaced result file (named; rerun
        ``moth sweep`` to fly a corrupt one again).
    """
    from moth.io import output_folder

    _check_alpha(alpha, tracking_error_definition)
    manifest, df = _load_study(pathlib.Path(study_dir))
    folder = pathlib.Path(out) if out is not None else pathlib.Path(study_dir)
    with output_folder(folder, "report", REPORT_FILES, last="report.md") as stage:
        _write_report_files(stage, study_dir, manifest, df, alpha, tracking_error_definition)
    return folder / "report.md"


#: Every file :func:`write_report` writes; ``report.md`` last (:func:`moth.io.output_folder`).
REPORT_FILES = ("flights.csv", "fig3.png", "figA2_regular.png", "figA3_reduced.png",
                "report.json", "report.md")


def _write_report_files(d, study_dir, manifest, df, alpha, tracking_error_definition):
    """The files of :func:`write_report`, written into the (staging) folder ``d``."""
    from moth.io import atomic_write
    from moth.study import figures

    te_key = TE_COLUMNS[tracking_error_definition]
    atomic_write(d / "flights.csv", lambda tmp: df.to_csv(tmp, index=False))
    an = analyse(df, alpha)
    sc = _scale(manifest, df)
    sc["tracking_error_definition"] = tracking_error_definition
    cl = claim_rows(an, alpha, sc["duration"], tracking_error_definition)
    te, cot = an["metrics"][te_key], an["metrics"][COT]
    figs = {"fig3": figures.fig3(df[df["complete"]], te["letters"], cot["letters"],
                                 d / "fig3.png", te=te_key)}
    reps = _representatives(df, pathlib.Path(study_dir))
    for ab, name in zip(ABDOMENS, ("figA2_regular.png", "figA3_reduced.png")):
        fl = {g.split("-")[0]: f for g, (f, _) in reps.items() if g.endswith(ab)}
        figs[ab] = figures.timeseries(fl, ab, d / name)

    md = [f"# Simulation study report: {_code(pathlib.Path(study_dir).name)}", ""]
    md += [("Generated by `moth report` from the result files of `moth sweep` "
           f"({_code(manifest.get('command', ''))})."), ""]
    md += ["## Settings", "",
           _table(["control box", "runs per group", "duration [s]", "samples", "screen steps",
                   "study seed", "moth", "generated hash"],
                  [[sc["box"], sc["runs"], sc["duration"], sc["samples"], sc["screen_steps"],
                    sc["seed"], manifest.get("versions", {}).get("moth"),
                    str(manifest.get("generated_hash", ""))[:12]]]), "",
           (f"Control box: {sc['box_bounds']} (docs/decisions.md §D7). Tracking error of the "
            f"tables and Fig. 3: `{tracking_error_definition}` (see Definitions)."), "",
           f"Cost: {sc['cost']}.", ""]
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
        rows.append([g, len(dd), miqr(te_key), te["letters"].get(g, ""), miqr(COT),
                     cot["letters"].get(g, ""), f"{s.get('full_turn', 0)}/{s.get('n', 0)}",
                     _fmt(s.get("rate_median", math.nan))])
    md += [_table(["group", "flights", "tracking error [body lengths]", "letters",
                   "cost of transport (dimensionless)", "letters", "abdomen full turn",
                   "abdomen rate [rad/s]"], rows), ""]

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
    md += [("The tracking-error claims are given under both definitions (column "
            "“tracking error”; docs/decisions.md §D14)."), ""]
    md += [_table(["claim", "tracking error", "paper (section: quote)", "this study", "verdict"],
                  [[c["claim"], c["definition"] or "—", f"{c['section']}: “{c['quote']}”",
                    c["found"], f"**{c['verdict']}**"] for c in cl]), ""]

    md += ["## Regular vs reduced abdomen (Mann–Whitney, two-sided)", "", _table(
        ["metric", "treatment", "median regular", "median reduced", "U", "P", "P × 4 (Bonferroni)"],
        [[stats.METRICS[v].split(" (")[0], t, _fmt(r["median_x"]), _fmt(r["median_y"]),
          _fmt(r["U"]), _fmt(r["p"]), _fmt(r["p_bonferroni"])]
         for (v, t), r in an["mannwhitney"].items()]), ""]

    md += ["## Dunn's test, Bonferroni-adjusted P", ""]
    for k in (te_key, COT):
        p = an["metrics"][k]["dunn"]
        gs = an["groups"]
        md += [f"**{stats.METRICS[k]}**", "",
               _table([""] + gs, [[a] + [_fmt(p.loc[a, b]) for b in gs] for a in gs]), ""]

    md += ["## Definitions", "",
           *[f"- Tracking error `{k}`: {v}." for k, v in TRACKING_ERROR_DEFINITIONS.items()],
           ("- Cost of transport: eq. 6 per interval "
           "(intervals with |Δr| = 0 are infinite and left out of the per-flight mean and median; "
           "the CoT mean is sensitive to near-zero displacements, hence the medians in "
           "`flights.csv` and the tables above)."),
           ("- Abdomen spin: turns = max |φ(t) − φ(0)| / 2π over the flight; a *full turn* is "
           "turns ≥ 1; the rate is Σ|Δφ| / flight time."),
           ("- Files: `flights.csv` (one row per flight), `report.json` (every number here) and "
            "the figures, written as one set with this file last (a folder with this file "
            "holds only files of its own run)."), ""]
    text = "\n".join(md)
    atomic_write(d / "report.md", lambda tmp: tmp.write_text(text))
    js = {"settings": sc, "claims": cl,
          "metrics": {k: {kk: vv for kk, vv in m.items()} for k, m in an["metrics"].items()},
          "mannwhitney": {f"{v}/{t}": r for (v, t), r in an["mannwhitney"].items()},
          "spin": an["spin"], "figures": {k: v.name for k, v in figs.items() if v is not None}}
    atomic_write(d / "report.json",
                 lambda tmp: tmp.write_text(json.dumps(json_safe(js), indent=1, allow_nan=False)))
    return d / "report.md"


#: Settings compared between studies (:func:`write_comparison`), with their labels.
_COMPARED = (("cost", "cost"), ("box", "control box"), ("box_bounds", "control box bounds"),
             ("runs", "runs per group"), ("duration", "duration [s]"), ("samples", "samples"),
             ("screen_steps", "screen steps"), ("horizon", "horizon [s]"),
             ("execute", "executed fraction"), ("mid_steps", "tier-1 steps"),
             ("tol", "accurate tolerance"),
             ("seed", "study seed"), ("moth", "moth version"), ("generated_hash", "generated hash"),
             ("tracking_error_definition", "tracking-error definition (Fig. 3, medians)"),
             ("flights", "complete flights"))


def write_comparison(study_dirs, out, alpha: float = 0.05,
                     tracking_error_definition: str = "horizon-end") -> pathlib.Path:
    """Compare studies: ``out/report.md`` with the paper's claims, one verdict column per study.

    Writes ``out/report.md``, ``out/report.json`` and ``out/fig3_compare.png`` (Fig. 3 of
    every study side by side). The report holds: the settings of each study and the ones
    that differ; each claim (tracking-error claims under both definitions, §D14) as a row
    with one verdict per study and the differing settings; the per-group medians side by side.

    Parameters
    ----------
    study_dirs : sequence of paths
        Two or more folders written by ``moth sweep``.
    out : path
        Output folder (created).
    alpha : float
        Significance level, in (0, 1).
    tracking_error_definition : {"horizon-end", "authors-matlab"}
        The tracking error of the figure; the tables give both.

    Raises
    ------
    FileNotFoundError, ValueError
        As :func:`write_report`, for any study; fewer than two studies.
    """
    from moth.io import output_folder

    _check_alpha(alpha, tracking_error_definition)
    with output_folder(out, "report-comparison", COMPARISON_FILES, last="report.md") as stage:
        _write_comparison_files(stage, study_dirs, alpha, tracking_error_definition)
    return pathlib.Path(out) / "report.md"


#: Every file :func:`write_comparison` writes; ``report.md`` last.
COMPARISON_FILES = ("fig3_compare.png", "report.json", "report.md")


def _write_comparison_files(out, study_dirs, alpha, tracking_error_definition):
    """The files of :func:`write_comparison`, written into the (staging) folder ``out``."""
    from moth.io import atomic_write
    from moth.study import figures

    dirs = [pathlib.Path(p) for p in study_dirs]
    if len(dirs) < 2:
        raise ValueError("write_comparison: expected two or more study folders")
    labels = [p.name or str(p) for p in dirs]
    if len(set(labels)) < len(labels):
        labels = [str(p) for p in dirs]
    te_key = TE_COLUMNS[tracking_error_definition]
    studies = []
    for label, d in zip(labels, dirs):
        manifest, df = _load_study(d)
        an = analyse(df, alpha)
        sc = _scale(manifest, df)
        sc.update(moth=manifest.get("versions", {}).get("moth"),
                  generated_hash=str(manifest.get("generated_hash", ""))[:12],
                  tracking_error_definition=tracking_error_definition,
                  flights=int(df["complete"].sum()))
        studies.append({"label": label, "dir": str(d), "df": df, "an": an, "settings": sc,
                        "claims": claim_rows(an, alpha, sc["duration"], tracking_error_definition)})
    differ = [name for key, name in _COMPARED
              if key != "cost" and len({json.dumps(s["settings"].get(key), sort_keys=True) for s in studies}) > 1]
    differ_text = ", ".join(differ) or "none"

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig = figures.fig3_compare(
        [(s["label"], s["df"][s["df"]["complete"]], s["an"]["metrics"][te_key]["letters"],
          s["an"]["metrics"][COT]["letters"]) for s in studies], out / "fig3_compare.png", te=te_key)

    md = [f"# Comparison of {len(studies)} simulation studies", "",
          "Generated by `moth report` from: " + ", ".join(_code(s["dir"]) for s in studies) + ".",
          "", "## Settings", ""]
    md += [_table(["setting"] + labels,
                  [[name] + [str(s["settings"].get(key)) for s in studies]
                   for key, name in _COMPARED]), "",
           f"**Settings that differ:** {differ_text}.", ""]
    below = [f"{s['label']} ({'; '.join(s['settings']['below'])})" for s in studies
             if s["settings"]["below"]]
    if below:
        md += [(f"> **Below the paper's scale:** {', '.join(below)}; paper: 40 runs × 10 s × "
                "2500 samples. Verdicts reflect those settings only."), ""]
    md += ["## The paper's computational claims", "",
           ("One verdict per study (rule: `moth.study.report`; agree: every pairwise statement "
            f"shown at α = {alpha}; disagree: one contradicted; inconclusive: otherwise). The "
            "tracking-error claims are given under both definitions (docs/decisions.md §D14)."), ""]
    rows = []
    for i, c in enumerate(studies[0]["claims"]):
        verdicts = [f"**{s['claims'][i]['verdict']}**" for s in studies]
        rows.append([c["claim"], c["definition"] or "—", f"{c['section']}: “{c['quote']}”",
                     *verdicts, differ_text])
    md += [_table(["claim", "tracking error", "paper (section: quote)",
                   *[f"verdict: {lab}" for lab in labels], "settings that differ"], rows), ""]
    md += ["## Fig. 3 side by side", "", "![Fig. 3, side by side](fig3_compare.png)", "",
           (f"Per-flight tracking error (`{tracking_error_definition}`, top) and cost of transport "
            "(bottom), one column per study; each panel has its own y axis (compare the numbers "
            "in the medians table below); letters from each study's own Dunn test."), ""]
    md += ["## Per-group medians side by side", "",
           ("Median across complete flights of the per-flight mean; n = complete flights. "
            "TE: tracking error by definition; CoT: cost of transport."), ""]
    cols = [("n", None), ("TE horizon-end", TE), ("TE authors-matlab", TE_COLUMNS["authors-matlab"]),
            ("CoT", COT)]
    header = ["group"] + [f"{name}: {s['label']}" for name, _ in cols for s in studies]
    med_rows, medians = [], {}
    for g in GROUPS:
        row = [g]
        for name, key in cols:
            for s in studies:
                ok = s["df"][(s["df"]["group"] == g) & s["df"]["complete"]]
                if key is None:
                    row.append(len(ok))
                    continue
                m = s["an"]["metrics"].get(key, {}).get("medians", {}).get(g, math.nan)
                medians.setdefault(s["label"], {}).setdefault(key, {})[g] = m
                row.append(_fmt(m))
        med_rows.append(row)
    md += [_table(header, med_rows), ""]
    text = "\n".join(md)
    atomic_write(out / "report.md", lambda tmp: tmp.write_text(text))
    js = {"studies": [{"label": s["label"], "dir": s["dir"], "settings": s["settings"],
                       "claims": s["claims"]} for s in studies],
          "differ": differ, "medians": medians, "figures": {"fig3_compare": fig.name}}
    atomic_write(out / "report.json",
                 lambda tmp: tmp.write_text(json.dumps(json_safe(js), indent=1, allow_nan=False)))
    return out / "report.md"
