"""Sphinx extension of the moth docs: the pages generated from the code at each build.

At ``config-inited`` (before Sphinx lists the sources) it writes, into the (git-ignored) folders of ``docs/``:

* ``api/``: one page per public module of the ``moth`` package, found by walking
  the package (:func:`public_modules`), so a module that is added or moved gets
  its page with no edit here; and ``api/index.md``, their table of contents;
* ``commands/``: one page per ``moth`` subcommand with its ``--help`` text, taken
  from the parser at build time (:func:`command_pages`), and ``commands/index.md``
  with ``moth --help``;
* ``notebooks/walkthrough.ipynb``: a copy of the walkthrough, which myst-nb executes.

Each folder is emptied first, so a module that is gone leaves no page behind.

Two fixes to what the pages say, at build time:

* the Markdown pages link to files of the repository, so that the links work when the
  repository is browsed (on GitHub, say): ``../notebooks/walkthrough.ipynb``,
  ``../moth/commands/tracks.py``, ``../moth/experiment/``. On the site such a link goes to
  the page generated from that file (:func:`site_link`, at ``source-read``);
* docutils reads any ``word:word`` that looks like a URI as a link: "file:line" in a
  docstring became a link to nowhere. A bare "link" whose scheme is not a web one is made
  plain text again (:func:`bare_uris_as_text`, at ``doctree-read``).
"""

from __future__ import annotations

import ast
import contextlib
import importlib
import inspect
import io
import os
import pathlib
import pkgutil
import re
import shutil

__all__ = ["api_page", "bare_uris_as_text", "command_pages", "generate", "module_members",
           "module_sections_as_rubrics", "plain_bars", "public_modules", "repository_links",
           "setup", "site_link", "write_api_pages", "write_command_pages"]

DOCS = pathlib.Path(__file__).resolve().parent.parent
ROOT = DOCS.parent
#: Packages mapped from outside moth/'s folder (pyproject [tool.setuptools.package-dir]).
MAPPED = ("moth.generated",)
#: Width of the help texts (argparse wraps at $COLUMNS).
HELP_COLUMNS = 100


def _public(name: str) -> bool:
    return not any(part.startswith("_") for part in name.split("."))


def public_modules(package: str = "moth") -> list[str]:
    """Every public module and package under ``package`` (no part starting with "_"), sorted.

    Walks the package as Python imports it (:func:`pkgutil.walk_packages`), plus the
    packages of :data:`MAPPED`, which live in another folder.
    """
    pkg = importlib.import_module(package)
    names = {package}
    for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{package}."):
        names.add(info.name)
    for mapped in MAPPED:
        if mapped.startswith(f"{package}."):
            sub = importlib.import_module(mapped)
            names.add(mapped)
            names |= {i.name for i in pkgutil.walk_packages(sub.__path__, prefix=f"{mapped}.")}
    return sorted(n for n in names if _public(n))


