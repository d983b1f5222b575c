"""Figures: one Fig. A2 panel function (degrees), and no library function switches the backend."""

import ast
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _flight(n=20):
    from moth.flight import Flight
    from moth.model import params

    t = np.arange(n + 1) * 0.005
    states = np.zeros((n + 1, 8))
    states[:, 1] = np.sin(t)
    states[:, 2] = math.pi / 2 + 0.1 * t
    states[:, 3] = 3 * math.pi / 2 + 0.2 * t
    z = np.zeros(n)
    return Flight(times=t, states=states, controls=np.zeros((n, 4)), predicted=states[1:],
                  goal=np.zeros((n, 8)), loss=z, diverged=z.astype(np.int64),
                  refined=np.full(n, 8), tracking_error=z + 0.1, work=z + 1.0,
                  cost_of_transport=z + 2.0, params=params(), settings={"horizon": 0.02},
                  seed=1)


def test_flight_panels_are_in_degrees():
    from moth.plots import PANELS, flight_panels

    f = _flight()
    fig = flight_panels(f)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == [p[0] for p in PANELS]
    assert labels[2:] == ["θ [deg]", "φ [deg]", "φ − θ − 180° [deg]"]
    np.testing.assert_allclose(fig.axes[2].lines[0].get_ydata(), np.degrees(f.states[:, 2]))
    flex = np.degrees(f.states[:, 3] - f.states[:, 2] - math.pi)
    np.testing.assert_allclose(fig.axes[4].lines[0].get_ydata(), flex)


def test_report_timeseries_draws_the_same_panels(tmp_path, monkeypatch):
    import moth.plots
    from moth.study import figures

    calls = []
    real = moth.plots.draw_panels
    monkeypatch.setattr(moth.plots, "draw_panels", lambda axes, f, **kw: calls.append(f) or
                        real(axes, f, **kw))
    f = _flight()
    out = figures.timeseries({"fa": f, "ua": f}, "regular", tmp_path / "a2.png")
    assert out.read_bytes()[:4] == b"\x89PNG" and calls == [f, f]


def test_library_figures_keep_the_users_backend(tmp_path):
    """Drawing every kind of figure leaves matplotlib's backend as the user set it.

    (python-control imports pyplot itself, so the check is on the backend, not on pyplot;
    the library's own code is checked for pyplot below.)"""
    code = f"""
import sys
sys.path.insert(0, {str(ROOT / 'tests')!r})
import matplotlib
matplotlib.use("svg")
import numpy as np, pandas as pd
from test_figures import _flight
from moth.plots import flight_panels
from moth.study import figures
from moth.modal import linear_model
from moth.modal.figures import write_figures
from moth.experiment.stiffness import fit_kappa, plot_fit
f = _flight()
flight_panels(f, {str(tmp_path / 'a.png')!r})
figures.timeseries({{"fa": f}}, "regular", {str(tmp_path / 'b.png')!r})
write_figures(linear_model(), {str(tmp_path / 'modal')!r})
table = pd.DataFrame({{"frequency_hz": [0.2, 1, 5, 10, 20], "kappa": [1.0, 2, 3, 4, 6]}})
plot_fit(table, fit_kappa(table.frequency_hz, table.kappa))
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
"""
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path)


def test_no_backend_switch_or_pyplot_in_the_library():
    for path in sorted((ROOT / "moth").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names]
                mod = getattr(node, "module", None) or ""
                assert "matplotlib.pyplot" not in names and mod != "matplotlib.pyplot", path
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "use" and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "matplotlib"):
                raise AssertionError(f"{path}: matplotlib.use() in the library")
