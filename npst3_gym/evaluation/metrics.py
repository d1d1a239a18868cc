"""Objective evaluation of style policies against following the content and direct optimisation.

For a fixed, seeded set of held-out contents (:func:`held_out_contents`) and each style, three
methods generate a 5-s motion through the environment (the robot in the loop on Panda/TEO):

- ``follow``: the content itself (every step commands the content's next point);
- ``policy``: a trained style policy in closed loop;
- ``optimize``: the direct optimiser's motion (planned on the kinematic body; on a robot each
  step commands the planned point, so the executed path is what is scored).

Per episode: the return, each weighted loss term (episode sums), the end-point and mean position
errors (mm) and, on robots, the mean tracking error (mm). Per style: **gain** =
(R_policy - R_follow) / (R_optimize - R_follow) on the mean returns. **Style recognition**: a
kinematic classifier (:class:`npst3_gym.core.kinematics.StyleClassifier`) that never sees the encoder
or the loss, trained on windows of the four bundled demonstrations, labels every motion; features
are computed on the motion's *deviation* from its content (for a demo window: from its straight
start-to-end line), because a stylized motion still carries its content's own speed and extent.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.content import EXAMPLES, HELD_OUT_SEED, example_content, linear_content, smooth_content
from npst3_gym.core.kinematics import StyleClassifier, cross_validated_accuracy
from npst3_gym.core.losses import TERMS
from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.core.names import ENV_BY_ROBOT, OPTIMIZE_ITERATIONS
from npst3_gym.envs.episode import policy_act, run_episode, track
from npst3_gym.motions.styles import bundled_demo, list_styles, load_style
from npst3_gym.sb3.style_policy import load_policy

METHODS: tuple[str, ...] = ("follow", "policy", "optimize")


def held_out_contents(random: int = 20, seed: int = HELD_OUT_SEED) -> dict[str, NDArray[np.float64]]:
    """The evaluation contents, (50, 3) mm each: line, sine, circle, ``random`` random linear and
    ``random`` smooth random motions from ``seed``."""
    rng = np.random.default_rng(seed)
    contents = {name: example_content(name) for name in EXAMPLES}
    contents.update({f"linear_{k:02d}": linear_content(rng) for k in range(random)})
    contents.update({f"smooth_{k:02d}": smooth_content(rng) for k in range(random)})
    return contents


def deviation(motion_mm: NDArray[np.float64], content_mm: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The motion's deviation from its content, or (no content) from its straight start-to-end line (mm)."""
    if content_mm is None:
        ramp = np.linspace(0.0, 1.0, motion_mm.shape[-2])[:, None]
        start, end = motion_mm[..., :1, :], motion_mm[..., -1:, :]
        content_mm = start + ramp * (end - start)
    return motion_mm - content_mm


def recognition_rate(
    classifier: Any, motions_mm: NDArray[np.float64], contents_mm: NDArray[np.float64], style: str
) -> float:
    """The fraction of motions (B, 50, 3) mm whose deviation from their contents the classifier labels ``style``."""
    return float(np.mean(classifier.predict(deviation(motions_mm, contents_mm)) == style))


def demo_windows(style: str, stride: int = 10) -> NDArray[np.float64]:
    """The bundled demo's 5-s windows starting every ``stride`` samples, (K, 50, 3) mm."""
    motion, _ = bundled_demo(style)
    return np.stack([motion[s : s + WINDOW_SAMPLES] for s in range(0, len(motion) - WINDOW_SAMPLES + 1, stride)])


def demo_classifier(
    stride: int = 10, extra: Mapping[str, NDArray[np.float64]] | None = None, *, family: str = "synthetic"
) -> tuple[Any, float]:
    """The style classifier on deviations of one family's bundled demos' 5-s windows (every ``stride``
    samples), and its 5-fold cross-validated accuracy on them. ``family``: ``"synthetic"`` (labels angry,
    calm, happy, sad) or ``"paper"`` (the paper's human demos, labels paper-angry, ...). ``extra``: more
    labelled windows (label -> (K, 50, 3) mm), e.g. a new demonstration's, learned beside the bundled ones."""
    per_style = {style: demo_windows(style, stride) for style in list_styles(family)}
    per_style.update(dict(extra or {}))
    labels = [style for style, windows in per_style.items() for _ in windows]
    deviations = deviation(np.concatenate(list(per_style.values())))
    folds = min(5, *(len(windows) for windows in per_style.values()))  # a short extra demo has few windows
    accuracy = cross_validated_accuracy(deviations, labels, folds=folds) if folds >= 2 else float("nan")
    return StyleClassifier().fit(deviations, labels), accuracy


