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
``OUT_DIR/scoresheet.csv`` (columns ``clip, scorer, score, blinding``, blank
but for the identifier) and the key ``OUT_DIR_key.csv`` *beside* ``OUT_DIR``
(columns ``clip, original, treatment, seed, blinding``), to be kept from the
scorers. An existing key is never overwritten.

The blinding identifier (:func:`blinding_id`) is a hash of the seed and the
clip list (neutral name, original, treatment); it tells one blinding from
another without revealing the seed. :func:`unblind` refuses scores whose
identifier is not the key's (also scores that carry none, or a blank one on a
scored row), and a key whose rows no longer hash to its identifier (edited).
Only a key without an identifier (hand-made) takes scores without one.

Scores for :func:`unblind`: CSV with a ``clip`` column and either a
``score`` column (long form, one row per scorer and clip; without a ``scorer``
column one row per clip) or one column per scorer (wide form; a ``blinding``
column is not a scorer). Values yes/no, y/n, 1/0 or true/false (any case);
blank cells are unscored and skipped. A scored row without its scorer, or a
second score of one scorer (or of one anonymous row) for a clip, is refused.
"""

from __future__ import annotations

import csv
import hashlib
import secrets
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["VIDEO_SUFFIXES", "BlindResult", "UnblindResult", "blind", "blinding_id", "parse_score",
           "unblind"]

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
    blinding : str
        The blinding identifier (:func:`blinding_id`).
    """

    out_dir: Path
    key_path: Path
    sheet_path: Path
    clips: list
    seed: int
    blinding: str = ""


