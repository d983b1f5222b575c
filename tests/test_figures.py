"""Figures: one Fig. A2 panel function (degrees), and no library function switches the backend."""

import ast
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _flight(n=20, config=None, treatment="fa", interval=0.005):
    from moth.flight import Flight
    from moth.model import params

    t = np.arange(n + 1) * interval
    states = np.zeros((n + 1, 8))
    states[:, 1] = np.sin(t)
    states[:, 2] = math.pi / 2 + 0.1 * t
    states[:, 3] = 3 * math.pi / 2 + 0.2 * t
    controls = np.column_stack([np.linspace(0, 44300, n), np.linspace(0, 2 * math.pi, n),
                                np.linspace(-1e5, 1e5, n), np.linspace(1e5, -1e5, n)])
    if treatment in ("ua", "us"):
        controls[:, 3] = 0.0
    z = np.zeros(n)
    p = config.model if config is not None else params(treatment)
    return Flight(times=t, states=states, controls=controls, predicted=states[1:],
                  goal=np.zeros((n, 8)), loss=z, diverged=z.astype(np.int64),
                  refined=np.full(n, 8), tracking_error=z + 0.1, work=z + 1.0,
                  cost_of_transport=z + 2.0, params=p,
                  settings={"horizon": 0.02, "box": "paper-text"}, seed=1, config=config)


def test_flight_panels_are_in_degrees():
    from moth.plots import CONTROL_PANELS, PANELS, flight_panels

    f = _flight()
    fig = flight_panels(f)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == [p[0] for p in PANELS] + [p[0] for p in CONTROL_PANELS]
    assert labels[2:5] == ["θ [deg]", "φ [deg]", "φ − θ − 180° [deg]"]
    assert labels[5:] == ["F [dyn]", "α [deg]", "τ_abdo [dyn·cm]", "τ_wing [dyn·cm]"]
    np.testing.assert_allclose(fig.axes[2].lines[0].get_ydata(), np.degrees(f.states[:, 2]))
    flex = np.degrees(f.states[:, 3] - f.states[:, 2] - math.pi)
    np.testing.assert_allclose(fig.axes[4].lines[0].get_ydata(), flex)


def _goal_line(ax):
    (line,) = [ln for ln in ax.lines if ln.get_label().startswith("goal")]
    return line


def test_the_goal_drawn_is_the_flights_own_not_the_papers():
    """A flight aiming at θ = π/4 draws its goal at 45°, not the paper's 90° (issue 28: the
    code-2019 figures drew 90° over flights holding 45°); a hovering flight's goal y is 0."""
    from moth.configuration import configuration
    from moth.plots import flight_panels

    f = _flight(config=configuration("paper-2022", goal__theta=math.pi / 4))
    theta_ax = flight_panels(f).axes[2]
    line = _goal_line(theta_ax)
    np.testing.assert_allclose(line.get_ydata(), 45.0)
    assert line.get_label() == "goal θ = 45°"
    paper = _goal_line(flight_panels(_flight(config=configuration("paper-2022"))).axes[2])
    np.testing.assert_allclose(paper.get_ydata(), 90.0)
    hover = _flight(config=configuration("paper-2022", goal__task="hover"))
    y = _goal_line(flight_panels(hover).axes[1])
    np.testing.assert_array_equal(y.get_ydata(), 0.0)
    assert y.get_label() == "goal y = 0 (hover)"


def test_the_goal_drawn_runs_on_the_goals_clock():
    """code-2019's goal runs on a clock of its own (re-plan k aims at the flower at k · step):
    at the re-plan instants the drawn goal is the one the metrics compare each state with."""
    from moth.configuration import configuration
    from moth.metric_table import goal_at_instants
    from moth.plots import draw_panels, goal_states

    c = configuration("code-2019", goal__amplitude=7.0)
    f = _flight(200, config=c, interval=c.controller.horizon * c.controller.execute)
    np.testing.assert_array_equal(goal_states(f, f.times), goal_at_instants(f))
    from matplotlib.figure import Figure

    axes = Figure().subplots(5, 1)
    draw_panels(axes, f)
    line = _goal_line(axes[1])
    drawn = np.interp(f.times, line.get_xdata(), line.get_ydata())
    np.testing.assert_allclose(drawn, goal_at_instants(f)[:, 1], atol=0.02)
    # not the flower at the flight's own time (the clocks part: 5.0001 ms, 5.0505 ms)
    from moth.controller.goal import y_goal

    assert np.max(np.abs(drawn - y_goal(f.times, 7.0))) > 0.05
    assert line.get_label() == "goal y (eq. 2, A₁ = 7 cm, f₁ = 0.2 Hz)"
    np.testing.assert_allclose(_goal_line(axes[2]).get_ydata(), 45.0)


