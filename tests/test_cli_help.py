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