def _write(path: pathlib.Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def _fresh(folder: pathlib.Path) -> pathlib.Path:
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    return folder


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or (
            callable(obj) and hasattr(obj, "__name__") and hasattr(obj, "__module__")):
        return "function"
    return "data"


def _top_level(tree) -> tuple[dict, dict]:
    """Names assigned or defined at a module's top level (→ line), and ``from X import`` origins."""
    defined, imported = {}, {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.setdefault(node.name, node.lineno)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for t in ast.walk(target):
                    if isinstance(t, ast.Name):
                        defined.setdefault(t.id, node.lineno)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for alias in node.names:
                imported[alias.asname or alias.name] = (node.module, alias.name)
    return defined, imported


def module_members(name: str) -> tuple[list, list]:
    """The public names of module ``name``: ``(own, reexported)``.

    The names are its ``__all__`` (without one, the public names its source defines).
    ``own``: ``(kind, member)`` defined in the module, in source order. ``reexported``:
    ``(kind, member, origin)`` for names it imports, ``origin`` the full name where the
    object is documented. ``kind`` is "class", "exception", "function" or "data".
    """
    mod = importlib.import_module(name)
    path = getattr(mod, "__file__", None)
    tree = ast.parse(pathlib.Path(path).read_text()) if path else ast.Module(body=[])
    defined, imported = _top_level(tree)
    names = getattr(mod, "__all__", None)
    if names is None:
        names = [n for n in defined if not n.startswith("_")]
    own, reexported = [], []
    for member in names:
        obj = getattr(mod, member)
        kind = _kind(obj)
        home = getattr(obj, "__module__", None) if kind != "data" else None
        if kind == "data" and member in defined or home == name:
            own.append((defined.get(member, 10**9), kind, member))
            continue
        if home is None:  # data: where it is imported from (a star import: that module)
            origin_mod, _origin_name = imported.get(member, (None, member))
            if origin_mod is None:
                origin_mod = next(m for (m, n) in imported.values() if n == "*" and hasattr(
                    importlib.import_module(m), member))
            home = origin_mod
        reexported.append((kind, member, f"{home}.{member}"))
    own.sort()
    return [(k, m) for _, k, m in own], reexported


def _member_rst(name: str, kind: str, member: str) -> list[str]:
    full = f"{name}.{member}"
    if kind in ("class", "exception"):
        return [f".. auto{kind}:: {full}", "   :members:", "   :undoc-members:",
                "   :show-inheritance:", ""]
    if kind == "function":
        return [f".. autofunction:: {full}", ""]
    value = getattr(importlib.import_module(name), member)
    hide = ["   :no-value:"] if len(repr(value)) > 300 else []
    return [f".. autodata:: {full}", *hide, ""]


def api_page(name: str) -> str:
    """The page of module ``name``: its docstring, its own members, then what it re-exports."""
    own, reexported = module_members(name)
    rst = [f".. automodule:: {name}", "   :no-members:", ""]
    for kind, member in own:
        rst += _member_rst(name, kind, member)
    if reexported:
        rst += [".. rubric:: Re-exported here", ""]
        for kind, member, origin in reexported:
            directive = {"class": "class", "exception": "exception", "function": "function"}.get(
                kind, "data")
            role = {"class": "class", "exception": "exc", "function": "func"}.get(kind, "data")
            rst += [f".. py:{directive}:: {member}", f"   :module: {name}", "",
                    f"   The same object as :py:{role}:`{origin}`.", ""]
    return f"# `{name}`\n\n```{{eval-rst}}\n" + "\n".join(rst).rstrip() + "\n```\n"


def _summary(name: str) -> str:
    """The first sentence-line of a module's docstring, for the index table."""
    doc = (importlib.import_module(name).__doc__ or "").strip().splitlines()
    text = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", doc[0] if doc else "")  # roles as code
    return text.replace("``", "`").replace("|", "\\|")


def write_api_pages(out: pathlib.Path, modules=None) -> list[pathlib.Path]:
    """One page ``out/<module>.md`` per module (:func:`api_page`) and ``out/index.md``."""
    out = _fresh(pathlib.Path(out))
    modules = public_modules() if modules is None else modules
    pages = []
    for name in modules:
        page = out / f"{name}.md"
        _write(page, api_page(name))
        pages.append(page)
    packages = {n for n in modules if any(m.startswith(n + ".") for m in modules)} - {"moth"}
    groups: dict[str, list[str]] = {}
    for name in modules:  # each module under its innermost subpackage, the rest under moth
        top = max((p for p in packages if name == p or name.startswith(p + ".")), key=len,
                  default="moth")
        groups.setdefault(top, []).append(name)
    lines = ["# API reference", "",
             ("Generated from the docstrings (numpydoc) at each build: one page per public module "
             "of the `moth` package, found by walking it. Units are in the docstrings "
             "(CGS inside the model, docs/decisions.md §D1)."), ""]
    for top, names in groups.items():
        lines += [f"## `{top}`", "", "| module | what it holds |", "| --- | --- |"]
        lines += [f"| [`{n}`]({n}.md) | {_summary(n)} |" for n in names]
        lines += ["", "```{toctree}", ":hidden:", f":caption: {top}", "", *names, "```", ""]
    _write(out / "index.md", "\n".join(lines))
    return pages


def _help(argv) -> str:
    from moth import cli

    buf = io.StringIO()
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_COLUMNS)
    try:
        with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
            cli.main([*argv, "--help"])
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return buf.getvalue().rstrip() + "\n"


def command_pages() -> dict[str, tuple[str, str]]:
    """``{name: (one-line help, --help text)}`` of every ``moth`` subcommand, in ``moth --help`` order."""
    from moth import cli

    out = {}
    for modname in cli.COMMANDS:
        mod = importlib.import_module(modname)
        out[mod.NAME] = (mod.HELP, _help([mod.NAME]))
    return out


def write_command_pages(out: pathlib.Path) -> list[pathlib.Path]:
    """``out/<name>.md`` per subcommand (its ``--help``) and ``out/index.md`` (``moth --help``)."""
    from moth import cli

    out = _fresh(pathlib.Path(out))
    pages = command_pages()
    for name, (short, text) in pages.items():
        _write(out / f"{name}.md", f"# `moth {name}`\n\n{short[0].upper() + short[1:]}.\n\n"
                                   f"```text\n$ moth {name} --help\n{text}```\n")
    order = [n for names in cli.HELP_GROUPS.values() for n in names if n in pages]
    order += [n for n in pages if n not in order]
    index = ["# Commands", "",
             ("One page per `moth` subcommand: its `--help` text, generated from the command line "
             "parser at each build. Every bad input gets one line naming the field and exit "
             "status 2."), "", "```text", "$ moth --help", _help([]).rstrip(), "```", "",
             "```{toctree}", ":maxdepth: 1", "", *order, "```", ""]
    _write(out / "index.md", "\n".join(index))
    return [out / f"{n}.md" for n in pages]


def generate(docs: pathlib.Path = DOCS) -> None:
    """Write the API pages, the command pages and the notebook copy into ``docs``."""
    write_api_pages(docs / "api")
    write_command_pages(docs / "commands")
    nb = _fresh(docs / "notebooks")
    shutil.copy2(ROOT / "notebooks" / "walkthrough.ipynb", nb / "walkthrough.ipynb")


def module_sections_as_rubrics(app, what, name, obj, options, lines) -> None:
    """numpydoc leaves module docstrings as they are: their "Examples" (or other) heading
    becomes a page section, one per module with the same name. Make it a rubric, as
    numpydoc does for functions and classes."""
    if what != "module":
        return
    i = 0
    while i + 1 < len(lines):
        title, rule = lines[i], lines[i + 1]
        if (title.strip() and not title.startswith(" ") and len(set(rule.strip())) == 1
                and rule.strip()[:1] in "-=~^" and len(rule.strip()) >= len(title.strip())):
            lines[i:i + 2] = [f".. rubric:: {title.strip()}", ""]
        i += 1


#: ``|x|`` (an absolute value or a norm, as the docstrings write them): RST would read it as a
#: substitution reference.
_BARS = re.compile(r"(?<![\\|`])\|(?=[^\s|])([^|`\n]*?[^\s\\|])\|(?![|`_])")


def plain_bars(app, what, name, obj, options, lines) -> None:
    """Escape ``|x|`` outside inline literals: the docstrings are plain text for ``help()``,
    where |v| is a norm; moth uses no RST substitutions."""
    for i, line in enumerate(lines):
        if "|" not in line or line.lstrip().startswith(("| ", "+-", "+=")):
            continue
        parts = line.split("``")
        for j in range(0, len(parts), 2):  # the even parts are outside ``literals``
            parts[j] = _BARS.sub(lambda m: f"\\|{m.group(1)}\\|", parts[j])
        lines[i] = "``".join(parts)


def site_link(page: pathlib.Path, target: str, root: pathlib.Path = ROOT,
              docs: pathlib.Path = DOCS) -> str | None:
    """The site's link for ``target``, a link of the Markdown page ``page`` to a repository
    file that the site shows as a generated page; None for any other link.

    ``../notebooks/NAME.ipynb`` → ``notebooks/NAME.ipynb`` (the executed copy);
    ``../moth/commands/`` → ``commands/index.md``, ``../moth/commands/NAME.py`` →
    ``commands/NAME.md`` (its ``--help``); ``../moth/`` → ``api/index.md``, any other
    module or package of ``moth/`` (or ``generated/``, installed as ``moth.generated``) →
    ``api/<module>.md``. The result is relative to ``page``'s folder.

    >>> site_link(DOCS / "index.md", "../moth/commands/tracks.py")
    'commands/tracks.md'
    >>> site_link(DOCS / "results" / "index.md", "../../moth/experiment/")
    '../api/moth.experiment.md'
    >>> site_link(DOCS / "index.md", "usage.md") is None
    True
    """
    if "://" in target or target.startswith(("#", "mailto:")):
        return None
    path = pathlib.Path(os.path.normpath(page.parent / target))
    try:
        rel = path.relative_to(root)
    except ValueError:
        return None
    parts = rel.parts
    new = None
    if len(parts) == 2 and parts[0] == "notebooks" and rel.suffix == ".ipynb":
        new = docs / "notebooks" / parts[1]
    elif parts[:2] == ("moth", "commands") and len(parts) <= 3:
        name = "index" if len(parts) == 2 or rel.stem == "__init__" else rel.stem
        new = docs / "commands" / f"{name}.md"
    elif parts == ("moth",):
        new = docs / "api" / "index.md"
    elif parts[:1] in (("moth",), ("generated",)):
        mod = list(parts[1:])
        if mod and mod[-1].endswith(".py"):
            mod[-1] = mod[-1][:-3]
        if mod and mod[-1] == "__init__":
            mod = mod[:-1]
        base = ["moth", "generated"] if parts[0] == "generated" else ["moth"]
        new = docs / "api" / (".".join(base + mod) + ".md")
    if new is None:
        return None
    return pathlib.Path(os.path.relpath(new, page.parent)).as_posix()


#: A Markdown link's target (and its #anchor): ``](target#anchor)``.
_LINK = re.compile(r"(\]\()([^)\s#]+)(#[^)\s]*)?\)")


def repository_links(page: pathlib.Path, text: str) -> str:
    """``text`` of the Markdown page ``page`` with its repository links pointing to the site's
    pages instead (:func:`site_link`); every other link is left as it is."""
    def swap(m):
        new = site_link(page, m.group(2))
        return m.group(0) if new is None else f"{m.group(1)}{new}{m.group(3) or ''})"

    return _LINK.sub(swap, text)


def _on_source_read(app, docname, source) -> None:
    page = pathlib.Path(app.env.doc2path(docname))
    if page.suffix == ".md":
        source[0] = repository_links(page, source[0])


#: Schemes a bare URI in a docstring or page may keep as a link.
WEB_SCHEMES = ("http", "https", "mailto", "ftp")


def bare_uris_as_text(doctree) -> int:
    """Turn the bare "links" docutils found in plain text (``file:line``, ``P2:337``) whose
    scheme is not a web one back into text; return how many. A link written as one, with
    text of its own, is kept."""
    from docutils import nodes

    count = 0
    for ref in list(doctree.findall(nodes.reference)):
        uri = ref.get("refuri", "")
        scheme = uri.split(":", 1)[0].lower() if ":" in uri else ""
        if scheme and scheme not in WEB_SCHEMES and ref.astext() == uri:
            ref.replace_self(nodes.Text(uri))
            count += 1
    return count


#: Pages (fnmatch patterns of their names) that get ``_static/moth-report.css``: the study
#: reports, whose tables of numbers must not wrap inside a number.
REPORT_PAGES = ("results/*/report",)


def _on_page_context(app, pagename, templatename, context, doctree) -> None:
    import fnmatch

    if any(fnmatch.fnmatch(pagename, pattern) for pattern in REPORT_PAGES):
        app.add_css_file("moth-report.css", priority=900)  # here: this page only; after moth.css


def setup(app):
    app.connect("config-inited", lambda app, config: generate(pathlib.Path(app.srcdir)))
    app.connect("html-page-context", _on_page_context)
    app.connect("source-read", _on_source_read)
    app.connect("doctree-read", lambda app, doctree: bare_uris_as_text(doctree))
    app.connect("autodoc-process-docstring", module_sections_as_rubrics)
    app.connect("autodoc-process-docstring", plain_bars, priority=600)  # after numpydoc
    return {"parallel_read_safe": True, "parallel_write_safe": True}