def test_moth_plot_draws_the_controls_with_the_box():
    from moth.plots import flight_panels

    f = _flight()
    fig = flight_panels(f)
    force, alpha, tau_abdo, tau_wing = fig.axes[5:]
    (held,) = [ln for ln in force.lines if ln.get_drawstyle() == "steps-post"]
    np.testing.assert_array_equal(held.get_xdata(), f.times)
    np.testing.assert_array_equal(held.get_ydata()[:-1], f.controls[:, 0])
    np.testing.assert_allclose(alpha.lines[0].get_ydata()[:-1], np.degrees(f.controls[:, 1]))
    np.testing.assert_array_equal(tau_wing.lines[0].get_ydata()[:-1], f.controls[:, 3])
    box = [ln for ln in tau_abdo.lines if ln.get_label() == "control box bounds (paper-text)"]
    assert len(box) == 1 and np.nanmin(box[0].get_ydata()) == -1e5
    assert np.nanmax(box[0].get_ydata()) == 1e5
    alpha_box = next(ln for ln in alpha.lines if ln.get_label().startswith("control box"))
    assert np.nanmax(alpha_box.get_ydata()) == 360.0
    ua = flight_panels(_flight(treatment="ua")).axes[8]
    assert "ua is underactuated" in ua.lines[0].get_label()
    assert not [ln for ln in force.lines if ln.get_label().startswith("its mean")]  # 0.1 s only


def test_the_controls_running_mean():
    """A flight of random controls is a band: F and the torques get their mean over 0.1 s
    (20 re-plans of 5 ms), α none."""
    from moth.plots import flight_panels

    f = _flight(100)
    f.controls[:, 0] = np.arange(100) % 2 * 1000.0        # 0, 1000, 0, …: the mean is 500
    force, alpha, tau_abdo, _ = flight_panels(f).axes[5:]
    (mean,) = [ln for ln in force.lines if ln.get_label() == "its mean over 0.1 s"]
    np.testing.assert_allclose(mean.get_ydata(), 500.0)
    np.testing.assert_allclose(mean.get_xdata(), f.times[10:91])   # centred on its 20 re-plans
    (ramp,) = [ln for ln in tau_abdo.lines if ln.get_label() == "its mean over 0.1 s"]
    np.testing.assert_allclose(ramp.get_ydata(), np.interp(ramp.get_xdata() - 0.0025, f.times[:-1],
                                                            f.controls[:, 2]), atol=1e-6)
    assert not [ln for ln in alpha.lines if ln.get_label().startswith("its mean")]


def test_titles_name_the_configuration_not_only_the_group(tmp_path, monkeypatch):
    """A kappa = 46000 variant of paper-2022 fa-regular reads differently from paper-2022
    itself, in moth plot's figure, in the study's Figs. A2/A3 and in the animation."""
    from matplotlib.figure import Figure

    from moth import animation
    from moth.configuration import configuration
    from moth.plots import flight_panels
    from moth.study import figures

    plain = _flight(config=configuration("paper-2022"))
    stiff = _flight(config=configuration("paper-2022", kappa=46000.0))
    assert flight_panels(plain).get_suptitle().startswith("paper-2022 · fa-regular, seed 1")
    title = flight_panels(stiff).get_suptitle()
    assert title.startswith("paper-2022+changes (kappa=46000) · fa-regular, seed 1")
    assert "control box paper-text" in title
    assert animation.snapshot(stiff, 0.0).get_suptitle().startswith(
        "paper-2022+changes (kappa=46000) · fa-regular, seed 1")
    made = []
    real = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: made.append(self) or
                        real(self, *a, **k))
    figures.timeseries({"fa": stiff}, "regular", tmp_path / "a2.png")
    assert made[-1].get_suptitle().startswith("paper-2022+changes (kappa=46000) · regular abdomen")
    assert made[-1].axes[0].get_title() == "fa-regular  (seed …1)\ntracking error 0.1 (mean)"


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
from moth.modal.analysis import linear_model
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


