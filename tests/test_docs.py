"""The documentation site's generated pages, checked without building Sphinx.

Every public module of the package (found here from the files, independently of the
docs extension's import walk) has an API page listed in the API index; every command has
a page with its --help text; and the Markdown pages link only to files that exist.
"""

import importlib.util
import pathlib
import re

import pytest

from moth import cli

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def ext():
    spec = importlib.util.spec_from_file_location("moth_docs", DOCS / "_ext" / "moth_docs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _modules_from_files() -> set:
    """Module names of the package's files: moth/ and generated/ (installed as moth.generated)."""
    names = set()
    for folder, package in ((ROOT / "moth", "moth"), (ROOT / "generated", "moth.generated")):
        for path in folder.rglob("*.py"):
            if "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            name = ".".join([package, *parts])
            if not any(p.startswith("_") for p in name.split(".")):
                names.add(name)
    return names


def test_every_public_module_has_an_api_page(ext, tmp_path):
    files = _modules_from_files()
    assert {"moth", "moth.animation", "moth.generated.dynamics", "moth.commands.fly"} <= files
    assert set(ext.public_modules()) == files
    pages = ext.write_api_pages(tmp_path / "api")
    assert {p.stem for p in pages} == files
    index = (tmp_path / "api" / "index.md").read_text()
    listed = set(re.findall(r"^(moth[\w.]*)$", index, re.MULTILINE))
    assert listed == files, sorted(listed ^ files)
    for page in pages:
        assert f".. automodule:: {page.stem}\n" in page.read_text()


def test_api_pages_document_own_members_and_link_reexports(ext, tmp_path, monkeypatch):
    own, reexported = ext.module_members("moth.dynamics")
    assert ("function", "rhs") in own and ("data", "STATE_UNITS") in own and not reexported
    assert ".. autofunction:: moth.dynamics.rhs" in ext.api_page("moth.dynamics")
    # moth has one home per name (tests/test_layout.py); a package that re-exports gets links
    pkg = tmp_path / "docpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""A package."""\nfrom docpkg.a import LIMIT, f\n\n'
                                     '__all__ = ["LIMIT", "f", "g"]\n\n\n'
                                     'def g():\n    """Its own."""\n')
    (pkg / "a.py").write_text('"""A module."""\n__all__ = ["LIMIT", "f"]\n#: A limit.\n'
                              'LIMIT = 3\n\n\ndef f():\n    """Defined here."""\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    own, reexported = ext.module_members("docpkg")
    assert own == [("function", "g")]
    assert reexported == [("data", "LIMIT", "docpkg.a.LIMIT"), ("function", "f", "docpkg.a.f")]
    page = ext.api_page("docpkg")
    assert ".. autofunction:: docpkg.g" in page
    assert "The same object as :py:func:`docpkg.a.f`." in page


def test_every_command_has_a_page_with_its_help(ext, tmp_path):
    pages = ext.write_command_pages(tmp_path / "commands")
    names = {m.rsplit(".", 1)[1] for m in cli.COMMANDS}
    assert {p.stem for p in pages} == names
    text = (tmp_path / "commands" / "animate.md").read_text()
    assert "$ moth animate --help\nusage: moth animate [-h]" in text and "--speed SPEED" in text
    index = (tmp_path / "commands" / "index.md").read_text()
    assert "$ moth --help" in index and all(f"\n{n}\n" in index for n in names)


def test_bars_are_escaped_outside_literals(ext):
    lines = ["|v| = √(ẋ² + ẏ² + v_eps²)", "``|x|`` stays", "| a line block", ":math:`|x|`"]
    ext.plain_bars(None, "function", "f", None, None, lines)
    assert lines == [r"\|v\| = √(ẋ² + ẏ² + v_eps²)", "``|x|`` stays", "| a line block",
                     ":math:`|x|`"]


def test_module_headings_become_rubrics(ext):
    lines = ["Intro.", "", "Examples", "--------", ">>> 1", "1"]
    ext.module_sections_as_rubrics(None, "module", "m", None, None, lines)
    assert lines[2:4] == [".. rubric:: Examples", ""]


def test_markdown_links_point_to_existing_files():
    """Relative links of the README and the docs pages resolve (Sphinx checks them too)."""
    generated = {"api", "commands", "notebooks"}
    bad = []
    for page in [ROOT / "README.md", ROOT / "CHANGELOG.md", *DOCS.rglob("*.md")]:
        if {"_build", *generated} & set(page.relative_to(ROOT).parts[1:2]):
            continue
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            path = (page.parent / target).resolve()
            if path.relative_to(ROOT).parts[:2] in {("docs", g) for g in generated}:
                continue  # written at build time
            if not path.exists():
                bad.append(f"{page.relative_to(ROOT)} -> {target}")
    assert not bad, bad
