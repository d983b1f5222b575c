"""Readable text table of a modal-analysis report.

:func:`format_report` turns the JSON-ready dict of :func:`moth.modal.analysis.report`
into a plain-text table: the lowest nonzero undamped frequency beside the
paper's, the undamped modes and their shapes, the damped poles, the matrices
M, C, K at the operating point, the assumptions and the sensitivity rows.
:func:`format_notebook` does the same for the authors' notebook recipe
(:func:`moth.modal.notebook.report`): its cells' numbers and the walk to it.
Frequencies are in Hz; an unstable mode (ω² < 0) is shown as an imaginary
frequency, "2.290i Hz (unstable)" (:func:`moth.modal.analysis.format_frequency`).
"""

from __future__ import annotations

import numpy as np

from moth.modal.analysis import format_frequency as _fmt_hz

__all__ = ["format_notebook", "format_report"]


def format_report(rep: dict) -> str:
    """A readable text table of a :func:`moth.modal.analysis.report` dict."""
    p = rep["params"]
    lines = [
        f"Modal analysis ({p['treatment']}-{p['abdomen']}, K convention: {rep['k_convention']})",
        "",
        (f"  project: lowest nonzero undamped frequency "
         f"{_fmt_hz(rep['lowest_nonzero_hz'], rep['lowest_nonzero_kind'])}"
         f"    paper: {rep['paper_hz']:.2f} Hz"),
        "",
        "  undamped modes (K v = w^2 M v), shapes mass-normalised:",
        f"    {'#':>2} {'f':>22} {'w^2 [1/s^2]':>14}   shape (x, y, theta, phi)",
    ]
    shapes = np.array(rep["mode_shapes"], dtype=object)
    for k, (f, kind, w2) in enumerate(zip(rep["frequencies_hz"], rep["kinds"], rep["omega2"])):
        col = shapes[:, k] if shapes.ndim == 2 else shapes[:, k, 0]
        shp = ", ".join(f"{float(c):+.3f}" for c in col)
        gen = "  generalized eigenvector" if rep.get("generalized", [False] * 4)[k] else ""
        lines.append(f"    {k:>2} {_fmt_hz(f, kind):>22} {w2:>14.4g}   ({shp}){gen}")
    if rep["defective"]:
        lines.append("    note: the zero eigenvalue is defective (Jordan block): the "
                     "generalized shape is a neutral mode whose drift grows in time")
    lines += ["", "  damped poles (python-control damp):",
              f"    {'pole [1/s]':>28} {'wn [Hz]':>12} {'zeta':>10}"]
    d = rep["damped"]
    for (re, im), wn, z in zip(d["poles"], d["natural_frequencies_hz"], d["damping_ratios"]):
        zs = "-" if z is None else f"{z:.4g}"
        lines.append(f"    {re:>13.5g} {im:+13.5g}j {wn:>12.4g} {zs:>10}")
    lines += ["", "  matrices at the operating point (rows/cols x, y, theta, phi):"]
    for name in ("M", "C", "K"):
        for r, row in enumerate(rep[name]):
            head = f"    {name} =" if r == 0 else "       "
            lines.append(head + " [" + "  ".join(f"{v:>11.5g}" for v in row) + "]")
    lines += ["", "  assumptions:"]
    for k, v in rep["assumptions"].items():
        lines.append(f"    {k}: {v}")
    if rep["sensitivity"]:
        lines += ["", ("  sensitivity of the lowest nonzero undamped frequency (paper: "
                       f"{rep['paper_hz']:.2f} Hz):"),
                  (f"    {'variant':<20} {'abdomen':<8} {'inertia':<9} {'kappa x':>7} "
                   f"{'thrust':<6} {'lowest':>22}   all [Hz] (i: unstable)")]
        for row in rep["sensitivity"]:
            allf = ", ".join(_fmt_hz(f, k).replace(" Hz (rigid)", "").replace(" Hz", "")
                             .replace(" (unstable)", "") for f, k in zip(row["frequencies_hz"],
                                                                       row["kinds"]))
            lines.append(
                f"    {row['variant']:<20} {row['abdomen']:<8} {row['inertia_formula']:<9} "
                f"{row['kappa_factor']:>7g} {row['thrust']!s:<6} "
                f"{_fmt_hz(row['lowest_nonzero_hz'], row['lowest_nonzero_kind']):>22}   "
                f"{allf}")
    return "\n".join(lines) + "\n"


