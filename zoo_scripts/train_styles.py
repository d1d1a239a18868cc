"""Train a TD3 style policy for each style on one body, through the zoo wrapper (npst3_gym.sb3.zoo).

    .venv/bin/python zoo_scripts/train_styles.py --robot point --steps 100000 --workers 2 --save-freq 10000

Each style trains in its own log folder (``<log-folder>/<style>``, TensorBoard in ``<tb>/<style>``)
with a fixed seed. With ``--save-freq`` rl_zoo3 writes checkpoints; ``--resume`` continues each
style from its newest checkpoint (or final model), so a crash loses at most one interval.
Arguments after ``--`` go to rl_zoo3's train unchanged.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from npst3_gym.core.names import ENV_BY_ROBOT as ENVS
from npst3_gym.core.names import STYLES


def newest_checkpoint(folder: Path, env_id: str) -> Path | None:
    """The newest rl_zoo3 checkpoint (rl_model_<steps>_steps.zip) or final model of env_id under folder."""
    candidates = list(folder.glob(f"td3/{env_id}_*/rl_model_*_steps.zip")) + list(
        folder.glob(f"td3/{env_id}_*/{env_id}.zip")
    )
    return max(candidates, key=lambda p: p.stat().st_mtime) if candidates else None


def command(style: str, args: argparse.Namespace, extra: list[str]) -> list[str]:
    env_id = ENVS[args.robot]
    log = Path(args.log_folder) / style
    cmd = [
        sys.executable,
        "-m",
        "npst3_gym.sb3.zoo",
        "train",
        "--algo",
        "td3",
        "--env",
        env_id,
        "--env-kwargs",
        f"style:{style!r}",
        "-n",
        str(args.steps),
        "--seed",
        str(args.seed),
        "-f",
        str(log),
        "-tb",
        str(Path(args.tb) / style),
        "--log-interval",
        "10",
    ]
    if args.conf_file:
        cmd += ["--conf-file", args.conf_file]
    if args.save_freq:
        cmd += ["--save-freq", str(args.save_freq)]
    if args.resume:
        previous = newest_checkpoint(log, env_id)
        if previous is not None:
            cmd += ["-i", str(previous)]
    return cmd + extra


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=sorted(ENVS), default="point")
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--steps", type=int, default=100_000, help="env steps per style")
    parser.add_argument("--workers", type=int, default=1, help="styles trained at once")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--log-folder", default="logs")
    parser.add_argument("--tb", default="runs", help="TensorBoard folder")
    parser.add_argument("--save-freq", type=int, default=0, help="checkpoint every N steps (0: none)")
    parser.add_argument("--conf-file", default=None, help="zoo config (default: npst3_gym.sb3.hyperparams.td3)")
    parser.add_argument("--resume", action="store_true", help="continue from each style's newest checkpoint")
    args, extra = parser.parse_known_args()
    extra = [a for a in extra if a != "--"]
    commands = [command(style, args, extra) for style in args.styles]

    def run(cmd: list[str]) -> int:
        print("+", " ".join(cmd), flush=True)
        return subprocess.run(cmd, check=False).returncode

    with ThreadPoolExecutor(max_workers=max(1, args.workers)) as pool:
        codes = list(pool.map(run, commands))
    failed = [s for s, code in zip(args.styles, codes, strict=True) if code]
    if failed:
        print(f"training failed for: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
