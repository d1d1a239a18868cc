"""Plot training curves (episode return vs env steps) of each style from the rl_zoo3 monitor logs.

    .venv/bin/python zoo_scripts/plot_training.py --robot point --out docs/figures/training_point.png

Reads ``<log-folder>/<style>/td3/<env>_*/*.monitor.csv`` (the newest run of each style); draws the
rolling mean of the return and, with ``--eval-csv`` (from evaluate_styles.py), each style's
follow-the-content return as a dashed line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from npst3_gym.core.names import ENV_BY_ROBOT as ENVS
from npst3_gym.core.names import STYLES


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=sorted(ENVS), default="point")
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--log-folder", default="logs")
    parser.add_argument("--window", type=int, default=20, help="episodes in the rolling mean")
    parser.add_argument("--eval-csv", default=None, help="evaluate_styles.py output, for the follow lines")
    parser.add_argument("--out", default="training.png")
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    env_id = ENVS[args.robot]
    follow = {}
    if args.eval_csv:
        table = pd.read_csv(args.eval_csv)
        follow = dict(table[table["method"] == "follow"][["style", "return"]].values)
    fig, ax = plt.subplots(figsize=(7, 4))
    plotted = 0
    for index, style in enumerate(args.styles):
        runs = sorted(
            Path(args.log_folder, style, "td3").glob(f"{env_id}_*"), key=lambda p: int(p.name.rsplit("_", 1)[1])
        )
        monitors = list(runs[-1].glob("*.monitor.csv")) if runs else []
        if not monitors:
            print(f"no monitor log for {style} under {args.log_folder}/{style}")
            continue
        data = pd.read_csv(monitors[0], skiprows=1)
        steps = data["l"].cumsum()
        color = f"C{index}"
        ax.plot(steps, data["r"].rolling(args.window, min_periods=1).mean(), color=color, label=f"{style} (TD3)")
        if style in follow:
            ax.axhline(follow[style], color=color, linestyle="--", linewidth=1, label=f"{style} (follow)")
        plotted += 1
    ax.set_xlabel("env steps")
    ax.set_ylabel(f"episode return (rolling mean of {args.window})")
    ax.set_title(f"TD3 training on {env_id}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out} ({plotted} styles)")
    return 0 if plotted else 1


if __name__ == "__main__":
    raise SystemExit(main())
