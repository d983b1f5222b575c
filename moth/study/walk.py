"""A walk between two configurations: which difference between them moves each claim.

Two configurations (for example the paper's text, ``paper-2022``, and the first author's
later script, ``code-2020``) differ in a short list of fields
(:meth:`moth.configuration.Configuration.changes`). A walk groups those fields into named
**steps** that a person would change together (:data:`STEPS`: the torque box; the pose and
goal angle; the geometry; the executed fraction and the goal's clock; the initial
velocities; the spring; the densities; any other field is a step of its own), and flies
the paper's eight groups at these **points**:

- ``start``: A itself;
- ``alone``: A with one step's fields set to B's, for every step (what each difference
  does by itself);
- ``path``: A with the first k steps set to B's, for k = 1 … n (the cumulative path A → B;
  its first point is the first step alone, its last is B itself, labelled ``end``).

Each point is a study folder of its own (``points/<label>/``, written by
:func:`moth.study.sweep.run_sweep` with :func:`moth.study.design.paper_design`), so every
point flies the eight groups with the seeds every study of the paper's groups uses: the
walk's endpoints are the studies of A and of B flown directly, flight for flight. The walk
itself is ``walk.json`` (the two configurations, the steps with their fields, the points);
:func:`moth.study.walk_report.write_walk_report` reads it back.

A walk is committed as a table (``walk.json`` and ``flights.csv``), without its flight
files. Flying it on, on another machine or in another session, starts from that table:
``run_walk(..., carry=committed)`` carries each point the committed table holds whole into
the new walk as ``points/<label>/carried.csv`` (the rows, checked against the point's
design) and does not fly it again; the report reads such a point from its table. So a walk
too long for one sitting is flown point by point, and no finished point is lost.

A point changes only fields of the configurations' identity
(:meth:`~moth.configuration.Configuration.identity`): the selection's tiers (which change
only the cost, docs/decisions.md §D13) are A's at every point but the end, which is B as
written. The walk is described in docs/decisions.md §D19.

Examples
--------
>>> from moth.study.walk import steps
>>> [(s.name, s.fields) for s in steps("paper-2022", "code-2020")][:2]
[('pose and goal angle', ('goal.theta', 'params.phi0', 'params.theta0')), ('geometry', ('params.L1', 'params.a1', 'scaling.petiole_inertia'))]
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import re

from moth.configuration import Configuration, configuration
from moth.study.walk_tables import CARRIED

__all__ = ["FORMAT", "STEPS", "Point", "Step", "WalkPlan", "plan_walk", "read_walk",
           "record_plan", "run_walk", "steps"]

#: The format of ``walk.json``.
FORMAT = "moth-walk/1"

#: The named steps, in the default order of the cumulative path: (name, field prefixes).
#: A field matches a step when its dotted name equals a prefix or starts with a prefix that
#: ends in a dot. The fields the paper's groups set themselves (treatment, abdomen and the
#: abdomen's density factor) are never a step: every point flies all eight groups.
STEPS = (
    ("torque box", ("box.",)),
    ("pose and goal angle", ("params.theta0", "params.phi0", "goal.theta")),
    ("geometry", ("params.a1", "params.b1", "params.a2", "params.b2", "params.L1", "params.L2",
                  "params.L3_shifted", "scaling.")),
    ("executed fraction and goal clock", ("controller.execute", "controller.horizon",
                                          "goal.lead", "goal.step")),
    ("initial velocities", ("initial.",)),
    ("spring", ("params.kappa", "params.eta")),
    ("densities", ("params.rho1", "params.rho2")),
)
#: Fields set per cell by the paper's design: not part of any step.
GROUP_FIELDS = ("params.treatment", "params.abdomen", "params.abdomen_scale")


@dataclasses.dataclass(frozen=True)
class Step:
    """One named step: the fields it changes, with their values in A and in B."""

    name: str
    fields: tuple  # dotted names, sorted
    values: tuple  # ((value in A, value in B), ...) in the order of ``fields``

    @property
    def changes(self) -> dict:
        """``{field: value in B}``: what the step sets."""
        return {f: b for f, (_, b) in zip(self.fields, self.values)}

    def describe(self) -> str:
        return "; ".join(f"{f}: {_show(a)} → {_show(b)}" for f, (a, b) in zip(self.fields,
                                                                              self.values))


@dataclasses.dataclass(frozen=True)
class Point:
    """One point of the walk: a label, its kind, the steps applied and its configuration."""

    label: str
    kind: str  # "start", "alone", "path" or "end"
    steps: tuple  # names of the steps set to B's values
    config: Configuration

    @property
    def folder(self) -> str:
        """The point's study folder, relative to the walk's."""
        return f"points/{self.label}"


@dataclasses.dataclass(frozen=True)
class WalkPlan:
    """A walk: A, B, the steps in path order and the distinct points to fly."""

    a: Configuration
    b: Configuration
    steps: tuple
    points: tuple  # distinct configurations, each once (Point)
    alone: tuple  # labels of the point of each step alone, in step order
    path: tuple  # labels of the cumulative path: start, then after each step

    def point(self, label: str) -> Point:
        for p in self.points:
            if p.label == label:
                return p
        raise KeyError(label)

    def as_dict(self) -> dict:
        return {"a": self.a.as_dict(), "b": self.b.as_dict(),
                "steps": [{"name": s.name, "fields": {f: [a, b] for f, (a, b) in
                                                      zip(s.fields, s.values)}}
                          for s in self.steps],
                "points": [{"label": p.label, "kind": p.kind, "steps": list(p.steps),
                            "folder": p.folder} for p in self.points],
                "alone": list(self.alone), "path": list(self.path)}


def _show(v) -> str:
    if isinstance(v, float):
        return format(v, ".6g")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return repr(v) if isinstance(v, str) else str(v)


def _matches(field: str, prefix: str) -> bool:
    return field == prefix or (prefix.endswith(".") and field.startswith(prefix))


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def steps(a, b, order=None) -> list:
    """The named steps from configuration ``a`` to ``b`` (module docstring), in path order.

    Parameters
    ----------
    a, b : configuration spec
        Names, files or :class:`~moth.configuration.Configuration`.
    order : list of str, optional
        Step names in the order of the cumulative path (every step of the walk, each once);
        default the order of :data:`STEPS`, then the other fields' own steps by name.

    Returns
    -------
    list of Step
        Only the steps with at least one differing field. A field no named step claims is a
        step of its own, named by the field.

    Raises
    ------
    ValueError
        ``a`` and ``b`` do not differ (outside the groups' own fields), or ``order`` names a
        step the walk does not have or leaves one out.
    """
    a, b = configuration(a), configuration(b)
    changes = {k: v for k, v in a.changes(b).items() if k not in GROUP_FIELDS}
    if not changes:
        raise ValueError(f"walk: {a.name} and {b.name} do not differ (but for the fields the "
                         "paper's groups set); nothing to walk")
    out, left = [], dict(changes)
    for name, prefixes in STEPS:
        fields = sorted(f for f in left if any(_matches(f, p) for p in prefixes))
        if fields:
            out.append(Step(name, tuple(fields), tuple(left.pop(f) for f in fields)))
    out += [Step(f, (f,), (v,)) for f, v in sorted(left.items())]
    if order is not None:
        order = [s.strip() for s in order] if not isinstance(order, str) else \
            [s.strip() for s in order.split(",") if s.strip()]
        names = [s.name for s in out]
        unknown = [s for s in order if s not in names]
        if unknown or sorted(order) != sorted(names):
            raise ValueError(f"walk order: {order}; expected every step of this walk once, in "
                             f"any order: {', '.join(names)}")
        out = sorted(out, key=lambda s: order.index(s.name))
    return out


def _point_config(a: Configuration, applied, label: str) -> Configuration:
    fields = {f: v for s in applied for f, v in s.changes.items()}
    cfg = a.with_fields(fields)
    names = " + ".join(s.name for s in applied)
    return dataclasses.replace(cfg, name=f"{a.name} + {names}" if applied else a.name,
                               source=f"walk point {label}: {a.name} with {names} set as in "
                                      f"the other configuration" if applied else a.source)


def plan_walk(a, b, order=None) -> WalkPlan:
    """The points of the walk from ``a`` to ``b`` (module docstring), each configuration once.

    The end point is ``b`` as given, after checking that A with every step applied has the
    same identity (:meth:`~moth.configuration.Configuration.identity`) as B."""
    a, b = configuration(a), configuration(b)
    st = steps(a, b, order)
    by_identity, points = {}, []

    def add(label, kind, applied, cfg):
        key = json.dumps(cfg.identity(), sort_keys=True)
        if key in by_identity:
            return by_identity[key]
        p = Point(label, kind, tuple(s.name for s in applied), cfg)
        by_identity[key] = p.label
        points.append(p)
        return p.label

    start = add("start", "start", (), a)
    alone = []
    for i, s in enumerate(st):
        label = f"alone-{i + 1}-{_slug(s.name)}"
        alone.append(add(label, "alone", (s,), _point_config(a, (s,), label)))
    full = _point_config(a, st, "end")
    if json.dumps(full.identity(), sort_keys=True) != json.dumps(b.identity(), sort_keys=True):
        diff = full.differences(b, "after every step", b.name)
        raise ValueError(f"walk: {a.name} with every step applied is not {b.name}: "
                         + "; ".join(diff))
    path = [start]
    for k in range(1, len(st) + 1):
        if k == len(st):
            path.append(add("end", "end", tuple(st), b))
        else:
            label = f"path-{k}-{_slug(st[k - 1].name)}"
            path.append(add(label, "path", tuple(st[:k]), _point_config(a, st[:k], label)))
    return WalkPlan(a, b, tuple(st), tuple(points), tuple(alone), tuple(path))


def run_walk(out, a, b, *, runs: int = 10, duration: float = 10.0, samples=None, seed: int = 0,
             order=None, reuse=(), carry=None, workers=None, progress: bool = True,
             command: str | None = None, log=None) -> WalkPlan:
    """Fly (or resume) the walk from ``a`` to ``b`` into the folder ``out``.

    Writes ``out/walk.json`` (the plan, the scale) first, then flies each point's study
    (:func:`moth.study.sweep.run_sweep`: the paper's eight groups, ``runs`` each, the study
    seed ``seed``) into ``out/points/<label>/``. Running it again resumes: finished flights
    are kept. A walk folder that holds another walk (other configurations, steps or scale)
    is refused.

    Parameters
    ----------
    out : path
    a, b : configuration spec
    runs, duration, samples, seed
        Flights per group and point (≥ 1), flight time [s], samples per re-plan (default the
        configurations'), the study seed.
    order : list of str, optional
        The order of the cumulative path (:func:`steps`).
    reuse : list of path, optional
        Study folders (or other walks) with flight files: a flight of theirs that is the
        same flight as one of a point (the same configuration identity, seed and duration:
        :func:`moth.study.records.check_flight`) is copied in rather than flown again, unless
        its file records floating-point bits other than this machine's
        (:mod:`moth.engine.fingerprint`; those are flown here); a file that records none
        (made before the fingerprint) is copied, and counted in the log. The sweep checks
        every copied file as it checks its own on a resume.
    carry : path, optional
        Another folder of this same walk (the same configurations, steps, order and scale),
        usually its committed form (``walk.json`` and ``flights.csv``): every point whose
        flights it holds whole, and that this walk has not started (no folder
        ``points/<label>``), is carried in as that point's table, ``points/<label>/carried.csv``
        (its rows, checked against the point's design: cells, runs, seeds, groups), and is
        not flown. A point holding a carried table is never flown, on a resume either; the
        report reads it from the table. Its rows are taken as they are: the table records no
        floating-point bits (:mod:`moth.engine.fingerprint`), so a carried point may have
        been flown on another platform.
    workers, progress, command, log
        As :func:`moth.study.sweep.run_sweep`.

    Returns
    -------
    WalkPlan
    """
    import sys

    from moth.io import atomic_write
    from moth.study.design import paper_design
    from moth.study.records import portable_command
    from moth.study.sweep import run_sweep

    log = log or (lambda msg: print(msg, file=sys.stderr))
    plan = plan_walk(a, b, order)
    designs = {p.label: paper_design(p.config, runs=runs, duration=duration, seed=seed,
                                     samples=samples) for p in plan.points}
    from moth import validate

    out = validate.output_dir("--out", out)
    donors = _donors(reuse)  # every --reuse folder read before anything is written
    record = {"format": FORMAT, **plan.as_dict(),
              "scale": {"runs": designs["start"].runs, "duration": designs["start"].duration,
                        "seed": designs["start"].seed,
                        "samples": designs["start"].base.controller.samples},
              "command": None if command is None else portable_command(command, out)}
    carried = _carried(carry, record)  # read, like the donors, before anything is written
    old = out / "walk.json"
    if old.is_file():
        if not _same_walk(record, read_walk(out, check=False)):
            raise ValueError(f"{old}: another walk is recorded here (other configurations, "
                             "steps, order or scale); give another --out")
    elif out.exists() and any(out.iterdir()):
        raise ValueError(f"--out: {out} exists and holds no walk.json; expected a new or "
                         "empty folder, or a walk's to resume")
    out.mkdir(parents=True, exist_ok=True)
    if not old.is_file():
        atomic_write(old, lambda tmp: pathlib.Path(tmp).write_text(
            json.dumps(record, indent=2, sort_keys=True) + "\n", encoding="utf-8"))
    for i, p in enumerate(plan.points):
        log(f"moth walk: point {i + 1} of {len(plan.points)}: {p.label} "
            f"({', '.join(p.steps) or plan.a.name})")
        if _carry_in(out, p, carried.get(p.label), carry, log):
            continue
        copied, unrecorded, left = _copy_flights(out / p.folder, designs[p.label], donors)
        if copied:
            log(f"moth walk: {p.label}: {copied} flight(s) copied from the studies given to "
                "--reuse" + (f", {unrecorded} of them with no floating-point bits recorded "
                             "(files made before moth.engine.fingerprint: their platform is "
                             "not checked)" if unrecorded else ""))
        if left:
            log(f"moth walk: {p.label}: {left} flight(s) of the studies given to --reuse were "
                "flown with other floating-point bits or cannot be read "
                "(moth.engine.fingerprint): flown here instead")
        run_sweep(out / p.folder, designs[p.label], workers=workers, progress=progress,
                  command=command, log=log)
    return plan


def _same_walk(mine: dict, theirs: dict) -> bool:
    """Whether two walk records are the same walk (all but the recorded command)."""
    a = {k: v for k, v in mine.items() if k != "command"}
    b = {k: v for k, v in theirs.items() if k != "command"}
    return json.loads(json.dumps(a)) == json.loads(json.dumps(b))


def _carried(carry, record: dict) -> dict:
    """``{label: flight table}`` of the points the walk folder ``carry`` holds whole, read
    and checked (:func:`moth.study.walk_tables.point_tables`); refused if ``carry`` is
    another walk than ``record``'s."""
    if carry is None:
        return {}
    from moth.study.walk_tables import flight_counts, point_designs, point_tables

    theirs = read_walk(carry)
    if not _same_walk(record, theirs):
        raise ValueError(f"--carry: {pathlib.Path(carry) / 'walk.json'} records another walk "
                         "(other configurations, steps, order or scale); expected a folder "
                         "of this walk")
    plan = record_plan(theirs)
    designs = point_designs(theirs, plan)
    tables, _ = point_tables(carry, plan, designs)
    return {label: tables[label] for label, (n, want) in flight_counts(designs, tables).items()
            if n == want}


def _carry_in(out: pathlib.Path, point, table, carry, log) -> bool:
    """Write ``table`` as the point's carried table if the point is not started; whether
    the point holds a carried table (then it is not flown)."""
    from moth.io import atomic_write
    from moth.study.paths import study_path

    folder = study_path(out, *point.folder.split("/"), kind="folder", what="a walk's point")
    path = study_path(out, *point.folder.split("/"), CARRIED, what="a point's carried table")
    if table is not None and not folder.exists():
        folder.mkdir(parents=True)
        atomic_write(path, lambda tmp: table.to_csv(tmp, index=False))
        log(f"moth walk: {point.label}: its {len(table)} flights carried in from {carry} "
            f"({point.folder}/{CARRIED}): not flown here")
        return True
    if path.is_file():
        log(f"moth walk: {point.label}: carried in as a table ({point.folder}/{CARRIED}): "
            "not flown here")
        return True
    return False


def _donors(reuse) -> list:
    """``(identity key, seed, duration, path)`` of every flight file under the given study or
    walk folders (each read with its own manifest)."""
    from moth.study.design import flight_seed
    from moth.study.records import flight_path, manifest_design, read_manifest

    found = []
    for folder in reuse or ():
        folder = pathlib.Path(folder)
        studies = ([folder] if (folder / "manifest.json").is_file() else
                   sorted(p.parent for p in folder.glob("points/*/manifest.json")))
        if not studies:
            raise ValueError(f"--reuse: {folder} holds no manifest.json (not a study or a walk)")
        for st in studies:
            design = manifest_design(read_manifest(st), st / "manifest.json")
            for cell in design.cells:
                key = json.dumps(cell.config.identity(), sort_keys=True)
                for run in range(design.runs):
                    path = flight_path(st, cell.name, run)
                    if path.is_file() and not path.is_symlink():
                        found.append((key, flight_seed(design.seed, cell.name, run),
                                      float(design.duration), path))
    return found


def _copy_flights(folder: pathlib.Path, design, donors) -> tuple:
    """Copy into the point's study folder every donor flight that is one of its flights, is not
    there yet, can be read and was flown with this machine's floating-point bits or with
    bits not recorded (files made before the fingerprint: copied, and counted);
    ``(copied, unrecorded, left)``: the numbers copied, copied without recorded bits, and
    left to fly here because their bits are another machine's or the file cannot be read
    (:mod:`moth.engine.fingerprint`)."""
    import shutil

    from moth.engine.fingerprint import same_bits
    from moth.flight import ResultFileError, recorded_engine
    from moth.study.design import flight_seed
    from moth.study.records import flight_path

    if not donors:
        return 0, 0, 0
    index = {(k, s, d): p for k, s, d, p in donors}
    copied = unrecorded = left = 0
    for cell in design.cells:
        key = json.dumps(cell.config.identity(), sort_keys=True)
        for run in range(design.runs):
            src = index.get((key, flight_seed(design.seed, cell.name, run),
                             float(design.duration)))
            dst = flight_path(folder, cell.name, run)
            if src is None or dst.exists():
                continue
            try:
                same = same_bits(recorded_engine(src))
            except ResultFileError:
                same = False  # unreadable: this walk flies it
            if same is False:
                left += 1  # another platform's flight, or no flight: this walk flies its own
                continue
            unrecorded += same is None
            dst.parent.mkdir(parents=True, exist_ok=True)
            tmp = dst.with_name(f".{dst.name}.copy")
            shutil.copyfile(src, tmp)
            tmp.replace(dst)
            copied += 1
    return copied, unrecorded, left


def read_walk(folder, check: bool = True) -> dict:
    """``walk.json`` of a walk folder, checked: its format, its configurations, its points'
    folders inside the walk (``points/<label>`` with a plain label)."""
    from moth.configuration import from_dict

    path = pathlib.Path(folder) / "walk.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: not a walk folder (run `moth walk`)")
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{path}: unreadable ({exc})") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ValueError(f"{path}: not a walk record (expected format {FORMAT!r})")
    if not check:
        return d
    try:
        from_dict(d["a"], f"{path}: a"), from_dict(d["b"], f"{path}: b")
        labels = []
        for p in d["points"]:
            label = p["label"]
            if not isinstance(label, str) or not re.fullmatch(r"[a-z0-9][a-z0-9-]*", label) \
                    or p["folder"] != f"points/{label}":
                raise ValueError(f"{path}: point {label!r}: expected a plain label and the "
                                 "folder points/<label>")
            labels.append(label)
        for key in ("alone", "path"):
            if not all(x in labels for x in d[key]):
                raise ValueError(f"{path}: {key} names a point the walk does not list")
        if len(d["alone"]) != len(d["steps"]) or len(d["path"]) != len(d["steps"]) + 1:
            raise ValueError(f"{path}: {len(d['steps'])} steps, {len(d['alone'])} alone and "
                             f"{len(d['path'])} path points; expected n, n and n + 1")
        scale = d["scale"]
        int(scale["runs"]), float(scale["duration"])
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"{path}: a field is missing or of the wrong type ({exc!r})") from None
    return d


def record_plan(record: dict) -> WalkPlan:
    """The plan a walk record (``walk.json``, :func:`read_walk`) describes, checked: its
    configurations and steps must make the points it lists."""
    from moth.configuration import from_dict

    plan = plan_walk(from_dict(record["a"], "walk.json: a"), from_dict(record["b"], "walk.json: b"),
                     [s["name"] for s in record["steps"]])
    if [p.label for p in plan.points] != [p["label"] for p in record["points"]]:
        raise ValueError("walk.json: its points are not the walk of its configurations (edited "
                         "by hand?); expected " + ", ".join(p.label for p in plan.points))
    return plan
