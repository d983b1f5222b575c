"""The derivation pipeline is deterministic and the committed generated/ is fresh.

The two derivation tests (marked ``slow``) run ``python -m derive`` under PYTHONHASHSEED=1
and =2 in parallel subprocesses; the freshness test reuses the PYTHONHASHSEED=1 output.
``make test`` deselects them (``-m "not slow"``): ``make check-generated``, which CI runs,
does the same two derivations (``derive --check`` under both hash seeds: fresh, hence the
same under both). What ``make test`` keeps is the cheap check below: every generated file
names the sha256 of today's derive/ sources and the pinned SymPy, so a change to derive/
without ``make derive`` fails without deriving. A generation takes ~5–20 s since 3be8dad.
With 963e765 it took ~55 s under PYTHONHASHSEED=1 and did not finish in 5–10 min under =2,
which TIMEOUT turns into a failure.
"""

from __future__ import annotations

import difflib
import hashlib
import os
import pathlib
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"

#: Limit [s] for both generations, from their start: well above a normal one
#: (~5–20 s, ~55 s before 3be8dad), so a runaway derivation fails instead of blocking.
TIMEOUT = 180


class _Generations:
    """Both derivations, started together; ``result(seed)`` waits for one of them."""

    def __init__(self, tmp_path_factory):
        self.procs = {}
        self.deadline = time.monotonic() + TIMEOUT
        for seed in ("1", "2"):
            out = tmp_path_factory.mktemp(f"gen-seed{seed}")
            env = {**os.environ, "PYTHONHASHSEED": seed}
            proc = subprocess.Popen([sys.executable, "-m", "derive", "--out", str(out)], cwd=ROOT,
                                    env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            self.procs[seed] = (out, proc)
        self.outputs = {}

    def result(self, seed: str) -> pathlib.Path:
        out, proc = self.procs[seed]
        if seed not in self.outputs:
            try:
                self.outputs[seed] = proc.communicate(
                    timeout=max(1.0, self.deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                self.outputs[seed] = proc.communicate()
                pytest.fail(f"derive (PYTHONHASHSEED={seed}) did not finish within {TIMEOUT} s")
        stdout, stderr = self.outputs[seed]
        assert proc.returncode == 0, (
            f"derive (PYTHONHASHSEED={seed}) failed:\n{stdout.decode()}\n{stderr.decode()}")
        return out

    def close(self):
        for _, proc in self.procs.values():  # only the two processes started here
            if proc.poll() is None:
                proc.kill()
                proc.communicate()


@pytest.fixture(scope="module")
def generations(tmp_path_factory):
    """``python -m derive --out DIR`` under PYTHONHASHSEED=1 and =2, run in parallel."""
    gens = _Generations(tmp_path_factory)
    yield gens
    gens.close()


def _files(d: pathlib.Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.glob("*.py"))}


def _diff(a: dict[str, bytes], b: dict[str, bytes], la: str, lb: str) -> str:
    lines = []
    for name in sorted(set(a) | set(b)):
        x = a.get(name, b"").decode().splitlines(keepends=True)
        y = b.get(name, b"").decode().splitlines(keepends=True)
        lines += difflib.unified_diff(x, y, f"{la}/{name}", f"{lb}/{name}")
    return "".join(lines[:200])


def _source_hash() -> str:
    """sha256 of the derive/ sources as derive.build.source_hash computes it (names and bytes)."""
    h = hashlib.sha256()
    for path in sorted((ROOT / "derive").glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def test_generated_names_todays_derive_sources():
    """Each generated module's header (and moth.generated.SOURCE_HASH) holds the sha256 of the
    derive/ sources as they are now and the pinned SymPy version: derive/ was not changed since
    ``make derive`` (the full check, a fresh derivation, is ``make check-generated``)."""
    import tomllib

    from moth.generated import SOURCE_HASH, SYMPY_VERSION

    digest = _source_hash()
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert f"sympy=={SYMPY_VERSION}" in extras["derive"]
    assert SOURCE_HASH == digest, "derive/ changed since generated/ was written: run `make derive`"
    modules = sorted(GENERATED.glob("*.py"))
    assert {p.name for p in modules} >= {"__init__.py", "dynamics.py", "lanes.py", "solvers.py"}
    for path in modules:
        head = path.read_text().split('"""')[0]
        assert f"# derive/ sources sha256: {digest}\n" in head, f"{path.name}: run `make derive`"
        assert f"# SymPy version: {SYMPY_VERSION}\n" in head, path.name


@pytest.mark.slow
def test_committed_generated_is_fresh(generations):
    """generated/ in the tree is byte-identical to a fresh derivation from derive/."""
    fresh, tree = _files(generations.result("1")), _files(GENERATED)
    assert set(fresh) == set(tree), f"file sets differ: fresh {sorted(fresh)}, tree {sorted(tree)}"
    assert fresh == tree, ("generated/ is stale; run `make derive`:\n"
                           + _diff(tree, fresh, "generated", "fresh"))


@pytest.mark.slow
def test_derivation_is_deterministic(generations):
    """Two runs under different hash seeds write byte-identical files (within the time limit)."""
    a, b = _files(generations.result("1")), _files(generations.result("2"))
    assert a, "derive wrote no .py files"
    assert a == b, _diff(a, b, "seed1", "seed2")
