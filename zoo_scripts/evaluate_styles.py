"""Evaluate trained style policies headless against follow-the-content, on fixed seeded contents.

    .venv/bin/python zoo_scripts/evaluate_styles.py --robot point --episodes 20 --out results/eval.csv

For each style it loads the newest model under ``<log-folder>/<style>``, builds the env it was
trained on (its saved env_kwargs), and runs ``--episodes`` episodes with the policy and with the
follow-the-content action on the same contents (env seeds ``EVALUATION_ENV_SEED + k``, 10_000 + k). It prints and
writes a CSV:
mean return, the weighted loss terms, end-point and mean position error (mm).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from npst3_gym.core.content import EVALUATION_ENV_SEED
from npst3_gym.core.losses import TERMS
from npst3_gym.core.names import ENV_BY_ROBOT as ENVS
from npst3_gym.core.names import STYLES
from npst3_gym.envs.episode import follow_act, policy_act, run_episode


def run_episodes(env, act, episodes: int) -> dict[str, float]:
    records = [run_episode(env, act, seed=EVALUATION_ENV_SEED + k) for k in range(episodes)]
    returns = [r.episode_return for r in records]
    row = {"return": float(np.mean(returns)), "return_std": float(np.std(returns))}
    weighted = np.mean([r.weighted_terms for r in records], axis=0)
    row.update({f"weighted_{t}": float(v) for t, v in zip(TERMS, weighted, strict=True)})
    row.update(
        end_error_mm=float(np.mean([r.end_error_mm for r in records])),
        mean_position_error_mm=float(np.mean([r.mean_position_error_mm for r in records])),
    )
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=sorted(ENVS), default="point")
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--log-folder", default="logs")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--out", default=None, help="CSV to write")
    args = parser.parse_args()

    import gymnasium as gym
    import pandas as pd
    from stable_baselines3 import TD3

    from npst3_gym.core.files import warn_pickle_once
    from npst3_gym.sb3.zoo import find_model, saved_env_kwargs

    env_id = ENVS[args.robot]
    rows = []
    for style in args.styles:
        try:
            model_path = find_model(Path(args.log_folder) / style, env_id)
        except FileNotFoundError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        kwargs = saved_env_kwargs(model_path)
        kwargs["style"] = style
        env = gym.make(env_id, **kwargs)
        warn_pickle_once(model_path, "SB3 model zip")
        model = TD3.load(model_path, device="cpu")
        policy = run_episodes(env, policy_act(model), args.episodes)
        follow = run_episodes(env, follow_act(env), args.episodes)
        env.close()
        for method, row in (("policy", policy), ("follow", follow)):
            rows.append({"style": style, "method": method, "model": str(model_path), **row})
    table = pd.DataFrame(rows)
    print(table.drop(columns=["model"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
