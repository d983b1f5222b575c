"""The package layout: one direction of imports, no cycles, commands parse arguments only."""

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / "moth"


def _modules() -> dict:
    mods = {}
    for path in PKG.rglob("*.py"):
        if "__pycache__" in path.parts:
            continue
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = path
    return mods


def _imports(path: pathlib.Path, name: str, mods: dict) -> set:
    """Every moth module imported anywhere in the file (function-level imports included)."""
    out = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
        else:
            continue
        out |= {t for t in targets if t in mods and t != name}
    return out


def _graph() -> dict:
    mods = _modules()
    return {name: _imports(path, name, mods) for name, path in mods.items()}


def test_no_import_cycles():
    graph = _graph()
    state, stack = {}, []

    def visit(n):
        state[n] = "open"
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == "open":
                cycle = stack[stack.index(m):] + [m]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n)


def test_imports_go_one_way():
    """core ← modal, study, experiment ← commands; the subpackages never import each other
    or the command layer, and only the core and the command `derive` touch moth.generated."""
    graph = _graph()
    layers = ("moth.modal", "moth.study", "moth.experiment")
    for name, deps in graph.items():
        for dep in deps:
            if dep.startswith("moth.commands") or dep == "moth.cli":
                assert name.startswith("moth.commands") or name == "moth.cli", (name, dep)
            for layer in layers:
                if dep.startswith(layer) and not name.startswith(layer):
                    assert name.startswith(("moth.commands", "moth.cli")) or name in (
                        "moth.modal", "moth.study"), f"{name} imports {dep}"
            if name.startswith(layers) and dep.startswith("moth.generated"):
                raise AssertionError(f"{name} imports {dep}: go through moth.dynamics")


#: The value types of the controller: they sit in the core, below the engine (docs/layout.md).
VALUE_TYPES = ("moth.controller", "moth.controller.boxes", "moth.controller.goal",
               "moth.controller.settings", "moth.controller.planner_options",
               "moth.controller.task")
LAYERS = ("the core", "the engine", "the controller", "the analyses", "the commands")


def layer(name: str) -> int:
    """The layer of a module (docs/layout.md): 0 the core (the top-level modules and the
    controller's value types), 1 the engine, 2 the controller, 3 the analyses (moth.modal,
    moth.study, moth.experiment, moth.plots, moth.animation), 4 the commands and the cli."""
    if name.startswith("moth.commands") or name == "moth.cli":
        return 4
    if name.startswith(("moth.modal", "moth.study", "moth.experiment")) or name in (
            "moth.plots", "moth.animation"):
        return 3
    if name in VALUE_TYPES:
        return 0
    if name.startswith("moth.controller"):
        return 2
    if name.startswith("moth.engine"):
        return 1
    return 0


def test_no_module_imports_a_layer_above_its_own():
    """The core (the configuration and the controller's value types included) ← the engine ←
    the controller ← the analyses ← the commands, function-level imports included: building
    a configuration needs neither numba nor the engine."""
    bad = [f"{name} ({LAYERS[layer(name)]}) imports {dep} ({LAYERS[layer(dep)]})"
           for name, deps in _graph().items() for dep in sorted(deps) if layer(dep) > layer(name)]
    assert not bad, bad


def test_a_configuration_is_built_without_numba():
    import subprocess
    import sys

    code = ("import sys; from moth.configuration import configuration; "
            "configuration('code-2020', planner='cem'); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite') "
            "or m.startswith(('moth.engine', 'moth.controller.selection'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_commands_hold_no_analysis():
    """A command module defines only add_arguments and run (plus NAME, HELP); any other
    function is analysis that belongs in the library. The one exception is
    `derive._root`, which locates the source checkout for the subprocess."""
    for path in sorted((PKG / "commands").glob("*.py")):
        if path.name == "__init__.py":
            continue
        tree = ast.parse(path.read_text())
        funcs = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        allowed = {"add_arguments", "run"} | ({"_root"} if path.name == "derive.py" else set())
        assert funcs <= allowed, f"{path.name} defines {sorted(funcs - allowed)}: move it to the library"


def _tracked_text_files():
    import subprocess

    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=False)
    if out.returncode != 0:  # not a git checkout (e.g. an sdist): every file under ROOT
        paths = [p for p in ROOT.rglob("*") if p.is_file() and ".venv" not in p.parts]
    else:
        paths = [ROOT / line for line in out.stdout.splitlines()]
    for p in paths:
        if p.suffix in (".py", ".md", ".toml", ".ipynb", ".txt", ".cfg") or p.name in (
                "Makefile", "run"):
            yield p


def test_decisions_are_in_the_repository():
    """Nothing points outside the repository for why the model is settled as it is."""
    bad = []
    for p in _tracked_text_files():
        text = p.read_text(errors="replace")
        for needle in ("NOTES.md", "../shared", "shared/paper"):
            if needle in text and p.name != "test_layout.py":
                bad.append(f"{p.relative_to(ROOT)}: {needle}")
    assert not bad, bad


def test_every_cited_decision_exists():
    import re

    sections = set(re.findall(r"^## (D\d+) ", (ROOT / "docs" / "decisions.md").read_text(), re.MULTILINE))
    assert sections == {f"D{i}" for i in range(1, len(sections) + 1)}, sorted(sections)
    cited = {}
    for p in _tracked_text_files():
        for m in re.findall(r"§(D\d+)", p.read_text(errors="replace")):
            cited.setdefault(m, p.relative_to(ROOT))
    missing = {k: str(v) for k, v in cited.items() if k not in sections}
    assert not missing, f"cited but not in docs/decisions.md: {missing}"
    assert len(cited) >= 10  # the code, README and CLI do cite it


def test_layout_page_lists_every_module():
    """docs/layout.md (the repository's layout table) has a row per folder naming each module."""
    rows = {}
    for line in (ROOT / "docs" / "layout.md").read_text().splitlines():
        if line.startswith("| `moth/"):
            folder = line.split("`")[1]
            rows[folder] = line
    for path in sorted(PKG.rglob("*.py")):
        if "__pycache__" in path.parts or path.name == "__init__.py" or path.parent.name in (
                "commands", "generated"):
            continue
        folder = path.parent.relative_to(ROOT).as_posix() + "/"
        assert folder in rows, f"docs/layout.md has no row for {folder}"
        assert f"`{path.stem}`" in rows[folder], f"docs/layout.md row {folder} lacks `{path.stem}`"


def test_every_name_has_one_home():
    """No module lists in ``__all__`` a name it imports from another moth module (a re-export
    would give one thing two import paths), and no package ``__init__`` star-imports."""
    for name, path in _modules().items():
        tree = ast.parse(path.read_text())
        imported = set()
        for node in tree.body:
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("moth"):
                assert not any(a.name == "*" for a in node.names), f"{name} star-imports"
                imported |= {a.asname or a.name for a in node.names}
        exported = set()
        for node in tree.body:
            if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__"
                                                    for t in node.targets):
                exported = {e.value for e in node.value.elts}
        assert not exported & imported, f"{name} re-exports {sorted(exported & imported)}"


def test_runtime_never_imports_the_optional_extras():
    """moth runs without the derive and jax extras: no module imports sympy, derive, jax or diffrax
    (the benchmark's JAX peer lives in scripts/bench.py)."""
    banned = {"sympy", "derive", "jax", "diffrax"}
    for path in PKG.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            for n in names:
                assert n.split(".")[0] not in banned, f"{path.relative_to(ROOT)} imports {n}"
