"""A ground-truth style-transfer benchmark on acted emotions (``npst3-gym benchmark-transfer``).

The data are BVH files named like the Bandai-Namco Research Motion dataset 1's,
``<set>_<action>_<style>_<NNN>.bvh[.gz]``, where the same actions are acted ``normal``, ``angry``,
``happy`` and ``sad`` (other styles in the folder are ignored). The project never bundles them: point
``--data`` at your copy.

Protocol (docs/results.md, "Ground truth"):

- **Motion.** The right hand (``Hand_R``) relative to the hips (``Hips``) in the body's heading frame
  (x forward, y left, z up; the heading, frame by frame, is perpendicular to the line between the two hip
  joints ``UpperLeg_R`` -> ``UpperLeg_L`` in the horizontal plane), so that walking, turning and running
  leave only the arm's own motion. Resampled to 10 Hz; the first 5 s (50 samples), a shorter clip padded
  with its last sample as the paper pads; shifted to start at the origin.
- **Scale.** One factor per case for its content, style and truth together (:func:`scale_factor`): the largest
  (<= 1) that keeps the three windows inside +-RT and every 0.1-s step inside +-AR, so that following the
  content is exact, the robot's workspace is used, and the content and the truth keep their relative size and
  speed. The methods work in that scaled workspace; the judges see every motion divided back by the factor
  (human mm, like the real clips they were trained on), and errors are reported in human mm.
- **Cases.** Forward (transfer an emotion): the content is the ``normal`` version of action A, the style
  the emotional version (angry, happy, sad) of another action B, the truth the emotional version of A.
  Reverse (remove a teleoperator's emotion, the paper's practical use): the content is an emotional
  version of A, the style the ``normal`` version of B, the truth the ``normal`` version of A.
- **Splits.** :data:`TUNE_ACTIONS` and :data:`HELD_OUT_ACTIONS` (each two gestures and three
  locomotions): a case is ``tune`` or ``held-out`` when A and B both lie in that half, else ``mixed``.
  Profiles are chosen on ``tune`` cases only.
- **References.** ``follow`` (the content, unstyled), ``truth`` and ``style`` (the style demo itself in place of
  the motion). Every clip is a style in some cases and the truth in others, and each case's judges leave out both
  its actions, so the classifier judges recognise the style exactly as often as the truth: matching the truth's
  recognition means reading as the emotion as clearly as the demonstration does.
- **Judges**, none of which sees an encoder or a loss: a nearest-centroid kinematic classifier
  (:class:`npst3_gym.core.kinematics.StyleClassifier`) and a 1-nearest-neighbour one, both trained on the
  real clips of every action except A and B, label the motion; the *closed* share of the kinematic
  feature distance between the content and the truth (1 = the truth's features, 0 = no closer than the
  content, < 0 farther), in the classifier's standardised features; the content error (mean distance of
  the motion from the content, mm) and end error (mm); the jitter (reversal rate of the motion's own
  steps) against the truth's.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike
from npst3_gym.core.kinematics import PERCEPTUAL_FLOORS, StyleClassifier, window_features
from npst3_gym.core.motion import ACTION_BOUND_MM, RATE_HZ, RT_MM, WINDOW_SAMPLES, pad, resample
from npst3_gym.core.names import OPTIMIZE_ITERATIONS

#: The labels the judges tell apart; the first is the neutral one.
LABELS: tuple[str, ...] = ("normal", "angry", "happy", "sad")
NEUTRAL = LABELS[0]
EMOTIONS: tuple[str, ...] = LABELS[1:]
DIRECTIONS: tuple[str, ...] = ("forward", "reverse")
#: The split of the dataset's ten actions: profiles are tuned on the first half only.
TUNE_ACTIONS: tuple[str, ...] = ("bow", "byebye", "dash", "walk", "walk-left")
HELD_OUT_ACTIONS: tuple[str, ...] = ("bye", "guide", "run", "walk-back", "walk-right")
SPLITS: tuple[str, ...] = ("tune", "held-out", "mixed")
#: The joints read from each file: the hand, the body's origin and the two hips that give its heading.
HAND_JOINT, HIPS_JOINT, LEFT_HIP_JOINT, RIGHT_HIP_JOINT = "Hand_R", "Hips", "UpperLeg_L", "UpperLeg_R"

_FILE_NAME = re.compile(r"^(?P<set>[^_]+)_(?P<action>[^_]+)_(?P<style>[^_]+)_(?P<take>\d+)\.bvh(?:\.gz)?$")


@dataclass(frozen=True)
class Clip:
    """One BVH file of the benchmark folder and what its name says."""

    path: Path
    action: str
    style: str
    take: int


def find_clips(folder: PathLike) -> list[Clip]:
    """The clips of ``folder`` (searched recursively) whose style is one of :data:`LABELS`, first take of each
    (action, style), sorted. A ValueError says what is missing when the folder cannot give a benchmark."""
    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"--data {root}: not a folder; point it at a folder of <set>_<action>_<style>_<NNN>.bvh[.gz]")
    chosen: dict[tuple[str, str], Clip] = {}
    for path in sorted(root.rglob("*.bvh*")):
        match = _FILE_NAME.match(path.name)
        if match is None or match["style"] not in LABELS:
            continue
        clip = Clip(path, match["action"], match["style"], int(match["take"]))
        key = (clip.action, clip.style)
        if key not in chosen or clip.take < chosen[key].take:
            chosen[key] = clip
    actions = sorted({action for action, _ in chosen})
    complete = [a for a in actions if all((a, label) in chosen for label in LABELS)]
    if len(complete) < 4:
        raise ValueError(
            f"--data {root}: {len(complete)} action(s) with all of {list(LABELS)} found (files named "
            "<set>_<action>_<style>_<NNN>.bvh[.gz]); the benchmark needs at least 4"
        )
    return [chosen[(a, label)] for a in complete for label in LABELS]


def body_frame_hand(
    path: PathLike,
    *,
    hand: str = HAND_JOINT,
    hips: str = HIPS_JOINT,
    left_hip: str = LEFT_HIP_JOINT,
    right_hip: str = RIGHT_HIP_JOINT,
) -> tuple[NDArray[np.float64], float]:
    """The hand relative to the hips in the body's heading frame (x forward, y left, z up), mm, and the file's
    rate (Hz)."""
    from npst3_gym.motions.readers import read_bvh_joints

    joints = read_bvh_joints(path, (hand, hips, left_hip, right_hip))
    offset = joints[hand].positions_mm - joints[hips].positions_mm
    lateral = joints[left_hip].positions_mm - joints[right_hip].positions_mm
    lateral[:, 2] = 0.0
    left = lateral / np.maximum(np.linalg.norm(lateral, axis=1, keepdims=True), 1e-9)
    forward = np.stack([left[:, 1], -left[:, 0], np.zeros(len(left))], axis=1)
    body = np.stack([np.sum(offset * forward, axis=1), np.sum(offset * left, axis=1), offset[:, 2]], axis=1)
    rate = joints[hand].rate_hz
    assert rate is not None
    return body, rate


def clip_window(motion_mm: NDArray[np.float64], rate_hz: float) -> NDArray[np.float64]:
    """The first 5 s of a motion at 10 Hz (a shorter one padded with its last sample), starting at the origin,
    (50, 3) mm."""
    at_rate = resample(motion_mm, rate_hz=rate_hz, target_hz=RATE_HZ)[:WINDOW_SAMPLES]
    window = pad(at_rate, WINDOW_SAMPLES, "last")
    return window - window[0]


def scale_factor(windows_mm: NDArray[np.float64]) -> float:
    """The one factor (<= 1) that keeps every window (..., 50, 3) inside +-RT and every step inside +-AR."""
    largest = float(np.abs(windows_mm).max())
    fastest = float(np.abs(np.diff(windows_mm, axis=-2)).max())
    return min(1.0, RT_MM / max(largest, 1e-9), ACTION_BOUND_MM / max(fastest, 1e-9))


@dataclass
class TransferData:
    """The benchmark's windows: (action, style) -> (50, 3) mm (human size, body frame, starting at the origin)."""

    windows: dict[tuple[str, str], NDArray[np.float64]]
    actions: tuple[str, ...]
    sources: dict[tuple[str, str], str] = field(default_factory=dict)


