"""Clone the direct optimiser into a TD3 style policy per style (behaviour cloning + DAgger rounds).

    .venv/bin/python zoo_scripts/clone_styles.py --styles happy calm --out runs/clone

Each style gets ``<out>/<style>/``: ``model.zip`` (a stock SB3 TD3 model with NPST3Policy, CPU
preset, residual actions + time feature; TD3 can fine-tune it), ``data.npz`` (the cloning data),
``progress.json`` (rounds done, loss, wall-clock) and ``actor.pt``/``actor.json`` (the small actor
file :func:`npst3_gym.load_policy` reads). Each DAgger round is a checkpoint: ``--resume`` goes on
from the last finished round, so a crash loses at most one round.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from npst3_gym.core.names import OPTIMIZE_ITERATIONS, STYLES
from npst3_gym.learn.cloning import Dataset, Validation, clone_style
from npst3_gym.learn.runs import RunFolder


def make_model(seed: int):
    import gymnasium as gym
    from stable_baselines3 import TD3

    import npst3_gym  # noqa: F401
    from npst3_gym.sb3.policies import NPST3Policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    return TD3(NPST3Policy, env, seed=seed, device="cpu", policy_kwargs={"preset": "cpu"})


def clone_one(style: str, args: argparse.Namespace) -> None:
    from stable_baselines3 import TD3

    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.style_policy import save_policy

    validation = Validation.prepare(load_style(style))  # before the clock starts, as on every resume
    run = RunFolder(Path(args.out) / style, resume=args.resume, requires=("model.zip", "data.npz"))
    progress = run.progress
    data = Dataset()
    first_round = 0
    if run.resuming:
        model = TD3.load(run.file("model.zip"), device="cpu")
        saved = run.load_arrays("data.npz")
        data.add({k: saved[k] for k in ("content", "generated", "step")}, saved["actions"])
        first_round = progress["rounds_done"]
        print(f"{style}: resuming after round {first_round - 1} ({len(data)} samples)", flush=True)
    else:
        model = make_model(args.seed)
        progress.update({"style": style, "seed": args.seed, "wall_clock_s": 0.0, "rounds": []})
    progress["validation"] = {"follow": validation.follow, "optimize": validation.optimize}

    def checkpoint(round_index: int, dataset: Dataset, losses: list[float]) -> None:
        run.save_model("model.zip", model)
        run.save_arrays("data.npz", actions=dataset.actions, **dataset.observations)
        progress["rounds_done"] = round_index + 1
        wall_clock_s = run.elapsed_s()
        value, gain = validation.score(model.policy.actor)
        progress["rounds"].append(
            {
                "round": round_index,
                "samples": len(dataset),
                "loss": losses[-1],
                "return": value,
                "gain": gain,
                "epochs": args.epochs,
                "wall_clock_s": wall_clock_s,
            }
        )
        run.save_progress()  # last, so that a resume finds the model and data of every round it lists
        print(
            f"{style}: round {round_index}: {len(dataset)} samples, loss {losses[-1]:.4f}, gain {gain:.2f}", flush=True
        )

    clone_style(
        model,
        load_style(style),
        episodes=args.episodes,
        dagger_rounds=args.dagger_rounds,
        dagger_episodes=args.dagger_episodes,
        epochs=args.epochs,
        iterations=args.iterations,
        seed=args.seed,
        data=data,
        first_round=first_round,
        on_round=checkpoint,
    )
    save_policy(
        model,
        run.file("actor"),
        action_mode="residual",
        style=style,
        recipe="behaviour cloning of the direct optimiser with DAgger relabelling (npst3_gym.learn.cloning)",
        trained_on="point",
        seed=args.seed,
        episodes=args.episodes,
        dagger_rounds=args.dagger_rounds,
        dagger_episodes=args.dagger_episodes,
        optimiser_iterations=args.iterations,
        epochs_per_round=[r.get("epochs", args.epochs) for r in progress["rounds"]],
        samples=len(data),
        wall_clock_s=round(progress["wall_clock_s"], 1),
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--out", default="runs/clone")
    parser.add_argument("--episodes", type=int, default=256, help="optimiser episodes of round 0")
    parser.add_argument("--dagger-rounds", type=int, default=2)
    parser.add_argument("--dagger-episodes", type=int, default=96, help="rollouts relabelled per DAgger round")
    parser.add_argument("--epochs", type=int, default=20, help="regression epochs after each round")
    parser.add_argument("--iterations", type=int, default=OPTIMIZE_ITERATIONS, help="optimiser iterations per window")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--resume", action="store_true", help="go on from each style's last finished round")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for style in args.styles:
        clone_one(style, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
