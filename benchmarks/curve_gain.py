"""Gain of a trained policy over follow-the-content, against the direct optimiser, on the evaluation contents.

    .venv/bin/python -m benchmarks.curve_gain --eval-csv runs/curve/eval.csv --style happy --episodes 20

Rebuilds the evaluate_styles.py contents (NPST3-Point-v0, linear content, seeds 10_000 + k),
optimises them all at once with npst3_gym.learn.optimize, and prints
gain = (R_policy - R_follow) / (R_optimize - R_follow).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import pandas as pd

import npst3_gym  # noqa: F401
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.learn.optimize import optimize_windows
from npst3_gym.motions.styles import load_style


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--eval-csv", required=True)
    parser.add_argument("--style", default="happy")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--iterations", type=int, default=OPTIMIZE_ITERATIONS)
    args = parser.parse_args()
    env = gym.make("NPST3-Point-v0", style=args.style)
    contents = []
    for k in range(args.episodes):
        env.reset(seed=10_000 + k)
        contents.append(env.unwrapped.content_mm.copy())
    started = time.perf_counter()
    result = optimize_windows(np.stack(contents), load_style(args.style), iterations=args.iterations)
    seconds = time.perf_counter() - started
    table = pd.read_csv(args.eval_csv)
    row = table[(table["style"] == args.style)].set_index("method")["return"]
    r_opt = -float(result.episode_loss.mean())
    r_follow_opt = -float(result.follow_loss.mean())
    gain = (row["policy"] - row["follow"]) / (r_opt - row["follow"])
    print(
        f"style {args.style}: R_follow {row['follow']:.4f} (optimiser's own follow {r_follow_opt:.4f}), "
        f"R_policy {row['policy']:.4f}, R_optimize {r_opt:.4f} ({args.iterations} iterations, "
        f"{args.episodes} windows in {seconds:.0f} s); gain {gain:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
