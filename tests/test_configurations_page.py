"""docs/configurations.md explains every configuration field: one row per field of
moth.configuration.FIELDS under its section's heading, with a unit and words."""

import pathlib
import re

from moth.configuration import FIELDS

PAGE = pathlib.Path(__file__).resolve().parent.parent / "docs" / "configurations.md"


def _rows() -> dict:
    """``{section: {field: (unit, text)}}`` of the tables under "## Every field"."""
    text = PAGE.read_text(encoding="utf-8")
    part = text[text.index("\n## Every field\n"):]
    part = part[:part.index("\n## ", 1)]
    out = {}
    for block in re.split(r"\n### ", part)[1:]:
        section = re.match(r"`(\w+)`", block).group(1)
        rows = out.setdefault(section, {})
        for line in block.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) != 3 or not cells[0].startswith("`"):
                continue
            for name in re.findall(r"`(\w+)`", cells[0]):
                assert name not in rows, f"{section}.{name} explained twice"
                rows[name] = (cells[1], cells[2])
    return out


def test_every_field_is_explained_with_a_unit_and_its_effect():
    rows = _rows()
    missing = [f for f in FIELDS if f.split(".")[1] not in rows.get(f.split(".")[0], {})]
    assert not missing, f"docs/configurations.md does not explain {missing}"
    for dotted in FIELDS:
        section, field = dotted.split(".")
        unit, text = rows[section][field]
        assert unit, f"{dotted}: no unit (write — for a name or a switch)"
        assert len(text.split()) >= 5, f"{dotted}: {text!r} is not an explanation"
    stale = [f"{s}.{n}" for s, names in rows.items() for n in names if f"{s}.{n}" not in FIELDS]
    assert not stale, f"docs/configurations.md explains fields that do not exist: {stale}"


def test_abdomen_scale_says_what_it_scales():
    _unit, text = _rows()["params"]["abdomen_scale"]
    assert "density" in text and "mass" in text and "inertia" in text
