"""Blinded scoring of video clips: hide treatment and order, then unblind.

The paper had eight volunteers score each flight bout yes/no for rolling,
with the clips in random order and the treatment hidden ("Double-blind
scoring of rolling maneuvers"). :func:`blind` prepares such a set and
:func:`unblind` tallies the scores per treatment and tests the difference.

Input layout for :func:`blind`, either

* ``VIDEOS_DIR/manifest.csv`` with columns ``file`` (relative to
  ``VIDEOS_DIR``) and ``treatment``; or, without a manifest,
* one subfolder per treatment, ``VIDEOS_DIR/<treatment>/<clip>.mp4``; every
  file with a video suffix (:data:`VIDEO_SUFFIXES`) is a clip.

Output: ``OUT_DIR/clip_001.mp4, ...`` (shuffled, neutral names, same suffix),
``OUT_DIR/scoresheet.csv`` (columns ``clip, scorer, score``, blank) and the
key ``OUT_DIR_key.csv`` *beside* ``OUT_DIR`` (columns ``clip, original,
treatment, seed``), to be kept from the scorers. An existing key is never
overwritten.

Scores for :func:`unblind`: CSV with a ``clip`` column and either a
``score`` column (long form, one row per scorer and clip, optional
``scorer``) or one column per scorer (wide form). Values yes/no, y/n, 1/0
or true/false (any case); blank cells are unscored and skipped.
"""

from __future__ import annotations

import csv
import secrets
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["VIDEO_SUFFIXES", "BlindResult", "UnblindResult", "blind", "parse_score", "unblind"]

#: File suffixes treated as video clips when treatments come from subfolders.
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".wmv", ".mpg", ".mpeg", ".webm")

_YES = {"yes", "y", "1", "true", "t"}
_NO = {"no", "n", "0", "false", "f"}


@dataclass(frozen=True)
class BlindResult:
    """What :func:`blind` wrote.

    Attributes
    ----------
    out_dir : Path
        Folder of renamed clips and the scoring sheet.
    key_path : Path
        The key CSV (neutral name -> original file, treatment).
    sheet_path : Path
        Blank scoring sheet.
    clips : list of str
        Neutral names, in scoring order.
    seed : int
        Seed of the shuffle (drawn at random if none was given).
    """

    out_dir: Path
    key_path: Path
    sheet_path: Path
    clips: list
    seed: int


def _listing(videos_dir: Path) -> list[tuple[Path, str]]:
    manifest = videos_dir / "manifest.csv"
    if manifest.is_file():
        with open(manifest, newline="") as fh:
            reader = csv.DictReader(fh)
            missing = {"file", "treatment"} - set(reader.fieldnames or ())
            if missing:
                raise ValueError(f"{manifest}: missing column(s) {sorted(missing)}")
            rows = [(videos_dir / r["file"], (r["treatment"] or "").strip()) for r in reader]
        for path, treatment in rows:
            if not path.is_file():
                raise FileNotFoundError(f"{path}: listed in {manifest} but not found")
            if not treatment:
                raise ValueError(f"{manifest}: no treatment for {path.name}")
    else:
        rows = [
            (p, sub.name)
            for sub in sorted(d for d in videos_dir.iterdir() if d.is_dir())
            for p in sorted(sub.iterdir())
            if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES
        ]
    if not rows:
        raise ValueError(
            f"{videos_dir}: no clips found (need manifest.csv with file, treatment, "
            f"or one subfolder per treatment holding {', '.join(VIDEO_SUFFIXES)} files)"
        )
    return rows


