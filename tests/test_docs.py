"""The documentation site's generated pages, checked without building Sphinx.

Every public module of the package (found here from the files, independently of the
docs extension's import walk) has an API page listed in the API index; every command has
a page with its --help text; and the Markdown pages link only to files that exist.
"""

import importlib.util
import os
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


def _ext_module(name):
    spec = importlib.util.spec_from_file_location(name, DOCS / "_ext" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_repository_links_go_to_the_generated_pages_on_the_site(ext):
    """A page links to repository files (so the link works when browsing the repository); the
    site turns each into the page generated from that file."""
    page = DOCS / "index.md"
    cases = {"../notebooks/walkthrough.ipynb": "notebooks/walkthrough.ipynb",
             "../moth/commands/": "commands/index.md",
             "../moth/commands/tracks.py": "commands/tracks.md",
             "../moth/": "api/index.md",
             "../moth/experiment/": "api/moth.experiment.md",
             "../moth/experiment/compare.py": "api/moth.experiment.compare.md",
             "../generated/dynamics.py": "api/moth.generated.dynamics.md"}
    for target, site in cases.items():
        assert (page.parent / target).exists(), target  # it works in the repository
        assert ext.site_link(page, target) == site, target
    assert ext.site_link(DOCS / "results" / "index.md", "../../moth/commands/fly.py") == \
        "../commands/fly.md"
    for other in ("usage.md", "decisions.md#d3-drag", "https://example.org/moth/x.py",
                  "../CITATION.cff", "../scripts/model_schematic.py"):
        assert ext.site_link(page, other) is None, other
    text = "[a](../moth/commands/tracks.py#options) and [b](usage.md) and [c](../moth/)"
    assert ext.repository_links(page, text) == (
        "[a](commands/tracks.md#options) and [b](usage.md) and [c](api/index.md)")


def test_the_pages_link_to_repository_files_not_to_generated_ones():
    """The site's generated folders (api/, commands/, notebooks/) do not exist in the
    repository: a page that links there has a broken link when the repository is browsed."""
    bad = []
    for page in DOCS.glob("*.md"):
        for target in re.findall(r"\]\(([^)#\s]+)", page.read_text()):
            path = pathlib.Path(os.path.normpath(page.parent / target))
            if path.parent == DOCS or path == DOCS:
                continue
            if any(path.is_relative_to(DOCS / g) for g in ("api", "commands", "notebooks")):
                bad.append(f"{page.name} -> {target}")
    assert not bad, bad


def test_bare_uris_that_are_not_web_links_become_text(ext):
    from docutils.core import publish_doctree
    from docutils.nodes import reference

    tree = publish_doctree("Where it comes from (repository, commit, file:line), see "
                           "https://example.org and P2:337.\n",
                           settings_overrides={"report_level": 5})
    assert {r["refuri"] for r in tree.findall(reference)} >= {"file:line", "https://example.org"}
    assert ext.bare_uris_as_text(tree) >= 1
    assert [r["refuri"] for r in tree.findall(reference)] == ["https://example.org"]
    assert "file:line" in tree.astext()


def test_every_formula_of_the_pages_is_drawn_offline(tmp_path):
    """The site's math renderer (docs/_ext/moth_math.py) draws each $...$ of the Markdown pages
    as an SVG with matplotlib: no MathJax, no network, no TeX."""
    mm = _ext_module("moth_math")
    conf = (DOCS / "conf.py").read_text()
    assert 'html_math_renderer = "mathtext"' in conf and '"moth_math"' in conf
    formulas = []
    for page in DOCS.rglob("*.md"):
        if "_build" in page.parts:
            continue
        text = page.read_text()
        formulas += re.findall(r"^\$\$(.+?)\$\$$", text, re.MULTILINE)
        inline = re.sub(r"^\$\$.+?\$\$$", "", text, flags=re.MULTILINE)
        inline = re.sub(r"`[^`\n]*`", "", inline)  # code spans hold no math
        formulas += re.findall(r"(?<![\\$\w])\$([^$\s][^$\n]*?[^$\s\\]|[^$\s])\$(?![\w$])",
                               inline)
    assert len(formulas) >= 10  # the model page's equations of motion, at least
    for latex in formulas:
        name, depth = mm.render(latex.strip(), tmp_path, 13.0)
        svg = (tmp_path / name).read_text()
        assert "<path" in svg and "<script" not in svg and "http://www.w3.org" in svg
        assert "dc:date" not in svg  # the same formula, the same bytes
        assert depth >= 0
    with pytest.raises(Exception, match="cannot read the formula"):
        mm.render(r"\begin{aligned} x \end{aligned}", tmp_path, 13.0)


def test_no_placeholder_and_no_issue_numbers_in_page_titles():
    for page in [*DOCS.rglob("*.md"), ROOT / "README.md"]:
        if {"_build", "api", "commands", "notebooks"} & set(page.relative_to(DOCS.parent).parts):
            continue
        text = page.read_text()
        assert "Placeholder: to be completed" not in text, page
        title = next((ln for ln in text.splitlines() if ln.startswith("# ")), "")
        assert not re.search(r"\(issue \d+\)|\bEngine II\b", title), (page, title)


def test_the_animation_on_the_home_page_and_in_the_readme_is_small():
    gif = DOCS / "_static" / "flight.gif"
    assert gif.stat().st_size < 1.5e6
    assert "](_static/flight.gif)" in (DOCS / "index.md").read_text()
    readme = (ROOT / "README.md").read_text().split("\n\n")
    assert readme[0].startswith("# ") and "](docs/_static/flight.gif)" in readme[2]


def test_report_tables_keep_their_numbers_on_one_line_and_markdown_outputs_are_tables(ext):
    import fnmatch

    assert any(fnmatch.fnmatch("results/paper-2022-40x10s/report", p) for p in ext.REPORT_PAGES)
    assert not any(fnmatch.fnmatch("experiments", p) for p in ext.REPORT_PAGES)
    css = (DOCS / "_static" / "moth-report.css").read_text()
    assert "white-space: nowrap" in css
    for sheet in DOCS.glob("_static/*.css"):  # a "*/" inside a comment ends it early
        rules = re.sub(r"/\*.*?\*/", "", sheet.read_text(), flags=re.DOTALL)
        assert "*/" not in rules, sheet.name
    conf = (DOCS / "conf.py").read_text()
    # the notebook's display(Markdown(report)) has tables: CommonMark (the default) has none
    assert 'nb_render_markdown_format = "myst"' in conf
    assert 'html_sidebars["results/*/report"] = []' in conf