def load_transfer_data(folder: PathLike, *, progress: Callable[[str], None] | None = None) -> TransferData:
    """Read and scale the benchmark's clips (the protocol in the module docstring)."""
    clips = find_clips(folder)
    raw = {}
    for clip in clips:
        if progress is not None:
            progress(clip.path.name)
        raw[(clip.action, clip.style)] = clip_window(*body_frame_hand(clip.path))
    return TransferData(
        windows=raw,
        actions=tuple(sorted({clip.action for clip in clips})),
        sources={(clip.action, clip.style): clip.path.name for clip in clips},
    )


@dataclass(frozen=True)
class Case:
    """One transfer: content action and style, style action and style, and the truth's key."""

    direction: str
    content_action: str
    content_style: str
    style_action: str
    style_style: str

    @property
    def target(self) -> str:
        """The label the result should read as (the truth's)."""
        return self.style_style

    @property
    def emotion(self) -> str:
        """The emotion involved (the style's forward, the content's in reverse)."""
        return self.style_style if self.direction == "forward" else self.content_style

    def split(self) -> str:
        """``tune``, ``held-out`` or ``mixed`` (:data:`SPLITS`)."""
        for name, half in (("tune", TUNE_ACTIONS), ("held-out", HELD_OUT_ACTIONS)):
            if self.content_action in half and self.style_action in half:
                return name
        return "mixed"


