"""Regenerate docs/results.md: the bundled style policies evaluated against follow and direct optimisation.

    .venv/bin/python -m tools.results_report                  # bundled policies, point + Panda + TEO

Evaluation: npst3_gym.evaluation on the seeded held-out contents (line, sine, circle, 20 random
linear, 20 smooth), for each style and method (follow, policy, optimize), on the kinematic body and
both robots. Writes docs/results.md (the user page: what is bundled, the tables per style and robot,
the protocol, the known limits, figures and videos), its tables as CSV in docs/results_data/, figures in
docs/figures/ (trajectories, confusion matrices, training curves) and one video per style per robot in
docs/videos/; and, from the same evaluation, the study page research/results/policies.md
(research/policy_report.py: reversal rates, the loss trade-off, training curves, every trained actor).
docs/results.md keeps the "## Ground truth" sections that their own commands write.

Training curves come from the training logs under ``--runs`` (rl_zoo3 monitor files of TD3 runs,
progress.json of cloning runs); they are summarised into docs/results_data/curves.csv, which is
reused when the logs are absent (a fresh clone).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from npst3_gym.core.losses import PROFILE_NAMES
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.evaluation import (
    EvaluationResult,
    compare_policies,
    held_out_contents,
    recognition_rate,
    reversal_rate,
    run_evaluation,
    write_evaluation,
)
from npst3_gym.evaluation.reports import budget_section, markdown_table, sections_starting_with
from npst3_gym.motions.styles import list_styles
from npst3_gym.sb3.style_policy import bundled_policy_path, list_policies
from npst3_gym.stylize.plots import plot_stylized, save
from research.policy_report import STUDY_PAGE, write_study_page
from research.studies import velocity_variants

ROOT = Path(__file__).resolve().parents[1]
#: The sections other commands write into docs/results.md, kept on regeneration: the ground-truth benchmark's
#: (``npst3-gym benchmark-transfer --docs docs``) and its profile search's (``python -m research.transfer_profiles
#: --report docs``).
CARRIED_PREFIX = "## Ground truth"
#: The TD3 study's data (research/td3_report.py), read for the known limits.
TD3_STUDY_CSVS = ("td3_levers.csv", "td3_long_runs.csv", "td3_long_runs_actor0.1.csv")
DOCS = ROOT / "docs"
#: Training runs summarised as curves: (recipe label, glob under --runs for TD3 monitor files or progress.json).
RUN_GLOBS: tuple[tuple[str, str], ...] = (
    ("TD3 from scratch, residual + time feature", "scratch/logs/{style}/td3/NPST3-Point-v0_*/0.monitor.csv"),
    ("TD3 from scratch, residual + time feature", "curve/logs/{style}/td3/NPST3-Point-v0_*/0.monitor.csv"),
    ("TD3 from scratch, absolute actions", "absolute/logs/{style}/td3/NPST3-Point-v0_*/0.monitor.csv"),
    ("cloned from the optimiser (BC + DAgger)", "clone/{style}/progress.json"),
    ("cloned, then TD3 fine-tuned", "finetune/{style}/progress.json"),
    ("cloned, then refined on the episode loss{loss}", "refine/{style}/progress.json"),
    ("cloned, then refined{loss}", "refine/{style}_*/progress.json"),
    ("cloned, refined, then refined again{loss}", "refine_more/{style}*/progress.json"),
)


def _card_wall_clock(card: dict[str, Any]) -> float:
    """The wall-clock of the whole chain of runs behind an actor file's card (cloning, then refinements)."""
    own = float(card.get("wall_clock_s", 0.0)) + float(card.get("refine_wall_clock_s", 0.0))
    return own + (_card_wall_clock(card["init"]["card"]) if "init" in card else 0.0)


def _init_wall_clock(progress: dict[str, Any]) -> float:
    """The wall-clock of the run a refinement started from (its card's), so that curves add up."""
    card = Path(str(progress.get("init", ""))).with_suffix(".json")
    return _card_wall_clock(json.loads(card.read_text())) if card.is_file() else 0.0


def _loss_label(path: Path) -> str:
    """', signed share s, jerk weight w' for a refinement run's non-default training loss (else '')."""
    settings = json.loads(path.read_text()).get("settings", {})
    parts = [f"signed share {settings['signed_share']:g}"] if settings.get("signed_share") else []
    parts += [f"jerk weight {settings['jerk_weight']:g}"] if settings.get("jerk_weight") else []
    return "".join(f", {part}" for part in parts)


