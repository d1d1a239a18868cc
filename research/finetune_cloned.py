"""Fine-tune a cloned style policy with stock SB3 TD3: replay buffer pre-filled with optimiser episodes,
critic warmed up with the actor frozen, then TD3 with a smaller actor step.

    .venv/bin/python -m research.finetune_cloned --style calm --clone runs/clone --out runs/finetune --steps 10000

The cloned model (``<clone>/<style>/model.zip`` from zoo_scripts/clone_styles.py) is loaded into TD3
(CPU profile's hyperparameters) on NPST3-Point-v0 with residual actions and the time feature. The
replay buffer first receives ``--prefill`` optimiser episodes (their real env transitions and rewards).
For the first ``--critic-warmup`` gradient updates the actor's Adam step is scaled by 0 (a callback
swaps in npst3_gym.sb3.policies.ScaledAdam), then by ``--actor-scale``. Every ``--eval-every`` env steps the
actor is scored on the cloning validation contents (gain against follow and optimize); results and a
checkpoint go to ``<out>/<style>/`` (progress.json, model.zip).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from npst3_gym.core.content import training_contents
from npst3_gym.core.motion import EPISODE_STEPS
from npst3_gym.learn.cloning import Validation, teacher_labels
from npst3_gym.learn.runs import RunFolder
from npst3_gym.sb3.policies import ScaledAdam


class Schedule(BaseCallback):
    """Freeze the actor for the first updates, then let it move with a scaled step; score it regularly."""

    def __init__(self, warmup: int, actor_scale: float, every: int, validation: Validation, run: RunFolder) -> None:
        super().__init__()
        self.warmup, self.actor_scale, self.every = warmup, actor_scale, every
        self.validation, self.run = validation, run
        self.records: list[dict[str, float]] = []

    def _on_training_start(self) -> None:
        policy = self.model.policy
        lr = policy.actor.optimizer.param_groups[0]["lr"]
        policy.actor.optimizer = ScaledAdam(policy.actor.parameters(), lr_scale=0.0, lr=lr)  # frozen for the warm-up
        self._record()

    def _record(self) -> None:
        value, gain = self.validation.score(self.model.policy.actor)
        self.records.append(
            {
                "steps": self.num_timesteps,
                "wall_clock_s": self.run.elapsed_s(),
                "return": value,
                "gain": gain,
            }
        )
        print(f"steps {self.num_timesteps}: return {value:.3f}, gain {gain:.3f}", flush=True)
        self.run.progress.update(follow=self.validation.follow, optimize=self.validation.optimize, records=self.records)
        self.run.save_model("model.zip", self.model)
        self.run.save_progress()

    def _on_step(self) -> bool:
        if self.model._n_updates >= self.warmup:
            self.model.policy.actor.optimizer.lr_scale = self.actor_scale
        if self.num_timesteps % self.every == 0:
            self._record()
        return True


def prefill(model, env, contents: np.ndarray, style_mm: np.ndarray) -> int:
    """Add the optimiser's episodes on ``contents`` to the replay buffer as real env transitions."""
    _, actions, _ = teacher_labels(contents, style_mm)
    actions = actions.reshape(len(contents), EPISODE_STEPS, 3)
    added = 0
    for content, episode_actions in zip(contents, actions, strict=True):
        obs, _ = env.reset(options={"content": content})
        for action in episode_actions:
            next_obs, reward, terminated, truncated, _ = env.step(action)
            model.replay_buffer.add(
                {k: v[None] for k, v in obs.items()},
                {k: v[None] for k, v in next_obs.items()},
                action[None],
                np.array([reward]),
                np.array([terminated]),
                [{"TimeLimit.truncated": truncated}],
            )
            obs = next_obs
            added += 1
    return added


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--style", required=True)
    parser.add_argument("--clone", default="runs/clone")
    parser.add_argument("--out", default="runs/finetune")
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--prefill", type=int, default=128, help="optimiser episodes put in the replay buffer")
    parser.add_argument("--critic-warmup", type=int, default=3000, help="gradient updates with the actor frozen")
    parser.add_argument("--actor-scale", type=float, default=0.1, help="actor step / critic step after warm-up")
    parser.add_argument("--eval-every", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    import gymnasium as gym
    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    import npst3_gym  # noqa: F401
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.hyperparams.td3 import hyperparams

    config = hyperparams["NPST3-Point-v0"]
    env = gym.make("NPST3-Point-v0", style=args.style, action_mode="residual", time_feature=True)
    model = TD3.load(
        Path(args.clone) / args.style / "model.zip",
        env=env,
        device="cpu",
        seed=args.seed,
        learning_rate=config["learning_rate"],
        batch_size=config["batch_size"],
        tau=config["tau"],
        learning_starts=0,
        buffer_size=config["buffer_size"],
        action_noise=NormalActionNoise(np.zeros(3), config["noise_std"] * np.ones(3)),
        target_policy_noise=config["target_policy_noise"],
    )
    model.set_random_seed(args.seed)
    style_mm = load_style(args.style)
    added = prefill(model, env, training_contents(args.prefill, seed=args.seed + 5000), style_mm)
    print(f"{args.style}: {added} optimiser transitions in the replay buffer", flush=True)
    validation = Validation.prepare(style_mm)
    run = RunFolder(Path(args.out) / args.style, resume=False, wall_clock=False)  # the clock starts here
    schedule = Schedule(args.critic_warmup, args.actor_scale, args.eval_every, validation, run)
    model.learn(total_timesteps=args.steps, callback=schedule)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