def transfer_cases(actions: Sequence[str], direction: str = "forward", *, splits: Sequence[str] = SPLITS) -> list[Case]:
    """Every (content action A, emotion, style action B != A) case of ``direction`` whose split is in ``splits``."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}; got {direction!r}")
    cases = []
    for content_action in actions:
        for emotion in EMOTIONS:
            for style_action in actions:
                if style_action == content_action:
                    continue
                if direction == "forward":
                    case = Case(direction, content_action, NEUTRAL, style_action, emotion)
                else:
                    case = Case(direction, content_action, emotion, style_action, NEUTRAL)
                if case.split() in splits:
                    cases.append(case)
    return cases


def case_windows(
    data: TransferData, cases: Sequence[Case]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The contents, styles and truths of ``cases`` in the scaled workspace, each (C, 50, 3) mm, and the cases'
    scale factors (C,) (:func:`scale_factor` of each case's three windows)."""
    content = np.stack([data.windows[(c.content_action, c.content_style)] for c in cases])
    style = np.stack([data.windows[(c.style_action, c.style_style)] for c in cases])
    truth = np.stack([data.windows[(c.content_action, c.target)] for c in cases])
    scales = np.array([scale_factor(np.stack(triple)) for triple in zip(content, style, truth, strict=True)])
    factor = scales[:, None, None]
    return content * factor, style * factor, truth * factor, scales


#: The judges' feature floors: ``raw`` (1e-6, the kinematic features' default) and ``perceptual``
#: (:data:`npst3_gym.core.kinematics.PERCEPTUAL_FLOORS`). With raw floors a hand that has stopped exactly (a clip
#: padded with its last sample) and one that creeps at 0.01 mm/s lie 9 log units apart; the perceptual judge reads
#: them alike, so that it cannot be passed or failed by exact stillness.
JUDGE_FLOORS: dict[str, tuple[float, ...] | None] = {"raw": None, "perceptual": PERCEPTUAL_FLOORS}


