import numpy as np
import pandas as pd
import pytest

from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM
from npst3_gym.evaluation import demo_classifier, deviation, evaluate_style, gain_table, held_out_contents

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_held_out_contents_are_fixed_and_valid():
    first, second = held_out_contents(), held_out_contents()
    assert len(first) == 43 and list(first)[:3] == ["line", "sine", "circle"]
    for name, content in first.items():
        np.testing.assert_array_equal(content, second[name])
        assert content.shape == (50, 3) and np.abs(content).max() <= RT_MM
        assert np.abs(np.diff(content, axis=0)).max() <= ACTION_BOUND_MM + 1e-9


def test_gain_is_the_policys_share_of_the_optimisers_improvement():
    table = pd.DataFrame(
        {"robot": "point", "style": "happy", "method": ["follow", "policy", "optimize"], "return": [-3.0, -2.0, -1.0]}
    )
    assert gain_table(table)["gain"].iloc[0] == pytest.approx(0.5)


def test_deviation_of_a_straight_motion_is_zero():
    line = np.linspace(0, 1, 50)[:, None] * np.array([10.0, 20.0, 30.0])
    np.testing.assert_allclose(deviation(line), 0.0, atol=1e-12)
    np.testing.assert_allclose(deviation(line + 1.0, line), 1.0)


def test_demo_classifier_recognises_held_out_demo_windows():
    classifier, accuracy = demo_classifier()
    assert accuracy > 0.9
    assert sorted(classifier.labels) == ["angry", "calm", "happy", "sad"]


def test_evaluate_style_scores_all_methods(untrained_policy):
    contents = {name: value for name, value in list(held_out_contents(random=1).items())[:2]}
    episodes = evaluate_style("happy", str(untrained_policy), contents, iterations=10)
    assert sorted({e.method for e in episodes}) == ["follow", "optimize", "policy"] and len(episodes) == 6
    by = {(e.method, e.content): e for e in episodes}
    assert by[("follow", "line")].end_error_mm == 0.0 and by[("follow", "line")].weighted_terms[0] == 0.0
    assert by[("optimize", "line")].episode_return > by[("follow", "line")].episode_return


def test_loss_tradeoff_scores_each_training_loss_on_the_faithful_reward():
    from npst3_gym.core.content import VALIDATION_SEED, training_contents
    from research.studies import loss_tradeoff

    table = loss_tradeoff(training_contents(3, VALIDATION_SEED), ["calm"], [(0.0, 0.0), (0.0, 30.0)], iterations=15)
    faithful, smooth = table.set_index("jerk_weight").loc[0.0], table.set_index("jerk_weight").loc[30.0]
    # a heavy jerk penalty smooths the motion and costs faithful return
    assert smooth["deviation_jerk"] < 0.5 * faithful["deviation_jerk"] and smooth["gain"] < 1.0


def test_run_evaluation_writes_each_episode_as_it_finishes(untrained_policy, tmp_path):
    from npst3_gym.evaluation import run_evaluation

    contents = dict(list(held_out_contents(random=1).items())[:2])
    partial = tmp_path / "partial.csv"
    result = run_evaluation({"happy": str(untrained_policy)}, contents=contents, iterations=5, partial=partial)
    written = pd.read_csv(partial)
    assert len(written) == len(result.episodes) == 6
    assert list(written["method"]) == [e.method for e in result.episodes]


def test_a_regenerated_report_keeps_the_sections_other_scripts_wrote(tmp_path):
    from npst3_gym.evaluation.reports import sections_starting_with

    report = tmp_path / "results.md"
    assert sections_starting_with(report, "## Stock TD3") == ""
    report.write_text(
        "# R\n\nintro\n\n## A\n\na\n\n## Stock TD3: levers\n\nt\n\n## Stock TD3, by hand\n\nh\n\n## B\n\nb\n"
    )
    kept = sections_starting_with(report, "## Stock TD3")
    assert kept == "## Stock TD3: levers\n\nt\n\n## Stock TD3, by hand\n\nh\n"
