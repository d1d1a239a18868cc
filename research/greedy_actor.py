"""TD3's gamma = 0 actor without a critic: does the actor network learn the one-step greedy policy at all?

    .venv/bin/python -m research.greedy_actor --style calm --steps 10000

The same actor as train-style's TD3 (the CPU preset, the follow start), the same data (its own actions plus
N(0, 0.1) noise on the env's training contents, 100 random start-up steps), the same update schedule (an
actor step of batch 256, Adam 1e-3, every second env step), but the objective is the exact step reward
itself (``npst3_gym.sb3.critics.KnownReward``: what TD3's reward critic gives the actor at gamma = 0, without
the learned part that fits zero). Prints the validation gain (train-style's 16 validation contents) every
``--check`` env steps and the held-out gain of the best actor. A diagnostic, not a training method: it is
not stock TD3 (research/results/td3.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--style", required=True, help="a bundled style name or a demonstration file")
    parser.add_argument("--steps", type=int, default=10_000, help="env steps")
    parser.add_argument("--check", type=int, default=2000, help="env steps between validations")
    parser.add_argument("--actor-lr", type=float, default=1e-3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)

    import copy

    import gymnasium as gym
    from stable_baselines3 import TD3

    from npst3_gym.envs.wrappers import EnvOptions
    from npst3_gym.evaluation.train_style import held_out_gain
    from npst3_gym.learn.cloning import Validation
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.critics import KnownReward, afterstate
    from npst3_gym.sb3.policies import NPST3Policy, follow_start
    from npst3_gym.sb3.style_policy import StylePolicy

    style_mm = load_style(args.style)
    env = EnvOptions(gym.make("NPST3-Point-v0", style=style_mm), action_mode="residual", time_feature=True)
    model = TD3(NPST3Policy, env, seed=args.seed, device="cpu", policy_kwargs={"preset": "cpu"})
    actor = follow_start(model).policy.actor  # the follow start, as train-style's TD3
    optimiser = torch.optim.Adam(actor.parameters(), lr=args.actor_lr)
    known = KnownReward()
    known.configure(env)
    validation = Validation.prepare(style_mm)
    rng = np.random.default_rng(args.seed)

    keys = ("content", "generated", "step")
    buffer: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    observation, _ = env.reset(seed=args.seed)
    best_gain, best_actor = validation.score(actor)[1], copy.deepcopy(actor)
    print(f"step 0: validation gain {best_gain:.3f}", flush=True)
    start = time.perf_counter()
    for step in range(1, args.steps + 1):
        for k in keys:
            buffer[k].append(observation[k])
        if step <= 100:
            action = rng.uniform(-1, 1, 3)
        else:
            with torch.no_grad():
                batch = {k: torch.as_tensor(observation[k])[None] for k in keys}
                action = actor(batch)[0].numpy() + rng.normal(0, 0.1, 3)
        observation, _, terminated, truncated, _ = env.step(np.clip(action, -1, 1).astype(np.float32))
        if terminated or truncated:
            observation, _ = env.reset()
        if step > 100 and step % 2 == 0:
            rows = rng.integers(0, len(buffer["step"]), 256)
            batch = {k: torch.as_tensor(np.stack([buffer[k][i] for i in rows])) for k in keys}
            loss = -known(batch, afterstate(batch, actor(batch))).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        if step % args.check == 0:
            gain = validation.score(actor)[1]
            if gain > best_gain:
                best_gain, best_actor = gain, copy.deepcopy(actor)
            print(f"step {step}: validation gain {gain:.3f} ({time.perf_counter() - start:.0f} s)", flush=True)

    policy = StylePolicy(best_actor, action_mode="residual", time_feature=True, style=str(args.style))
    gain = held_out_gain(policy, style_mm)
    print(f"{args.style}: best validation gain {best_gain:.3f}; its held-out gain {gain:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