def blind(videos_dir, out_dir, seed: int | None = None, key_path=None) -> BlindResult:
    """Copy clips to neutral, shuffled names and write the key separately.

    Parameters
    ----------
    videos_dir : str or Path
        Clips with treatments, as in the module docstring.
    out_dir : str or Path
        Destination for the renamed copies; created if needed. Must not
        already hold ``clip_*`` files.
    seed : int, optional
        Shuffle seed. None draws one (recorded in the key).
    key_path : str or Path, optional
        Where to write the key; default ``<out_dir>_key.csv`` beside
        ``out_dir``. Must not exist and must not be inside ``out_dir``.

    Returns
    -------
    BlindResult

    Raises
    ------
    FileNotFoundError
        ``videos_dir`` or a manifest entry missing.
    ValueError
        No clips, a bad manifest, an existing key, or clips already in
        ``out_dir``.

    Notes
    -----
    The key is created first, exclusively, so an existing key is never
    overwritten. Copies are made with :func:`shutil.copyfile` (contents only)
    so that timestamps, which may reveal recording day and thus treatment,
    are not carried over.

    Warnings
    --------
    Renaming hides the file name only. Metadata inside the video container
    (creation time, title) and visible cues (markers, the rod itself) can
    still reveal the treatment; check a few copies before handing them out.
    """
    videos_dir, out_dir = Path(videos_dir), Path(out_dir)
    if not videos_dir.is_dir():
        raise FileNotFoundError(f"{videos_dir}: no such folder of videos")
    key_path = Path(key_path) if key_path is not None else out_dir.parent / f"{out_dir.name}_key.csv"
    if key_path.exists():
        raise ValueError(f"{key_path}: key already exists; refusing to overwrite it")
    if key_path.resolve().parent == out_dir.resolve() or out_dir.resolve() in key_path.resolve().parents:
        raise ValueError(f"{key_path}: the key must not be inside the scorers' folder {out_dir}")
    rows = _listing(videos_dir)
    if out_dir.exists() and any(out_dir.glob("clip_*")):
        raise ValueError(f"{out_dir}: already holds clip_* files; choose an empty folder")

    seed = secrets.randbits(32) if seed is None else int(seed)
    order = np.random.default_rng(seed).permutation(len(rows))
    width = max(3, len(str(len(rows))))
    plan = [
        (f"clip_{i + 1:0{width}d}{rows[j][0].suffix.lower()}", rows[j][0], rows[j][1])
        for i, j in enumerate(order)
    ]

    out_dir.mkdir(parents=True, exist_ok=True)
    key_path.parent.mkdir(parents=True, exist_ok=True)
    with open(key_path, "x", newline="") as fh:  # "x": never overwrite a key
        writer = csv.writer(fh)
        writer.writerow(["clip", "original", "treatment", "seed"])
        for name, src, treatment in plan:
            writer.writerow([name, src.relative_to(videos_dir).as_posix(), treatment, seed])
    for name, src, _ in plan:
        shutil.copyfile(src, out_dir / name)
    sheet = out_dir / "scoresheet.csv"
    with open(sheet, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["clip", "scorer", "score"])
        writer.writerows([name, "", ""] for name, _, _ in plan)
    return BlindResult(out_dir, key_path, sheet, [p[0] for p in plan], seed)


