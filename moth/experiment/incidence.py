"""Incidence tests: does the proportion of yes (flew, rolled) differ by group?

The paper compared flight incidence, 7 of 40 restricted trials against 18 of
37 sham trials, by a chi-squared test without continuity correction:
chi2(1, N = 77) = 8.5053, P = 0.003541 ("Moth free flight: incidence of
flight"). :func:`incidence` reproduces that and optionally adds Fisher's exact
test. It also gives each group's proportion and, for two groups, the effect
size: the odds ratio of yes in the first group against the second, with
Woolf's (log) 95 % confidence interval (paper's counts: 0.224, 95 % CI 0.079 to
0.633). Groups are named by ``names`` (default "group 1", "group 2", ...), and
every line of the result says which group it is about.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from moth.validate import count

__all__ = ["IncidenceResult", "incidence", "parse_count"]


@dataclass(frozen=True)
class IncidenceResult:
    """Result of :func:`incidence`.

    Attributes
    ----------
    chi2 : float
        Pearson's chi-squared statistic.
    df : int
        Degrees of freedom, ``groups - 1``.
    n : int
        Total trials, N.
    p : float
        P value of the chi-squared test.
    yates : bool
        Whether Yates' continuity correction was applied (2 x 2 only).
    fisher_p : float or None
        Two-sided Fisher's exact P (2 x 2 only), if asked for.
    table : ndarray, shape (groups, 2)
        Counts, columns yes / no.
    names : tuple of str
        The groups' names, in the order of ``table`` (default "group 1", "group 2", ...).
    """

    chi2: float
    df: int
    n: int
    p: float
    yates: bool
    fisher_p: float | None
    table: np.ndarray
    names: tuple = ()

    @property
    def groups(self) -> tuple:
        """The groups' names: :attr:`names`, or "group 1", "group 2", ... without them."""
        return tuple(self.names) or tuple(f"group {k}" for k in range(1, len(self.table) + 1))

    def proportion_lines(self) -> list:
        """One line per group: "sham: 18 of 37 yes (48.6 %)" ("group 2: ..." unnamed)."""
        return [f"{g}: {y} of {y + n} yes ({100 * y / (y + n):.1f} %)"
                for g, (y, n) in zip(self.groups, self.table)]

    @property
    def proportions(self) -> list:
        """Yes / total per group (dimensionless, 0 to 1)."""
        return [float(y / (y + n)) for y, n in self.table]

    def odds_ratio(self, confidence: float = 0.95) -> dict | None:
        """Odds ratio of yes, first group against the second, with Woolf's log CI (2 groups).

        OR = (a / b) / (c / d) for the table [[a, b], [c, d]] (yes, no per group);
        CI exp(ln OR ± z √(1/a + 1/b + 1/c + 1/d)). With a zero cell 0.5 is added to
        every cell first (Haldane–Anscombe; ``corrected`` is then True).

        Returns
        -------
        dict or None
            ``odds_ratio``, ``ci_low``, ``ci_high``, ``confidence``, ``corrected``,
            ``groups`` ("experimental vs sham", or "group 1 vs group 2" unnamed); None
            unless there are exactly two groups.
        """
        import math

        from scipy.stats import norm

        if self.table.shape != (2, 2):
            return None
        cells = self.table.astype(float)
        corrected = bool((cells == 0).any())
        if corrected:
            cells = cells + 0.5
        (a, b), (c, d) = cells
        or_ = (a * d) / (b * c)
        se = math.sqrt(1 / a + 1 / b + 1 / c + 1 / d)
        z = float(norm.ppf(0.5 + confidence / 2))
        return {"odds_ratio": or_, "ci_low": math.exp(math.log(or_) - z * se),
                "ci_high": math.exp(math.log(or_) + z * se), "confidence": confidence,
                "corrected": corrected, "groups": " vs ".join(self.groups)}

    def as_dict(self) -> dict:
        """Plain-Python form (JSON-ready)."""
        return {
            "chi2": self.chi2,
            "df": self.df,
            "n": self.n,
            "p": self.p,
            "yates": self.yates,
            "fisher_p": self.fisher_p,
            "groups": list(self.groups),
            "yes": [int(v) for v in self.table[:, 0]],
            "total": [int(v) for v in self.table.sum(axis=1)],
            "proportions": self.proportions,
            "odds_ratio": self.odds_ratio(),
        }

    def __str__(self) -> str:
        lines = []
        s = f"chi2({self.df}, N={self.n}) = {self.chi2:.4f}, P = {self.p:.4g}"
        if self.yates:
            s += " (Yates)"
        if self.fisher_p is not None:
            s += f"; Fisher's exact P = {self.fisher_p:.4g}"
        lines.append(s)
        o = self.odds_ratio()
        if o is not None:
            lines.append(f"odds ratio of yes ({o['groups']}) = {o['odds_ratio']:.3g}, "
                         f"{o['confidence']:.0%} CI {o['ci_low']:.3g} to {o['ci_high']:.3g} (Woolf"
                         + (", 0.5 added to every cell" if o["corrected"] else "") + ")")
        return "\n".join(lines)


