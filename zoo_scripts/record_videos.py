"""Record a video of each trained style policy (rl_zoo3's record_video through npst3_gym.sb3.zoo).

    .venv/bin/python zoo_scripts/record_videos.py --robot panda --steps 98 --out videos

Writes ``<out>/<style>/*.mp4`` (rgb_array frames: the robot, the content path in green and the
generated path in red; the point env draws both views of the motion).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from npst3_gym.core.names import ENV_BY_ROBOT as ENVS
from npst3_gym.core.names import STYLES


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=sorted(ENVS), default="point")
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--log-folder", default="logs")
    parser.add_argument("--steps", type=int, default=98, help="video length in env steps (49 per episode)")
    parser.add_argument("--out", default="videos")
    args = parser.parse_args()
    failed = []
    for style in args.styles:
        cmd = [
            sys.executable,
            "-m",
            "npst3_gym.sb3.zoo",
            "record_video",
            "--algo",
            "td3",
            "--env",
            ENVS[args.robot],
            "-f",
            str(Path(args.log_folder) / style),
            "-n",
            str(args.steps),
            "-o",
            str(Path(args.out) / style),
            "--env-kwargs",
            f"style:{style!r}",
        ]
        print("+", " ".join(cmd), flush=True)
        if subprocess.run(cmd, check=False).returncode:
            failed.append(style)
    if failed:
        print(f"recording failed for: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
