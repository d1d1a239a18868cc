"""Probe a TD3 model's critic: does Q rank candidate actions the way the replayed returns do?

    .venv/bin/python zoo_scripts/critic_probe.py --model logs/td3/NPST3-Point-v0_1/NPST3-Point-v0.zip --style calm

Prints the means (sign agreement over candidate pairs, 0.5 = chance; Spearman's rho; how often Q and the
returns agree on the actor's action against zero) and writes the per-state table to ``--out``
(see npst3_gym.evaluation.critic_probe).
"""

from __future__ import annotations

import argparse
import json

import torch
from stable_baselines3 import TD3

import npst3_gym  # noqa: F401
from npst3_gym.evaluation.critic_probe import critic_probe


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", required=True, help="an SB3 TD3 zip")
    parser.add_argument("--style", required=True, help="the style it was trained for (name, file)")
    parser.add_argument("--action-mode", default="residual")
    parser.add_argument("--states-per-content", type=int, default=4)
    parser.add_argument("--random-candidates", type=int, default=6)
    parser.add_argument("--out", default=None, help="CSV of the per-state table")
    args = parser.parse_args()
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