def parse_count(text: str) -> tuple[int, int]:
    """Parse ``"7/40"`` into ``(7, 40)``; ValueError on anything else."""
    parts = str(text).split("/")
    try:
        if len(parts) != 2:
            raise ValueError
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise ValueError(f"count {text!r} is not of the form YES/TOTAL, e.g. 7/40") from None


def incidence(counts, yates: bool = False, fisher: bool = False, names=None) -> IncidenceResult:
    """Chi-squared test of equal incidence across groups.

    Parameters
    ----------
    counts : sequence of (int, int)
        ``(yes, total)`` per group, e.g. ``[(7, 40), (18, 37)]``.
    yates : bool
        Apply Yates' continuity correction (2 x 2 only: with more groups it is refused,
        not silently skipped). Default False, as in the paper.
    fisher : bool
        Also compute Fisher's exact test (2 x 2 only).
    names : sequence of str, optional
        One name per group, in the order of ``counts`` (e.g. ``["experimental", "sham"]``),
        used in every line of the result; default "group 1", "group 2", ...

    Returns
    -------
    IncidenceResult

    Raises
    ------
    ValueError
        Fewer than two groups, ``yates`` with more than two, counts that are not integers with
        ``0 <= yes <= total``, an empty group, a column of zeros (every
        trial yes, or none: the test is undefined), or ``names`` that are not one distinct,
        non-blank name per group.

    Notes
    -----
    Pearson's test on the groups x (yes, no) contingency table via
    :func:`scipy.stats.chi2_contingency`; Fisher's test via
    :func:`scipy.stats.fisher_exact` (two-sided).

    Warnings
    --------
    Each trial must be independent. Repeated trials of the same moth, or
    several scorers rating the same clip, are not: the chi-squared P is then
    too small. With expected counts under 5 prefer Fisher's exact P.
    """
    from scipy.stats import chi2_contingency, fisher_exact

    rows = []
    for item in counts:
        try:
            yes, total = item
        except (TypeError, ValueError):
            raise ValueError(f"count {item!r} is not a (yes, total) pair") from None
        try:
            total = count("total", total)
            yes = count("yes", yes, high=total)
        except ValueError:
            raise ValueError(f"count {yes}/{total}: expected integers with 0 <= yes <= total, "
                             "0 < total <= 1e15") from None
        if total == 0:
            raise ValueError(f"count {yes}/{total}: expected integers with 0 <= yes <= total, "
                             "0 < total <= 1e15")
        rows.append((yes, total - yes))
    if len(rows) < 2:
        raise ValueError(f"need at least two groups, got {len(rows)}")
    names = _names(names, len(rows))
    table = np.array(rows, dtype=np.int64)
    if yates and len(rows) != 2:
        raise ValueError(f"yates: Yates' continuity correction applies to two groups only, got "
                         f"{len(rows)}; expected two counts (or no --yates)")
    if (table.sum(axis=0) == 0).any():
        raise ValueError("every trial has the same outcome; the chi-squared test is undefined")
    chi2, p, df, _ = chi2_contingency(table, correction=yates)
    fisher_p = None
    if fisher:
        if table.shape != (2, 2):
            raise ValueError("Fisher's exact test needs exactly two groups")
        fisher_p = float(fisher_exact(table, alternative="two-sided")[1])
    return IncidenceResult(
        chi2=float(chi2),
        df=int(df),
        n=int(table.sum()),
        p=float(p),
        yates=bool(yates and df == 1),
        fisher_p=fisher_p,
        table=table,
        names=names,
    )


def _names(names, groups: int) -> tuple:
    """``names`` as a tuple of one distinct, non-blank name per group (() for None)."""
    if names is None:
        return ()
    if isinstance(names, str):
        names = [names]
    names = tuple(str(n).strip() for n in names)
    if len(names) != groups:
        raise ValueError(f"names: {len(names)} name(s) for {groups} groups; expected one name "
                         "per YES/TOTAL count, in the same order")
    if not all(names):
        raise ValueError("names: a blank name; expected a name per group, e.g. experimental sham")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"names: {dup[0]!r} is given twice; expected a distinct name per group")
    return names
