"""The held-out gain of an rl_zoo3 TD3 run's checkpoints against env steps and wall-clock, on any body.

    .venv/bin/python zoo_scripts/held_out_curve.py --run runs/panda/logs/td3/NPST3-Panda-v0_1 --style happy \\
        --robot panda --csv docs/results_data/td3_panda_happy_curve.csv --figure docs/figures/td3_panda_happy_curve.png

Reads the checkpoints rl_zoo3's ``--save-freq`` wrote into the run folder (``rl_model_<steps>_steps.zip``) and the
final model (``<env>.zip``), and scores each with :func:`npst3_gym.evaluation.held_out_gain` on ``--robot``: follow,
the policy and the direct optimiser's motion run on that body (a robot tracks the commanded points) on the held-out
contents (line, sine, circle, 20 random linear and 20 smooth windows); the optimiser's motions are computed once.
A checkpoint's wall-clock (s) is read from the run's monitor log: the time since the training env was made at
which the episode holding that step ended, linearly interpolated between episode ends. Scoring takes ~30 s a
checkpoint on a robot and runs after training (it is not in the wall-clock). The CSV has one row per checkpoint:
``steps``, ``wall_clock_s`` and ``gain_<robot>`` for each robot.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np
import torch

from npst3_gym.core.losses import PROFILE_NAMES
from npst3_gym.core.names import ENV_BY_ROBOT, OPTIMIZE_ITERATIONS
from npst3_gym.evaluation import held_out_contents
from npst3_gym.evaluation.train_style import held_out_gain
from npst3_gym.learn.optimize import optimize_windows
from npst3_gym.motions.styles import load_style
from npst3_gym.sb3.style_policy import load_policy

CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip$")


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    """The run's models by env steps, in order: its ``rl_model_<steps>_steps.zip`` and its final ``<env>.zip`` (at
    the monitor's steps of complete episodes) where no checkpoint was saved at or after the last complete episode."""
    found = {
        int(match.group(1)): path
        for path in run.glob("rl_model_*_steps.zip")
        if (match := CHECKPOINT.search(path.name))
    }
    finals = [
        path for path in run.glob("*.zip") if not CHECKPOINT.search(path.name) and path.stem in ENV_BY_ROBOT.values()
    ]
    if finals:
        ends, _ = monitor_clock(run)
        if not found or max(found) < ends[-1]:
            found[int(ends[-1])] = finals[0]
    return sorted(found.items())


def monitor_clock(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative env steps at each episode end and its wall-clock (s since the training env was made), from the run's
    monitor logs (``*.monitor.csv``; one env)."""
    import pandas as pd

    monitors = sorted(run.glob("*.monitor.csv"))
    if not monitors:
        raise FileNotFoundError(f"{run}: no monitor log (*.monitor.csv); give an rl_zoo3 run folder")
    data = pd.read_csv(monitors[0], skiprows=1)
    return data["l"].cumsum().to_numpy(dtype=float), data["t"].to_numpy(dtype=float)


def wall_clock(run: Path, steps: int) -> float:
    """The training wall-clock (s) at ``steps`` env steps, interpolated between the monitor's episode ends."""
    ends, seconds = monitor_clock(run)
    return float(np.interp(steps, np.concatenate([[0.0], ends]), np.concatenate([[0.0], seconds])))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, type=Path, help="rl_zoo3 run folder (logs/td3/<env>_<n>)")
    parser.add_argument("--style", required=True, help="the style it was trained for (bundled name or demo file)")
    parser.add_argument(
        "--robot", nargs="+", choices=sorted(ENV_BY_ROBOT), default=["point"], help="bodies to score on"
    )
    parser.add_argument("--random", type=int, default=20, help="random linear and smooth contents each")
    parser.add_argument("--every", type=int, default=1, help="score every k-th checkpoint (and always the last)")
    parser.add_argument("--csv", type=Path, required=True)
    parser.add_argument("--figure", type=Path, help="gain against env steps and wall-clock (png)")
    parser.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        help="loss profile of the returns (default: the run's env_kwargs, else faithful)",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    import pandas as pd

    style = load_style(args.style)
    models = checkpoints(args.run)
    if not models:
        raise SystemExit(f"{args.run}: no rl_model_<steps>_steps.zip or final <env id>.zip; give an rl_zoo3 run folder")
    profile = args.profile or load_policy(str(models[-1][1]), action_mode="residual").profile
    contents = held_out_contents(random=args.random)
    stacked = np.stack(list(contents.values()))
    planned = optimize_windows(stacked, style, iterations=OPTIMIZE_ITERATIONS, profile=profile).generated_mm
    chosen = [m for k, m in enumerate(models) if k % args.every == 0 or k == len(models) - 1]
    rows = []
    for steps, path in chosen:
        policy = load_policy(str(path), action_mode="residual")
        row: dict[str, float] = {"steps": steps, "wall_clock_s": round(wall_clock(args.run, steps), 1)}
        for robot in args.robot:
            gain = held_out_gain(policy, style, random=args.random, robot=robot, planned=planned, profile=profile)
            row[f"gain_{robot}"] = round(gain, 4)
        rows.append(row)
        print(", ".join(f"{key} {value}" for key, value in row.items()), flush=True)
    table = pd.DataFrame(rows)
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.csv, index=False)
    if args.figure is not None:
        title = f"TD3 (zoo config) on {args.run.name}, style {args.style}, profile {profile}"
        plot(table, args.robot, title, args.figure)
    return 0


def plot(table: object, robots: list[str], title: str, out: Path) -> None:
    """Two panels: held-out gain against env steps and against wall-clock (min), one line per body."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for axis, column, label, scale in (
        (axes[0], "steps", "env steps", 1.0),
        (axes[1], "wall_clock_s", "training wall-clock (min)", 60.0),
    ):
        for robot in robots:
            axis.plot(table[column] / scale, table[f"gain_{robot}"], marker="o", label=f"held-out gain on {robot}")  # type: ignore[index]
        axis.axhline(0.0, color="grey", linewidth=1, linestyle="--", label="follow")
        axis.axhline(0.5, color="C3", linewidth=1, linestyle=":", label="acceptance 0.5")
        axis.set_xlabel(label)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("gain over follow (1 = optimiser)")
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