class Judges:
    """The benchmark's judges for cases, each trained on the real clips of every action but the case's two."""

    def __init__(self, data: TransferData) -> None:
        self.data = data
        self._classifiers: dict[
            tuple[frozenset[str], str], tuple[StyleClassifier, NDArray[np.float64], NDArray[np.str_]]
        ] = {}

    def _for(
        self, left_out: frozenset[str], floors: str = "raw"
    ) -> tuple[StyleClassifier, NDArray[np.float64], NDArray[np.str_]]:
        if (left_out, floors) not in self._classifiers:
            keys = [(a, label) for a in self.data.actions if a not in left_out for label in LABELS]
            windows = np.stack([self.data.windows[k] for k in keys])
            labels = np.array([label for _, label in keys])
            classifier = StyleClassifier(JUDGE_FLOORS[floors]).fit(windows, labels)
            self._classifiers[(left_out, floors)] = (classifier, classifier.transform(windows), labels)
        return self._classifiers[(left_out, floors)]

    def judge(self, case: Case, motion_mm: NDArray[np.float64]) -> dict[str, Any]:
        """The judges' view of one motion (50, 3) in human mm (divided back by the case's scale) for ``case``."""
        left_out = frozenset((case.content_action, case.style_action))
        classifier, train_features, train_labels = self._for(left_out)
        content = self.data.windows[(case.content_action, case.content_style)]
        truth = self.data.windows[(case.content_action, case.target)]
        motions = np.stack([motion_mm, content, truth])
        features = classifier.transform(motions)
        nearest = train_labels[int(np.argmin(np.linalg.norm(train_features - features[0], axis=1)))]
        perceptual = self._for(left_out, "perceptual")[0]
        style = self.data.windows[(case.style_action, case.style_style)]
        return {
            "predicted": str(classifier.predict(motion_mm[None])[0]),
            "predicted_1nn": str(nearest),
            "predicted_perceptual": str(perceptual.predict(motion_mm[None])[0]),
            "closed": closed_share(features),
            "closed_perceptual": closed_share(perceptual.transform(motions)),
            "content_error_mm": float(np.linalg.norm(motion_mm - content, axis=1).mean()),
            "end_error_mm": float(np.linalg.norm(motion_mm[-1] - content[-1])),
            "jitter": reversal(motion_mm),
            "truth_jitter": reversal(truth),
            "rhythm_style": rhythm(motion_mm, style),
            "rhythm_truth": rhythm(motion_mm, truth),
        }

    def clip_accuracy(self, floors: str = "raw") -> float:
        """Leave-one-action-out accuracy of a nearest-centroid judge (``floors``: a key of :data:`JUDGE_FLOORS`) on
        the real clips (chance 0.25)."""
        correct = total = 0
        for action in self.data.actions:
            classifier, _, _ = self._for(frozenset((action,)), floors)
            windows = np.stack([self.data.windows[(action, label)] for label in LABELS])
            correct += int(np.sum(classifier.predict(windows) == np.array(LABELS)))
            total += len(LABELS)
        return correct / total


def closed_share(features: NDArray[np.float64]) -> float:
    """The share of the feature distance from the content (row 1) to the truth (row 2) that the motion (row 0)
    closes: 1 at the truth's features, 0 no closer than the content, < 0 farther."""
    to_truth = float(np.linalg.norm(features[0] - features[2]))
    content_to_truth = float(np.linalg.norm(features[1] - features[2]))
    return 1.0 - to_truth / max(content_to_truth, 1e-9)


def rhythm(motion_mm: NDArray[np.float64], other_mm: NDArray[np.float64]) -> float:
    """How far a motion keeps another's rhythm: the correlation of their speed profiles (step lengths, 49) over
    time, from -1 to 1 (0 when either stands still). Against the style it shows a method copying the style action's
    timing; against the truth, keeping the acted version's."""
    a = np.linalg.norm(np.diff(motion_mm, axis=-2), axis=-1)
    b = np.linalg.norm(np.diff(other_mm, axis=-2), axis=-1)
    a, b = a - a.mean(), b - b.mean()
    scale = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b) / scale if scale > 1e-12 else 0.0


def reversal(motion_mm: NDArray[np.float64]) -> float:
    """Jitter: the fraction of consecutive step pairs, per axis, that point opposite ways (steps under 0.5 mm
    ignored)."""
    steps = np.diff(motion_mm, axis=-2)
    moving = (np.abs(steps[1:]) > 0.5) & (np.abs(steps[:-1]) > 0.5)
    reversed_ = (np.sign(steps[1:]) != np.sign(steps[:-1])) & moving
    return float(reversed_.sum() / max(int(moving.sum()), 1))


