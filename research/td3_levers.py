"""One TD3 lever at a time: stock SB3 TD3 (train-style's td3 method) with a changed setting, at equal env steps.

    .venv/bin/python -m research.td3_levers --style calm --levers base relative --steps 10000 --out runs/levers

``--profile fidelity`` trains and scores on another loss profile (the run folder's name says it; the critic probe,
which replays the faithful reward, is then skipped).

Each run is ``OUT/<style>-<lever>-s<seed>/`` (a train-style folder: the best actor on the validation
contents, checkpoints every 2000 steps, so a killed study resumes with the same command). After a run
the study scores the last model's critic with the critic probe and the best actor on the held-out
contents, writes them to ``OUT/<run>/lever_result.json`` (validation gain per 2000 steps, held-out gain,
the probe's figures, wall-clock, updates/s) and the table of every run in OUT to ``OUT/levers.csv``.
A finished run is scored again, not retrained. The levers are :data:`research.levers.LEVERS`; a
demonstrations lever's row also has its demonstrations' transitions, the optimiser's seconds (part of the
wall-clock) and the validation gain of the cloned actor before TD3's first step.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import torch

from npst3_gym.core.losses import PROFILE_NAMES
from research.levers import LEVERS, lever_config


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--style", required=True, help="bundled style name or demonstration file")
    parser.add_argument("--levers", nargs="+", required=True, choices=sorted(LEVERS))
    parser.add_argument("--steps", type=int, default=10_000, help="env steps per run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/levers")
    parser.add_argument("--no-probe", action="store_true", help="skip the critic probe")
    parser.add_argument(
        "--profile", default="faithful", choices=PROFILE_NAMES, help="the loss profile (default faithful)"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)

    from stable_baselines3 import TD3

    from npst3_gym.evaluation.train_style import held_out_gain, train_style
    from npst3_gym.sb3.style_policy import load_policy
    from research.critic_probe import critic_probe

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = Path(args.style).stem
    for lever in args.levers:
        run_lever = lever if args.profile == "faithful" else f"{lever}-{args.profile}"  # a run and a row of its own
        folder = out / f"{name}-{run_lever}-s{args.seed}"
        config = {**lever_config(lever, args.style), "n_timesteps": args.steps}
        started = time.time()
        progress = folder / "progress.json"
        done = progress.exists() and json.loads(progress.read_text()).get("td3_steps", 0) >= args.steps
        if not done:
            train_style(
                args.style,
                name,
                out=folder,
                method="td3",
                resume=(folder / "checkpoint.pt").exists(),
                seed=args.seed,
                progress=False,
                td3_config=config,
                profile=args.profile,
            )
        state = json.loads(progress.read_text())
        policy = load_policy(folder / "actor.pt")
        row = {
            "style": name,
            "lever": run_lever,
            "profile": args.profile,
            "seed": args.seed,
            "steps": state["td3_steps"],
            "updates": state.get("td3_updates"),
            "wall_clock_s": round(state["wall_clock_s"], 1),
            "updates_per_s": round(state.get("td3_updates", 0) / max(state["wall_clock_s"], 1e-9), 2),
            "validation_curve": " ".join(f"{p['gain']:.3f}" for p in state["curve"] if p["stage"].startswith("td3")),
            "best_validation_gain": round(state["best"]["gain"], 3),
            "held_out_gain": round(held_out_gain(folder / "actor.pt", policy.style_mm), 3),
            "best_stage": state["best"]["stage"],
        }
        demos = state.get("callbacks", {}).get("DemoCallback")
        if demos:  # the demonstrations (npst3_gym.learn.demos): their cost is inside wall_clock_s
            clone = [p["gain"] for p in state["curve"] if p["stage"] == "td3 demos 0"]
            row.update(
                {
                    "demo_transitions": demos["transitions"],
                    "demo_optimiser_s": demos["optimiser_s"],
                    "clone_validation_gain": round(clone[0], 3) if clone else None,
                }
            )
        if not args.no_probe and args.profile == "faithful":
            model = TD3.load(folder / "model.zip", device="cpu")
            probe = critic_probe(model, policy.style_mm).summary
            row.update({f"probe_{k}": round(v, 4) for k, v in probe.items() if k != "states"})
        row["study_s"] = round(time.time() - started, 1)
        (folder / "lever_result.json").write_text(json.dumps(row, indent=2) + "\n")
        _write_table(out)
        print(json.dumps(row), flush=True)
    return 0


def _write_table(out: Path) -> None:
    """``OUT/levers.csv`` from every run's ``lever_result.json`` (runs of other studies in OUT included)."""
    rows = [json.loads(path.read_text()) for path in sorted(out.glob("*/lever_result.json"))]
    fields = list(dict.fromkeys(key for row in rows for key in row))
    with (out / "levers.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    raise SystemExit(main())
