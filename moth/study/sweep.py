"""The paper's simulation study: every group × run index, one result file per flight.

Layout of a study folder ``DIR``::

    DIR/manifest.json                    command, options, versions, generated-code hash
    DIR/flights/<group>/run-<NNN>.nc     one flight (moth.flight.save_flight), written atomically

Seeding
-------
Flight (group, run) is flown with the integer seed

    ``SeedSequence(study_seed, spawn_key=(GROUPS.index(group), run)).generate_state(1, uint64)[0]``

(:func:`flight_seed`), using the index in :data:`moth.model.GROUPS`, not in the
selected subset. A flight therefore reproduces bit for bit whatever the groups,
runs, worker count, backend or completion order; the flight engine itself is
independent of the thread count.

Resume
------
Running the same study again skips every flight whose file loads and matches
its group and seed. Files are written by the coordinating process only, each
atomically (a temporary file, then a rename; :mod:`moth.io`), so a crash or
``kill -9`` loses only the flights in progress; their leftover temporary files
(:func:`moth.io.temporary_glob`) are removed. A file that is truncated, corrupt
or belongs to another flight is reported by name and flown again. A resume is
refused, naming the difference, if the manifest records other settings, and
also, with or without a manifest, if a kept file records other controller
settings or another control box (:func:`check_settings`): nothing flown under
other settings is kept or overwritten. A flight that fails (every sample of a re-plan diverged,
:class:`moth.controller.tracker.FlightError`) is saved with ``complete = False`` and
counted; it is not retried.

Parallelism
-----------
``workers == 1`` flies in this process. Otherwise a local process pool
(``spawn`` context) flies ``workers`` flights at a time, each worker with one
numba thread, so workers × threads stays within the cores. Each pool worker
watches its parent and exits if the parent dies (a ``kill -9`` of the sweep
leaves no orphaned workers flying on). ``dask="local"``
starts a :class:`distributed.LocalCluster` (processes, one thread each) and
``dask="tcp://host:port"`` uses a running scheduler. Workers return the flight
to the coordinator, which writes it: remote Dask workers need no shared disk.
"""

from __future__ import annotations

import dataclasses
import fcntl
import json
import os
import pathlib
import sys
import time

import numpy as np

from moth import __version__
from moth.model import GROUPS

__all__ = [
    "PAPER_SCALE",
    "STUDY_KEYS",
    "SweepResult",
    "Task",
    "check_settings",
    "flight_path",
    "flight_seed",
    "plan",
    "read_manifest",
    "run_sweep",
]

#: The paper's scale (Fig. 3 caption, Methods).
PAPER_SCALE = {"runs": 40, "duration": 10.0, "samples": 2500}
#: Options that must not change between a study and its resumption (they change the flights).
STUDY_KEYS = ("seed", "duration", "samples", "screen_steps", "horizon", "execute", "mid_steps",
              "tol", "box", "generated_hash")
_FORMAT = "moth-sweep/1"


def flight_seed(study_seed: int, group: str, run: int) -> int:
    """The integer seed of flight ``run`` of ``group`` (module docstring), in [0, 2⁶⁴)."""
    ss = np.random.SeedSequence(int(study_seed), spawn_key=(GROUPS.index(group), int(run)))
    return int(ss.generate_state(1, dtype=np.uint64)[0])


def flight_path(out, group: str, run: int) -> pathlib.Path:
    """``out/flights/<group>/run-<NNN>.nc``."""
    return pathlib.Path(out) / "flights" / group / f"run-{int(run):03d}.nc"


@dataclasses.dataclass(frozen=True)
class Task:
    """One flight to fly: group, run index, its seed and the keyword arguments of ``fly``."""

    group: str
    run: int
    seed: int
    fly_kwargs: tuple  # sorted (name, value) pairs, hashable and picklable


@dataclasses.dataclass
class SweepResult:
    """What a sweep did.

    Attributes
    ----------
    out : pathlib.Path
    total : int — flights in the study (groups × runs).
    skipped : int — finished flights found on disk and kept.
    flown : int — flights flown by this call.
    failed : int — flights of the study (kept or flown) saved with complete = False.
    rerun : list of str — result files that were corrupt, truncated or stale and were flown again.
    wall_time : float [s]
    """

    out: pathlib.Path
    total: int
    skipped: int
    flown: int
    failed: int
    rerun: list
    wall_time: float