#: A method: the cases' contents, styles and the cases themselves -> the generated motions (C, 50, 3) mm.
Method = Callable[[NDArray[np.float64], NDArray[np.float64], Sequence[Case]], NDArray[np.float64]]


def follow_method(
    contents: NDArray[np.float64], styles: NDArray[np.float64], cases: Sequence[Case]
) -> NDArray[np.float64]:
    """Follow the content exactly (the unstyled baseline)."""
    return contents.copy()


def optimize_method(
    profile: Any,
    *,
    iterations: int = OPTIMIZE_ITERATIONS,
    encoder: Any = None,
    weights: Any = None,
    options: Any = None,
) -> Method:
    """The direct optimiser's motion under a loss profile (name or :class:`npst3_gym.core.losses.LossProfile`)."""

    def run(contents: NDArray[np.float64], styles: NDArray[np.float64], cases: Sequence[Case]) -> NDArray[np.float64]:
        from npst3_gym.learn.optimize import optimize_windows

        result = optimize_windows(
            contents, styles, encoder=encoder, profile=profile, weights=weights, options=options, iterations=iterations
        )
        return result.generated_mm

    return run


def policy_method(policies: Mapping[str, Any]) -> Method:
    """A style policy per emotion (label -> anything :func:`npst3_gym.load_policy` takes), run in closed loop on
    the point body; cases whose target has no policy get NaN motions (left out of the scores)."""

    def run(contents: NDArray[np.float64], styles: NDArray[np.float64], cases: Sequence[Case]) -> NDArray[np.float64]:
        import gymnasium as gym

        from npst3_gym.envs.episode import policy_act, run_episode
        from npst3_gym.sb3.style_policy import load_policy

        motions = np.full(contents.shape, np.nan)
        for label, source in policies.items():
            index = [k for k, case in enumerate(cases) if case.target == label]
            if not index:
                continue
            policy = load_policy(source, "point")
            env = gym.make("NPST3-Point-v0", **policy.env_options)
            try:
                for k in index:
                    motions[k] = run_episode(env, policy_act(policy), content=contents[k]).generated_mm
            finally:
                env.close()
        return motions

    return run


def truth_method(data: TransferData) -> Method:
    """The truth itself: the acted version of the content's action (the ceiling of what the judges can see)."""

    def run(contents: NDArray[np.float64], styles: NDArray[np.float64], cases: Sequence[Case]) -> NDArray[np.float64]:
        return case_windows(data, cases)[2]  # scaled, like every method's motions

    return run


def style_method(
    contents: NDArray[np.float64], styles: NDArray[np.float64], cases: Sequence[Case]
) -> NDArray[np.float64]:
    """The style demo itself, in place of the content: what copying the style would give.

    Every clip is the style of some cases and the truth of others, and each case's judges leave out both its
    actions, so the classifier judges recognise the style exactly as often as the truth: the truth's recognition is
    the style demo's own. Its content error is the price of copying the style outright."""
    return styles.copy()


def run_benchmark(
    data: TransferData,
    methods: Mapping[str, tuple[Method, Sequence[str]]],
    *,
    splits: Sequence[str] = SPLITS,
    progress: Callable[[str], None] | None = None,
) -> Any:
    """Judge every method on every case: one row per (method, case) (pandas).

    Args:
        data: the benchmark's windows.
        methods: name -> (method, the directions it runs in).
        splits: the splits whose cases run.
    """
    import pandas as pd

    judges = Judges(data)
    rows = []
    for direction in DIRECTIONS:
        cases = transfer_cases(data.actions, direction, splits=splits)
        if not cases:
            continue
        contents, styles, _, scales = case_windows(data, cases)
        for name, (method, directions) in methods.items():
            if direction not in directions:
                continue
            if progress is not None:
                progress(f"{direction}: {name} on {len(cases)} cases")
            motions = method(contents, styles, cases)
            for case, motion, scale in zip(cases, motions, scales, strict=True):
                if not np.isfinite(motion).all():
                    continue
                rows.append(
                    {
                        "direction": direction,
                        "method": name,
                        "split": case.split(),
                        "content_action": case.content_action,
                        "style_action": case.style_action,
                        "emotion": case.emotion,
                        "target": case.target,
                        "scale": float(scale),
                        **judges.judge(case, motion / scale),
                    }
                )
    return pd.DataFrame(rows)