def _curve_points(path: Path, window: int) -> tuple[str, list[tuple[float, float, float]], float, float]:
    """(x unit, [(steps or rounds, wall-clock s, return)], follow, optimize) of one training log."""
    if path.name == "progress.json":
        progress = json.loads(path.read_text())
        if "curve" in progress:  # zoo_scripts/refine_styles.py: after the cloning run it started from
            offset = _init_wall_clock(progress)
            points = [(r["step"], offset + r["wall_clock_s"], r["return"]) for r in progress["curve"]]
            return "refinement step", points, progress["validation"]["follow"], progress["validation"]["optimize"]
        if "records" in progress:  # research/finetune_cloned.py
            points = [(r["steps"], r["wall_clock_s"], r["return"]) for r in progress["records"]]
            return "env steps", points, progress["follow"], progress["optimize"]
        points = [(r["round"] + 1, r["wall_clock_s"], r["return"]) for r in progress.get("rounds", [])]  # cloning
        return "DAgger round", points, progress["validation"]["follow"], progress["validation"]["optimize"]
    monitor = pd.read_csv(path, skiprows=1)  # rl_zoo3 monitor of a TD3 run
    smooth = monitor["r"].rolling(window, min_periods=1).mean()
    steps = monitor["l"].cumsum()
    chosen = range(window - 1, len(monitor), max(1, len(monitor) // 60))
    points = [(int(steps.iloc[k]), float(monitor["t"].iloc[k]), float(smooth.iloc[k])) for k in chosen]
    return "env steps", points, np.nan, np.nan


def collect_curves(runs: Path, window: int = 50) -> pd.DataFrame:
    """Return-vs-steps/wall-clock points of every training run found under ``runs``."""
    rows: list[dict[str, Any]] = []
    for style in list_styles("synthetic"):
        for recipe, pattern in RUN_GLOBS:
            for path in sorted(runs.glob(pattern.format(style=style))):
                unit, points, follow, optimize = _curve_points(path, window)
                loss = _loss_label(path) if "{loss}" in recipe else ""
                rows += [
                    {
                        "style": style,
                        "recipe": recipe.format(loss=loss),
                        "steps": steps,
                        "wall_clock_s": seconds,
                        "return": value,
                        "x_unit": unit,
                        "follow": follow,
                        "optimize": optimize,
                    }
                    for steps, seconds, value in points
                ]
    columns = ["style", "recipe", "steps", "wall_clock_s", "return", "x_unit", "follow", "optimize"]
    return pd.DataFrame(rows, columns=columns)


#: Trained actor files compared side by side (bundled or not), under --runs.
CANDIDATE_GLOBS: tuple[str, ...] = ("clone/*/actor.pt", "refine/*/actor.pt", "refine_more/*/actor.pt")


def _curve_figure(curves: pd.DataFrame, reference: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = list_styles("synthetic")
    recipes = list(dict.fromkeys(label for label, _ in RUN_GLOBS)) + sorted(set(curves["recipe"]))
    palette = plt.get_cmap("tab20").colors  # more recipes than the default cycle's ten colours
    colours = {recipe: palette[index % len(palette)] for index, recipe in enumerate(dict.fromkeys(recipes))}
    figure, axes = plt.subplots(2, len(styles), figsize=(4 * len(styles), 7.2), layout="constrained", squeeze=False)
    for column, style in enumerate(styles):
        ref = reference[reference["style"] == style]
        for row, x in enumerate(("steps", "wall_clock_s")):
            ax = axes[row][column]
            for recipe, part in curves[curves["style"] == style].groupby("recipe"):
                if part["x_unit"].iloc[0] != "env steps" and x == "steps":
                    continue  # DAgger rounds and refinement steps are not env steps: wall-clock only
                style_ = "o-" if len(part) < 15 else "-"
                ax.plot(part[x], part["return"], style_, ms=3, color=colours[str(recipe)], label=recipe)
            if not ref.empty:
                ax.axhline(float(ref["follow"].iloc[0]), color="0.4", ls="--", lw=1, label="follow (held-out)")
                ax.axhline(float(ref["optimize"].iloc[0]), color="black", ls=":", lw=1, label="optimize (held-out)")
            ax.set_title(style)
            ax.set_xlabel("env steps" if x == "steps" else "wall-clock (s)")
            ax.set_ylabel("episode return")
    handles: dict[str, Any] = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    figure.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=3, fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)


def _confusion_figure(result: EvaluationResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [m for m in ("follow", "policy", "optimize") if (m, "point") in result.confusions]
    figure, axes = plt.subplots(1, len(methods), figsize=(3.6 * len(methods), 3.4), layout="constrained", squeeze=False)
    for ax, method in zip(axes[0], methods, strict=True):
        matrix = result.confusions[(method, "point")]
        ax.imshow(matrix.to_numpy(), vmin=0, vmax=1, cmap="Blues")
        ax.set_xticks(range(matrix.shape[1]), matrix.columns, rotation=45)
        ax.set_yticks(range(matrix.shape[0]), matrix.index)
        for i in range(matrix.shape[0]):
            for j in range(matrix.shape[1]):
                value = matrix.iloc[i, j]
                ax.text(j, i, f"{value:.0%}", ha="center", va="center", color="white" if value > 0.5 else "black")
        ax.set_title(method)
        ax.set_xlabel("recognised")
        ax.set_ylabel("intended")
    figure.savefig(path, dpi=100)
    plt.close(figure)


def _demo_reversals(style: str) -> float:
    from npst3_gym.evaluation import demo_windows, deviation

    windows = demo_windows(style)
    return reversal_rate(windows, windows - deviation(windows))  # deviation from their straight lines


def _group(episodes: list[Any]) -> list[tuple[tuple[str, str], list[Any]]]:
    groups: dict[tuple[str, str], list[Any]] = {}
    for episode in episodes:
        if episode.robot == "point":
            groups.setdefault((episode.style, episode.method), []).append(episode)
    return sorted(groups.items())


def _last_points(curves: pd.DataFrame) -> pd.DataFrame:
    if curves.empty:
        return pd.DataFrame({"style": [], "recipe": []})
    last = curves.sort_values("wall_clock_s").groupby(["style", "recipe"]).tail(1)
    last = last.rename(columns={"steps": "steps or rounds"})
    return last[["style", "recipe", "x_unit", "steps or rounds", "return", "wall_clock_s"]].sort_values(
        ["style", "recipe"]
    )


def _videos(result: EvaluationResult, robots: list[str], folder: Path) -> list[Path]:
    from npst3_gym.stylize.playback import playback

    written = []
    for episode in result.episodes:
        if episode.method == "policy" and episode.content == "line" and episode.robot in robots:
            target = folder / f"{episode.style}_{episode.robot}.mp4"
            video = playback(episode.generated_mm, episode.robot, video=target).video  # 12.5 fps, 480 x 360
            if video is not None:
                written.append(video)
    return written


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", nargs="+", default=["point", "panda", "teo"])
    parser.add_argument("--random", type=int, default=20)
    parser.add_argument("--runs", default=str(ROOT / "runs"), help="training logs (for the curves)")
    parser.add_argument("--iterations", type=int, default=OPTIMIZE_ITERATIONS)
    parser.add_argument("--docs", default=str(DOCS), help="the docs folder to write into")
    parser.add_argument("--study-page", default=str(STUDY_PAGE), help="the study page (research/results/policies.md)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    docs = Path(args.docs)
    data_dir, figures, videos = docs / "results_data", docs / "figures", docs / "videos"
    synthetic = list_styles("synthetic")
    policies = {style: (style if bundled_policy_path(style) is not None else None) for style in synthetic}
    contents = held_out_contents(random=args.random)
    result = run_evaluation(policies, robots=args.robots, contents=contents, iterations=args.iterations)
    write_evaluation(result, data_dir)
    paper_policies = {s: (s if bundled_policy_path(s) is not None else None) for s in list_styles("paper")}
    paper = run_evaluation(paper_policies, contents=contents, iterations=args.iterations, family="paper")
    write_evaluation(paper, data_dir / "paper")

    curves_file = data_dir / "curves.csv"
    curves = collect_curves(Path(args.runs))
    if curves.empty and curves_file.is_file():
        curves = pd.read_csv(curves_file)
    elif not curves.empty:
        curves.to_csv(curves_file, index=False)
    reference = result.gains[result.gains["robot"] == "point"][["style", "follow", "optimize"]]
    _curve_figure(curves, reference, figures / "results_curves.png")
    _confusion_figure(result, figures / "results_confusion.png")
    episodes = [e for e in result.episodes if e.robot == "point" and e.content == "line"]
    for method in ("policy", "optimize"):
        chosen = {e.style: e.generated_mm for e in episodes if e.method == method}
        if chosen:
            content = next(e.content_mm for e in episodes)
            save(plot_stylized(content, chosen, f"line, {method}"), figures / f"results_line_{method}.png")
    variants = velocity_variants(contents, synthetic, iterations=args.iterations, classifier=result.classifier)
    variants.to_csv(data_dir / "velocity_variants.csv", index=False)
    candidates_file = data_dir / "candidates.csv"
    candidates = compare_policies(Path(args.runs), CANDIDATE_GLOBS, result, contents)
    if candidates.empty and candidates_file.is_file():
        candidates = pd.read_csv(candidates_file)
    elif not candidates.empty:
        candidates.to_csv(candidates_file, index=False)
    movie_files = _videos(result, [r for r in args.robots if r != "point"], videos)

    cards = {
        name: json.loads(Path(str(bundled_policy_path(*name.split("_", 1)))).with_suffix(".json").read_text())
        for name in list_policies()
    }
    tradeoff_file = data_dir / "loss_tradeoff.csv"
    tradeoff = pd.read_csv(tradeoff_file) if tradeoff_file.is_file() else None
    paper_lines, paper_table = _paper_section(paper, result.classifier)
    extra = paper_lines + budget_section(docs).splitlines() + [""] + td3_lever_section(data_dir)
    limits = _known_limits(result, paper_table, data_dir)
    text = _report(result, cards, movie_files, args, extra, limits)
    carried = sections_starting_with(docs / "results.md", CARRIED_PREFIX)  # written by the commands above
    text = text.rstrip("\n") + "\n\n" + carried if carried else text
    (docs / "results.md").write_text(text)
    print(text)
    reversals, terms = _study_tables(result)
    page = write_study_page(
        Path(args.study_page),
        reversals=reversals,
        variants=variants,
        tradeoff=tradeoff,
        terms=terms,
        curves=curves,
        last_points=_last_points(curves),
        candidates=candidates,
        docs=docs,
    )
    print(f"wrote {docs / 'results.md'} and {page}")
    return 0


def _paper_section(paper: EvaluationResult, synthetic_classifier: Any) -> tuple[list[str], pd.DataFrame]:
    """The paper's human styles: gain, fidelity and recognition by both classifiers (kinematic body); the
    section's lines and its table."""
    rows = []
    for style, group in pd.DataFrame([e.row() for e in paper.episodes]).groupby("style"):
        means = group.groupby("method")[["return", "end_error_mm", "mean_position_error_mm"]].mean()
        row: dict[str, Any] = {"style": style}
        if "policy" in means.index:
            row["gain"] = (means.loc["policy", "return"] - means.loc["follow", "return"]) / (
                means.loc["optimize", "return"] - means.loc["follow", "return"]
            )
        for method in [m for m in ("policy", "optimize") if m in means.index]:
            chosen = [e for e in paper.episodes if e.style == style and e.method == method]
            motions, targets = np.stack([e.generated_mm for e in chosen]), np.stack([e.content_mm for e in chosen])
            row[f"{method}: recognised (human-demo classifier)"] = recognition_rate(
                paper.classifier, motions, targets, style
            )
            row[f"{method}: recognised as its emotion (synthetic-demo classifier)"] = recognition_rate(
                synthetic_classifier, motions, targets, style.removeprefix("paper-")
            )
        row["policy end error (mm)"] = means.loc["policy", "end_error_mm"] if "policy" in means.index else np.nan
        row["policy mean position error (mm)"] = (
            means.loc["policy", "mean_position_error_mm"] if "policy" in means.index else np.nan
        )
        rows.append(row)
    table = pd.DataFrame(rows)
    percent = {c: ".0%" for c in table.columns if "recognised" in c}
    return [
        "## The paper's human styles",
        "",
        "The NPST3 authors' four human demonstrations, bundled as `paper-<style>` (style_demos/README.md), with",
        "policies trained by `npst3-gym train-style --demo paper-<style> --minutes 10` (their cards: below). On",
        "the same held-out contents (kinematic body): gain over following the content, content fidelity, and",
        "recognition by two classifiers — one trained on the human demonstrations' windows (labels paper-*,",
        f"cross-validated accuracy {paper.classifier_accuracy:.1%}), one on the synthetic demos' (labels angry, calm,",
        "happy, sad): does a policy trained on a human style also move like our synthetic version of it?",
        "",
        markdown_table(table, percent),
        "",
    ], table


CLONING_FACTS = ("episodes", "dagger_rounds", "dagger_episodes", "epochs_per_round", "samples", "wall_clock_s")
REFINE_FACTS = ("steps", "steps_done", "batch", "learning_rate", "final_fraction", "signed_share", "jerk_weight")


def _training_facts(card: dict[str, Any]) -> str:
    """The model card's training facts in one line: cloning's, then each refinement's in order."""
    chain = [card]
    while "init" in chain[0]:
        chain.insert(0, chain[0]["init"]["card"])
    facts = [f"{key} {card[key]}" for key in ("trained_on", "seed") if key in card]
    facts += [f"{key} {chain[0][key]}" for key in CLONING_FACTS if key in chain[0]]
    refinements = [link for link in chain if "refine" in link]
    for number, link in enumerate(refinements, start=1):
        name = "refinement" if len(refinements) == 1 else f"refinement {number}"
        facts += [f"{name} {key} {link['refine'][key]}" for key in REFINE_FACTS if key in link["refine"]]
        facts.append(f"{name} wall_clock_s {link.get('refine_wall_clock_s')}")
    if "validation" in card:
        scores = card["validation"]
        facts.append(f"validation gain {scores['gain']:.3f} and recognised {scores['recognised']:.0%}")
    return ", ".join(facts)


def _study_tables(result: EvaluationResult) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The study page's reversal rates (policy, optimize, demo windows) and mean weighted loss terms (point)."""
    reversals = pd.DataFrame(
        [
            {
                "style": style,
                "method": method,
                "reversal_rate": reversal_rate(
                    np.stack([e.generated_mm for e in group]), np.stack([e.content_mm for e in group])
                ),
            }
            for (style, method), group in _group(result.episodes)
            if method != "follow"
        ]
        + [
            {"style": style, "method": "demo windows", "reversal_rate": _demo_reversals(style)}
            for style in list_styles("synthetic")
        ]
    ).sort_values(["style", "method"])
    terms = (
        result.table[result.table["robot"] == "point"]
        .groupby(["style", "method"])[[c for c in result.table.columns if c.startswith("weighted_")]]
        .mean()
        .reset_index()
    )
    return reversals, terms


def td3_study_runs(data_dir: Path) -> pd.DataFrame:
    """Every run of the TD3 study (``docs/results_data/td3_*.csv``, which ``research/td3_report.py`` writes), a
    row each; ``profile`` is "faithful" for the runs recorded before the study took other profiles."""
    frames = [pd.read_csv(data_dir / name) for name in TD3_STUDY_CSVS if (data_dir / name).is_file()]
    columns: dict[str, list[Any]] = {"style": [], "lever": [], "held_out_gain": []}
    runs = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns)
    runs["profile"] = runs["profile"].fillna("faithful") if "profile" in runs else "faithful"
    return runs


def _td3_limit(data_dir: Path) -> list[str]:
    """Stock TD3's known limit: its bundled policies' held-out gain and, for the styles without one, the best
    held-out gain of the TD3 study's runs from the follow start (the polisher starts from the bundled actor)."""
    bundled = {}
    for name in list_policies("td3"):
        style, robot = name.split("_", 1)
        card = json.loads(Path(str(bundled_policy_path(style, robot, kind="td3"))).with_suffix(".json").read_text())
        bundled[card["style"]] = float(card["evaluation"]["gain"])
    runs = td3_study_runs(data_dir)
    # gains on another profile's reward are not faithful's: they get their own sentence
    other, runs = runs[runs["profile"] != "faithful"], runs[runs["profile"] == "faithful"]
    lever = runs["lever"].astype(str)  # an empty study (no CSV) has no strings for pandas' .str
    # from the follow start: not the polishers (the bundled actor) nor the demonstrations runs with a cloned actor
    warm = lever.str.contains("polish") | lever.str.contains("clone")
    best = runs[~warm].groupby("style")["held_out_gain"].max()
    cloned = runs[lever.str.startswith("demos") & lever.str.contains("clone")]
    learned = ", ".join(f"{style} (held-out gain {gain:.3f})" for style, gain in sorted(bundled.items()))
    missing = [style for style in list_styles("synthetic") if style not in bundled]
    line = f'- **Stock TD3** (`kind="td3"`) is bundled for {learned or "no style"}.'
    if missing:
        reached = ", ".join(f"{style} {best[style]:.3f}" for style in missing if style in best)
        line += (
            f" It does not learn {', '.join(missing)}: the best held-out gain of the TD3 study's runs from the"
            f" follow start is {reached or 'not measured'} (acceptance 0.5;"
            " [research/results/td3.md](../research/results/td3.md), data `docs/results_data/td3_*.csv`)."
        )
        rows = [cloned[cloned["style"] == style] for style in missing]
        best_rows = [
            (style, row.loc[row["held_out_gain"].idxmax()])
            for style, row in zip(missing, rows, strict=True)
            if len(row)
        ]
        warm_started = [
            f"{style} {row['held_out_gain']:.3f} (the best actor on validation: {_stage(row['best_stage'])}; the"
            f" clone's validation gain {row['clone_validation_gain']:.3f})"
            for style, row in best_rows
        ]
        if warm_started:
            line += (
                " With the optimiser's demonstrations in the replay buffer and the actor warm-started by cloning"
                f" them (the `demos*clone*` levers) the best held-out gain is {', '.join(warm_started)}."
            )
    for profile in (name for name in PROFILE_NAMES if name != "faithful"):
        studied = other[other["profile"] == profile]
        if len(studied):
            best_runs = studied.loc[studied.groupby("style")["held_out_gain"].idxmax()]
            listed = ", ".join(
                f"{row.style} {row.held_out_gain:.3f} ({row.lever}, best actor {_stage(str(row.best_stage))})"
                for row in best_runs.itertuples()
            )
            line += f" The TD3 study's runs on the `{profile}` profile reach held-out gain {listed} on its reward."
        gains = {}
        for name in list_policies("td3", profile):
            style, robot = name.split("_", 1)
            path = Path(str(bundled_policy_path(style, robot, kind="td3", profile=profile)))
            gains[style] = float(json.loads(path.with_suffix(".json").read_text())["evaluation"]["gain"])
        if gains:
            listed = ", ".join(f"{style} (held-out gain {gain:.3f})" for style, gain in sorted(gains.items()))
            line += (
                f' Trained on the `{profile}` profile (`kind="td3", profile="{profile}"`, gains on that profile\'s'
                f" reward) it is bundled for {listed}."
            )
    return [line]


#: The lever table's columns on docs/results.md (the full table, probes included, is research/results/td3.md's).
LEVER_COLUMNS = {
    "profile": "profile",
    "style": "style",
    "lever": "lever",
    "steps": "env steps",
    "wall_clock_s": "wall-clock (min)",
    "demo_optimiser_s": "of it, optimiser (s)",
    "best_validation_gain": "validation gain, best",
    "held_out_gain": "held-out gain (best actor)",
    "best_stage": "best actor at",
}


def td3_lever_section(data_dir: Path) -> list[str]:
    """docs/results.md's "Stock TD3: every lever run" section: one row per run of the TD3 study
    (:func:`td3_study_runs`), the runs that failed included;
    wall-clock in minutes on the 2-core CPU, the optimiser's seconds part of it."""
    runs = td3_study_runs(data_dir)
    if runs.empty:
        return []
    runs["lever"] = runs["lever"].astype(str).str.removesuffix("-fidelity")
    table = runs.reindex(columns=list(LEVER_COLUMNS)).sort_values(["profile", "style", "lever"], kind="stable")
    table["best_stage"] = [_stage(stage) if isinstance(stage, str) else "" for stage in table["best_stage"]]
    table["steps"] = table["steps"].map(lambda steps: f"{steps:,.0f}")
    table["demo_optimiser_s"] = table["demo_optimiser_s"].map(lambda s: "" if pd.isna(s) else f"{s:.0f}")
    for column in ("best_validation_gain", "held_out_gain"):
        table[column] = table[column].map(lambda gain: f"{gain:.3f}")
    table["wall_clock_s"] = table["wall_clock_s"].map(lambda minutes: f"{minutes:.1f}")  # stored in minutes
    return [
        "## Stock TD3: every lever run",
        "",
        f"Every run of the TD3 study (issue 27), {len(runs)} runs, the ones that failed included: the lever"
        " (research/levers.py), its env steps, the best actor on the 16 validation contents and its held-out gain on"
        " its profile's reward (43 held-out contents; 0 is following, 1 the direct optimiser). Where the best actor"
        " is the start (a polisher's bundled actor, a clone), TD3 did not improve on it. Commands,"
        " curves and the probes: [research/results/td3.md](../research/results/td3.md),"
        " [training.md](training.md#demonstrations-in-td3s-replay-buffer-npst3_gymlearndemos).",
        "",
        markdown_table(table.rename(columns=LEVER_COLUMNS)),
        "",
    ]


def _stage(stage: str) -> str:
    """A train-style TD3 curve stage in words."""
    if stage == "td3 demos 0":
        return "the clone itself, before TD3's first step"
    if stage == "td3 step 0":
        return "the start itself, before TD3's first step"
    return stage.replace("td3 step", "after", 1) + " env steps"


def _known_limits(result: EvaluationResult, paper: pd.DataFrame, data_dir: Path) -> list[str]:
    """The known limits, each from a table of this page or a file it names."""
    lines = ["## Known limits", ""]
    point = result.gains[result.gains["robot"] == "point"]
    recognised = result.diagonals()
    recognised = recognised[(recognised["robot"] == "point") & (recognised["method"] == "policy")]
    if "gain" in point:
        merged = point.merge(recognised[["style", "recognised"]], on="style")
        for row in merged.itertuples():
            missed = [f"gain {row.gain:.3f} < 0.8"] if row.gain < 0.8 else []
            missed += [f"recognised {row.recognised:.0%} < 75 %"] if row.recognised < 0.75 else []
            if missed:
                lines.append(f"- **{row.style}** misses the target (kinematic body): {', '.join(missed)}.")
    lines += _td3_limit(data_dir)
    column = "policy: recognised (human-demo classifier)"
    if column in paper:
        weak = paper[paper[column] < 0.6]
        if not weak.empty:
            listed = ", ".join(f"{r['style']} {r[column]:.0%}" for _, r in weak.iterrows())
            lines.append(
                f"- **The paper's human styles**: below 60 % recognition by the human-demo classifier: {listed}."
            )
    robots = result.table[(result.table["robot"] != "point") & (result.table["method"] == "policy")]
    if not robots.empty:
        worst = robots.groupby("robot")["tracking_error_mm"].mean()
        listed = ", ".join(f"{robot} {error:.1f} mm" for robot, error in worst.items())
        lines.append(
            "- **Robots**: the policies are trained on the kinematic body and the robots track their points;"
            f" mean tracking error of the policy's motions: {listed}."
        )
    lines.append(
        "- **Real acted emotions**: how far the methods transfer a recorded human emotion (acted clips the"
        " project does not bundle) is measured by the ground-truth benchmark; its results are in its own"
        " section, [Ground truth: transferring acted emotions](#ground-truth-transferring-acted-emotions)."
    )
    return [*lines, ""]


def _report(
    result: EvaluationResult,
    cards: dict[str, Any],
    movies: list[Path],
    args: argparse.Namespace,
    extra: list[str],
    limits: list[str],
) -> str:
    gains = result.gains.copy()
    recognition = result.diagonals().pivot_table(index=["robot", "style"], columns="method", values="recognised")
    recognition = recognition.reset_index()
    summary = (
        result.table.groupby(["robot", "style", "method"])[
            ["return", "end_error_mm", "mean_position_error_mm", "tracking_error_mm"]
        ]
        .mean()
        .reset_index()
    )
    lines = [
        "# Results: bundled style policies, measured",
        "",
        "Generated by `.venv/bin/python -m tools.results_report` and the commands under 'Regenerate this page'",
        "(no number here is typed by hand; the tables are also in `docs/results_data/`). The studies behind these",
        "policies (training losses, curves, every trained actor, the TD3 and search studies) are in",
        "[research/results/](../research/results/).",
        "",
        "## Protocol",
        "",
        f"Held-out contents: line, sine, circle, {args.random} random linear and {args.random} smooth random",
        "motions (seed `npst3_gym.evaluation.HELD_OUT_SEED`, never used in training); bundled encoder;",
        "the faithful reward.",
        "",
        "Methods: **follow** (the content itself), **policy** (the bundled policy in closed loop),",
        f"**optimize** (direct optimisation, {args.iterations} iterations; robots track its planned points).",
        "**gain** = (R_policy − R_follow) / (R_optimize − R_follow) on mean returns (acceptance ≥ 0.5, target 0.8).",
        "",
        "## What is bundled",
        "",
    ]
    if not cards:
        lines.append("No policy is bundled yet: the tables show follow and optimize only.")
    else:
        lines += [
            "Each style's bundled policy was chosen among the trained actor files (all of them are compared in",
            "[research/results/policies.md](../research/results/policies.md)) on the 16 validation contents: the",
            "one that meets both acceptance criteria there with the highest gain, or, where none meets both, the one",
            "with the highest gain.",
            "",
        ]
    for name, card in sorted(cards.items()):
        lines.append(
            f"- `{name}`: {card.get('recipe', 'unknown recipe')}; {_training_facts(card)}; "
            f"sha256 `{card['sha256'][:16]}…`."
        )
    point = gains[gains["robot"] == "point"]
    if "gain" in point:
        recognised = result.diagonals()
        recognised = recognised[(recognised["robot"] == "point") & (recognised["method"] == "policy")]
        baseline = result.diagonals()
        baseline = baseline[(baseline["robot"] == "point") & (baseline["method"] == "follow")]
        verdict = point[["style", "follow", "policy", "gain"]].rename(
            columns={"follow": "return follow", "policy": "return policy"}
        )
        verdict = verdict.merge(recognised[["style", "recognised"]], on="style").merge(
            baseline[["style", "recognised"]].rename(columns={"recognised": "follow recognised"}), on="style"
        )
        verdict["gain >= 0.5"] = np.where(verdict["gain"] >= 0.5, "met", "missed")
        verdict["recognised >= 60 %"] = np.where(verdict["recognised"] >= 0.6, "met", "missed")
        verdict["target gain 0.8"] = np.where(verdict["gain"] >= 0.8, "met", "missed")
        verdict["target 75 %"] = np.where(verdict["recognised"] >= 0.75, "met", "missed")
        lines += [
            "",
            "## Acceptance (kinematic body)",
            "",
            markdown_table(verdict, {"recognised": ".0%", "follow recognised": ".0%"}),
            "",
            "Acceptance: gain ≥ 0.5 and recognised ≥ 60 %; targets: gain ≥ 0.8 and recognised ≥ 75 %. A missed",
            "target is missed: 'Known limits' below and research/results/ say what was tried.",
            "",
        ]
    else:
        lines.append("")
    lines += ["## Gain (kinematic body and robots)", "", markdown_table(gains), ""]
    lines += [
        "## Style recognition",
        "",
        "A nearest-centroid classifier on kinematic features (`npst3_gym.core.kinematics`: speed, acceleration, jerk,",
        "curvature, extent, vertical share) of the motion's **deviation from its content** (for the demos: from their",
        "straight start-to-end line), trained only on 5-s windows of the four bundled demonstrations; its 5-fold",
        f"cross-validated accuracy on those windows is {result.classifier_accuracy:.1%}.",
        "Each cell: the fraction of a style's motions recognised as that style (the diagonal of the confusion",
        "matrix; chance is 25 %). Follow has",
        "no deviation at all, so the classifier gives every follow motion the same label: its column is the",
        "chance baseline, not a measurement of style. Acceptance: policy ≥ 60 % (target 75 %).",
        "",
        markdown_table(recognition, {c: ".0%" for c in recognition.columns}),
        "",
        "![confusion matrices](figures/results_confusion.png)",
        "",
        "## Content fidelity and tracking (means over the held-out contents)",
        "",
        markdown_table(summary),
        "",
        "## Trajectories (the line content, kinematic body)",
        "",
        "![policy](figures/results_line_policy.png)",
        "",
        "![optimize](figures/results_line_optimize.png)",
        "",
        *extra,
        "## Videos",
        "",
        "The policy's motion on the line content, played on each robot the paper's way (500 points, 20 ms apart):",
        "",
    ]
    lines += [f"- [{movie.name}](videos/{movie.name})" for movie in movies]
    lines += ["", *limits, *REGENERATE]
    return "\n".join(lines) + "\n"


#: The page's last generated section: the commands that write it (the carried sections follow it).
REGENERATE: tuple[str, ...] = (
    "## Regenerate this page",
    "",
    "```bash",
    ".venv/bin/python -m tools.results_report      # this page and research/results/policies.md",
    "```",
    "",
    "It keeps the sections below it, which their own commands rewrite in place:",
    '`npst3-gym benchmark-transfer ... --docs docs` ("Ground truth: transferring acted emotions") and',
    '`python -m research.transfer_profiles --report docs` ("Ground truth: the profile search"). The budget',
    "section's data comes from `python -m research.budget_curve`.",
)


if __name__ == "__main__":
    raise SystemExit(main())