# -- input checks -------------------------------------------------------------

def _groups(groups) -> list:
    if groups is None:
        return list(GROUPS)
    if isinstance(groups, str):
        groups = [g.strip() for g in groups.split(",") if g.strip()]
    groups = list(groups)
    if not groups:
        raise ValueError(f"groups: expected at least one of {', '.join(GROUPS)}")
    for g in groups:
        if g not in GROUPS:
            raise ValueError(f"unknown group {g!r}; expected one of {', '.join(GROUPS)}")
    return list(dict.fromkeys(groups))  # drop repeats, keep order


#: Most flights per group, and most workers, a sweep accepts.
RUNS_MAX, WORKERS_MAX = 100_000, 1024


def _check_options(runs, duration, samples, workers, seed, screen_steps):
    from moth import validate

    runs = validate.integer("runs", runs, low=1, high=RUNS_MAX)
    samples = validate.integer("samples", samples, low=1)
    workers = validate.integer("workers", workers, low=1, high=WORKERS_MAX)
    seed = validate.seed("seed", seed)
    if screen_steps is not None:
        screen_steps = validate.integer("screen_steps", screen_steps, low=1)
    duration = validate.number("duration", duration, low=0, low_open=True, unit="seconds")
    return runs, duration, samples, workers, seed, screen_steps


def _prepare_out(out) -> pathlib.Path:
    from moth import validate

    out = validate.output_dir("out", out)
    try:
        (out / "flights").mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"output folder {out}: not writable ({exc.strerror or exc})") from None
    return out


# -- manifest -------------------------------------------------------------------

def _versions() -> dict:
    import numba

    return {"moth": __version__, "numpy": np.__version__, "numba": numba.__version__,
            "python": sys.version.split()[0]}


def read_manifest(out) -> dict:
    """The study's manifest.json (FileNotFoundError or ValueError naming the file)."""
    path = pathlib.Path(out) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: not a study folder (run `moth sweep` first)")
    try:
        m = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: unreadable manifest ({exc})") from None
    if not isinstance(m, dict) or m.get("format") != _FORMAT:
        raise ValueError(f"{path}: not a moth sweep manifest")
    return m


def _write_manifest(out: pathlib.Path, manifest: dict) -> None:
    from moth.io import atomic_write

    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    atomic_write(out / "manifest.json", lambda tmp: tmp.write_text(text))


def _check_resume(out, study: dict) -> dict | None:
    path = out / "manifest.json"
    if not path.exists():
        return None
    old = read_manifest(out)
    diffs = [_difference(k, old.get("study", {}).get(k), study[k]) for k in STUDY_KEYS
             if old.get("study", {}).get(k) != study[k]]
    if diffs:
        raise ValueError(f"{path} records a study with other settings ({'; '.join(diffs)}); "
                         "use the same options to resume, or another output folder")
    return old


def _difference(key, there, now) -> str:
    """``key: <there> there, <now> now``; control boxes by name and bounds."""
    if key == "box":
        from moth.controller.boxes import control_box

        def show(b):
            return "not recorded" if b is None else control_box(b).describe()
        return f"box: {show(there)} there, {show(now)} now"
    return f"{key}: {there!r} there, {now!r} now"


def check_settings(recorded: dict, fly_kwargs: dict) -> list:
    """Differences between a result file's recorded settings and the study's ``fly`` options.

    Parameters
    ----------
    recorded : dict
        ``Flight.settings`` as read from the file.
    fly_kwargs : dict
        The options the sweep passes to :func:`moth.controller.tracker.fly` (``box`` a ControlBox);
        an option that is None (left to ``fly``'s default) is not compared.

    Returns
    -------
    list of str
        One ``key: <file> there, <study> now`` per difference; empty if they agree.
    """
    from moth.controller.boxes import control_box

    diffs = []
    for key, want in sorted(fly_kwargs.items()):
        if want is None:
            continue
        got = recorded.get(key)
        if key == "box":
            try:
                same = got is not None and control_box(got).bounds() == want.bounds()
            except ValueError:
                same = False
            if not same:
                diffs.append(_difference("box", got, want.as_dict()))
            continue
        if got != want:
            diffs.append(f"{key}: {got!r} there, {want!r} now")
    return diffs


