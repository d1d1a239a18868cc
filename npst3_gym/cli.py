"""The ``npst3-gym`` command line (also ``python -m npst3_gym``).

Commands import what they need when they run, so ``--help`` is instant. Errors in the input
(a missing file, a bad array, an unknown name) print one line on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path


def _demo(args: argparse.Namespace) -> int:
    from npst3_gym.demo import run_demo

    run_demo(out_dir=Path(args.out), encoder=args.encoder, seed=args.seed)
    return 0


def _train_encoder(args: argparse.Namespace) -> int:
    from npst3_gym.encoder_training import main as train_main

    return train_main(args.rest)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="npst3-gym", description="Neural Policy Style Transfer with TD3 (NPST3) tools."
    )
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser(
        "demo",
        help="score a generated content motion against each bundled style with the bundled encoder",
        description="The main job on bundled defaults: generate a content motion, compute the NPST3 loss terms "
        "and reward of following it exactly and of a naive stylization for every bundled style, and write a "
        "CSV table and the motions to --out.",
    )
    demo.add_argument("--out", default="npst3_out", help="output folder (default: npst3_out)")
    demo.add_argument("--encoder", default=None, help="encoder weights (.pt of ours or Keras .h5); default: bundled")
    demo.add_argument("--seed", type=int, default=0, help="seed of the generated content motion")
    demo.set_defaults(handler=_demo)

    train = commands.add_parser("train-encoder", help="train the motion autoencoder (see --help of it)", add_help=False)
    train.add_argument("rest", nargs=argparse.REMAINDER)
    train.set_defaults(handler=_train_encoder)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except (ValueError, FileNotFoundError) as error:
        print(f"npst3-gym {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
