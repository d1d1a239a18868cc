"""Train styles with ``train-style`` under several budgets and measure each policy on the held-out contents.

    .venv/bin/python -m research.budget_curve paper-calm:3 paper-calm:10 calm:3 calm:30 calm:full

Each ``STYLE:MINUTES`` (``full``: the whole recipe, no budget) trains into
``<runs>/train_style/<style>_<minutes>min`` (resumed if a run there is unfinished, skipped if finished),
then scores the best actor on the held-out contents (kinematic body; cached in ``held_out.json`` beside
it). Every finished run under ``<runs>/train_style`` is then listed in ``--csv``
(docs/results_data/budget_curve.csv): validation and held-out gain, recognition, wall-clock.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from npst3_gym.evaluation.reports import BUDGET_HEADING, budget_section, write_markdown_section
from npst3_gym.evaluation.train_style import held_out_gain, train_style
from npst3_gym.sb3.style_policy import load_policy


def run_folder(runs: Path, style: str, minutes: str) -> Path:
    return runs / "train_style" / f"{style}_{minutes}{'' if minutes == 'full' else 'min'}"


def train_and_score(runs: Path, style: str, minutes: str) -> None:
    folder = run_folder(runs, style, minutes)
    progress = folder / "progress.json"
    done = progress.is_file() and json.loads(progress.read_text()).get("phase") == "done"
    if not done:
        budget = None if minutes == "full" else float(minutes)
        train_style(style, style, out=folder, minutes=budget, resume=folder.exists(), progress=False)
    scored = folder / "held_out.json"
    if not scored.is_file():
        policy = load_policy(folder)
        scored.write_text(json.dumps({"gain": held_out_gain(folder / "actor.pt", policy.style_mm)}) + "\n")
    print(f"{style} {minutes}: held-out gain {json.loads(scored.read_text())['gain']:.3f}", flush=True)


def table(runs: Path) -> pd.DataFrame:
    rows = []
    for folder in sorted((runs / "train_style").glob("*")):
        if not (folder / "held_out.json").is_file():
            continue
        card = load_policy(folder).card
        validation = card["validation"]
        rows.append(
            {
                "style": card["style"],
                "budget_minutes": card["budget_minutes"] if card["budget_minutes"] is not None else "full",
                "wall_clock_min": round(card["wall_clock_s"] / 60, 2),
                "best_at": validation["stage"],
                "validation_gain": round(validation["gain"], 4),
                "recognised": round(validation["recognised"], 4),
                "held_out_gain": round(json.loads((folder / "held_out.json").read_text())["gain"], 4),
            }
        )
    return pd.DataFrame(rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs_to_do", nargs="*", help="STYLE:MINUTES entries (MINUTES a number or 'full')")
    parser.add_argument("--runs", default="runs")
    parser.add_argument("--csv", default="docs/results_data/budget_curve.csv")
    args = parser.parse_args()
    runs = Path(args.runs)
    for entry in args.runs_to_do:
        style, _, minutes = entry.partition(":")
        if not minutes:
            parser.error(f"{entry!r}: give STYLE:MINUTES")
        train_and_score(runs, style, minutes)
    result = table(runs)
    print(result.to_string(index=False))
    Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
    result.to_csv(args.csv, index=False)
    docs = Path(args.csv).parents[1]
    write_markdown_section(docs / "results.md", BUDGET_HEADING, budget_section(docs))
    print(f"wrote {args.csv} and its section of {docs / 'results.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
