"""The ground-truth transfer benchmark (npst3_gym.evaluation.transfer) and the loss profiles it chooses between."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from npst3_gym.core.losses import PROFILES, LossOptions, LossWeights, loss_profile, resolve_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM

pytestmark = pytest.mark.usefixtures("one_torch_thread")

ACTIONS = ("bow", "dash", "walk", "guide")


def test_profiles_resolve_and_explicit_settings_win() -> None:
    assert resolve_loss() == (LossWeights(), LossOptions())  # the faithful default
    weights, options = resolve_loss("paper")
    assert options == LossOptions(padding="last", gram="channel", velocity="signed") and weights == LossWeights()
    weights, options = resolve_loss("fidelity", {"style": 3.0}, {"padding": "last"})
    assert weights.style == 3.0 and weights.velocity == PROFILES["fidelity"].weights.velocity
    assert options.padding == "last" and options.velocity == PROFILES["fidelity"].options.velocity
    with pytest.raises(ValueError, match="unknown loss profile 'fast'"):
        loss_profile("fast")
    with pytest.raises(ValueError, match="unknown loss option"):
        resolve_loss("faithful", options={"gramm": "time"})


def test_env_takes_a_profile_and_keeps_faithful_by_default() -> None:
    import gymnasium as gym

    import npst3_gym  # noqa: F401

    env = gym.make("NPST3-Point-v0", profile="fidelity")
    assert env.unwrapped.profile == "fidelity"
    assert env.unwrapped.loss_options == PROFILES["fidelity"].options
    assert env.unwrapped.weights == PROFILES["fidelity"].weights != LossWeights()
    assert gym.make("NPST3-Point-v0").unwrapped.loss_options == LossOptions()
    with pytest.raises(ValueError, match="unknown loss profile"):
        gym.make("NPST3-Point-v0", profile="nope")


def test_find_clips_needs_actions_acted_in_every_label(tmp_path: Path) -> None:
    from npst3_gym.evaluation.transfer import find_clips

    for action in ("a", "b", "c", "d"):
        for label in ("normal", "angry", "happy"):  # no sad
            (tmp_path / f"set_{action}_{label}_001.bvh").write_text("")
    with pytest.raises(ValueError, match="0 action"):
        find_clips(tmp_path)
    with pytest.raises(ValueError, match="not a folder"):
        find_clips(tmp_path / "missing")


@pytest.fixture(scope="module")
def small_data(human_motion: Path, tmp_path_factory: pytest.TempPathFactory):
    """Four actions of the Bandai-Namco dataset 1, linked into a folder of their own."""
    from npst3_gym.evaluation.transfer import LABELS, load_transfer_data

    source = human_motion / "bandai_namco_bvh" / "dataset-1" / "data"
    folder = tmp_path_factory.mktemp("transfer")
    for action in ACTIONS:
        for label in LABELS:
            name = f"dataset-1_{action}_{label}_001.bvh.gz"
            (folder / name).symlink_to(source / name)
    return folder, load_transfer_data(folder)


def test_cases_fit_the_workspace_with_one_scale_each(small_data) -> None:
    from npst3_gym.evaluation.transfer import case_windows, transfer_cases

    _, data = small_data
    assert data.actions == tuple(sorted(ACTIONS)) and len(data.windows) == 16
    cases = transfer_cases(data.actions, "forward")
    contents, styles, truths, scales = case_windows(data, cases)
    assert contents.shape == (len(cases), 50, 3) and np.all((scales > 0) & (scales <= 1))
    windows = np.stack([contents, styles, truths], axis=1)  # (C, 3, 50, 3)
    assert np.allclose(windows[:, :, 0], 0.0)
    reach = np.abs(windows).max(axis=(1, 2, 3))
    step = np.abs(np.diff(windows, axis=2)).max(axis=(1, 2, 3))
    assert np.all(reach <= RT_MM + 1e-9) and np.all(step <= ACTION_BOUND_MM + 1e-9)
    # the largest factor that fits: each case's reach or step sits on its bound
    assert np.all(np.isclose(reach, RT_MM) | np.isclose(step, ACTION_BOUND_MM))
    first = cases[0]
    assert np.allclose(contents[0] / scales[0], data.windows[(first.content_action, first.content_style)])


def test_judges_score_the_truth_and_the_content_at_the_ends(small_data) -> None:
    from npst3_gym.evaluation.transfer import Judges, case_windows, transfer_cases

    _, data = small_data
    judges = Judges(data)
    case = transfer_cases(data.actions, "forward")[0]
    content, _, truth, scales = case_windows(data, [case])
    at_truth, at_content = judges.judge(case, truth[0] / scales[0]), judges.judge(case, content[0] / scales[0])
    assert at_truth["closed"] == pytest.approx(1.0) and at_content["closed"] == pytest.approx(0.0)
    assert at_truth["closed_perceptual"] == pytest.approx(1.0) and at_content["closed_perceptual"] == pytest.approx(0.0)
    assert at_truth["predicted_perceptual"] in ("normal", "angry", "happy", "sad")
    assert at_content["content_error_mm"] < 1e-9 and at_truth["content_error_mm"] > 1.0
    assert at_truth["jitter"] == at_truth["truth_jitter"]
    assert at_truth["rhythm_truth"] == pytest.approx(1.0) and -1.0 <= at_content["rhythm_style"] <= 1.0
    assert 0.0 <= judges.clip_accuracy() <= 1.0 and 0.0 <= judges.clip_accuracy("perceptual") <= 1.0


def test_cases_and_splits() -> None:
    from npst3_gym.evaluation.transfer import HELD_OUT_ACTIONS, TUNE_ACTIONS, transfer_cases

    actions = TUNE_ACTIONS + HELD_OUT_ACTIONS
    forward = transfer_cases(actions, "forward")
    assert len(forward) == 10 * 3 * 9
    held_out = transfer_cases(actions, "forward", splits=("held-out",))
    assert len(held_out) == 5 * 3 * 4
    assert all(c.content_action in HELD_OUT_ACTIONS and c.style_action in HELD_OUT_ACTIONS for c in held_out)
    reverse = transfer_cases(actions, "reverse", splits=("tune",))
    assert {c.target for c in reverse} == {"normal"} and {c.content_style for c in reverse} == {"angry", "happy", "sad"}


def test_benchmark_runs_every_method_and_reports(small_data, tmp_path: Path) -> None:
    from npst3_gym.evaluation import transfer

    _, data = small_data
    methods = transfer.benchmark_methods(data, profiles=("faithful",), families=("synthetic",), iterations=2)
    table = transfer.run_benchmark(data, methods, splits=transfer.SPLITS)
    summary = transfer.summarise(table)
    forward = summary[(summary["direction"] == "forward") & (summary["split"] == "tune")].set_index("method")
    assert set(forward.index) == {"follow", "truth", "style", "optimize faithful", "policy synthetic"}
    assert forward.loc["truth", "closed_median"] == pytest.approx(1.0)
    for judge in ("recognised", "recognised_1nn", "recognised_perceptual"):  # every clip is a style and a truth
        assert forward.loc["style", judge] == pytest.approx(forward.loc["truth", judge])
    assert forward.loc["follow", "content_error_mm"] < 1e-9
    reverse = summary[summary["direction"] == "reverse"]
    assert "policy synthetic" not in set(reverse["method"])  # a policy transfers only its own emotion
    written = transfer.write_report(table, data, tmp_path)
    assert (tmp_path / "transfer_confusion.png").stat().st_size > 0 and len(written) > 3
    matrix = transfer.confusion_matrix(table, "truth")
    assert np.allclose(matrix.sum(axis=1), 1.0)
    by_emotion = transfer.recognition_by_emotion(table, split="tune").set_index("method")
    truth_rows = table[(table["method"] == "truth") & (table["direction"] == "forward") & (table["split"] == "tune")]
    happy = truth_rows[truth_rows["target"] == "happy"]
    assert by_emotion.loc["truth", "happy/nc"] == pytest.approx((happy["predicted"] == "happy").mean())
    assert "recognised_perceptual" in summary and "closed_perceptual_median" in summary


@pytest.mark.slow
def test_benchmark_command_writes_results_and_docs(small_data, tmp_path: Path) -> None:
    from npst3_gym.cli.main import main

    folder, _ = small_data
    docs = tmp_path / "docs"
    (docs / "figures").mkdir(parents=True)
    out = tmp_path / "out"
    argv = ["benchmark-transfer", "--data", str(folder), "--out", str(out), "--profiles", "faithful"]
    argv += ["--families", "--iterations", "2", "--splits", "tune", "held-out", "mixed", "--docs", str(docs)]
    assert main(argv) == 0
    text = (docs / "results.md").read_text()
    assert "## Ground truth" in text and "optimize faithful" in text
    assert (docs / "figures" / "transfer_confusion.png").exists()
    assert main(argv) == 2  # the results are there: --force to replace them
    assert main(["benchmark-transfer", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2


def test_a_profile_changes_what_the_optimiser_minimises_and_what_stylize_reports() -> None:
    from npst3_gym.core.content import example_content
    from npst3_gym.stylize import score, stylize

    content = example_content("line")
    faithful = stylize(content, "happy", iterations=5, profile="faithful")
    paper = stylize(content, "happy", iterations=5, profile="paper")
    assert not np.allclose(faithful, paper)
    scored = score(paper, content, "happy", profile="paper")
    assert scored["episode_loss"] <= scored["follow_loss"]  # the optimiser never ends worse than following
    assert score(paper, content, "happy", profile="faithful")["follow_loss"] != scored["follow_loss"]


def test_a_policy_card_names_its_profile_for_the_env(untrained_policy: Path, tmp_path: Path) -> None:
    import json
    import shutil

    from npst3_gym.sb3.style_policy import load_policy

    assert load_policy(untrained_policy).env_options["profile"] == "faithful"
    copy = tmp_path / untrained_policy.name  # the fixture's policy is shared by the session: edit a copy
    for suffix in (".pt", ".json"):
        shutil.copy(untrained_policy.with_suffix(suffix), copy.with_suffix(suffix))
    card = copy.with_suffix(".json")
    data = json.loads(card.read_text())
    data["profile"] = "nope"
    card.write_text(json.dumps(data))
    with pytest.raises(ValueError):
        load_policy(copy).env_options  # noqa: B018 - a changed card is refused, or the name is
