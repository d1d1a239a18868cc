"""The held-out gain of the one-step greedy policy: each step, the residual action of a grid that maximises the
exact step reward (``npst3_gym.sb3.critics.KnownReward``), or with ``--ascent N`` the action that N steps of
gradient ascent on that reward reach from a = 0 (a smooth, only approximately greedy policy).

    .venv/bin/python -m research.greedy_gain --styles calm sad happy angry --grid 5 --random 2
    .venv/bin/python -m research.greedy_gain --styles calm sad --ascent 60 --random 2

What TD3 with the reward critic and gamma = 0 can learn at best (its actor climbs the same step reward, over
continuous actions instead of a grid): a yardstick between following (gain 0) and the direct optimiser (1) on
the held-out contents (``npst3_gym.evaluation.held_out_contents``; kinematic body, the env's own reward).
"""

from __future__ import annotations

import argparse
import itertools
from typing import Any

import numpy as np
import torch


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--styles", nargs="+", required=True, help="bundled style names or demonstration files")
    parser.add_argument("--grid", type=int, default=5, help="candidate actions per axis, in [-1, 1] (grid**3 in all)")
    parser.add_argument("--random", type=int, default=20, help="random linear and smooth held-out contents each")
    parser.add_argument(
        "--ascent", type=int, default=0, help="Adam steps (rate 0.05, on tanh-squashed actions) from a = 0; 0: the grid"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)

    import gymnasium as gym
    import pandas as pd

    from npst3_gym.envs.episode import run_episode
    from npst3_gym.envs.wrappers import EnvOptions
    from npst3_gym.evaluation import evaluate_style, held_out_contents
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.critics import KnownReward, afterstate

    axis = np.linspace(-1.0, 1.0, args.grid)
    candidates = torch.tensor(list(itertools.product(axis, axis, axis)), dtype=torch.float32)
    contents = held_out_contents(random=args.random)
    for style in args.styles:
        style_mm = load_style(style)
        env = EnvOptions(gym.make("NPST3-Point-v0", style=style_mm), action_mode="residual", time_feature=True)
        known = KnownReward()
        known.configure(env)

        def act(observation: dict[str, np.ndarray], info: Any, known: KnownReward = known) -> np.ndarray:
            batch = {k: torch.as_tensor(v)[None].expand(len(candidates), *v.shape) for k, v in observation.items()}
            with torch.no_grad():
                rewards = known(batch, afterstate(batch, candidates))
            return candidates[int(rewards.argmax())].numpy()

        def ascend(observation: dict[str, np.ndarray], info: Any, known: KnownReward = known) -> np.ndarray:
            batch = {k: torch.as_tensor(v)[None] for k, v in observation.items()}
            raw = torch.zeros(1, 3, requires_grad=True)
            optimiser = torch.optim.Adam([raw], lr=0.05)
            for _ in range(args.ascent):
                optimiser.zero_grad()
                (-known(batch, afterstate(batch, torch.tanh(raw))).sum()).backward()
                optimiser.step()
            return torch.tanh(raw)[0].detach().numpy()

        chooser = ascend if args.ascent else act
        greedy = pd.Series({name: run_episode(env, chooser, content=c).episode_return for name, c in contents.items()})
        table = pd.DataFrame([e.row() for e in evaluate_style(str(style), None, contents, style_mm=style_mm)])
        means = table.pivot_table(index="content", columns="method", values="return")
        follow, optimize = means["follow"].mean(), means["optimize"].mean()
        gain = (greedy.mean() - follow) / (optimize - follow)
        print(
            f"{style}: one-step greedy gain {gain:.3f} over following ({len(contents)} held-out contents, "
            f"{f'{args.ascent} ascent steps' if args.ascent else f'{len(candidates)} candidate actions'}; "
            f"mean returns: follow {follow:.4f}, greedy {greedy.mean():.4f}, "
            f"optimize {optimize:.4f})",
            flush=True,
        )
        env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
