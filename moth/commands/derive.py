"""Regenerate generated/ from derive/ (SymPy); needs a source checkout and the [derive] extra.

This runs ``python -m derive`` in the source tree as a separate process: the
runtime package never imports derive/.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys

NAME = "derive"
HELP = "regenerate generated/ from the SymPy derivation (source checkout only)"


def add_arguments(parser):
    parser.add_argument("--check", action="store_true",
                        help="do not write: fail with a diff if generated/ is stale")
    parser.add_argument("--root", type=pathlib.Path, default=None,
                        help="source checkout (default: the one this package was installed from)")


def _root(arg) -> pathlib.Path:
    if arg is not None:
        root = arg
    else:
        import moth

        root = pathlib.Path(moth.__file__).resolve().parent.parent
    if not (root / "derive" / "__main__.py").exists():
        raise FileNotFoundError(f"no derive/ in {root}: `moth derive` needs a source checkout "
                                "(pass --root PATH)")
    return root


def run(args) -> int:
    root = _root(args.root)
    cmd = [sys.executable, "-m", "derive"]
    cmd += ["--check", "generated"] if args.check else ["--out", "generated"]
    return subprocess.call(cmd, cwd=root)