@dataclass
class Episode:
    """One evaluated motion."""

    style: str
    method: str
    content: str
    robot: str
    content_mm: NDArray[np.float64]
    generated_mm: NDArray[np.float64]
    weighted_terms: NDArray[np.float64]
    episode_return: float
    end_error_mm: float
    mean_position_error_mm: float
    tracking_error_mm: float

    def row(self) -> dict[str, Any]:
        """A flat table row (no motion)."""
        row: dict[str, Any] = {
            "style": self.style,
            "method": self.method,
            "content": self.content,
            "robot": self.robot,
            "return": self.episode_return,
        }
        row.update({f"weighted_{t}": float(v) for t, v in zip(TERMS, self.weighted_terms, strict=True)})
        row.update(
            end_error_mm=self.end_error_mm,
            mean_position_error_mm=self.mean_position_error_mm,
            tracking_error_mm=self.tracking_error_mm,
        )
        return row


def evaluate_style(
    style: str,
    policy: Any,
    contents: Mapping[str, NDArray[np.float64]],
    *,
    robots: Sequence[str] = ("point",),
    iterations: int = OPTIMIZE_ITERATIONS,
    planned: NDArray[np.float64] | None = None,
    encoder: Any = None,
    style_mm: NDArray[np.float64] | None = None,
    on_episode: Callable[[Episode], None] | None = None,
    profile: str | None = None,
) -> list[Episode]:
    """Evaluate follow, policy (skipped when None) and optimize for one style on each robot.

    ``planned``: optimiser motions (C, 50, 3) for ``contents`` if already computed. ``style_mm``: the
    style window (50, 3) mm, for a style that is not a bundled name (``style`` then only labels the rows).
    ``on_episode``: called with each episode as it finishes (progress, partial results). ``profile``: the loss
    profile every method is scored with (and the optimiser minimises); default: the policy's own (its card's),
    else ``faithful``.
    """
    style_window = load_style(style) if style_mm is None else style_mm
    import gymnasium as gym

    from npst3_gym.learn.optimize import optimize_windows

    names = list(contents)
    stacked = np.stack([contents[n] for n in names])
    if profile is None and policy is not None:
        profile = load_policy(policy, "point").profile
    if planned is None:
        planned = optimize_windows(
            stacked, style_window, encoder=encoder, iterations=iterations, profile=profile
        ).generated_mm
    episodes: list[Episode] = []
    for robot in robots:
        env_id = ENV_BY_ROBOT[robot]
        tracker = gym.make(env_id, style=style_window, encoder=encoder, profile=profile)  # absolute: command a point
        runs: list[tuple[str, Any, Any]] = [("follow", tracker, None), ("optimize", tracker, planned)]
        loaded = None
        if policy is not None:
            loaded = load_policy(policy, robot)
            options = {**loaded.env_options, "profile": profile}
            policy_env = gym.make(env_id, style=style_window, encoder=encoder, **options)
            runs.insert(1, ("policy", policy_env, None))
        for method, env, plans in runs:
            for index, name in enumerate(names):
                content = contents[name]
                act = policy_act(loaded) if method == "policy" else track(content if plans is None else plans[index])
                record = run_episode(env, act, content=content)
                episodes.append(
                    Episode(
                        style,
                        method,
                        name,
                        robot,
                        content,
                        record.generated_mm,
                        record.weighted_terms,
                        record.episode_return,
                        record.end_error_mm,
                        record.mean_position_error_mm,
                        record.mean_tracking_error_mm,
                    )
                )
                if on_episode is not None:
                    on_episode(episodes[-1])
        for _, env, _ in runs:
            env.close()
    return episodes