# -- flying -------------------------------------------------------------------

def plan(groups, runs: int, seed: int, fly_kwargs: dict) -> list:
    """The study's tasks, run-major (all groups' run 0 first, so a partial study stays balanced)."""
    kw = tuple(sorted(fly_kwargs.items()))
    return [Task(g, r, flight_seed(seed, g, r), kw) for r in range(runs) for g in groups]


def _init_worker(parent_pid: int | None = None) -> None:
    """Set one numba thread; with ``parent_pid``, exit as soon as that parent is gone."""
    from moth.engine.integrate import set_threads

    if parent_pid is not None:
        import threading

        threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                         name="moth-watch-parent").start()
    set_threads(1)


def _watch_parent(parent_pid: int, every: float = 0.2) -> None:
    """Exit this worker process when its parent dies (it is re-parented: getppid changes)."""
    while os.getppid() == parent_pid:
        time.sleep(every)
    os._exit(1)


def fly_task(task: Task, single_thread: bool = True):
    """Fly one task; returns (task, flight, generated hash). A FlightError gives its partial flight."""
    from moth.controller.tracker import FlightError, fly
    from moth.generated import SOURCE_HASH
    from moth.model import params

    if single_thread:
        _init_worker()
    treatment, abdomen = task.group.split("-")
    try:
        flight = fly(params(treatment, abdomen), seed=task.seed, **dict(task.fly_kwargs))
    except FlightError as exc:
        flight = exc.flight
    return task, flight, SOURCE_HASH


def _existing(out, tasks, fly_kwargs, log):
    """Split tasks into done (file loads and matches) and todo; report bad files by name.

    Raises ValueError (naming the files) if a kept file records other settings.
    """
    from moth.flight import ResultFileError, load_flight
    from moth.io import remove_temporaries

    done, todo, rerun, failed, other = [], [], [], 0, []
    for t in tasks:
        path = flight_path(out, t.group, t.run)
        remove_temporaries(path)  # left by a killed sweep: never a result
        if not path.exists():
            todo.append(t)
            continue
        try:
            f = load_flight(path)
        except ResultFileError as exc:
            log(f"moth sweep: {exc}; flying it again")
            rerun.append(str(path))
            todo.append(t)
            continue
        if f.params.group != t.group or f.seed != t.seed:
            log(f"moth sweep: result file {path} belongs to another flight (group {f.params.group}, "
                f"seed {f.seed}); flying it again")
            rerun.append(str(path))
            todo.append(t)
            continue
        diffs = check_settings(f.settings, fly_kwargs)
        if diffs:
            other.append(f"{path} ({'; '.join(diffs)})")
            continue
        done.append(t)
        failed += not f.complete
    if other:
        more = f"; and {len(other) - 3} more" if len(other) > 3 else ""
        raise ValueError(f"{len(other)} result file(s) in {out} were flown with other settings: "
                         f"{'; '.join(other[:3])}{more}. Use the same options to resume, or "
                         "another output folder (nothing was changed)")
    return done, todo, rerun, failed


def _executor(workers: int, dask):
    """A context manager yielding (submit, as_completed) for the chosen backend."""
    import contextlib

    @contextlib.contextmanager
    def local():
        yield _Lazy, lambda fs: iter(fs)

    @contextlib.contextmanager
    def pool():
        import concurrent.futures as cf
        import multiprocessing as mp

        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                    initializer=_init_worker, initargs=(os.getpid(),))
        try:
            yield (lambda t: ex.submit(fly_task, t)), cf.as_completed
        finally:
            ex.shutdown(wait=True, cancel_futures=True)

    @contextlib.contextmanager
    def dask_client():
        import distributed

        cluster = None
        if dask == "local":
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                               processes=True, dashboard_address=None)
            client = distributed.Client(cluster)
        else:
            try:
                client = distributed.Client(dask, timeout=30)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ValueError(f"dask: cannot connect to scheduler {dask!r} ({exc})") from None
        try:
            yield (lambda t: client.submit(fly_task, t, pure=False)), distributed.as_completed
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    if dask:
        return dask_client()
    return local() if workers == 1 else pool()


