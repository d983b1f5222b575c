"""Prepare a blinded scoring set: shuffled clips with neutral names.

VIDEOS_DIR holds one subfolder per treatment, or a ``manifest.csv`` with
columns ``file`` and ``treatment``. The clips are copied to ``--out`` as
``clip_001.mp4``, ... in random order with a blank ``scoresheet.csv``; the
key (neutral name -> original file, treatment) goes to ``<out>_key.csv``
beside the folder, or to ``--key``. An existing key is never overwritten.
"""

from __future__ import annotations

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "blind"
HELP = "copy clips to shuffled neutral names and write a separate key"


def add_arguments(parser) -> None:
    parser.add_argument("videos_dir", help="clips: one subfolder per treatment, or manifest.csv")
    parser.add_argument("--out", required=True, help="folder for the renamed clips")
    parser.add_argument("--seed", type=int, default=None,
                        help="shuffle seed, an integer in [0, 2^64) (default: random)")
    parser.add_argument("--key", default=None, help="key CSV path (default: <out>_key.csv)")


def run(args) -> int:
    from moth.experiment.blinding import blind

    res = blind(args.videos_dir, args.out, seed=args.seed, key_path=args.key)
    print(f"{len(res.clips)} clips -> {res.out_dir} (scoring sheet {res.sheet_path.name})")
    print(f"key -> {res.key_path} (seed {res.seed}, blinding {res.blinding}); keep it from the scorers")
    return 0
