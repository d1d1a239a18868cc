"""Bundle trained style policies into the package (npst3_gym/data/policies/<style>_<robot>.pt + .json).

    .venv/bin/python -m tools.bundle_policies happy=runs/clone/happy/actor.pt calm=logs/.../NPST3-Point-v0.zip

A policy trained on another loss profile than ``faithful`` (its card's, or its rl_zoo3 run's env_kwargs') is scored on
that profile and belongs in that profile's subfolder (``--out npst3_gym/data/policies/td3/fidelity``), where
``load_policy(style, kind="td3", profile="fidelity")`` finds it.

Each policy (an actor file written by zoo_scripts/clone_styles.py, or an SB3 TD3 zip of an rl_zoo3
run, whose env options come from its config) is written as a small actor file whose model card
keeps the training facts and adds its evaluation on the held-out contents (kinematic body):
the mean returns of follow, policy and optimize, the gain, and the end-point error.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import pandas as pd
import torch

from npst3_gym.core.files import sha256
from npst3_gym.evaluation import evaluate_style, gain_table, held_out_contents
from npst3_gym.sb3.style_policy import load_policy, save_policy, write_card

PACKAGE_POLICIES = Path(__file__).resolve().parents[1] / "npst3_gym" / "data" / "policies"


def validation_scores(style: str, policy) -> dict[str, float | str]:
    """Gain (on the policy's own loss profile) and style recognition on the 16 validation contents (seed 777; how
    bundled policies are chosen)."""

    from npst3_gym.evaluation import demo_classifier, recognition_rate
    from npst3_gym.learn.cloning import Validation
    from npst3_gym.learn.rollout import rollout
    from npst3_gym.motions.styles import list_styles, load_style

    validation = Validation.prepare(load_style(style), profile=policy.profile)
    with torch.no_grad():
        options = {"action_mode": policy.action_mode, "time_feature": policy.time_feature}
        motions = rollout(policy.actor, torch.as_tensor(validation.contents), **options).numpy()
    _, gain = validation.rate(motions)
    classifier, _ = demo_classifier(family="paper" if style in list_styles("paper") else "synthetic")
    recognised = recognition_rate(classifier, motions, validation.contents, style)
    return {"contents": "npst3_gym.learn.cloning.Validation (16, seed 777)", "gain": gain, "recognised": recognised}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policies", nargs="+", help="STYLE=PATH (actor .pt or SB3 .zip)")
    parser.add_argument("--robot", default="point", help="the body it was trained on (file name suffix)")
    parser.add_argument("--recipe", default=None, help="how it was trained (default: from its card)")
    parser.add_argument("--out", default=str(PACKAGE_POLICIES))
    args = parser.parse_args()
    torch.set_num_threads(1)
    contents = held_out_contents()
    for item in args.policies:
        style, _, path = item.partition("=")
        if not path:
            raise SystemExit(f"expected STYLE=PATH, got {item!r}")
        policy = load_policy(path)
        kept = ("format", "sha256", "card_sha256", "weights", "policy_kwargs", "action_mode", "time_feature")
        card = {k: v for k, v in policy.card.items() if k not in kept}
        if path.endswith(".zip"):
            card.update(source_zip=Path(path).name, trained_on=args.robot, method="td3")  # a zip is SB3 TD3's
            meta = Path(path).parent / "0.monitor.csv"
            if meta.is_file():
                monitor = pd.read_csv(meta, skiprows=1)
                card.update(steps=int(monitor["l"].sum()), wall_clock_s=round(float(monitor["t"].iloc[-1]), 1))
        if args.recipe:
            card["recipe"] = args.recipe
        episodes = evaluate_style(style, policy, contents)
        table = pd.DataFrame([e.row() for e in episodes])
        gains = gain_table(table).iloc[0]
        card["evaluation"] = {
            "contents": "npst3_gym.evaluation.held_out_contents() (43), point body",
            "mean_return": {m: float(gains[m]) for m in ("follow", "policy", "optimize")},
            "gain": float(gains["gain"]),
            "end_error_mm": float(table[table["method"] == "policy"]["end_error_mm"].mean()),
        }
        card["validation"] = validation_scores(style, policy)
        card["style"] = style

        target = Path(args.out) / f"{style}_{args.robot}.pt"
        if path.endswith(".zip"):
            from stable_baselines3 import TD3

            model = TD3.load(path, device="cpu")
            save_policy(model, target, action_mode=policy.action_mode, time_feature=policy.time_feature, **card)
        else:  # an actor file already: copy its tensors unchanged, extend its card
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target)
            full = {**policy.card, **card, "weights": target.name, "sha256": sha256(target)}
            write_card(target.with_suffix(".json"), full)
        print(
            f"{style}: gain {card['evaluation']['gain']:.3f} -> {target} ({target.stat().st_size / 1e6:.2f} MB, "
            f"sha256 {sha256(target)[:12]}…)"
        )
        print(json.dumps(card["evaluation"], indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
