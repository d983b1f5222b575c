"""A flight, as data: the :class:`Flight` record, its xarray Dataset and its result file.

:meth:`Flight.to_xarray` gives an :class:`xarray.Dataset` with one variable
per state, control, predicted state, goal and metric, each with a CF
``units`` attribute (UDUNITS strings: ``cm``, ``rad``, ``cm s-1``, ``dyn``,
``dyn cm``, ``erg``, ``1``):

* the executed states ``x … phid`` over ``time`` [s], the re-plan times;
* everything decided per re-plan over ``replan_time`` [s], the time each
  re-plan starts: the controls ``F, alpha, tau_abdo, tau_wing``, the predicted
  state and the goal at the horizon's end (``predicted_x …``, ``goal_x …``;
  the coordinate ``horizon_end_time`` says when that is), ``loss``,
  ``diverged``, ``refined`` and the metrics ``tracking_error``, ``work``,
  ``cost_of_transport``.

The configuration the flight was flown with
(:class:`moth.configuration.Configuration`) is the attribute ``configuration_json``
(its name also as ``configuration``); the parameters the flight integrated and
its settings are also scalar attributes, for reading without moth
(``param_kappa``, ``setting_samples``, …; derived values as ``derived_m2`` …);
only nested settings are JSON (``setting_weights_json``, ``setting_box_json``). The
result file is that Dataset as NetCDF-4 (h5netcdf), written atomically
(:mod:`moth.io`); :func:`load_flight` reads it back exactly, parameter
overrides included. Files of the first format (one ``states`` matrix, JSON
parameters), and files without a configuration (its configuration is rebuilt
from their parameters and settings: :func:`recorded_configuration`), still load.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np

from moth import __version__, metric_table, metrics
from moth.configuration import Configuration, Initial, from_dict
from moth.controller.boxes import control_box
from moth.controller.settings import Settings
from moth.dynamics import CONTROL_UNITS, STATE_UNITS
from moth.flight_checks import param_differences, problems, recorded_settings
from moth.generated import CONTROL_NAMES, SOURCE_HASH, STATE_NAMES
from moth.io import ResultFileError, atomic_write
from moth.model import Params
from moth.model import params as make_params

__all__ = ["FORMAT", "Flight", "from_xarray", "load_flight",
           "recorded_configuration", "save_flight"]

#: Version of the result-file layout written by :func:`save_flight`.
FORMAT = 2
_TITLE = "moth flight"
_DERIVED = ("m1", "m2", "I1", "I2", "L3", "beta_rest", "body_length")
_STATE_LONG = {"x": "joint x position", "y": "joint y position",
               "theta": "head-thorax angle from +x", "phi": "abdomen angle from +x",
               "xd": "joint x velocity", "yd": "joint y velocity",
               "thetad": "head-thorax angular velocity", "phid": "abdomen angular velocity"}
_CONTROL_LONG = {"F": "wing force", "alpha": "wing force angle from the head-thorax axis",
                 "tau_abdo": "abdominal torque", "tau_wing": "wing torque"}
#: Per-re-plan variables other than controls, predicted state and goal: (units, long name);
#: the metrics' come from the metric table (:data:`moth.metric_table.REPLAN_METRICS`).
_PER_REPLAN = {
    "loss": ("1", "loss of eq. 3 of the chosen control"),
    "diverged": ("1", "samples of the re-plan that diverged"),
    "refined": ("1", "samples integrated at the accurate setting in the re-plan"),
    "planner_loss": ("1", ("the planner's own estimate of the loss of eq. 3 of the chosen "
                           "control (equal to loss for the certified random sampling)")),
    "rollouts": ("1", "horizon rollouts the planner spent in the re-plan"),
    **{m.name: (m.units, m.definition) for m in metric_table.REPLAN_METRICS},
}
_RECREATE = ("re-create it with `moth fly` (the same --treatment, --abdomen, --seed and options) "
             "or, for a study, run `moth sweep` again on its folder (it re-flies unreadable files)")


@dataclasses.dataclass
class Flight:
    """A flight: n re-plans.

    Attributes
    ----------
    times : (n + 1,) s — re-plan times; ``states[k]`` is the state at ``times[k]``.
    states : (n + 1, 8) — executed states (the initial state first), in the order of
        :data:`moth.generated.STATE_NAMES` [cm, rad, cm/s, rad/s].
    controls : (n, 4) — chosen controls (F [dyn], α [rad], τ_abdo, τ_wing [dyn·cm]).
    predicted : (n, 8) — each re-plan's predicted state at the horizon's end.
    goal : (n, 8) — the goal at the horizon's end (φ entries NaN: not a goal).
    loss : (n,) — loss of the chosen control.
    diverged : (n,) int — samples (rollouts) of the re-plan that diverged: for the random
        sampling, those integrated at the accurate setting that were not finite there (a
        sample that a cheap tier's interval puts above the winner is not integrated
        accurately and not counted, so this is all the diverging samples only without cheap
        tiers); for a heuristic planner, its rollouts that were not finite.
    refined : (n,) int — samples of the re-plan integrated at the accurate setting.
    tracking_error, work, cost_of_transport : (n,) — metrics per interval
        (1, erg, 1).
    params : Params — the parameters integrated: ``config.model`` (derived when not given;
        refused if it differs).
    settings : dict — duration and the controller's settings, flat, as files record them
        (:func:`moth.flight_checks.recorded_settings` of the configuration and the duration when not given).
    seed : int; wall_time : s; complete : bool.
    config : moth.configuration.Configuration — everything that decided the flight (rebuilt
        from ``params`` and ``settings`` for files recorded without one).
    duration : float — the flight time asked for [s] (``settings["duration"]`` when not given).
    planner_loss : (n,) — the planner's own estimate of the loss of its chosen control
        (``loss`` is the accurate one; the two are equal for the certified random sampling).
        Files without it: ``loss``.
    rollouts : (n,) int — horizon rollouts the planner spent per re-plan. Files without it:
        the samples per re-plan.
    engine : str or None — the floating-point bits it was flown with
        (:func:`moth.engine.fingerprint.engine_bits`; file attribute ``engine_bits``): a flight
        re-flies to the bit only where that value is the machine's. None: not recorded (files
        made before it, flights built by hand).
    """

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    predicted: np.ndarray
    goal: np.ndarray
    loss: np.ndarray
    diverged: np.ndarray
    refined: np.ndarray
    tracking_error: np.ndarray
    work: np.ndarray
    cost_of_transport: np.ndarray
    params: Params = None
    settings: dict = None
    seed: int = 0
    wall_time: float = 0.0
    complete: bool = True
    config: object = None
    duration: float = None
    planner_loss: np.ndarray = None
    rollouts: np.ndarray = None
    engine: str = None
    _summary: dict = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        # one source of truth: the configuration, the duration and the seed, and the arrays;
        # the parameters and the flat settings follow from them (files before configurations
        # give the other way round: their configuration is rebuilt from what they record)
        if self.config is None:
            if self.params is None or self.settings is None:
                raise ValueError("flight: expected a configuration (config=...) or the "
                                 "parameters and settings of a file without one")
            self.config = recorded_configuration(self.params, self.settings, self.states)
        if self.params is None:
            self.params = self.config.model
        elif self.params != self.config.model:
            raise ValueError("flight: params differ from the configuration's model; give the "
                             "configuration alone (params are config.model)")
        if self.settings is None:
            if self.duration is None:
                raise ValueError("flight: expected the duration with a configuration")
            self.settings = recorded_settings(self.config, self.duration)
        if self.duration is None:
            self.duration = float(self.settings.get("duration", math.nan))
        if self.planner_loss is None:
            self.planner_loss = np.array(self.loss, dtype=np.float64, copy=True)
        if self.rollouts is None:
            self.rollouts = np.full(len(self.loss), int(self.settings.get("samples", 0)),
                                    dtype=np.int64)

    @property
    def planner(self) -> str:
        """The planner's name (``config.controller.planner``;
        :data:`moth.controller.planners.PLANNERS`)."""
        return self.config.controller.planner

    def summary(self) -> dict:
        """Every per-flight metric, the refined samples, the wall time.

        Returns
        -------
        dict
            ``group``, ``seed``, ``replans``, every metric of
            :data:`moth.metric_table.FLIGHT_METRICS` by name (``tracking_error_mean``, …),
            ``cost_of_transport_nonfinite``, ``refined_min``, ``refined_median``,
            ``refined_max`` (samples per re-plan at the accurate setting; NaN for a flight
            without re-plans), ``wall_time_s``, ``complete``.

        Notes
        -----
        Computed once per flight (a flight's arrays are not changed after it is made; the
        result file and ``moth fly`` both read it); each call returns a copy.
        """
        if self._summary is None:
            self._summary = self._compute_summary()
        return dict(self._summary)

    def _compute_summary(self) -> dict:
        ref = np.asarray(self.refined)
        return {
            "group": self.params.group, "seed": self.seed, "replans": len(self.loss),
            **metric_table.compute(self),
            "cost_of_transport_nonfinite": metrics.summary(self.cost_of_transport)["n_nonfinite"],
            "refined_min": int(ref.min()) if ref.size else math.nan,
            "refined_median": float(np.median(ref)) if ref.size else math.nan,
            "refined_max": int(ref.max()) if ref.size else math.nan,
            "wall_time_s": self.wall_time, "complete": self.complete,
        }

    def tracking_error_of(self, definition: str = "horizon-end") -> np.ndarray:
        """Tracking error under a named definition (:data:`moth.metrics.TRACKING_ERROR_DEFINITIONS`).

        ``"horizon-end"`` is the recorded per-re-plan series (n,); ``"authors-matlab"`` is
        evaluated on the executed states against the configuration's goal at the same
        instants, on the goal's clock (n + 1,; :func:`moth.metric_table.goal_at_instants`).
        Dimensionless (body lengths; docs/decisions.md §D14).
        """
        if definition == "horizon-end":
            return np.asarray(self.tracking_error)
        return metrics.tracking_error_by(definition, self.times, self.states, self.predicted,
                                         self.goal, self.params.body_length,
                                         metric_table.goal_at_instants(self))

    @property
    def box(self):
        """The control box the flight was flown with (:class:`moth.controller.boxes.ControlBox`)."""
        return control_box(self.settings["box"])

    def to_xarray(self):
        """The flight as an :class:`xarray.Dataset` (see the module docstring).

        Returns
        -------
        xarray.Dataset
        """
        import xarray as xr

        replan = np.asarray(self.times)[:len(self.loss)]
        horizon = float(self.settings.get("horizon", math.nan))
        data = {}
        for i, name in enumerate(STATE_NAMES):
            data[name] = ("time", self.states[:, i],
                          {"units": STATE_UNITS[name], "long_name": f"executed {_STATE_LONG[name]}"})
        for i, name in enumerate(CONTROL_NAMES):
            data[name] = ("replan_time", self.controls[:, i],
                          {"units": CONTROL_UNITS[name],
                           "long_name": f"chosen {_CONTROL_LONG[name]}, held over the horizon"})
        for i, name in enumerate(STATE_NAMES):
            data[f"predicted_{name}"] = (
                "replan_time", self.predicted[:, i],
                {"units": STATE_UNITS[name],
                 "long_name": f"predicted {_STATE_LONG[name]} at the horizon's end"})
        for i, name in enumerate(STATE_NAMES):
            note = " (not a goal: NaN)" if name in ("phi", "phid") else ""
            data[f"goal_{name}"] = ("replan_time", self.goal[:, i],
                                    {"units": STATE_UNITS[name],
                                     "long_name": f"goal {_STATE_LONG[name]} at the horizon's "
                                                  f"end{note}"})
        for name, (units, long) in _PER_REPLAN.items():
            data[name] = ("replan_time", np.asarray(getattr(self, name)),
                          {"units": units, "long_name": long})
        coords = {
            "time": ("time", np.asarray(self.times, dtype=np.float64),
                     {"units": "s", "standard_name": "time", "axis": "T",
                      "long_name": "re-plan time (the state is the executed state then)"}),
            "replan_time": ("replan_time", replan.astype(np.float64),
                            {"units": "s", "long_name": "time the re-plan starts"}),
            "horizon_end_time": ("replan_time", replan + horizon,
                                 {"units": "s", "long_name": "end of the re-plan's horizon"}),
        }
        return xr.Dataset(data, coords=coords, attrs=self._attrs())

    def _attrs(self) -> dict:
        attrs = {
            "title": _TITLE, "Conventions": "CF-1.8", "moth_format": FORMAT,
            "moth_version": __version__, "generated_hash": SOURCE_HASH,
            "decisions": "docs/decisions.md (the settlements of the paper's open points)",
            "group": self.params.group, "seed": int(self.seed),
            "complete": int(bool(self.complete)), "wall_time_s": float(self.wall_time),
            "control_box": self.box.name,
            "control_box_json": json.dumps(self.box.as_dict(), sort_keys=True),
            "tracking_error_definition": "horizon-end",
            "tracking_error_definitions_json": json.dumps(metrics.TRACKING_ERROR_DEFINITIONS),
            "cost_of_transport_definition": metrics.COST_OF_TRANSPORT_DEFINITION,
            "configuration": self.config.name,
            "configuration_json": self.config.to_json(),
            "planner": self.planner,
        }
        if self.engine:
            attrs["engine_bits"] = str(self.engine)
        for f in dataclasses.fields(self.params):
            v = getattr(self.params, f.name)
            if v is None:
                continue  # an override that is not set
            attrs[f"param_{f.name}"] = int(v) if isinstance(v, bool) else v
        for name in _DERIVED:
            attrs[f"derived_{name}"] = float(getattr(self.params, name))
        for k, v in self.settings.items():
            if isinstance(v, (bool, int, float, str, np.integer, np.floating)):
                attrs[f"setting_{k}"] = int(v) if isinstance(v, bool) else v
            else:
                attrs[f"setting_{k}_json"] = json.dumps(v, sort_keys=True)
        for k, v in self.summary().items():
            if k not in ("group", "seed", "complete"):
                attrs[f"summary_{k}"] = v
        return attrs


def _py(v):
    """A NetCDF attribute value as a plain Python scalar."""
    return v.item() if isinstance(v, np.generic) else v


def _flag(name: str, value) -> bool:
    """A boolean attribute as written (an integer 0 or 1, or a bool); anything else is refused.

    Strict on purpose: ``bool("False")`` is True, so a string is never read as a flag.
    """
    value = _py(value)
    if isinstance(value, (bool, int)) and value in (0, 1):
        return bool(value)
    raise ValueError(f"attribute {name}: expected 0 or 1, got {value!r}")


def _params_from_attrs(attrs: dict) -> Params:
    fields = {f.name: f for f in dataclasses.fields(Params)}
    kw = {}
    for key, value in attrs.items():
        if not key.startswith("param_"):
            continue
        name = key.removeprefix("param_")
        if name not in fields:
            raise ValueError(f"unknown parameter attribute {key!r}")
        value = _py(value)
        if name == "drag":
            value = _flag(key, value)
        kw[name.removesuffix("_override")] = value
    missing = {f for f in fields if not f.endswith("_override")} - set(kw)
    if missing:
        raise KeyError(f"param_{min(missing)}")
    return make_params(kw.pop("treatment"), kw.pop("abdomen"), **kw)


def _settings_from_attrs(attrs: dict) -> dict:
    out = {}
    for key, value in attrs.items():
        if key.startswith("setting_"):
            name = key.removeprefix("setting_")
            if name.endswith("_json"):
                out[name.removesuffix("_json")] = json.loads(value)
            else:
                out[name] = _py(value)
    return out


def recorded_configuration(params: Params, settings: dict, states=None):
    """The configuration of a flight recorded without one (files before configurations).

    Its model is the recorded parameters (no scaling), its box and controller the recorded
    settings, its goal the one every such flight had (eq. 2, θ = π/2, A₁ = 5 cm), its initial
    velocities and position the first recorded state.
    """
    s, d = settings, Settings()
    tiers = {k: (0 if int(s.get(k, -1)) < 0 else int(s[k])) for k in ("screen_steps", "mid_steps")}
    controller = Settings(samples=int(s.get("samples", d.samples)),
                          horizon=float(s.get("horizon", d.horizon)),
                          execute=float(s.get("execute", d.execute)), tol=float(s.get("tol", d.tol)),
                          weights=tuple(sorted(s.get("weights", d.weight_dict).items())), **tiers)
    initial = Initial()
    if states is not None and len(states):
        y0 = np.asarray(states[0], dtype=float)
        initial = Initial(**{n: float(y0[i]) for i, n in ((0, "x"), (1, "y"), (4, "xd"), (5, "yd"),
                                                          (6, "thetad"), (7, "phid"))})
    box = control_box(s["box"]) if "box" in s else control_box(None)
    return Configuration(name="recorded", source="rebuilt from a result file's parameters and "
                         "settings", params=dataclasses.replace(params), initial=initial, box=box,
                         controller=controller)


def _config_from_attrs(attrs, params, settings, states):
    text = attrs.get("configuration_json")
    if text is None:
        return recorded_configuration(params, settings, states)
    return from_dict(json.loads(text), "configuration_json")


def from_xarray(ds) -> Flight:
    """The :class:`Flight` of a Dataset from :meth:`Flight.to_xarray` (or a flight file).

    Raises
    ------
    KeyError, ValueError
        A variable or attribute is missing or bad (the message names it).
    """
    def col(prefix):
        return np.stack([ds[f"{prefix}{n}"].values for n in STATE_NAMES], axis=-1)

    attrs = ds.attrs
    params, settings, states = _params_from_attrs(attrs), _settings_from_attrs(attrs), col("")
    config = _config_from_attrs(attrs, params, settings, states)
    differ = param_differences(params, config.model)
    if differ:
        raise ValueError("the recorded parameters disagree with the embedded configuration: "
                         + "; ".join(differ[:3]) + (f"; and {len(differ) - 3} more"
                                                    if len(differ) > 3 else ""))
    return Flight(
        times=ds["time"].values, states=states,
        controls=np.stack([ds[n].values for n in CONTROL_NAMES], axis=-1),
        predicted=col("predicted_"), goal=col("goal_"), loss=ds["loss"].values,
        diverged=ds["diverged"].values, refined=ds["refined"].values,
        tracking_error=ds["tracking_error"].values, work=ds["work"].values,
        cost_of_transport=ds["cost_of_transport"].values,
        params=params, settings=settings,
        seed=int(attrs["seed"]), wall_time=float(attrs["wall_time_s"]),
        complete=_flag("complete", attrs["complete"]),
        config=config,
        planner_loss=ds["planner_loss"].values if "planner_loss" in ds else None,
        rollouts=ds["rollouts"].values if "rollouts" in ds else None,
        engine=str(attrs["engine_bits"]) if "engine_bits" in attrs else None)


def _from_format1(ds) -> Flight:
    """A file of the first layout: ``states``/``controls`` matrices, parameters as JSON.

    That layout kept the derived masses, inertias and L3 but not which of them were
    overrides; a derived value that differs from the one its fields give was an
    override, and is restored as one. It had no ``refined``: the controller of that
    time refined ``refine`` samples per re-plan (all of them without screening).
    """
    pd = json.loads(ds.attrs["params_json"])
    fields = {k: v for k, v in pd.items() if k not in _DERIVED}
    p = make_params(**fields)
    for name in ("m1", "m2", "I1", "I2", "L3"):  # masses first: the inertias follow them
        if name in pd and pd[name] != getattr(p, name):
            p = p.replace(**{name: pd[name]})
    settings = json.loads(ds.attrs["settings_json"])
    n = ds.sizes["replan"]
    per = settings["samples"] if settings.get("screen_steps", -1) == -1 else settings["refine"]
    return Flight(
        times=ds["time"].values, states=ds["states"].values, controls=ds["controls"].values,
        predicted=ds["predicted"].values, goal=ds["goal"].values, loss=ds["loss"].values,
        diverged=ds["diverged"].values, refined=np.full(n, int(per), dtype=np.int64),
        tracking_error=ds["tracking_error"].values, work=ds["work"].values,
        cost_of_transport=ds["cost_of_transport"].values, params=p, settings=settings,
        seed=int(ds.attrs["seed"]), wall_time=float(ds.attrs["wall_time_s"]),
        complete=_flag("complete", ds.attrs["complete"]))


def save_flight(flight: Flight, path) -> pathlib.Path:
    """Write ``flight.to_xarray()`` to ``path`` (NetCDF-4, h5netcdf), atomically.

    The file is made in memory and written as bytes (:func:`moth.io.atomic_write`): HDF5
    never writes to the disk itself, so a full disk is one OSError naming ``path`` and
    leaves no partial file (HDF5 writing a file on a full disk crashes the process
    when the file is closed).

    Returns
    -------
    pathlib.Path
    """
    return atomic_write(path, _netcdf_bytes(flight.to_xarray()))


def _netcdf_bytes(ds) -> memoryview:
    """``ds`` as the bytes of a NetCDF-4 file (h5netcdf), made in memory.

    Under a dask.distributed client xarray would guard the in-memory buffer with a
    distributed lock keyed by the buffer object, which the scheduler cannot know: the
    write is done under dask's synchronous scheduler (a plain lock), as the data are
    in memory anyway.
    """
    import contextlib
    import sys

    guard = contextlib.nullcontext()
    if "dask" in sys.modules:
        import dask

        guard = dask.config.set(scheduler="synchronous")
    with guard:
        return ds.to_netcdf(engine="h5netcdf")


def recorded_engine(path) -> str | None:
    """The floating-point bits a flight file records (its ``engine_bits`` attribute, read
    alone: :mod:`moth.engine.fingerprint`); None for a file made before them.

    Raises
    ------
    ResultFileError
        The file cannot be opened as NetCDF-4 (named).
    """
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            bits = f.attrs.get("engine_bits")
    except (OSError, ValueError) as exc:
        raise ResultFileError(f"result file {path}: cannot be read ({exc}); expected a moth "
                              "flight file") from None
    return None if bits is None else str(bits)


def load_flight(path) -> Flight:
    """Read a flight file back into a :class:`Flight`, exactly as it was saved.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ResultFileError
        If it is truncated, corrupt, not a moth flight file, of a newer format or has a
        missing or bad field; the message names the file and how to re-create it.
    """
    import xarray as xr

    from moth.io import kind_of

    path = pathlib.Path(path)
    kind = kind_of(path, follow=True)
    if kind is None:
        raise FileNotFoundError(f"result file {path} does not exist")
    if kind != "a file":
        raise ResultFileError(f"result file {path} is {kind}; expected a moth flight file")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception as exc:  # noqa: BLE001 (h5py/xarray raise many kinds for a damaged file)
        raise ResultFileError(f"result file {path} is truncated or corrupt ({type(exc).__name__}: "
                              f"{exc}); {_RECREATE}") from None
    if ds.attrs.get("title") != _TITLE:
        raise ResultFileError(f"result file {path} is not a moth flight file")
    fmt = ds.attrs.get("moth_format", 1)
    flight = None
    try:
        if fmt == 1 and "states" in ds:
            flight = _from_format1(ds)
        elif fmt == FORMAT:
            flight = from_xarray(ds)
    except (KeyError, ValueError, TypeError, json.JSONDecodeError) as exc:
        raise ResultFileError(f"result file {path}: missing or bad field ({exc}); "
                              f"{_RECREATE}") from None
    except RecursionError:  # an attribute's JSON (the embedded configuration) nested too deeply
        from moth.validate import TOO_DEEP

        raise ResultFileError(f"result file {path}: an attribute is {TOO_DEEP}; "
                              f"{_RECREATE}") from None
    if flight is not None:

        found = problems(flight, ds.attrs if fmt == FORMAT else None)
        if found:
            more = f"; and {len(found) - 3} more" if len(found) > 3 else ""
            raise ResultFileError(f"result file {path} disagrees with itself: "
                                  f"{'; '.join(found[:3])}{more}; {_RECREATE}")
        return flight
    raise ResultFileError(f"result file {path} has moth_format {fmt!r}, which this moth "
                          f"({__version__}) cannot read (it reads 1 and {FORMAT}); upgrade moth "
                          f"or {_RECREATE}")
