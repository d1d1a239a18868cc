"""Does exploration noise held over k steps find a style's gain more often than TD3's per-step noise?

    python -m research.chunk_noise --style calm --profile fidelity --chunks 1 7 49
    python -m research.chunk_noise --style calm --profile fidelity --policy runs/levers_fidelity/calm-.../actor.pt

The direct optimiser's gain on calm and sad lies in steps coordinated over the whole window, and TD3's
exploration (Gaussian noise of std 0.1 action units, i.e. 3 mm, drawn afresh every step) around the actor's
own action does not find it (issue 27). This measures the question behind an action-chunk lever before building
one: from a start (following the content, or a policy), it perturbs every action by noise that is drawn once
per chunk of k steps and held (the same per-step std; k = 1 is TD3's noise), replays each perturbed episode on
the validation contents with the env's own reward, and prints, per k, in gain units (0 = following, 1 = the
direct optimiser, as train-style's gain): the start's gain, the perturbed episodes' mean change, the share of
samples that improve on the start, and the mean over contents of the best sample's change (what an agent that
kept its best exploratory episode would have found).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import torch


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--style", required=True, help="bundled style name or demonstration file")
    parser.add_argument("--profile", default="faithful")
    parser.add_argument("--policy", default=None, help="the start: a policy file or bundled name (default: follow)")
    parser.add_argument("--kind", default="refined", help="the bundled policy's kind, for a bundled --policy")
    parser.add_argument("--contents", type=int, default=16, help="validation contents")
    parser.add_argument("--samples", type=int, default=32, help="noise samples per content and chunk length")
    parser.add_argument("--std", type=float, default=0.1, help="per-step noise std (action units)")
    parser.add_argument("--chunks", nargs="+", type=int, default=[1, 7, 49], help="chunk lengths k (steps)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)

    import gymnasium as gym

    import npst3_gym  # noqa: F401  (registers the envs)
    from npst3_gym.core.content import VALIDATION_SEED, training_contents
    from npst3_gym.envs.episode import policy_act, run_episode, track
    from npst3_gym.evaluation.metrics import evaluate_style
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.style_policy import load_policy

    contents = training_contents(args.contents, VALIDATION_SEED)
    style_window = load_style(args.style)
    named = {f"validation_{k:02d}": c for k, c in enumerate(contents)}
    baseline = evaluate_style(args.style, None, named, style_mm=style_window, profile=args.profile)
    follow = np.array([e.episode_return for e in baseline if e.method == "follow"])
    optimum = np.array([e.episode_return for e in baseline if e.method == "optimize"])
    scale = float(np.mean(optimum - follow))  # gain units, as gain_table's ratio of means

    if args.policy is None:
        env = gym.make("NPST3-Point-v0", style=style_window, profile=args.profile)
        start_name = "follow"

        def base_act(index: int) -> Any:
            return track(contents[index])
    else:
        policy = load_policy(args.policy, "point", kind=args.kind)
        env = gym.make("NPST3-Point-v0", style=style_window, **{**policy.env_options, "profile": args.profile})
        start_name = str(args.policy)

        def base_act(index: int) -> Any:
            return policy_act(policy)

    def perturbed_return(index: int, noise: np.ndarray | None) -> float:
        act = base_act(index)
        step = [0]

        def noisy(obs: Any, info: Any) -> np.ndarray:
            action = np.asarray(act(obs, info), dtype=np.float64)
            if noise is not None:
                action = np.clip(action + noise[step[0]], -1.0, 1.0)
            step[0] += 1
            return action

        return run_episode(env, noisy, content=contents[index]).episode_return

    starts = np.array([perturbed_return(i, None) for i in range(len(contents))])
    print(
        f"{args.style}, profile {args.profile}, start {start_name}: start gain "
        f"{np.mean(starts - follow) / scale:.3f} on {len(contents)} validation contents, noise std {args.std}",
        flush=True,
    )
    rng = np.random.default_rng(args.seed)
    steps = contents.shape[1] - 1
    for k in args.chunks:
        changes = np.zeros((len(contents), args.samples))
        for i in range(len(contents)):
            for m in range(args.samples):
                held = rng.normal(0.0, args.std, size=(-(-steps // k), 3))
                changes[i, m] = (perturbed_return(i, np.repeat(held, k, axis=0)[:steps]) - starts[i]) / scale
        print(
            f"k={k:2d}: mean change {changes.mean():+.3f}, improving {100 * np.mean(changes > 0):.0f} %, "
            f"best of {args.samples} {changes.max(axis=1).mean():+.3f}",
            flush=True,
        )
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