def parse_score(value) -> bool | None:
    """``True`` for yes, ``False`` for no, ``None`` for blank; else ValueError."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return None
    text = str(value).strip().lower()
    if text == "" or text == "nan":
        return None
    if text in _YES:
        return True
    if text in _NO:
        return False
    try:
        num = float(text)
    except ValueError:
        num = None
    if num == 1.0:
        return True
    if num == 0.0:
        return False
    raise ValueError(f"score {value!r} is not yes/no")


@dataclass(frozen=True)
class UnblindResult:
    """Tally and tests from :func:`unblind`.

    Attributes
    ----------
    tally : pandas.DataFrame
        Per treatment: ``yes``, ``total``, ``fraction``, ``clips``.
    test : moth.experiment.incidence.IncidenceResult
        Chi-squared (and Fisher's exact) test on the yes/total counts.
    per_clip : pandas.DataFrame
        Per clip: ``treatment``, ``yes``, ``total``, ``fraction``.
    rank_sum : dict or None
        With two treatments: exact Wilcoxon rank-sum (Mann-Whitney) test of
        the per-clip yes fractions, ``{"U": ..., "p": ..., "first": name}``
        (U of the first treatment in sorted order; ``method`` is "exact"
        unless there are ties or more than 60 clips, then "asymptotic").
    unscored : list of str
        Clips in the key without any score.
    """

    tally: object
    test: object
    per_clip: object
    rank_sum: dict | None
    unscored: list


def _long_scores(scores_csv: Path):
    import pandas as pd

    df = pd.read_csv(scores_csv, dtype=str, keep_default_na=False)
    if "clip" not in df.columns:
        raise ValueError(f"{scores_csv}: no 'clip' column")
    if "score" not in df.columns:  # wide form: one column per scorer
        scorers = [c for c in df.columns if c != "clip"]
        if not scorers:
            raise ValueError(f"{scores_csv}: no 'score' column and no scorer columns")
        df = df.melt(id_vars="clip", value_vars=scorers, var_name="scorer", value_name="score")
    values = []
    for i, (clip, value) in enumerate(zip(df["clip"], df["score"])):
        try:
            values.append(parse_score(value))
        except ValueError as exc:
            raise ValueError(f"{scores_csv}: clip {clip!r} (row {i + 2}): {exc}") from None
    df = df.assign(score=values, clip=df["clip"].str.strip())
    return df[df["score"].notna()]


def unblind(scores_csv, key_csv, yates: bool = False, fisher: bool = True) -> UnblindResult:
    """Tally yes/no scores per treatment and test the difference.

    Parameters
    ----------
    scores_csv : str or Path
        Scores, long or wide form (module docstring).
    key_csv : str or Path
        Key written by :func:`blind` (columns ``clip``, ``treatment``).
    yates, fisher : bool
        Passed to :func:`moth.experiment.incidence.incidence` (Fisher needs exactly two
        treatments; it is skipped otherwise).

    Returns
    -------
    UnblindResult

    Raises
    ------
    FileNotFoundError
        Either file missing.
    ValueError
        Missing columns, a clip not in the key, an unreadable score, or
        fewer than two treatments with scores.

    Warnings
    --------
    Each score counts as one trial in the chi-squared test, but several
    scorers rating one clip are not independent, so its P is optimistic. The
    per-clip rank-sum test (``rank_sum``) treats the clip as the unit, which
    is closer to the paper's Wilcoxon test of the rolling scores.
    """
    import pandas as pd
    from scipy.stats import mannwhitneyu

    from moth.experiment.incidence import incidence

    scores_csv, key_csv = Path(scores_csv), Path(key_csv)
    for p in (scores_csv, key_csv):
        if not p.is_file():
            raise FileNotFoundError(f"{p}: not found")
    key = pd.read_csv(key_csv, dtype=str, keep_default_na=False)
    missing = {"clip", "treatment"} - set(key.columns)
    if missing:
        raise ValueError(f"{key_csv}: missing column(s) {sorted(missing)}")
    treatment_of = dict(zip(key["clip"].str.strip(), key["treatment"].str.strip()))
    scores = _long_scores(scores_csv)
    unknown = sorted(set(scores["clip"]) - set(treatment_of))
    if unknown:
        raise ValueError(f"{scores_csv}: clip(s) not in the key {key_csv}: {', '.join(unknown[:5])}")
    scores = scores.assign(treatment=scores["clip"].map(treatment_of), yes=scores["score"].astype(int))
    per_clip = scores.groupby("clip").agg(treatment=("treatment", "first"), yes=("yes", "sum"),
                                          total=("yes", "size"))
    per_clip["fraction"] = per_clip["yes"] / per_clip["total"]
    tally = per_clip.groupby("treatment").agg(yes=("yes", "sum"), total=("total", "sum"),
                                              clips=("yes", "size"))
    tally["fraction"] = tally["yes"] / tally["total"]
    if len(tally) < 2:
        raise ValueError(f"{scores_csv}: scores cover {len(tally)} treatment(s); need two or more")
    test = incidence(list(zip(tally["yes"], tally["total"])), yates=yates,
                     fisher=fisher and len(tally) == 2)
    rank_sum = None
    if len(tally) == 2:
        a, b = (per_clip.loc[per_clip["treatment"] == t, "fraction"].to_numpy() for t in tally.index)
        both = np.concatenate([a, b])
        tied = np.unique(both).size < both.size  # the exact null ignores ties
        method = "exact" if both.size <= 60 and not tied else "asymptotic"
        res = mannwhitneyu(a, b, alternative="two-sided", method=method)
        rank_sum = {"U": float(res.statistic), "p": float(res.pvalue), "first": str(tally.index[0]),
                    "method": method}
    unscored = sorted(set(treatment_of) - set(per_clip.index))
    return UnblindResult(tally, test, per_clip.reset_index(), rank_sum, unscored)