def blinding_id(seed: int, plan) -> str:
    """Identifier of one blinding: 16 hex digits of SHA-256 over the seed and the clip list.

    Parameters
    ----------
    seed : int
        The shuffle seed.
    plan : iterable of (clip, original, treatment)
        Neutral name, original file (relative, POSIX) and treatment, in scoring order.
    """
    text = f"moth-blind/1\n{int(seed)}\n" + "".join(f"{c}\t{o}\t{t}\n" for c, o, t in plan)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _listing(videos_dir: Path) -> list[tuple[Path, str]]:
    manifest = videos_dir / "manifest.csv"
    if manifest.is_file():
        with open(manifest, newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            missing = {"file", "treatment"} - set(reader.fieldnames or ())
            if missing:
                raise ValueError(f"{manifest}: missing column(s) {sorted(missing)}")
            rows = [(videos_dir / (r["file"] or "").strip(), (r["treatment"] or "").strip())
                    for r in reader]
        seen = set()
        for path, treatment in rows:
            if not path.is_file():
                raise FileNotFoundError(f"{path}: listed in {manifest} but not found")
            if not treatment:
                raise ValueError(f"{manifest}: blank treatment for {path.name}; expected one per clip")
            if path.resolve() in seen:
                raise ValueError(f"{manifest}: clip {path.name} is listed twice; expected each once")
            seen.add(path.resolve())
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
    from moth import validate

    videos_dir = validate.input_path("VIDEOS_DIR", videos_dir, kind="folder")
    out_dir = validate.output_dir("--out", out_dir)
    if seed is not None:
        seed = validate.seed("seed", seed)
    key_path = Path(key_path) if key_path is not None else out_dir.parent / f"{out_dir.name}_key.csv"
    validate.output_file("key", key_path)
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
    ident = blinding_id(seed, [(n, s.relative_to(videos_dir).as_posix(), t) for n, s, t in plan])

    from moth.io import output_folder

    key_path.parent.mkdir(parents=True, exist_ok=True)
    with open(key_path, "x", newline="") as fh:  # "x": never overwrite a key
        writer = csv.writer(fh)
        writer.writerow(["clip", "original", "treatment", "seed", "blinding"])
        for name, src, treatment in plan:
            writer.writerow([name, src.relative_to(videos_dir).as_posix(), treatment, seed, ident])
    try:
        with output_folder(out_dir) as stage:  # the clips and the sheet appear together
            for name, src, _ in plan:
                shutil.copyfile(src, stage / name)
            with open(stage / "scoresheet.csv", "w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(["clip", "scorer", "score", "blinding"])
                writer.writerows([name, "", "", ident] for name, _, _ in plan)
    except BaseException:
        key_path.unlink(missing_ok=True)  # a key without its clips would block a retry
        raise
    return BlindResult(out_dir, key_path, out_dir / "scoresheet.csv", [p[0] for p in plan], seed,
                       ident)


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
    blinding : str or None
        The key's blinding identifier; the scores' matched it when they carry one.
    """

    tally: object
    test: object
    per_clip: object
    rank_sum: dict | None
    unscored: list
    blinding: str | None = None


def _long_scores(scores_csv: Path):
    from moth.io import read_table

    df = read_table(scores_csv, "scores CSV (columns clip and score, or one per scorer)", dtype=str,
                    keep_default_na=False)
    if "clip" not in df.columns:
        raise ValueError(f"{scores_csv}: no 'clip' column")
    df = df.assign(_line=np.arange(len(df)) + 2)  # the file's line of each row (1: the header)
    named = "scorer" in df.columns or "score" not in df.columns
    if "score" not in df.columns:  # wide form: one column per scorer
        scorers = [c for c in df.columns if c not in ("clip", "blinding", "_line")]
        if not scorers:
            raise ValueError(f"{scores_csv}: no 'score' column and no scorer columns")
        ids = ["clip", "_line"] + (["blinding"] if "blinding" in df.columns else [])
        df = df.melt(id_vars=ids, value_vars=scorers, var_name="scorer", value_name="score")
    elif "scorer" not in df.columns:  # long form of one anonymous scorer: one row per clip
        df = df.assign(scorer="")
    values = []
    for clip, line, value in zip(df["clip"], df["_line"], df["score"]):
        try:
            values.append(parse_score(value))
        except ValueError as exc:
            raise ValueError(f"{scores_csv}: clip {clip!r} (row {line}): {exc}") from None
    df = df.assign(score=values, clip=df["clip"].str.strip(), scorer=df["scorer"].str.strip())
    df = df[df["score"].notna()]
    if named and (df["scorer"] == "").any():
        r = df[df["scorer"] == ""].iloc[0]
        raise ValueError(f"{scores_csv}: row {r['_line']} scores clip {r['clip']!r} without a scorer; "
                         "expected the scorer's name in every scored row")
    dup = df[df.duplicated(["clip", "scorer"])]
    if len(dup):
        r = dup.iloc[0]
        if not named:
            raise ValueError(f"{scores_csv}: clip {r['clip']!r} is scored again on row {r['_line']}; "
                             "expected one row per clip, or a scorer column naming each scorer")
        raise ValueError(f"{scores_csv}: scorer {r['scorer']!r} scored clip {r['clip']!r} twice "
                         f"(again on row {r['_line']}); expected one score per scorer and clip")
    return df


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
        Missing columns, a clip not in the key, an unreadable score, a
        scorer scoring a clip twice, fewer than two treatments with scores; a
        key with blank or duplicated clips, blank treatments, or rows that do
        not hash to its blinding identifier; scores of another blinding.

    Warnings
    --------
    Each score counts as one trial in the chi-squared test, but several
    scorers rating one clip are not independent, so its P is optimistic. The
    per-clip rank-sum test (``rank_sum``) treats the clip as the unit, which
    is closer to the paper's Wilcoxon test of the rolling scores.
    """
    from scipy.stats import mannwhitneyu

    from moth import validate
    from moth.experiment.incidence import incidence
    from moth.io import read_table

    scores_csv = validate.input_path("SCORES", scores_csv)
    key_csv = validate.input_path("KEY", key_csv)
    key = read_table(key_csv, "key CSV written by moth blind", dtype=str, keep_default_na=False)
    treatment_of, ident = _check_key(key, key_csv)
    scores = _long_scores(scores_csv)
    _check_blinding(scores, scores_csv, ident, key_csv)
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
                     fisher=fisher and len(tally) == 2, names=[str(t) for t in tally.index])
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
    return UnblindResult(tally, test, per_clip.reset_index(), rank_sum, unscored, ident)


def _check_blinding(scores, scores_csv: Path, ident: str | None, key_csv: Path) -> None:
    """Scores must carry their key's blinding identifier, in every scored row.

    A key with an identifier (every key moth blind writes) takes only scores whose
    ``blinding`` column holds that identifier on every scored row: scores without one
    could be of any blinding with the same clip names, which matches clips to the
    wrong treatments. A key without one (hand-made) takes scores without one.
    """
    found = (sorted(set(scores["blinding"].fillna("").astype(str).str.strip()))
             if "blinding" in scores.columns else [])
    if ident is None:
        if found and found != [""]:
            raise ValueError(f"{scores_csv}: scores of blinding {', '.join(f for f in found if f)}, "
                             f"but the key {key_csv} records no blinding; expected the key written "
                             "with these scoring sheets")
        return
    if "blinding" not in scores.columns:
        raise ValueError(f"{scores_csv}: no blinding column, so these scores cannot be told from "
                         f"another blinding's; expected the column blinding = {ident} of the "
                         f"scoring sheets written with the key {key_csv}")
    if found != [ident]:
        shown = ", ".join(f or "(blank)" for f in found)
        raise ValueError(f"{scores_csv}: scores of blinding {shown}, but the key {key_csv} is of "
                         f"blinding {ident}; expected the key written with these scoring sheets "
                         "(every scored row carrying its identifier)")


def _check_key(key, key_csv: Path) -> tuple[dict, str | None]:
    """Clip → treatment of a key, and its blinding identifier (None for a key without one).

    Refuses missing columns, blank clips or treatments, duplicated clips, and a key
    whose rows do not hash to its identifier (edited, or rows from two blindings).
    """
    missing = {"clip", "treatment"} - set(key.columns)
    if missing:
        raise ValueError(f"{key_csv}: missing column(s) {sorted(missing)}; expected the key "
                         "written by moth blind")
    if key.empty:
        raise ValueError(f"{key_csv}: lists no clips")
    clips, treatments = key["clip"].str.strip(), key["treatment"].str.strip()
    for i, (c, t) in enumerate(zip(clips, treatments)):
        if not c:
            raise ValueError(f"{key_csv}: row {i + 2} has a blank clip; expected a clip name")
        if not t:
            raise ValueError(f"{key_csv}: clip {c} has a blank treatment; expected one per clip")
    dup = sorted(set(clips[clips.duplicated()]))
    if dup:
        raise ValueError(f"{key_csv}: clip(s) listed more than once: {', '.join(dup[:5])}; "
                         "expected each once")
    ident = None
    if "blinding" in key.columns:
        ids = sorted(set(key["blinding"].str.strip()))
        if len(ids) != 1 or not ids[0]:
            raise ValueError(f"{key_csv}: rows of {len(ids)} blinding identifiers ({', '.join(ids)}); "
                             "expected one")
        ident = ids[0]
        seeds = sorted(set(key["seed"].str.strip())) if "seed" in key.columns else []
        try:
            again = blinding_id(int(seeds[0]), zip(clips, key["original"].str.strip(), treatments))
        except (IndexError, ValueError, KeyError):
            again = None
        if len(seeds) != 1 or again != ident:
            raise ValueError(f"{key_csv}: its rows do not hash to its blinding {ident} (edited, or "
                             "rows of another blinding); expected the key as moth blind wrote it")
    return dict(zip(clips, treatments)), ident
