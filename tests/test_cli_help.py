"""`moth --help` lists the commands in groups: simulate / study / modal / experiment."""

from moth import cli


def test_help_groups_every_command(capsys):
    import pytest

    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: moth [-h] [--version] COMMAND ...")
    assert "==SUPPRESS==" not in out
    text = out[out.index("commands ("):]
    order = [text.index(f"  {t}:\n") for t in ("simulate", "study", "modal", "experiment")]
    assert order == sorted(order)
    parser = cli.build_parser()
    names = set(parser._subparsers._group_actions[0].choices)  # every registered command
    grouped = {n for ns in cli.HELP_GROUPS.values() for n in ns}
    assert names <= grouped, f"not in a help group: {sorted(names - grouped)}"
    for title, members in cli.HELP_GROUPS.items():
        block = text[text.index(f"  {title}:\n"):].split("\n")[1:len(members) + 1]
        assert [line.split()[0] for line in block] == list(members), title


def test_ungrouped_command_is_listed_under_other():
    text = cli._grouped([("fly", "fly it"), ("newthing", "something new")])
    assert text.splitlines() == ["simulate:", "  fly       fly it", "other:",
                                 "  newthing  something new"]


def _help(command) -> str:
    import contextlib
    import io

    import pytest

    out = io.StringIO()
    with pytest.raises(SystemExit), contextlib.redirect_stdout(out):
        cli.main([command, "--help"])
    return out.getvalue()


def _commands() -> list:
    import importlib

    return [importlib.import_module(m).NAME for m in cli.COMMANDS]


def test_help_texts_show_no_rest_markup():
    """The descriptions are the command modules' docstrings, written in reST for the API
    pages; --help shows them without ``literals`` or :role:`targets`."""
    import re

    for name in _commands():
        text = _help(name)
        assert "``" not in text, name
        assert not re.search(r":[a-z]+:`", text), name
    text = _help("animate")
    assert "Details: moth.animation." in text and "--speed 1 plays in real time" in text
    assert cli.plain_text(":func:`~moth.plots.flight_panels` and ``trials.csv``") == \
        "flight_panels and 'trials.csv'"


def test_help_defaults_are_the_configurations():
    """--screen-steps once said "default 10" where paper-2022 has 5: the defaults shown are
    read from the shipped configurations."""
    import re

    from moth.configuration import configuration, named_configurations

    text = " ".join(_help("fly").split())
    text = text[text.index("configuration (docs/configurations.md"):]  # the options, not usage
    shipped = {n: c for n, (c, _) in named_configurations().items()}
    for option, attr in (("--screen-steps", "screen_steps"), ("--samples", "samples"),
                         ("--mid-steps", "mid_steps")):
        block = text[text.index(f"{option} {option.lstrip('-').upper().replace('-', '_')}"):]
        block = block[:block.index(" --", 3)]
        assert "default: the configuration's" in block, option
        paper = getattr(configuration("paper-2022").controller, attr)
        values = {getattr(c.controller, attr) for c in shipped.values()}
        if len(values) == 1:
            assert f"{paper} in every shipped one" in block, block
        else:
            assert re.search(rf"\b{paper} in paper-2022\b", block), block
            for n, c in shipped.items():
                assert re.search(rf"\b{getattr(c.controller, attr)} in [a-z0-9, -]*\b{n}\b",
                                 block), (n, block)
    assert "default 10" not in text


def test_an_unknown_option_is_the_subcommands_error(capsys):
    """argparse's "unrecognized arguments" came from the top-level parser ("moth: error:");
    it names the subcommand and its --help."""
    import pytest

    for name in _commands():
        with pytest.raises(SystemExit) as exit_info:
            cli.main([name, "--no-such-option"])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith(f"moth {name}: error: "), err
        assert err.rstrip().endswith(f"(see moth {name} --help)"), err
        assert err.count("\n") == 1
    with pytest.raises(SystemExit):
        cli.main(["fly", "--duration", "1", "--bogus", "x"])
    assert capsys.readouterr().err == ("moth fly: error: unrecognized arguments: --bogus x "
                                       "(see moth fly --help)\n")
    with pytest.raises(SystemExit):
        cli.main(["--bogus", "fly"])
    assert capsys.readouterr().err.startswith("moth: error: unrecognized arguments: --bogus")
