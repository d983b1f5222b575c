"""python -m derive --out DIR | --check DIR"""

import argparse
import pathlib
import sys
import time

from derive.build import check, write


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", type=pathlib.Path, help="write the generated modules into DIR")
    g.add_argument("--check", type=pathlib.Path, help="fail with a diff if DIR is stale")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.check:
        return check(args.check)
    for path in write(args.out):
        print(f"wrote {path}")
    print(f"derived in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