def summarise(table: Any) -> Any:
    """Per direction, split and method: recognition by both judges, median closed share, mean errors and jitter."""
    table = table.assign(
        recognised=table["predicted"] == table["target"],
        recognised_1nn=table["predicted_1nn"] == table["target"],
        recognised_perceptual=table["predicted_perceptual"] == table["target"],
    )
    grouped = table.groupby(["direction", "split", "method"], sort=False)
    return grouped.agg(
        cases=("recognised", "size"),
        recognised=("recognised", "mean"),
        recognised_1nn=("recognised_1nn", "mean"),
        recognised_perceptual=("recognised_perceptual", "mean"),
        closed_median=("closed", "median"),
        closed_perceptual_median=("closed_perceptual", "median"),
        content_error_mm=("content_error_mm", "mean"),
        end_error_mm=("end_error_mm", "mean"),
        jitter=("jitter", "mean"),
        truth_jitter=("truth_jitter", "mean"),
        rhythm_style=("rhythm_style", "mean"),
        rhythm_truth=("rhythm_truth", "mean"),
    ).reset_index()


def confusion_matrix(table: Any, method: str, direction: str = "forward", split: str | None = None) -> Any:
    """Rows: the intended label; columns: the nearest-centroid judge's label; cells: shares of the row (pandas)."""
    import pandas as pd

    rows = table[(table["method"] == method) & (table["direction"] == direction)]
    if split is not None:
        rows = rows[rows["split"] == split]
    counts = pd.crosstab(rows["target"], rows["predicted"]).reindex(index=LABELS, columns=LABELS, fill_value=0)
    counts = counts.loc[counts.sum(axis=1) > 0]
    return counts.div(counts.sum(axis=1), axis=0)


def window_kinematics(data: TransferData) -> Any:
    """The kinematic features of every window of the benchmark (pandas), for the docs' protocol table."""
    import pandas as pd

    from npst3_gym.core.kinematics import FEATURE_NAMES

    keys = sorted(data.windows)
    features = window_features(np.stack([data.windows[k] for k in keys]))
    frame = pd.DataFrame(features, columns=list(FEATURE_NAMES))
    frame.insert(0, "style", [style for _, style in keys])
    frame.insert(0, "action", [action for action, _ in keys])
    return frame


#: The heading of the benchmark's section of docs/results.md.
RESULTS_HEADING = "## Ground truth: transferring acted emotions"


def confusion_figure(table: Any, methods: Sequence[str], path: PathLike, *, split: str | None = "held-out") -> Path:
    """The forward direction's confusion matrices, one panel per method, laid out as the paper's Fig. 8
    (rows: the emotion transferred; columns: the judge's label; cells: share of the row), saved as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    present = [m for m in methods if ((table["method"] == m) & (table["direction"] == "forward")).any()]
    columns = min(4, max(1, len(present)))
    rows = int(np.ceil(len(present) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(present) :]:
        ax.axis("off")
    for ax, method in zip(axes.ravel(), present, strict=False):
        matrix = confusion_matrix(table, method, "forward", split)
        if not len(matrix):
            ax.axis("off")
            continue
        ax.imshow(matrix.to_numpy(), vmin=0.0, vmax=1.0, cmap="Blues")
        ax.set_xticks(range(len(matrix.columns)), matrix.columns, rotation=45, ha="right")
        ax.set_yticks(range(len(matrix.index)), matrix.index)
        for (i, j), value in np.ndenumerate(matrix.to_numpy()):
            ax.text(j, i, f"{100 * value:.0f}", ha="center", va="center", color="white" if value > 0.5 else "black")
        ax.set_title(method, fontsize=9)
    figure.suptitle(
        f"Recognised emotion (%), {split or 'all'} cases: rows transferred, columns recognised", fontsize=10
    )
    figure.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    plt.close(figure)
    return out


def write_report(table: Any, data: TransferData, out: PathLike, *, figure: PathLike | None = None) -> list[Path]:
    """Write ``cases.csv`` (every judged motion), ``summary.csv`` and one ``confusion_<method>_<split>.csv`` per
    forward method and split into ``out``, and the confusion figure (default ``out/transfer_confusion.png``)."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written = [folder / "cases.csv", folder / "summary.csv"]
    table.to_csv(written[0], index=False)
    summarise(table).to_csv(written[1], index=False)
    methods = list(dict.fromkeys(table["method"]))
    for method in methods:
        for split in sorted(set(table["split"])):
            matrix = confusion_matrix(table, method, "forward", split)
            if len(matrix):
                path = folder / f"confusion_{method.replace(' ', '_').replace(':', '-')}_{split}.csv"
                matrix.to_csv(path)
                written.append(path)
    written.append(confusion_figure(table, methods, figure or folder / "transfer_confusion.png"))
    return written