def test_every_panel_line_is_in_a_legend_and_goals_stop_with_the_data():
    from moth.plots import flight_panels

    f = _flight()
    fig = flight_panels(f)
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        assert [t.get_text() for t in legend.get_texts()] == [ln.get_label() for ln in ax.lines]
        for ln in ax.lines:
            x = ln.get_xdata()
            assert x[0] >= f.times[0] and x[-1] <= f.times[-1]
    names = [t.get_text() for ax in fig.axes[:3] for t in ax.get_legend().get_texts()]
    assert {"goal x = 0", "goal y (eq. 2)", "goal θ = 90°"} <= set(names)
    title = fig.get_suptitle()
    assert "body lengths" in title and "dimensionless" in title and "median" not in title


def test_timeseries_has_no_empty_columns(tmp_path):
    from moth.study import figures

    f = _flight()
    stale = tmp_path / "a3.png"
    stale.write_bytes(b"old")
    assert figures.timeseries({}, "reduced", stale) is None and not stale.exists()
    out = figures.timeseries({"fa": f, "us": f}, "regular", tmp_path / "a2.png")
    assert out.exists()


def test_fig3_compare_labels_every_panel_with_its_units(tmp_path, monkeypatch):
    """Each study's column has its own y axes, so each panel names its metric and unit
    (the right-hand log panels once read only "log scale")."""
    import pandas as pd
    from matplotlib.figure import Figure

    from moth.study import figures

    made = []
    real_savefig = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: made.append(self) or
                        real_savefig(self, *a, **k))
    spread = pd.DataFrame([{"cell": g, "tracking_error_mean": te, "cost_of_transport_mean": c}
                           for g, te, c in [("fa-regular", 2.0, 20.0), ("ua-regular", 0.02, 21.0)]])
    narrow = spread.assign(tracking_error_mean=[1.0, 2.0], cost_of_transport_mean=[1.0, 500.0])
    figures.fig3_compare([("paper-text", narrow, {}, {}), ("authors-code", spread, {}, {})],
                         tmp_path / "cmp.png")
    (te_a, te_b), (cot_a, cot_b) = made[-1].axes[0:2], made[-1].axes[2:4]
    assert te_a.get_ylabel() == "tracking error [body lengths]"
    assert te_b.get_ylabel() == "tracking error [body lengths], log scale"
    assert cot_a.get_ylabel() == "cost of transport (dimensionless), log scale"
    assert cot_b.get_ylabel() == "cost of transport (dimensionless)"


def test_fig3_log_axis_only_when_values_spread_over_a_decade(tmp_path, monkeypatch):
    import pandas as pd
    from matplotlib.figure import Figure

    from moth.study import figures

    made = []
    real_savefig = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: made.append(self) or
                        real_savefig(self, *a, **k))
    rows = [{"cell": g, "tracking_error_mean": te, "cost_of_transport_mean": 20.0 + i}
            for i, (g, te) in enumerate([("fa-regular", 2.0), ("fa-regular", 3.0),
                                         ("ua-regular", 0.02), ("ua-regular", 0.03)])]
    figures.fig3(pd.DataFrame(rows), {}, {}, tmp_path / "fig3.png")
    te_ax, cot_ax = made[-1].axes
    assert te_ax.get_yscale() == "log" and cot_ax.get_yscale() == "linear"
    assert te_ax.get_ylabel() == "tracking error [body lengths], log scale"
    assert cot_ax.get_ylabel() == "cost of transport (dimensionless)"
    assert [t.get_text() for t in te_ax.get_xticklabels()] == ["fa", "ua"]  # no empty slots
    made[-1].canvas.draw()
    labels = [t.get_text() for t in te_ax.get_yticklabels() if t.get_text()]
    assert labels and not any("times" in x or "$" in x for x in labels)


def test_a_reports_fig3_and_boxes_name_the_configuration(tmp_path, monkeypatch):
    """Fig. 3 and the every-metric figure of a report carry the study's configuration in their
    title (a kappa = 46000 variant is not shown as plain paper-2022)."""
    from moth.configuration import configuration
    from moth.study import figures, report
    from moth.study.design import paper_design
    from moth.study.sweep import run_sweep

    titles = {}
    real = figures.save_figure
    monkeypatch.setattr(figures, "save_figure", lambda fig, path, dpi: (
        titles.__setitem__(pathlib.Path(path).name, fig.get_suptitle()), real(fig, path, dpi))[1])
    base = configuration("paper-2022", samples=20, kappa=46000.0)
    run_sweep(tmp_path / "s", paper_design(base, runs=1, duration=0.01), workers=1,
              progress=False)
    report.write_report(tmp_path / "s")
    assert titles["fig3.png"] == titles["boxes.png"] == (
        "configuration paper-2022+changes (samples=20, kappa=46000)")