class _Lazy:
    """A 'future' of the in-process backend: the flight is flown when its result is asked for."""

    def __init__(self, task):
        self.task = task

    def result(self):
        return fly_task(self.task, single_thread=False)


def _acquire_lock(path: pathlib.Path, out):
    """Hold an exclusive lock on ``path`` (created), which the finished sweep removes.

    Because the file is unlinked on completion, a lock taken on a file that was
    unlinked meanwhile is worthless: retry until the locked file is the one at ``path``.
    """
    while True:
        lock = open(path, "a")  # noqa: SIM115 - held for the whole sweep
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            raise ValueError(f"output folder {out}: another sweep is running there") from None
        try:
            same = os.stat(path).st_ino == os.fstat(lock.fileno()).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return lock
        lock.close()


def run_sweep(out, runs: int = 40, duration: float = 10.0, samples: int = 2500, groups=None,
              workers: int | None = None, dask: str | None = None, seed: int = 0,
              screen_steps: int | None = None, horizon: float = 0.02, execute: float = 0.25,
              mid_steps: int | None = None, tol: float | None = None, box=None,
              progress: bool = True,
              command: str | None = None, log=None) -> SweepResult:
    """Fly (or resume) the study into ``out``.

    Parameters
    ----------
    out : path
        Study folder (created).
    runs : int
        Flights per group, ≥ 1 (paper: 40).
    duration : float
        Flight time [s] (paper: 10).
    samples : int
        Controls drawn per re-plan (paper: 2500).
    groups : str or sequence of str, optional
        Subset of :data:`moth.model.GROUPS` (comma-separated or a list); default all eight.
    workers : int, optional
        Flights at a time; default the number of cores.
    dask : {None, "local"} or str
        None: local process pool; "local": a dask LocalCluster; else a scheduler address.
    seed : int
        Study seed, ≥ 0; flight seeds come from it (:func:`flight_seed`).
    screen_steps, mid_steps : int, optional
        Steps per horizon of the selection's tiers; default
        :data:`moth.controller.selection.SCREEN_STEPS` and :data:`moth.controller.selection.MID_STEPS`.
    tol : float, optional
        Tolerance of the accurate setting; default :data:`moth.engine.integrate.ACCURATE_TOL`.
    horizon, execute
        Passed to :func:`moth.controller.tracker.fly`.
    box : str or moth.controller.boxes.ControlBox, optional
        Control box: a preset name (``"paper-text"``, the default, or ``"authors-code"``)
        or a box (:func:`moth.controller.boxes.control_box`); recorded in the manifest and in every
        result file, and part of the study's settings (docs/decisions.md §D7).
    progress : bool
        Show progress on stderr (flights done / total, with ETA): a tqdm bar on a
        terminal, plain lines otherwise (:func:`moth.progress.progress`).
    command : str, optional
        Command line recorded in the manifest (default ``sys.argv``).
    log : callable, optional
        Where messages go (default: print to stderr).

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        Unknown group, runs ≤ 0, a bad option or box, an unwritable output folder, a study
        in ``out`` with other settings (in its manifest or in a result file), another
        sweep running in ``out``.
    """
    from moth.controller.boxes import control_box
    from moth.controller.selection import MID_STEPS, SCREEN_STEPS
    from moth.engine.integrate import ACCURATE_TOL
    from moth.generated import SOURCE_HASH

    t0 = time.perf_counter()
    box = control_box(box)
    log = log or (lambda msg: print(msg, file=sys.stderr))
    groups = _groups(groups)
    if workers is None:
        workers = os.cpu_count() or 1
    runs, duration, samples, workers, seed, screen_steps = _check_options(
        runs, duration, samples, workers, seed, SCREEN_STEPS if screen_steps is None else screen_steps)
    if dask is not None and not (dask == "local" or "://" in str(dask)):
        raise ValueError(f"dask: expected 'local' or a scheduler address like tcp://host:8786, "
                         f"got {dask!r}")
    from moth import validate

    mid_steps = MID_STEPS if mid_steps is None else validate.integer("mid_steps", mid_steps, low=1)
    tol = ACCURATE_TOL if tol is None else validate.number("tol", tol, low=0, high=1,
                                                             low_open=True, high_open=True)
    from moth.model import params

    for g in groups:  # every flight's options, before any flight starts
        validate.flight_arguments(params(*g.split("-")), duration, samples, horizon, execute, 0,
                                  None, screen_steps)
    out = _prepare_out(out)
    lock = _acquire_lock(out / ".sweep.lock", out)
    try:
        return _sweep(out, groups, runs, duration, samples, workers, dask, seed, screen_steps,
                      horizon, execute, mid_steps, tol, box, progress, command, log, t0,
                      SOURCE_HASH)
    finally:
        # Unlinked while still locked: a sweep that opened this file meanwhile finds it
        # unlinked once it gets the lock and retries on a fresh one (_acquire_lock).
        (out / ".sweep.lock").unlink(missing_ok=True)
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()