def markdown_section(table: Any, data: TransferData, *, command: str, figure: str = "") -> str:
    """The benchmark's section of docs/results.md: the protocol in brief, the summary tables and the figure."""
    from npst3_gym.evaluation.reports import markdown_table

    summary = summarise(table)
    judges = Judges(data)
    lines = [
        RESULTS_HEADING,
        "",
        f"Generated by `{command}` (the protocol: `npst3_gym.evaluation.transfer`). {len(data.actions)} actions, each "
        f"acted {', '.join(LABELS)}; the right hand relative to the hips in the body's heading frame, 10 Hz, the first "
        "5 s padded with the last sample; each case's content, style and truth scaled by one factor so that they "
        "fit +-RT and every step +-AR (the judges see motions divided back by it). Forward: content = the normal "
        "version of action A, style = the emotional version of another action B, truth = the emotional version of "
        "A. Reverse: content = an emotional version of A, style = "
        "the normal version of B, truth = the normal version of A. Judges (trained on the real clips of the other "
        "actions, never on a loss): a nearest-centroid and a 1-nearest-neighbour kinematic classifier (`recognised`, "
        "`recognised_1nn`), a nearest-centroid one on features with perceptual floors (`recognised_perceptual`: a "
        "hand that has stopped reads the same whether it creeps at 0.01 mm/s or stands exactly still, as the padded "
        "clips do), the closed share of the feature distance from the content to the truth (in each "
        "nearest-centroid judge's features), content and end errors (human mm), the rhythm (the correlation of the "
        "motion's speed profile with the style's and with the truth's: a method that copies the style action's "
        "timing scores high on the first), "
        "jitter (reversal rate) against the truth's. `style` is the style demo itself in place of the motion: every "
        "clip is a style in some cases and the truth in others, and each case's judges leave out both its actions, so "
        "the classifier judges recognise the style exactly as often as the truth. Profiles were chosen on the tune "
        "split only "
        f"(A and B in {', '.join(TUNE_ACTIONS)}); held-out: A and B in {', '.join(HELD_OUT_ACTIONS)}.",
        "",
        f"Nearest-centroid judges on the real clips, leave one action out: {judges.clip_accuracy():.0%} (raw), "
        f"{judges.clip_accuracy('perceptual'):.0%} (perceptual floors); chance 25 %.",
        "",
    ]
    formats = {
        "recognised": ".0%",
        "recognised_1nn": ".0%",
        "recognised_perceptual": ".0%",
        "closed_median": ".0%",
        "closed_perceptual_median": ".0%",
        "jitter": ".2f",
        "truth_jitter": ".2f",
        "rhythm_style": ".2f",
        "rhythm_truth": ".2f",
    }
    formats.update({"content_error_mm": ".1f", "end_error_mm": ".1f"})
    for direction in DIRECTIONS:
        for split in ("held-out", "tune", "mixed"):
            rows = summary[(summary["direction"] == direction) & (summary["split"] == split)]
            if not len(rows):
                continue
            lines += [
                f"**{direction}, {split} cases**",
                "",
                markdown_table(rows.drop(columns=["direction", "split"]), formats),
                "",
            ]
    by_emotion = recognition_by_emotion(table)
    if len(by_emotion):
        lines += [
            "**Recognised by emotion, forward, held-out cases** (each judge's share of the cases that transfer that "
            "emotion; columns: emotion / judge)",
            "",
            markdown_table(by_emotion, {c: ".0%" for c in by_emotion.columns if c != "method"}),
            "",
        ]
    if figure:
        lines += [f"![Confusion matrices of the forward held-out cases]({figure})", ""]
    return "\n".join(lines)


