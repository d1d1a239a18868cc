"""An Optuna study of ``python -m npst3_gym.sb3.zoo optimize`` as a section of docs/results.md, with its data.

    .venv/bin/python -m research.search_report --storage runs/calm_search/logs/optuna/NPST3-Point-v0-calm.log \
        --study-name NPST3-Point-v0-calm --style calm --trial-models runs/calm_search/trials --evaluations 4

Writes the trials table (number, state, objective, minutes, parameters) to ``--csv`` and rewrites the section
``--heading`` of ``--markdown`` (nothing else in the file): the trials, the best trial's parameters, and two
yardsticks the objective lacks on its own. **Following the content** on the objective's own episodes: the
evaluation env is rebuilt as rl_zoo3 builds it (the env, ``--seed``, the config's ``EnvOptions``) and the
zero residual action is evaluated ``--evaluations`` times on ``--eval-episodes`` episodes with SB3's
``evaluate_policy``, as rl_zoo3's ``TrialEvalCallback`` does, so the last mean is what a trial that learned
nothing would score. **The held-out gain** (the 43 held-out contents, as docs/results.md reports every
policy) of the ``--top`` best finished trials' saved models (``--trial-models``: rl_zoo3's
``--optimization-log-path``, each trial's best evaluation).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import torch

from npst3_gym.evaluation.reports import markdown_table, write_markdown_section

HEADING = "## Stock TD3: the calm search (Optuna)"


class _Follow:
    """A predictor for SB3's ``evaluate_policy``: the zero residual action (follow the content)."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        count = len(next(iter(observation.values()))) if isinstance(observation, dict) else len(observation)
        return np.zeros((count, 3), dtype=np.float32), None


def follow_objective(env_id: str, style: str, seed: int, evaluations: int, episodes: int) -> list[float]:
    """The mean return of following in each of ``evaluations`` evaluations, on the contents a trial sees."""
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    from npst3_gym.envs.wrappers import EnvOptions

    def wrap(env: gym.Env[Any, Any]) -> gym.Env[Any, Any]:
        return EnvOptions(env, action_mode="residual", time_feature=True)

    env = make_vec_env(env_id, n_envs=1, seed=seed, env_kwargs={"style": style}, wrapper_class=wrap)
    means = []
    for _ in range(evaluations):
        mean, _ = evaluate_policy(_Follow(), env, n_eval_episodes=episodes, deterministic=True)  # type: ignore[arg-type]
        means.append(float(mean))
    env.close()
    return means


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--storage", required=True)
    parser.add_argument("--study-name", required=True)
    parser.add_argument("--style", required=True, help="the study's style (bundled name or demo file)")
    parser.add_argument("--env", default="NPST3-Point-v0")
    parser.add_argument("--seed", type=int, default=0, help="optimize's --seed (the default STUDY_SEED is 0)")
    parser.add_argument("--evaluations", type=int, default=4, help="optimize's --n-evaluations")
    parser.add_argument("--eval-episodes", type=int, default=5, help="optimize's --eval-episodes")
    parser.add_argument("--trial-models", type=Path, help="optimize's --optimization-log-path")
    parser.add_argument("--top", type=int, default=3, help="held-out gain of this many best trials")
    parser.add_argument(
        "--action-mode", default="residual", help="the config's EnvOptions action_mode (a trial zip has no config)"
    )
    parser.add_argument("--command", default="", help="the optimize command, quoted in the section")
    parser.add_argument("--markdown", type=Path, default=Path("docs/results.md"))
    parser.add_argument("--csv", type=Path, default=Path("docs/results_data/calm_search.csv"))
    parser.add_argument("--heading", default=HEADING)
    args = parser.parse_args()
    torch.set_num_threads(1)

    import optuna
    import pandas as pd

    from npst3_gym.evaluation.train_style import held_out_gain
    from npst3_gym.motions.styles import load_style
    from npst3_gym.sb3.search import load_study
    from npst3_gym.sb3.style_policy import load_policy

    study = load_study(args.storage, args.study_name)
    rows = []
    for trial in study.trials:
        minutes = (
            (trial.datetime_complete - trial.datetime_start).total_seconds() / 60
            if trial.datetime_complete and trial.datetime_start
            else float("nan")
        )
        rows.append(
            {
                "trial": trial.number,
                "state": trial.state.name,
                "objective": float("nan") if trial.value is None else trial.value,
                "evaluations": len(trial.intermediate_values),
                "minutes": minutes,
                **trial.params,
            }
        )
    table = pd.DataFrame(rows)
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.csv, index=False)

    follow = follow_objective(args.env, args.style, args.seed, args.evaluations, args.eval_episodes)
    finished = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    best = sorted(finished, key=lambda t: t.value or -np.inf, reverse=True)[: args.top]
    gains = []
    style_mm = load_style(args.style)
    for trial in best:
        model = args.trial_models / f"trial_{trial.number}" / "best_model.zip" if args.trial_models else None
        found = model is not None and model.is_file()
        gain = held_out_gain(load_policy(model, action_mode=args.action_mode), style_mm) if found else float("nan")
        gains.append({"trial": str(trial.number), "objective": trial.value, "held-out gain": gain})
        print(f"trial {trial.number}: objective {trial.value:.4f}, held-out gain {gain:.3f}", flush=True)

    states = table["state"].value_counts().to_dict() if len(table) else {}
    lines = [
        args.heading,
        "",
        f"Generated by `research/search_report.py` from the Optuna study `{args.study_name}` (`{args.storage}`;",
        "do not edit by hand).",
    ]
    if args.command:
        lines += ["", "```bash", args.command, "```"]
    lines += [
        "",
        f"Trials: {len(table)} ({', '.join(f'{count} {state.lower()}' for state, count in states.items())}); "
        f"{table['minutes'].sum():.0f} min of trial time in all. The objective is rl_zoo3's: the mean return of "
        f"the last of {args.evaluations} evaluations ({args.eval_episodes} episodes each, deterministic, the env's "
        f"own reward). Following the content scores {follow[-1]:.4f} on those same episodes (the evaluations in "
        f"turn: {', '.join(f'{v:.4f}' for v in follow)}); a trial above it beat following on its objective.",
        "",
        "Every trial (data: [results_data/" + args.csv.name + "](results_data/" + args.csv.name + ")):",
        "",
        markdown_table(table, {"objective": ".4f", "minutes": ".1f", "learning_rate": ".2e", "tau": ".4f"}),
        "",
    ]
    if gains:
        lines += [
            f"The {len(gains)} best finished trials on the held-out contents (each trial's saved model: the best of "
            "its evaluations):",
            "",
            markdown_table(pd.DataFrame(gains), {"objective": ".4f"}),
            "",
            f"Best trial {best[0].number}: "
            + ", ".join(
                f"`{key}` = {value:.4g}" if isinstance(value, float) else f"`{key}` = {value}"
                for key, value in best[0].params.items()
            )
            + ".",
            "",
        ]
    write_markdown_section(args.markdown, args.heading, "\n".join(lines))
    print(f"wrote {args.markdown} ({args.heading}), {args.csv}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