def gain_table(table: Any) -> Any:
    """Per style and robot: mean returns of the three methods and the policy's gain (pandas)."""
    means = table.pivot_table(index=["robot", "style"], columns="method", values="return", aggfunc="mean")
    if "policy" in means:
        means["gain"] = (means["policy"] - means["follow"]) / (means["optimize"] - means["follow"])
    return means.reset_index()


def confusion(episodes: Sequence[Episode], classifier: Any, method: str, robot: str = "point") -> Any:
    """The 4x4 confusion matrix (rows: intended style, columns: recognised, fractions) of one method (pandas)."""
    import pandas as pd

    chosen = [e for e in episodes if e.method == method and e.robot == robot]
    contents = np.stack([e.content_mm for e in chosen])
    motions = np.stack([e.generated_mm for e in chosen])
    predicted = classifier.predict(deviation(motions, contents))
    labels = list(classifier.labels)
    matrix = pd.crosstab(
        pd.Categorical([e.style for e in chosen], categories=labels),
        pd.Categorical(predicted, categories=labels),
        normalize="index",
        dropna=False,
    )
    matrix = matrix.loc[[label for label in labels if label in {e.style for e in chosen}]]
    matrix.index.name, matrix.columns.name = "intended", "recognised"
    return matrix


@dataclass
class EvaluationResult:
    """Everything :func:`run_evaluation` measured (pandas tables)."""

    table: Any
    gains: Any
    confusions: dict[tuple[str, str], Any]
    classifier_accuracy: float
    episodes: list[Episode]
    classifier: Any = None

    def diagonals(self) -> Any:
        """Per method and robot, the fraction of each style's motions recognised as that style (pandas)."""
        import pandas as pd

        rows = []
        for (method, robot), matrix in self.confusions.items():
            for style in matrix.index:
                rows.append(
                    {"method": method, "robot": robot, "style": style, "recognised": float(matrix.loc[style, style])}
                )
        return pd.DataFrame(rows)


