"""The derivation pipeline is deterministic and the committed generated/ is fresh.

Both generations run in parallel subprocesses, once per module; the freshness
test reuses the PYTHONHASHSEED=1 output instead of running
``python -m derive --check generated`` (which would derive a third time).
A generation takes ~5–20 s since 3be8dad. With 963e765 it took ~55 s under
PYTHONHASHSEED=1 and did not finish in 5–10 min under =2, which TIMEOUT now
turns into a failure. Deselect the module with ``-m "not slow"``.
"""

from __future__ import annotations

import difflib
import os
import pathlib
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"

pytestmark = pytest.mark.slow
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


def test_committed_generated_is_fresh(generations):
    """generated/ in the tree is byte-identical to a fresh derivation from derive/."""
    fresh, tree = _files(generations.result("1")), _files(GENERATED)
    assert set(fresh) == set(tree), f"file sets differ: fresh {sorted(fresh)}, tree {sorted(tree)}"
    assert fresh == tree, ("generated/ is stale; run `make derive`:\n"
                           + _diff(tree, fresh, "generated", "fresh"))


def test_derivation_is_deterministic(generations):
    """Two runs under different hash seeds write byte-identical files (within the time limit)."""
    a, b = _files(generations.result("1")), _files(generations.result("2"))
    assert a, "derive wrote no .py files"
    assert a == b, _diff(a, b, "seed1", "seed2")