def _sweep(out, groups, runs, duration, samples, workers, dask, seed, screen_steps, horizon,
           execute, mid_steps, tol, box, progress, command, log, t0, source_hash):
    fly_kwargs = {"duration": duration, "samples": samples, "horizon": float(horizon),
                  "execute": float(execute), "screen_steps": screen_steps, "mid_steps": mid_steps,
                  "tol": tol, "box": box}
    study = {"seed": seed, **{k: fly_kwargs[k] for k in STUDY_KEYS if k in fly_kwargs},
             "box": box.as_dict(), "generated_hash": source_hash}
    from moth.io import remove_temporaries

    remove_temporaries(out / "manifest.json")
    old = _check_resume(out, study)
    tasks = plan(groups, runs, seed, fly_kwargs)
    done, todo, rerun, failed = _existing(out, tasks, fly_kwargs, log)
    manifest = {
        "format": _FORMAT,
        "command": command if command is not None else " ".join(["moth"] + sys.argv[1:]),
        "options": {"runs": runs, "groups": groups, "workers": workers, "dask": dask,
                    **fly_kwargs, "box": box.as_dict(), "seed": seed},
        "study": study,
        "versions": _versions(),
        "generated_hash": source_hash,
        "layout": "flights/<group>/run-<NNN>.nc",
        "seeding": "SeedSequence(seed, spawn_key=(moth.model.GROUPS.index(group), run))"
                   ".generate_state(1, uint64)[0]",
        "created": (old or {}).get("created", time.strftime("%Y-%m-%dT%H:%M:%S%z")),
        "history": (old or {}).get("history", []),
        "status": "running",
    }
    _write_manifest(out, manifest)

    from moth.flight import save_flight
    from moth.progress import progress as make_progress

    bar = make_progress(len(tasks), "sweep", unit="flight", initial=len(done), enabled=progress)
    flown = 0
    try:
        if todo:
            with _executor(workers, dask) as (submit, as_completed):
                futures = [submit(t) for t in todo]
                for fut in as_completed(futures):
                    task, flight, worker_hash = fut.result()
                    if worker_hash != source_hash:
                        raise ValueError(f"worker generated-code hash {worker_hash[:12]}… differs "
                                         f"from this process's {source_hash[:12]}…: install the "
                                         "same moth on every worker")
                    save_flight(flight, flight_path(out, task.group, task.run))
                    flown += 1
                    failed += not flight.complete
                    if not flight.complete:
                        log(f"moth sweep: {task.group} run {task.run} failed (all samples diverged "
                            f"at t = {flight.times[-1]:.3f} s); saved with complete = False")
                    bar.update(1)
    finally:
        bar.close()
        wall = time.perf_counter() - t0
        manifest["history"].append({"command": manifest["command"],
                                    "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                                    "flown": flown, "skipped": len(done), "rerun": rerun,
                                    "wall_time_s": round(wall, 3)})
        manifest["status"] = "complete" if flown == len(todo) else "interrupted"
        manifest["total"] = len(tasks)
        manifest["failed"] = failed
        _write_manifest(out, manifest)
    return SweepResult(out=out, total=len(tasks), skipped=len(done), flown=flown, failed=failed,
                       rerun=rerun, wall_time=time.perf_counter() - t0)