def run_evaluation(
    policies: Mapping[str, Any],
    *,
    robots: Sequence[str] = ("point",),
    contents: Mapping[str, NDArray[np.float64]] | None = None,
    iterations: int = OPTIMIZE_ITERATIONS,
    encoder: Any = None,
    progress: bool = True,
    family: str = "synthetic",
    partial: Any = None,
) -> EvaluationResult:
    """Evaluate each style's policy (style -> anything load_policy takes, or None) on ``robots``; the
    recognition classifier learns the bundled demos of ``family`` (:func:`demo_classifier`).

    A progress bar counts episodes (with ETA); ``partial``: a CSV path that gets every finished episode's
    row as it comes, so that a run stopped early keeps what it measured."""
    import pandas as pd
    from tqdm.auto import tqdm

    chosen = dict(contents) if contents is not None else held_out_contents()
    classifier, accuracy = demo_classifier(family=family)
    episodes: list[Episode] = []
    per_style = len(robots) * len(chosen) * len(METHODS)
    total = sum(per_style if policy is not None else per_style * 2 // 3 for policy in policies.values())
    bar = tqdm(total=total, desc="evaluating", unit="episode", disable=not progress)
    partial_file = Path(partial) if partial is not None else None
    if partial_file is not None:
        partial_file.parent.mkdir(parents=True, exist_ok=True)
        partial_file.unlink(missing_ok=True)

    def finished(episode: Episode) -> None:
        bar.update(1)
        bar.set_postfix(style=episode.style, robot=episode.robot, method=episode.method)
        if partial_file is not None:
            row = pd.DataFrame([episode.row()])
            row.to_csv(partial_file, mode="a", header=not partial_file.is_file(), index=False)

    for style, policy in policies.items():
        episodes += evaluate_style(
            style, policy, chosen, robots=robots, iterations=iterations, encoder=encoder, on_episode=finished
        )
    bar.close()
    table = pd.DataFrame([e.row() for e in episodes])
    methods = [m for m in METHODS if m in set(table["method"])]
    confusions = {(m, r): confusion(episodes, classifier, m, r) for m in methods for r in robots}
    return EvaluationResult(table, gain_table(table), confusions, accuracy, episodes, classifier)


def write_evaluation(result: EvaluationResult, out: Any) -> list[Any]:
    """Write episodes.csv, summary.csv (means per style, method, robot), gains.csv, confusion_<method>_<robot>.csv
    and recognition.csv to the folder ``out``; returns the paths."""
    from pathlib import Path

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written = [folder / "episodes.csv", folder / "summary.csv", folder / "gains.csv", folder / "recognition.csv"]
    result.table.to_csv(written[0], index=False)
    numeric = [c for c in result.table.columns if c not in ("style", "method", "content", "robot")]
    result.table.groupby(["robot", "style", "method"])[numeric].mean().reset_index().to_csv(written[1], index=False)
    result.gains.to_csv(written[2], index=False)
    result.diagonals().to_csv(written[3], index=False)
    for (method, robot), matrix in result.confusions.items():
        path = folder / f"confusion_{method}_{robot}.csv"
        matrix.to_csv(path)
        written.append(path)
    return written


def reversal_rate(motions_mm: NDArray[np.float64], contents_mm: NDArray[np.float64]) -> float:
    """How often the deviation from the content turns back: the fraction of consecutive step pairs, per
    axis, whose deviation steps point opposite ways (0 smooth, about 0.5 noise, 1 pure back-and-forth)."""
    steps = np.diff(motions_mm - contents_mm, axis=-2)
    moving = (np.abs(steps[..., 1:, :]) > 0.5) & (np.abs(steps[..., :-1, :]) > 0.5)  # mm: ignore standstill
    reversed_ = (np.sign(steps[..., 1:, :]) != np.sign(steps[..., :-1, :])) & moving
    return float(reversed_.sum() / max(int(moving.sum()), 1))


def compare_policies(
    runs: Path, patterns: Sequence[str], result: EvaluationResult, contents: Mapping[str, NDArray[np.float64]]
) -> Any:
    """Every actor file under ``runs`` matching one of ``patterns`` (globs), scored on ``result``'s contents
    on the kinematic body against the same follow and optimize motions as ``result``'s policies: gain,
    recognition, reversal rate and end error (mm), one row per actor (pandas). Styles ``result`` did not
    evaluate are skipped."""
    import pandas as pd

    names = list(contents)
    rows = []
    for pattern in patterns:
        for path in sorted(runs.glob(pattern)):
            policy = load_policy(path)
            style, refine = str(policy.style), policy.card.get("refine", {})
            planned = {
                e.content: e.generated_mm
                for e in result.episodes
                if (e.style, e.method, e.robot) == (style, "optimize", "point")
            }
            if set(planned) != set(names):
                continue  # a style the report did not evaluate
            episodes = evaluate_style(style, policy, contents, planned=np.stack([planned[n] for n in names]))
            gain = float(gain_table(pd.DataFrame([e.row() for e in episodes]))["gain"].iloc[0])
            mine = [e for e in episodes if e.method == "policy"]
            motions, targets = np.stack([e.generated_mm for e in mine]), np.stack([e.content_mm for e in mine])
            rows.append(
                {
                    "style": style,
                    "run": str(path.parent.relative_to(runs)),
                    "init": str(policy.card.get("init", {}).get("path", ""))
                    .removeprefix("runs/")
                    .removesuffix("/actor.pt"),
                    "signed_share": float(refine.get("signed_share", 0.0)),
                    "jerk_weight": float(refine.get("jerk_weight", 0.0)),
                    "refinement_steps": int(refine.get("steps_done", refine.get("steps", 0))),
                    "gain": gain,
                    "recognised": recognition_rate(result.classifier, motions, targets, style),
                    "reversal_rate": reversal_rate(motions, targets),
                    "end_error_mm": float(np.mean([e.end_error_mm for e in mine])),
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "style",
            "run",
            "init",
            "signed_share",
            "jerk_weight",
            "refinement_steps",
            "gain",
            "recognised",
            "reversal_rate",
            "end_error_mm",
        ],
    )