def recognition_by_emotion(table: Any, direction: str = "forward", split: str = "held-out") -> Any:
    """Per method (rows), emotion and judge (columns ``emotion/judge``): the share of recognised cases of ``split``
    (pandas); the judges are ``nc`` (raw nearest-centroid), ``1nn`` and ``perceptual``."""
    import pandas as pd

    rows = table[(table["direction"] == direction) & (table["split"] == split)]
    if not len(rows):
        return pd.DataFrame()
    judged = pd.DataFrame(
        {
            "method": rows["method"],
            "emotion": rows["target"],
            "nc": rows["predicted"] == rows["target"],
            "1nn": rows["predicted_1nn"] == rows["target"],
            "perceptual": rows["predicted_perceptual"] == rows["target"],
        }
    )
    wide = judged.pivot_table(index="method", columns="emotion", values=["nc", "1nn", "perceptual"], sort=False)
    wide.columns = [f"{emotion}/{judge}" for judge, emotion in wide.columns]
    order = [f"{e}/{j}" for e in EMOTIONS for j in ("nc", "1nn", "perceptual") if f"{e}/{j}" in wide.columns]
    return wide[order].reindex(list(dict.fromkeys(rows["method"]))).reset_index()


#: The bundled policy families the benchmark runs by default: family -> label -> bundled policy name.
POLICY_FAMILIES: dict[str, dict[str, str]] = {
    "synthetic": {emotion: emotion for emotion in EMOTIONS},
    "paper": {emotion: f"paper-{emotion}" for emotion in EMOTIONS},
}


def benchmark_methods(
    data: TransferData,
    *,
    profiles: Sequence[str] = ("faithful", "paper", "fidelity"),
    families: Sequence[str] = tuple(POLICY_FAMILIES),
    policies: Mapping[str, Mapping[str, Any]] | None = None,
    iterations: int = OPTIMIZE_ITERATIONS,
    encoder: Any = None,
) -> dict[str, tuple[Method, Sequence[str]]]:
    """The methods the command reports: follow, the truth and the style demo itself (both directions), the
    optimiser under each profile (both), the bundled policy families and any ``policies`` (name -> label -> policy
    source; forward only, since a policy transfers its one emotion)."""
    from npst3_gym.core.losses import loss_profile

    methods: dict[str, tuple[Method, Sequence[str]]] = {
        "follow": (follow_method, DIRECTIONS),
        "truth": (truth_method(data), DIRECTIONS),
        "style": (style_method, DIRECTIONS),
    }
    for profile in profiles:
        name = loss_profile(profile).name
        methods[f"optimize {name}"] = (optimize_method(name, iterations=iterations, encoder=encoder), DIRECTIONS)
    for family in families:
        if family not in POLICY_FAMILIES:
            raise ValueError(f"unknown policy family {family!r}; choose from {list(POLICY_FAMILIES)}")
        methods[f"policy {family}"] = (policy_method(POLICY_FAMILIES[family]), ("forward",))
    for name, by_label in (policies or {}).items():
        unknown = sorted(set(by_label) - set(LABELS))
        if unknown:
            raise ValueError(f"policy {name!r}: unknown label(s) {unknown}; use one of {list(LABELS)}")
        methods[f"policy {name}"] = (policy_method(by_label), DIRECTIONS)
    return methods