def _g(values, digits: int = 6) -> str:
    return "{" + ", ".join(f"{float(v):.{digits}g}" for v in values) + "}"


def _complex_list(pairs, digits: int = 6) -> str:
    out = []
    for re_, im in pairs:
        out.append(f"{re_:.{digits}g}" if im == 0 else f"{re_:.{digits}g} {'+-'[im < 0]} "
                   f"{abs(im):.{digits}g}i")
    return "{" + ", ".join(out) + "}"


def format_notebook(rep: dict) -> str:
    """A readable text table of :func:`moth.modal.notebook.report`: cell by cell, then the walk."""
    src, par, pr = rep["source"], rep["parameters"], rep["printed"]
    cell = ", ".join(f"{k} = {par[k]:g}" for k in ("L1", "L2", "L3", "bhead", "babdo", "k",
                                                    "eta", "rhoa", "g", "rhoh", "rhoabd",
                                                    "Cdh", "Cda"))
    lines = [
        (f"Modal analysis, recipe notebook-2022: {src['path']} of {src['repository']}@"
         f"{src['commit'][:7]}, step by step (CGS; docs/decisions.md §D10)"),
        "",
        f"  In[9]  parameter cell: {cell}; tho = pi/4, pho = 5 pi/4",
        (f"         m1 = {par['m1']:.6g} g, m2 = {par['m2']:.6g} g (rhoh, the head-thorax "
         f"density), I1 = m1 (1 + L1/bhead) L1^2/5 = {par['I1']:.6g}, I2 = 2 m2 L2^2/5 = "
         f"{par['I2']:.6g} g*cm^2"),
        "  In[30] " + ", ".join(f"{k} = {v:.6g}" for k, v in rep["terms"].items()),
        "  In[40] the equations, with these forms of the notebook's:",
    ]
    lines += [f"           {name}: {text}" for name, text in rep["forms"].items()]
    lines.append("  In[46] MassMat, DampMat, StiffMat (rows: x, y, theta, phi equations):")
    for name in ("M", "C", "K"):
        for r, row in enumerate(rep[name]):
            head = f"           {name} =" if r == 0 else "              "
            lines.append(head + " [" + "  ".join(f"{v:>11.6g}" for v in row) + "]")
    lines += [
        (f"  In[49] Eigenvalues[MassMat] = {_g(rep['eigenvalues_M'])}"
         f"    notebook printed {_g(pr['eigenvalues_M'])}"),
        f"  In[50] Falpha: F = {par['F']:g} dyn, alpha = {par['alpha']:.6g} rad",
        f"  In[51] Eigenvalues[StiffMat /. Falpha] = {_complex_list(rep['eigenvalues_K'])}",
        (f"  In[52] Eigensystem[{{StiffMat, MassMat}}, 2]: lambda = "
         f"{_g(rep['lambda_pair'], 10)}    notebook printed {_g(pr['lambda_pair'], 10)}"),
        (f"  In[54] FundFreq = sqrt(|vals[[2]]|)/(2 pi) = {rep['fund_freq_hz']:.6g} Hz"
         f"    notebook printed {pr['fund_freq_hz']:.6g} Hz; paper {rep['paper_hz']:.2f} Hz"),
        "         largest relative difference from the printed numbers: " + ", ".join(
            f"{k} {v:.1e}" for k, v in rep["agreement"].items()),
    ]
    if rep.get("walk"):
        lines += ["", ("  The walk from this project's recipe to the notebook's, one deviation at a "
                       "time (cumulative; 'alone': that deviation only):"),
                  (f"    {'#':>2} {'step':<18} {'cell':<14} {'frequency':>22} {'alone':>22} "
                   f"{'min eig M':>10}   lambda of K v = lambda M v (nonzero)")]
        for row in rep["walk"]:
            lam = ", ".join(f"{re_:.6g}" if abs(im) <= 1e-9 * abs(re_) else f"{re_:.6g}{im:+.3g}i"
                            for re_, im in row["lambdas_nonzero"])
            lines.append(f"    {row['step']:>2} {row['name']:<18} {row['cell']:<14} "
                         f"{row['text']:>22} {row['alone_text']:>22} {row['min_eig_M']:>10.4g}"
                         f"   {lam}")
        lines.append("    steps:")
        lines += [f"      {row['name']}: {row['title']}" for row in rep["walk"]]
    return "\n".join(lines) + "\n"
