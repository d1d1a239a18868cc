"""Refine style policies by gradient descent on the episode loss through the kinematic body (npst3_gym.learn.refine).

    .venv/bin/python zoo_scripts/refine_styles.py --styles happy calm --init runs/clone/{style}/actor.pt

Each style gets ``<out>/<style>/`` (``<style>_signed<share>``, ``<style>_jerk<weight>`` or
``<style>_signed<share>_jerk<weight>`` with ``--signed-share`` or ``--jerk-weight``): ``checkpoint.pt``
(actor weights, Adam's state and the step, every ``--checkpoint-every`` steps; ``--resume`` goes
on from it, so a crash loses at most one interval), ``progress.json`` (the curve: training loss,
validation return, gain and style recognition, wall-clock) and, at the end, ``actor.pt``/``actor.json`` (the small actor
file :func:`npst3_gym.load_policy` reads; its card says how it was made).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from npst3_gym.core.files import sha256
from npst3_gym.core.names import STYLES
from npst3_gym.evaluation import demo_classifier, recognition_rate
from npst3_gym.learn.cloning import Validation, rollout_actor
from npst3_gym.learn.refine import RefineSettings, refine_actor
from npst3_gym.learn.runs import RunFolder


def make_policy(init: str):
    """An NPST3Policy holding the actor of ``init`` (an actor file), and that file's card."""
    from npst3_gym.sb3.style_policy import load_policy, policy_from_card

    source = load_policy(init)
    policy = policy_from_card(source.card)
    policy.actor.load_state_dict(source.actor.state_dict())
    return policy, source


def run_name(style: str, signed_share: float, jerk_weight: float) -> str:
    """The run folder's name: the style, then the non-default loss settings."""
    name = style + (f"_signed{signed_share:g}" if signed_share else "")
    return name + (f"_jerk{jerk_weight:g}" if jerk_weight else "")


def refine_one(style: str, args: argparse.Namespace) -> None:
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.style_policy import save_policy

    init = args.init.format(style=style)
    policy, source = make_policy(init)
    settings = RefineSettings(
        steps=args.steps,
        batch=args.batch,
        learning_rate=args.learning_rate,
        seed=args.seed,
        signed_share=args.signed_share,
        jerk_weight=args.jerk_weight,
        action_mode=source.action_mode,
        time_feature=source.time_feature,
    )
    style_mm = load_style(style)
    validation = Validation.prepare(style_mm)  # judged on the faithful reward, whatever the training loss
    classifier, _ = demo_classifier()
    folder = Path(args.out) / run_name(style, args.signed_share, args.jerk_weight)
    run = RunFolder(folder, resume=args.resume, requires=("checkpoint.pt",))  # the clock starts here
    progress = run.progress
    optimizer_state, first_step = None, 0
    if run.resuming:
        saved = run.load_torch("checkpoint.pt")
        policy.actor.load_state_dict(saved["actor"])
        optimizer_state, first_step = saved["optimizer"], int(saved["step"])
        progress["curve"] = [row for row in progress["curve"] if row["step"] <= first_step]
        print(f"{style}: resuming at step {first_step}", flush=True)
    else:
        progress.update(
            {
                "style": style,
                "init": init,
                "init_sha256": sha256(Path(init)) if Path(init).is_file() else None,
                "settings": settings.as_dict(),
                "wall_clock_s": 0.0,
                "curve": [],
            }
        )
    progress["validation"] = {"follow": validation.follow, "optimize": validation.optimize}
    recent: list[float] = []

    def record(step: int, actor: torch.nn.Module) -> None:
        motions = rollout_actor(actor, validation.contents)
        value, gain = validation.rate(motions)
        row = {"step": step, "train_loss": sum(recent) / max(len(recent), 1), "return": value, "gain": gain}
        row["recognised"] = recognition_rate(classifier, motions, validation.contents, style)
        row["wall_clock_s"] = run.elapsed_s()
        progress["curve"].append(row)
        recent.clear()
        print(
            f"{style}: step {step}: loss {row['train_loss']:.4f}, validation gain {gain:.3f}, "
            f"recognised {row['recognised']:.0%}",
            flush=True,
        )

    if first_step == 0 and not progress["curve"]:
        record(0, policy.actor)

    def on_step(step: int, loss: float, optimizer: torch.optim.Optimizer) -> None:
        recent.append(loss)
        done = step + 1
        if done % args.checkpoint_every == 0 or done in (settings.steps, args.stop_at):
            record(done, policy.actor)
            state = {"actor": policy.actor.state_dict(), "optimizer": optimizer.state_dict(), "step": done}
            run.save_torch("checkpoint.pt", state)  # a crash mid-write keeps the last one
            run.save_progress()  # after the checkpoint, so that a resume finds every step the curve lists

    refine_actor(
        policy.actor,
        style_mm,
        settings,
        optimizer_state=optimizer_state,
        first_step=first_step,
        stop_step=args.stop_at,
        on_step=on_step,
    )
    steps_done = min(args.stop_at, settings.steps) if args.stop_at is not None else settings.steps
    init_card = {
        k: v for k, v in source.card.items() if k not in ("format", "sha256", "card_sha256", "weights", "evaluation")
    }
    recipe = "cloned from the optimiser (BC + DAgger), then refined on the episode loss (npst3_gym.learn.refine)"
    if "refine" in source.card:  # started from a refined actor
        recipe = f"{source.card.get('recipe', 'refined')}; then refined again at learning rate {args.learning_rate:g}"
    if args.signed_share:
        recipe += f"; training loss {1 - args.signed_share:g} x faithful + {args.signed_share:g} x signed velocity term"
    if args.jerk_weight:
        recipe += f"; plus {args.jerk_weight:g} x deviation jerk (npst3_gym.learn.refine.deviation_jerk)"
    save_policy(
        policy,
        folder / "actor",
        action_mode=settings.action_mode,
        time_feature=settings.time_feature,
        style=style,
        recipe=recipe,
        trained_on="point",
        seed=args.seed,
        refine={**settings.as_dict(), "steps_done": steps_done},
        refine_wall_clock_s=round(progress["wall_clock_s"], 1),
        init={"path": init, "sha256": progress["init_sha256"], "card": init_card},
        validation_gain=progress["curve"][-1]["gain"],
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--init", default="runs/clone/{style}/actor.pt", help="actor file to start from ({style})")
    parser.add_argument("--out", default="runs/refine")
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--batch", type=int, default=64, help="training contents per step")
    parser.add_argument("--learning-rate", type=float, default=5e-4)
    parser.add_argument(
        "--signed-share", type=float, default=0.0, help="share of the signed-velocity loss in the training loss (0..1)"
    )
    parser.add_argument(
        "--jerk-weight",
        type=float,
        default=0.0,
        help="weight of the deviation-jerk penalty in the training loss (>= 0)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--checkpoint-every", type=int, default=100)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument(
        "--stop-at", type=int, default=None, help="stop after this many steps (of the --steps schedule) and save"
    )
    parser.add_argument("--resume", action="store_true", help="go on from each style's last checkpoint")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    for style in args.styles:
        refine_one(style, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
