"""`moth fly` and `moth sweep` set any configuration field: --set FIELD=VALUE (a TOML value),
--planner NAME; two options that set one field, or a field a study's cells set, are refused."""

import argparse
import math

import pytest

from moth import cli
from moth.commands import configuration_from_arguments, design_from_arguments, toml_value
from moth.configuration import FIELDS, configuration


def _args(command, *argv) -> argparse.Namespace:
    required = ["--out", "unused"] if command == "sweep" else []
    return cli.build_parser().parse_args([command, *required, *argv])


def _config(*argv):
    return configuration_from_arguments(_args("fly", *argv))


@pytest.mark.parametrize("text, value", [
    ("46000", 46000), ("2.3e4", 23000.0), ("hover", "hover"), ('"hover"', "hover"),
    ("true", True), ("[-2e5, 2e5]", [-200000.0, 200000.0]), ("pi/4", "pi/4"),
    ("45deg", "45deg"), ("{x = 1e9}", {"x": 1e9}), (" hover ", "hover"),
    ("1\nkappa = 2", "1\nkappa = 2"),  # one value, never a second key
])
def test_a_value_is_read_as_toml_and_a_bare_word_as_a_string(text, value):
    assert toml_value(text) == value


def test_set_changes_any_field_by_its_dotted_or_bare_name():
    c = _config("--set", "kappa=46000", "--set", "goal.task=hover", "--set", "goal.theta=45deg",
                "--set", "box.tau_abdo=[-2e5, 2e5]", "--set", "initial.xd=1e-4",
                "--set", "scaling.length_scale=1.5")
    base = configuration("paper-2022")
    assert c.params.kappa == 46000 and c.goal.task == "hover"
    assert c.goal.theta == pytest.approx(math.pi / 4)
    assert c.box.tau_abdo == (-2e5, 2e5) and c.initial.xd == 1e-4
    assert c.scaling.length_scale == 1.5 and c.name == "paper-2022+changes"
    assert sorted(c.changes(base)) == ["box.tau_abdo", "goal.task", "goal.theta",
                                       "initial.xd", "params.kappa", "scaling.length_scale"]


def test_set_is_what_the_python_api_gives():
    assert _config("--config", "code-2020", "--set", "abdomen=reduced", "--set",
                   "controller.samples=300") == configuration("code-2020", abdomen="reduced",
                                                              samples=300)
    assert _config() == configuration("paper-2022")  # no option: the configuration as it is


def test_set_beside_the_dedicated_options():
    c = _config("--samples", "40", "--treatment", "fs", "--set", "kappa=2300",
                "--tau-wing=-5e4,5e4", "--set", "box.F=[0, 30000]")
    assert (c.controller.samples, c.params.treatment, c.params.kappa) == (40, "fs", 2300)
    assert c.box.tau_wing == (-5e4, 5e4) and c.box.F == (0, 30000)


@pytest.mark.parametrize("argv, message", [
    (["--set", "kapa=1"], "--set kapa: unknown configuration field 'kapa'"),
    (["--set", "kappa"], "--set kappa: expected FIELD=VALUE"),
    (["--set", "=1"], "--set =1: expected FIELD=VALUE"),
    (["--set", "kappa=-1"], "--set kappa=-1: configuration: params.kappa: expected a non-negative"),
    (["--set", "goal.task=hovering"],
     "--set goal.task=hovering: configuration: goal.task: expected one of track, hover"),
    (["--set", "kappa=1", "--set", "params.kappa=2"],
     "--set params.kappa: --set kappa=1 sets params.kappa already"),
    (["--samples", "40", "--set", "samples=50"],
     "--set samples=50 and --samples 40 both set controller.samples; give one"),
    (["--box", "authors-code", "--set", "box.tau_abdo=[-1, 1]"],
     "--box authors-code sets the whole box"),
    (["--set", "x=[1, 2"], "configuration: initial.x"),  # not TOML: the text, refused by its field
])
def test_set_errors_name_the_option_and_the_field(argv, message):
    with pytest.raises(ValueError) as err:
        _config(*argv)
    assert message in str(err.value)


def test_a_flight_records_what_set_changed(tmp_path, capsys):
    from moth.flight import load_flight

    out = tmp_path / "f.nc"
    assert cli.main(["fly", "--set", "kappa=46000", "--set", "goal.task=hover", "--duration",
                     "0.01", "--samples", "20", "--out", str(out), "--no-progress"]) == 0
    f = load_flight(out)
    assert f.config.params.kappa == 46000.0 and f.config.goal.task == "hover"
    assert f.params.kappa == 46000.0 and f.goal[:, 1].tolist() == [0.0, 0.0]
    assert "configuration paper-2022+changes (" in capsys.readouterr().out


def test_sweep_sets_a_field_in_every_cell():
    d = design_from_arguments(_args("sweep", "--set", "kappa=46000", "--set", "goal.task=hover",
                                    "--runs", "1", "--groups", "fa-regular,us-reduced"))
    assert [c.name for c in d.cells] == ["fa-regular", "us-reduced"]
    assert {(c.config.params.kappa, c.config.goal.task) for c in d.cells} == {(46000, "hover")}
    assert d.base.name == "paper-2022+changes"


def test_sweep_refuses_a_field_its_cells_set(tmp_path):
    """The paper's groups set treatment, abdomen and with it the abdomen density factor; a
    design's factor sets its field: an option that sets one of them would silently lose."""
    with pytest.raises(ValueError, match=r"--set abdomen_scale=10: the study's cell fa-regular "
                                         r"sets params.abdomen_scale itself"):
        design_from_arguments(_args("sweep", "--set", "abdomen_scale=10"))
    with pytest.raises(ValueError, match="--set treatment=ua: the study's cell fa-regular"):
        design_from_arguments(_args("sweep", "--set", "treatment=ua"))
    design_file = tmp_path / "d.toml"
    design_file.write_text('runs = 1\nduration = 0.01\n[factors]\nkappa = [2300.0, 23000.0]\n')
    with pytest.raises(ValueError, match=r"--set kappa=5: the study's cell fa-regular\+kappa=2300 "
                                         r"sets params.kappa itself"):
        design_from_arguments(_args("sweep", "--design", str(design_file), "--set", "kappa=5"))
    d = design_from_arguments(_args("sweep", "--design", str(design_file), "--set", "eta=1000"))
    assert [c.config.params.eta for c in d.cells] == [1000, 1000]
    assert [c.config.params.kappa for c in d.cells] == [2300.0, 23000.0]


@pytest.mark.skipif("controller.planner" not in FIELDS, reason="no controller.planner field yet")
def test_planner_is_short_for_set_controller_planner():
    from moth.controller.planners import PLANNERS

    for name in PLANNERS:
        assert _config("--planner", name) == _config("--set", f"controller.planner={name}")
        assert _config("--planner", name).controller.planner == name
    with pytest.raises(ValueError, match="both set controller.planner"):
        _config("--planner", next(iter(PLANNERS)), "--set", "planner=random-sampling")
    with pytest.raises(ValueError, match="--planner no-such-planner: "):
        _config("--planner", "no-such-planner")
    d = design_from_arguments(_args("sweep", "--planner", next(iter(PLANNERS)), "--runs", "1"))
    assert {c.config.controller.planner for c in d.cells} == {next(iter(PLANNERS))}
