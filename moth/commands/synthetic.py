"""Write a made-up experiment: DeepLabCut tracks and lever trials, for trying the analyses.

Writes into OUT (a new or empty folder; nothing is written over files):

* ``OUT/tracks/<group>/<group>-01.csv``, ...: single-animal DeepLabCut CSVs of the
  body part ``head``, random walks in px; group k steps 2(k + 1) px per frame
  (standard deviation), so the groups differ in RMS velocity. No frame rate is
  recorded: analyse them with ``moth tracks OUT/tracks --fps 100``.
* ``OUT/lever/``: ``trials.csv`` and one sinusoidal lever trial per specimen and
  driving frequency (0.2, 1, 5, 10, 20 Hz; 10 s at 500 samples/s) with a known
  kappa: ``moth stiffness OUT/lever`` should find it.

Nothing here is a measurement (moth.experiment.synthetic; docs/experiments.md).
"""

from __future__ import annotations

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "synthetic"
HELP = "write made-up DeepLabCut tracks and lever trials to try the analyses on"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, help="a new or empty folder")
    parser.add_argument("--groups", nargs="+", default=["sham", "restricted"], metavar="NAME",
                        help="track groups, one subfolder each (default: sham restricted)")
    parser.add_argument("--per-group", type=int, default=6,
                        help="tracks per group (default: 6)")
    parser.add_argument("--frames", type=int, default=300,
                        help="frames per track (default: 300, 3 s at 100 frames/s)")
    parser.add_argument("--specimens", type=int, default=2,
                        help="lever specimens, five trials each (default: 2)")
    parser.add_argument("--kappa", type=float, default=23000.0,
                        help="true kappa of the lever trials, dyn*cm/rad (default: 23000, "
                             "Table A2)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every draw (default: 0)")


def run(args) -> int:
    from moth.experiment.synthetic import write_synthetic

    res = write_synthetic(args.out, groups=args.groups, per_group=args.per_group,
                          frames=args.frames, seed=args.seed, kappa=args.kappa,
                          specimens=args.specimens)
    print(f"{res['track_files']} DeepLabCut tracks ({len(args.groups)} groups, {args.frames} "
          f"frames each, no frame rate recorded) -> {res['tracks']}")
    print(f"{res['trial_files']} lever trials (true kappa {args.kappa:g} dyn*cm/rad) -> "
          f"{res['lever']}")
    print(f"try: moth tracks {res['tracks']} --fps 100 --out tracks-out; "
          f"moth stiffness {res['lever']}")
    return 0
