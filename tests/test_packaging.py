"""`pip install .` installs only the `moth` package (with moth.generated), no generic top level."""

import pathlib
import shutil
import subprocess
import sys
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_wheel_has_only_the_moth_package(tmp_path):
    src = tmp_path / "src"  # build from a copy: the build leaves build/ and *.egg-info behind
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "demo-out", "*.egg-info", "__pycache__", "docs", "notebooks"))
    out = tmp_path / "wheel"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                            "--no-build-isolation", "--quiet", "-w", str(out), str(src)],
                           check=True, capture_output=True, text=True)
    # packages and package data declared (pyproject [tool.setuptools]): a quiet build
    assert "warning" not in (build.stdout + build.stderr).lower(), build.stdout + build.stderr
    (wheel,) = out.glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"moth"}
    generated = {pathlib.PurePosixPath(n).name for n in names if n.startswith("moth/generated/")}
    emitted = {p.name for p in (ROOT / "generated").glob("*.py")}
    assert {"__init__.py", "dynamics.py", "kernels.py", "energy.py", "linear.py", "lanes.py",
            "solvers.py"} <= emitted
    assert emitted <= generated, sorted(emitted - generated)
    # the named configurations (moth.configuration reads them from the installed package)
    configs = {f"moth/configs/{p.name}" for p in (ROOT / "moth" / "configs").glob("*.toml")}
    assert "moth/configs/paper-2022.toml" in configs and configs <= set(names), sorted(
        configs - set(names))
    assert not any(n.startswith("moth/derive") for n in names)
    # every module of the source tree is in the wheel (a subpackage missing from
    # pyproject's `packages` list would be left out silently)
    source = {p.relative_to(ROOT).as_posix() for p in (ROOT / "moth").rglob("*.py")
              if "__pycache__" not in p.parts}
    missing = source - set(names)
    assert not missing, f"modules left out of the wheel (pyproject [tool.setuptools] packages): {sorted(missing)}"
    # the authors' data travel with their provenance (pyproject [tool.setuptools.package-data])
    data = {p.relative_to(ROOT).as_posix() for p in (ROOT / "moth" / "data").rglob("*")
            if p.is_file()}
    assert data and not data - set(names), sorted(data - set(names))


def test_requires_python_allows_only_versions_with_tomllib():
    """moth.model reads parameter files with tomllib (Python ≥ 3.11)."""
    import re
    import tomllib

    spec = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    low = tuple(int(x) for x in re.fullmatch(r">=\s*(\d+)\.(\d+)", spec.strip()).groups())
    uses_tomllib = any("import tomllib" in p.read_text() for p in (ROOT / "moth").rglob("*.py"))
    assert uses_tomllib and low >= (3, 11), spec


def test_citation_names_the_paper_by_its_doi():
    """CITATION.cff parses (YAML, CFF 1.2.0) and its preferred citation carries the paper's DOI."""
    import re

    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    paper = cff["preferred-citation"]
    assert paper["type"] == "article" and paper["journal"] == "Integrative Organismal Biology"
    assert re.fullmatch(r"10\.\d{4,9}(\.\d+)?/[A-Za-z0-9:/_;\-\.\(\)\[\]\\]+", paper["doi"])
    assert paper["doi"] == "10.1093/iob/obac039"
