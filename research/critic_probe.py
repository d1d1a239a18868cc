"""The critic probe: does a TD3 critic rank actions the way the returns do?

For a saved TD3 model, states are sampled along its own (deterministic) episodes on validation
contents; at each state a few candidate actions are tried — the actor's, zero (in residual mode:
follow the content) and random ones. Each candidate's *true* discounted return-to-go comes from
replaying the episode on the deterministic kinematic body (the prefix, the candidate, then the actor
to the end); its Q value from the critic. Per state:

- **sign agreement**: the fraction of candidate pairs that Q and the returns order the same way
  (0.5 is chance);
- **rank correlation**: Spearman's rho between Q and the returns over the candidates;
- **actor vs zero**: whether Q and the returns agree on the actor's action against the zero action;
- **gradient cosine**: the cosine between the critic's action gradient dQ/da at the actor's action (what
  the actor's update follows) and the returns' own gradient there (central differences of replays,
  ``gradient_step`` apart); > 0 means the actor update goes uphill.

These say whether a change to TD3 helped the critic before the policy's gain moves. As a script:

    .venv/bin/python -m research.critic_probe --model logs/td3/NPST3-Point-v0_1/NPST3-Point-v0.zip --style calm

prints the means (sign agreement over candidate pairs, 0.5 = chance; Spearman's rho; how often Q and the
returns agree on the actor's action against zero) and writes the per-state table to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.content import VALIDATION_SEED, training_contents
from npst3_gym.core.motion import EPISODE_STEPS
from npst3_gym.core.names import ENV_BY_ROBOT


@dataclass
class ProbeResult:
    """Per sampled state (pandas ``table``: content, step, sign agreement, rank correlation, actor vs zero)
    and the means (``summary``)."""

    table: Any
    summary: dict[str, float]


def _returns_to_go(rewards: list[float], gamma: float) -> float:
    total = 0.0
    for reward in reversed(rewards):
        total = reward + gamma * total
    return total


def critic_probe(
    model: Any,
    style: Any,
    *,
    action_mode: str = "residual",
    contents: NDArray[np.float64] | None = None,
    states_per_content: int = 4,
    random_candidates: int = 6,
    seed: int = 0,
    gradient_step: float = 0.05,
) -> ProbeResult:
    """Probe ``model``'s critic (an SB3 TD3 model with an NPST3 policy, Dict or flat observations) for a style.

    Args:
        model: the TD3 model.
        style: anything the env's ``style`` takes (a bundled name, a demo file, a (50, 3) window in mm).
        action_mode: the env action mode the model was trained with.
        contents: (C, 50, 3) mm; default: 8 validation contents.
        states_per_content: states sampled along each content's episode (steps 1..48, seeded).
        random_candidates: random actions tried beside the actor's and zero.
        seed: picks the states and the random candidates.
        gradient_step: the central-difference step of the returns' action gradient (action units, 1 = 30 mm).
    """
    import gymnasium as gym
    import pandas as pd
    import torch
    from scipy.stats import spearmanr

    from npst3_gym.envs.spaces import FLAT_MOTION_SIZE, flatten_observation

    flat = not hasattr(model.observation_space, "spaces")
    space = model.observation_space
    time_feature = space.shape == (FLAT_MOTION_SIZE + 1,) if flat else "step" in space.spaces

    def make() -> Any:
        return gym.make(ENV_BY_ROBOT["point"], style=style, action_mode=action_mode, time_feature=time_feature)

    env, replay_env = make(), make()  # the sampled episode, and the replays from its states
    chosen = training_contents(8, VALIDATION_SEED) if contents is None else np.asarray(contents, dtype=np.float64)
    rng = np.random.default_rng(seed)
    gamma = float(model.gamma)

    def as_input(obs: dict[str, Any]) -> Any:
        return flatten_observation(obs) if flat else obs

    def actor(obs: dict[str, Any]) -> NDArray[np.float32]:
        return np.asarray(model.predict(as_input(obs), deterministic=True)[0], dtype=np.float32)

    def q_value(obs: dict[str, Any], action: NDArray[np.float32]) -> float:
        tensor, _ = model.policy.obs_to_tensor(as_input(obs))
        with torch.no_grad():
            action_tensor = torch.as_tensor(action, dtype=torch.float32).reshape(1, -1)
            return float(model.critic.q1_forward(tensor, action_tensor).item())

    def q_gradient(obs: dict[str, Any], action: NDArray[np.float32]) -> NDArray[np.float64]:
        tensor, _ = model.policy.obs_to_tensor(as_input(obs))
        action_tensor = torch.as_tensor(action, dtype=torch.float32).reshape(1, -1).requires_grad_(True)
        (grad,) = torch.autograd.grad(model.critic.q1_forward(tensor, action_tensor).sum(), action_tensor)
        return grad.numpy().astype(np.float64).ravel()

    def replay(content: NDArray[np.float64], prefix: list[NDArray[np.float32]], first: NDArray[np.float32]) -> float:
        obs, _ = replay_env.reset(options={"content": content})
        for action in prefix:
            obs, *_ = replay_env.step(action)
        rewards, action, done = [], first, False
        while not done:
            obs, reward, done, _, _ = replay_env.step(action)
            rewards.append(float(reward))
            if not done:
                action = actor(obs)
        return _returns_to_go(rewards, gamma)

    rows = []
    for index, content in enumerate(chosen):
        obs, _ = env.reset(options={"content": content})
        prefix: list[NDArray[np.float32]] = []
        steps = set(rng.choice(np.arange(1, EPISODE_STEPS), size=states_per_content, replace=False).tolist())
        for step in range(1, EPISODE_STEPS):
            if step in steps:
                candidates = [actor(obs), np.zeros(3, np.float32)]
                candidates += [rng.uniform(-1, 1, 3).astype(np.float32) for _ in range(random_candidates)]
                q = np.array([q_value(obs, a) for a in candidates])
                g = np.array([replay(content, prefix, a) for a in candidates])
                pairs = [(i, j) for i in range(len(q)) for j in range(i + 1, len(q)) if g[i] != g[j]]
                agree = np.mean([np.sign(q[i] - q[j]) == np.sign(g[i] - g[j]) for i, j in pairs]) if pairs else np.nan
                rho = float(spearmanr(q, g).statistic) if np.ptp(g) > 0 and np.ptp(q) > 0 else np.nan
                true_gradient = np.zeros(3)
                for axis in range(3):
                    nudge = np.zeros(3, np.float32)
                    nudge[axis] = gradient_step
                    up = replay(content, prefix, np.clip(candidates[0] + nudge, -1, 1))
                    down = replay(content, prefix, np.clip(candidates[0] - nudge, -1, 1))
                    true_gradient[axis] = (up - down) / (2 * gradient_step)
                critic_gradient = q_gradient(obs, candidates[0])
                norms = np.linalg.norm(true_gradient) * np.linalg.norm(critic_gradient)
                cosine = float(true_gradient @ critic_gradient / norms) if norms > 0 else np.nan
                rows.append(
                    {
                        "content": index,
                        "step": step,
                        "sign_agreement": float(agree),
                        "rank_correlation": rho,
                        "actor_vs_zero_agrees": bool(np.sign(q[0] - q[1]) == np.sign(g[0] - g[1])),
                        "return_gain_actor_over_zero": float(g[0] - g[1]),
                        "q_gain_actor_over_zero": float(q[0] - q[1]),
                        "return_spread": float(np.ptp(g)),
                        "gradient_cosine": cosine,
                        **{f"return_gradient_{axis}": float(v) for axis, v in zip("xyz", true_gradient, strict=True)},
                        **{f"q_gradient_{axis}": float(v) for axis, v in zip("xyz", critic_gradient, strict=True)},
                    }
                )
            action = actor(obs)
            prefix.append(action)
            obs, *_ = env.step(action)
    env.close()
    replay_env.close()
    table = pd.DataFrame(rows)
    summary = {
        "states": float(len(table)),
        "sign_agreement": float(table["sign_agreement"].mean()),
        "rank_correlation": float(table["rank_correlation"].mean()),
        "actor_vs_zero_agreement": float(table["actor_vs_zero_agrees"].mean()),
        "mean_return_gain_actor_over_zero": float(table["return_gain_actor_over_zero"].mean()),
        "mean_q_gain_actor_over_zero": float(table["q_gain_actor_over_zero"].mean()),
        "gradient_cosine": float(table["gradient_cosine"].mean()),
        "gradient_uphill": float((table["gradient_cosine"] > 0).mean()),
    }
    return ProbeResult(table, summary)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", required=True, help="an SB3 TD3 zip")
    parser.add_argument("--style", required=True, help="the style it was trained for (name, file)")
    parser.add_argument("--action-mode", default="residual")
    parser.add_argument("--states-per-content", type=int, default=4)
    parser.add_argument("--random-candidates", type=int, default=6)
    parser.add_argument("--out", default=None, help="CSV of the per-state table")
    args = parser.parse_args()
    import torch
    from stable_baselines3 import TD3

    import npst3_gym  # noqa: F401 - registers the env ids

    torch.set_num_threads(1)
    model = TD3.load(args.model, device="cpu")
    result = critic_probe(
        model,
        args.style,
        action_mode=args.action_mode,
        states_per_content=args.states_per_content,
        random_candidates=args.random_candidates,
    )
    print(json.dumps(result.summary, indent=2))
    if args.out:
        result.table.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
