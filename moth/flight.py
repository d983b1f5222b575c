"""A flight and its result file: self-describing NetCDF-4 (HDF5) through xarray.

A flight file holds every per-re-plan array with its units, all parameters,
the controller settings, the seed, the package version and the hash of the
generated code. Files are written atomically (:mod:`moth.io`).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np

from moth import __version__, metrics
from moth.generated import SOURCE_HASH
from moth.io import ResultFileError, atomic_write
from moth.model import Params

__all__ = ["Flight", "ResultFileError", "load_flight", "save_flight"]

_STATE = ["x", "y", "theta", "phi", "xd", "yd", "thetad", "phid"]
_STATE_UNITS = "cm, cm, rad, rad, cm/s, cm/s, rad/s, rad/s"
_CONTROL = ["F", "alpha", "tau_abdo", "tau_wing"]


@dataclasses.dataclass
class Flight:
    """A flight: n re-plans.

    Attributes
    ----------
    times : (n + 1,) s — re-plan times; ``states[k]`` is the state at ``times[k]``.
    states : (n + 1, 8) — executed states (the initial state first).
    controls : (n, 4) — chosen controls (F [dyn], α [rad], τ_abdo, τ_wing [dyn·cm]).
    predicted : (n, 8) — each re-plan's predicted state at the horizon's end.
    goal : (n, 8) — the goal at the horizon's end (φ entries NaN: not a goal).
    loss : (n,) — loss of the chosen control.
    diverged : (n,) int — samples of the re-plan that diverged.
    tracking_error, work, cost_of_transport : (n,) — metrics per 20 ms interval.
    params : Params; settings : dict; seed : int; wall_time : s.
    """

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    predicted: np.ndarray
    goal: np.ndarray
    loss: np.ndarray
    diverged: np.ndarray
    tracking_error: np.ndarray
    work: np.ndarray
    cost_of_transport: np.ndarray
    params: Params
    settings: dict
    seed: int
    wall_time: float = 0.0
    complete: bool = True

    def summary(self) -> dict:
        """Mean and median tracking error and cost of transport, and wall time."""
        te = metrics.summary(self.tracking_error)
        cot = metrics.summary(self.cost_of_transport)
        return {
            "group": self.params.group, "seed": self.seed, "replans": len(self.loss),
            "tracking_error_mean": te["mean"], "tracking_error_median": te["median"],
            "cost_of_transport_mean": cot["mean"], "cost_of_transport_median": cot["median"],
            "cost_of_transport_nonfinite": cot["n_nonfinite"],
            "wall_time_s": self.wall_time, "complete": self.complete,
        }



def _dataset(flight):
    import xarray as xr

    n = len(flight.loss)
    ds = xr.Dataset(
        {
            "states": (("time", "state"), flight.states, {"units": _STATE_UNITS,
                                                           "long_name": "executed state"}),
            "controls": (("replan", "control"), flight.controls,
                         {"units": "dyn, rad, dyn*cm, dyn*cm", "long_name": "chosen controls"}),
            "predicted": (("replan", "state"), flight.predicted,
                          {"units": _STATE_UNITS, "long_name": "predicted state at the horizon's end"}),
            "goal": (("replan", "state"), flight.goal,
                     {"units": _STATE_UNITS, "long_name": "goal at the horizon's end (phi: none)"}),
            "loss": (("replan",), flight.loss, {"units": "1", "long_name": "loss of eq. 3"}),
            "diverged": (("replan",), flight.diverged, {"units": "samples"}),
            "tracking_error": (("replan",), flight.tracking_error,
                               {"units": "1", "long_name": "non-dimensional tracking error (eq. 4)"}),
            "work": (("replan",), flight.work, {"units": "erg", "long_name": "work (eq. 5)"}),
            "cost_of_transport": (("replan",), flight.cost_of_transport,
                                  {"units": "1", "long_name": "cost of transport (eq. 6)"}),
        },
        coords={
            "time": ("time", flight.times, {"units": "s"}),
            "replan": ("replan", np.arange(n)),
            "state": ("state", _STATE),
            "control": ("control", _CONTROL),
        },
        attrs={
            "title": "moth flight",
            "moth_version": __version__,
            "generated_hash": SOURCE_HASH,
            "group": flight.params.group,
            "seed": int(flight.seed),
            "complete": int(bool(flight.complete)),
            "wall_time_s": float(flight.wall_time),
            "params_json": json.dumps(flight.params.as_dict(), sort_keys=True),
            "settings_json": json.dumps(flight.settings, sort_keys=True),
            "summary_json": json.dumps(flight.summary(), sort_keys=True),
        },
    )
    return ds


def save_flight(flight, path) -> pathlib.Path:
    """Write a :class:`Flight` to ``path`` (NetCDF-4), atomically."""
    ds = _dataset(flight)
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))


def load_flight(path):
    """Read a flight file back into a :class:`Flight`.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ResultFileError
        If it is truncated, corrupt or not a moth flight file (the message names it).
    """
    import xarray as xr

    from moth.model import params as make_params

    path = pathlib.Path(path)
    if not path.exists():
        raise FileNotFoundError(f"result file {path} does not exist")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception as exc:  # h5py/xarray raise many kinds for a damaged file
        raise ResultFileError(f"result file {path} is truncated or corrupt ({type(exc).__name__}: "
                              f"{exc})") from None
    if ds.attrs.get("title") != "moth flight":
        raise ResultFileError(f"result file {path} is not a moth flight file")
    try:
        pd = json.loads(ds.attrs["params_json"])
        fields = {k: v for k, v in pd.items()
                  if k not in ("m1", "m2", "I1", "I2", "L3", "beta_rest", "body_length")}
        p = make_params(**fields)
        return Flight(
            times=ds["time"].values, states=ds["states"].values, controls=ds["controls"].values,
            predicted=ds["predicted"].values, goal=ds["goal"].values, loss=ds["loss"].values,
            diverged=ds["diverged"].values, tracking_error=ds["tracking_error"].values,
            work=ds["work"].values, cost_of_transport=ds["cost_of_transport"].values,
            params=p, settings=json.loads(ds.attrs["settings_json"]), seed=int(ds.attrs["seed"]),
            wall_time=float(ds.attrs["wall_time_s"]), complete=bool(ds.attrs["complete"]))
    except (KeyError, ValueError, json.JSONDecodeError) as exc:
        raise ResultFileError(f"result file {path}: missing or bad field ({exc})") from None
