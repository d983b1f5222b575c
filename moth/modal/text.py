"""Readable text table of a modal-analysis report.

:func:`format_report` turns the JSON-ready dict of :func:`moth.modal.report`
into a plain-text table: the lowest nonzero undamped frequency beside the
paper's, the undamped modes and their shapes, the damped poles, the matrices
M, C, K at the operating point, the assumptions and the sensitivity rows.
Frequencies are in Hz; an unstable mode (ω² < 0) is shown as an imaginary
frequency, "2.290i Hz (unstable)" (:func:`moth.modal.analysis.format_frequency`).
"""

from __future__ import annotations

import numpy as np

from moth.modal.analysis import format_frequency as _fmt_hz

__all__ = ["format_report"]


def format_report(rep: dict) -> str:
    """A readable text table of a :func:`report` dict."""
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
