"""The held-out gain of any trained policy (an rl_zoo3 / SB3 zip, an actor file, a train-style folder).

    .venv/bin/python zoo_scripts/held_out_gain.py --policy logs/td3/NPST3-Point-v0_1/NPST3-Point-v0.zip --style happy
    .venv/bin/python zoo_scripts/held_out_gain.py --policy logs/td3/NPST3-Panda-v0_1/NPST3-Panda-v0.zip --style happy \\
        --robot panda

Gain over following the content, as a fraction of what the direct optimiser reaches, on the held-out contents
(``npst3_gym.evaluation.held_out_contents``: line, sine, circle and 20 random linear and smooth windows), on the
kinematic body (the figure train-style prints and docs/results.md reports) or with ``--robot`` on a robot, where
follow, the policy and the optimiser's motion all run on the arm.
"""

from __future__ import annotations

import argparse

import torch

from npst3_gym.core.losses import PROFILE_NAMES
from npst3_gym.core.names import ENV_BY_ROBOT
from npst3_gym.evaluation.train_style import held_out_gain
from npst3_gym.motions.styles import load_style
from npst3_gym.sb3.style_policy import load_policy


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", required=True, help="SB3 zip, actor .pt or train-style folder")
    parser.add_argument("--style", required=True, help="the style it was trained for (bundled name or demo file)")
    parser.add_argument("--random", type=int, default=20, help="random linear and smooth contents each")
    parser.add_argument("--robot", choices=sorted(ENV_BY_ROBOT), default="point", help="the body to score on")
    parser.add_argument(
        "--action-mode",
        choices=("absolute", "residual"),
        help="for a zip with no rl_zoo3 config beside it (e.g. an optimize trial's best_model.zip)",
    )
    parser.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        help="loss profile of the returns (default: the policy's own, else faithful)",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.policy, action_mode=args.action_mode)
    profile = args.profile or policy.profile
    gain = held_out_gain(policy, load_style(args.style), random=args.random, robot=args.robot, profile=profile)
    print(
        f"{args.policy}: held-out gain over following the content {gain:.3f} ({args.style}, on {args.robot}, "
        f"profile {profile})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
