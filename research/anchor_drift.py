"""Where TD3 moves an anchored actor: toward the step reward, or toward the return?

    .venv/bin/python -m research.anchor_drift --run runs/levers/calm-anchored-polish-lownoise-s0

For a TD3 model with an :class:`~npst3_gym.sb3.policies.AnchoredActor` and the reward critic (a run of the
``anchored*`` levers, research/levers.py), along the actor's own episodes on the validation contents, at every
state: the *step* reward of the actor's action against its anchor's (the exact known reward, the critic's
``r``), and how the critic's two parts pull at the actor's action: the cosine of the correction (actor − anchor)
with dr/da (the known reward's gradient) and with dq/da (the learned part's). Per episode: the return of the
actor against the anchor's own episode. A correction that buys step reward while the return falls is TD3
following the myopic part of its critic, which the learned part does not offset.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    norm = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b / norm) if norm > 0 else float("nan")


def anchor_drift(model: Any, style: Any, contents: np.ndarray) -> dict[str, float]:
    """The means over the states of ``model``'s episodes on ``contents`` (C, 50, 3) mm (see the module doc)."""
    import gymnasium as gym
    import torch

    from npst3_gym.core.names import ENV_BY_ROBOT
    from npst3_gym.sb3.critics import afterstate
    from npst3_gym.sb3.policies import AnchoredActor

    actor, critic = model.policy.actor, model.critic
    if not isinstance(actor, AnchoredActor) or not hasattr(critic, "known_reward"):
        raise ValueError("anchor_drift needs a model with an anchored actor and the reward critic")
    env = gym.make(ENV_BY_ROBOT["point"], style=style, action_mode="residual", time_feature=True)

    def episode(anchor_only: bool, content: np.ndarray) -> tuple[float, list[dict[str, float]]]:
        obs, _ = env.reset(options={"content": content})
        total, rows, done = 0.0, [], False
        while not done:
            tensor, _ = model.policy.obs_to_tensor(obs)
            with torch.no_grad():
                mine, anchor = actor(tensor), actor.anchor_action(tensor).clamp(-1, 1)
            action = anchor if anchor_only else mine
            if not anchor_only:
                probe = mine.clone().requires_grad_(True)
                after = afterstate(tensor, probe)
                reward = critic.known_reward(tensor, after).sum()
                (g_r,) = torch.autograd.grad(reward, probe, retain_graph=True)
                (g_total,) = torch.autograd.grad(critic.q1_forward(tensor, probe).sum(), probe)
                g_q = g_total - g_r  # Q = r + q: the learned part's gradient
                with torch.no_grad():
                    r_anchor = critic.known_reward(tensor, afterstate(tensor, anchor))
                correction = (mine - anchor).numpy().ravel().astype(np.float64)
                rows.append(
                    {
                        "step_reward_gain": float(reward.detach() - r_anchor.sum()),
                        "cos_correction_dr": _cosine(correction, g_r.numpy().ravel().astype(np.float64)),
                        "cos_correction_dq": _cosine(correction, g_q.numpy().ravel().astype(np.float64)),
                        "cos_dr_dq": _cosine(g_r.numpy().ravel(), g_q.numpy().ravel()),
                        "correction_norm": float(np.linalg.norm(correction)),
                    }
                )
            obs, step_reward, done, _, _ = env.step(action.numpy().ravel())
            total += float(step_reward)
        return total, rows

    returns_gain, rows = [], []
    for content in contents:
        mine, states = episode(False, content)
        anchor, _ = episode(True, content)
        returns_gain.append(mine - anchor)
        rows += states
    summary = {key: float(np.nanmean([row[key] for row in rows])) for key in rows[0]}
    summary["step_reward_gain_positive_share"] = float(np.mean([row["step_reward_gain"] > 0 for row in rows]))
    summary["return_gain"] = float(np.mean(returns_gain))
    summary["episodes"] = len(contents)
    return summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, help="a train-style TD3 folder (its model.zip)")
    parser.add_argument("--contents", type=int, default=16, help="validation contents")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    from npst3_gym.core.content import VALIDATION_SEED, training_contents
    from npst3_gym.sb3.style_policy import load_policy, load_td3

    run = Path(args.run)
    model = load_td3(run / "model.zip", device="cpu")  # its reward critic keeps the run's style
    style_mm = load_policy(run / "actor.pt").style_mm  # the demo window the run trained on
    summary = anchor_drift(model, style_mm, training_contents(args.contents, VALIDATION_SEED))
    print(json.dumps({"run": args.run, **{k: round(v, 4) for k, v in summary.items()}}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
