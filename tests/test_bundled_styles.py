import json

import numpy as np
import pytest

from npst3_gym.core.kinematics import motion_stats
from npst3_gym.core.motion import RT_MM, split_windows
from npst3_gym.core.names import STYLES
from npst3_gym.motions.style_generator import demo_accuracy, generate_style, human_targets, write_demos
from npst3_gym.motions.styles import _bundled_folder, bundled_demo, list_styles, load_style


def test_four_bundled_styles():
    assert list_styles("synthetic") == ["angry", "calm", "happy", "sad"]
    assert list_styles("paper") == ["paper-angry", "paper-calm", "paper-happy", "paper-sad"]
    assert list_styles() == sorted(list_styles("synthetic") + list_styles("paper"))


@pytest.mark.parametrize("name", STYLES)
def test_bundled_demo_is_long_documented_and_inside_the_threshold(name):
    motion, metadata = bundled_demo(name)
    assert motion.shape[0] / 10.0 >= 20.0
    assert metadata["rate_hz"] == 10.0 and metadata["unit"] == "mm"
    assert "synthetic" in metadata["provenance"] and metadata["description"]
    windows = split_windows(motion)
    assert 0 <= metadata["default_window"] < windows.shape[0]
    assert np.abs(windows).max() <= RT_MM
    window = load_style(name)
    np.testing.assert_allclose(window, windows[metadata["default_window"]])
    np.testing.assert_allclose(load_style(name, window=0), windows[0])


def test_load_style_errors_list_the_choices(tmp_path):
    with pytest.raises(ValueError, match=r"\['angry', 'calm', 'happy', 'paper-angry'"):
        load_style("joyful")
    with pytest.raises(ValueError, match="window 99"):
        load_style("sad", window=99)
    with pytest.raises(ValueError, match="NaN"):
        load_style(np.full((50, 3), np.nan))


def test_load_style_array_as_given_and_from_file(tmp_path):
    array = np.cumsum(np.full((50, 3), 2.0), axis=0)
    assert load_style(array) is not array and np.array_equal(load_style(array), array)
    path = tmp_path / "mine.csv"
    motion = np.cumsum(np.ones((120, 3)), axis=0)
    path.write_text("t,x,y,z\n" + "\n".join(f"{i / 10},{x},{y},{z}" for i, (x, y, z) in enumerate(motion)) + "\n")
    np.testing.assert_allclose(load_style(path, window=1), motion[50:100] - motion[50])


def test_bundled_files_are_what_the_generator_writes(tmp_path):
    write_demos(tmp_path)
    for name in STYLES:
        assert (tmp_path / f"{name}.csv").read_text() == (_bundled_folder() / f"{name}.csv").read_text()
        assert json.loads((tmp_path / f"{name}.json").read_text()) == json.loads(
            (_bundled_folder() / f"{name}.json").read_text()
        )


def test_generator_is_seeded():
    np.testing.assert_array_equal(generate_style("angry", seed=3), generate_style("angry", seed=3))
    assert not np.array_equal(generate_style("angry", seed=3), generate_style("angry", seed=4))
    with pytest.raises(ValueError, match="knows"):
        generate_style("bored")


def test_styles_follow_the_published_kinematics():
    stats = {name: motion_stats(bundled_demo(name)[0]) for name in STYLES}
    # anger and happiness fast, calm and sadness slow; anger the jerkiest; sadness the smallest
    assert min(stats["angry"].speed_median, stats["happy"].speed_median) > 1.5 * max(
        stats["calm"].speed_median, stats["sad"].speed_median
    )
    assert (
        stats["angry"].jerk_median / stats["angry"].speed_median
        > stats["happy"].jerk_median / stats["happy"].speed_median
    )
    assert stats["sad"].extent_mm == min(s.extent_mm for s in stats.values())


def test_a_kinematic_classifier_tells_the_demos_apart():
    assert demo_accuracy(_bundled_folder()) >= 0.95


def test_calibrated_against_the_human_demos(reference):
    targets = human_targets(reference / "styles")
    ours = {name: motion_stats(bundled_demo(name)[0]) for name in STYLES}
    for name, (speed, jerk) in targets.items():
        assert 1 / 1.5 <= ours[name].speed_median / speed <= 1.5, name
        assert 1 / 1.5 <= ours[name].jerk_median / jerk <= 1.5, name
    by_speed_human = sorted(targets, key=lambda n: targets[n][0])
    by_speed_ours = sorted(ours, key=lambda n: ours[n].speed_median)
    assert by_speed_ours == by_speed_human


def test_readme_holds_the_current_calibration_table(reference):
    from npst3_gym.motions.style_generator import calibration_table

    readme = (_bundled_folder() / "README.md").read_text()
    assert calibration_table(reference / "styles", _bundled_folder()) in readme
    assert f"{demo_accuracy(_bundled_folder()):.1%}" in readme


@pytest.mark.parametrize("name", ["paper-angry", "paper-calm", "paper-happy", "paper-sad"])
def test_the_papers_human_styles_are_bundled_with_attribution(name):
    motion, metadata = bundled_demo(name)
    assert metadata["family"] == "paper" and "GPL-3.0" in metadata["provenance"]
    assert "Fernandez-Fernandez" in metadata["provenance"] and "every 10th sample" in metadata["processing"]
    assert np.abs(load_style(name)).max() <= RT_MM and motion.shape[0] >= 5 * 50


def test_the_bundled_paper_styles_are_the_papers_windows(reference):
    from npst3_gym.motions.styles import paper_styles

    for style, window in paper_styles(reference / "styles").items():
        np.testing.assert_allclose(load_style(f"paper-{style}"), window, atol=1e-3)  # CSV keeps 3 decimals (mm)


def test_the_paper_demos_are_what_the_converter_writes(reference, tmp_path):
    from npst3_gym.motions.style_generator import write_paper_demos

    for path in write_paper_demos(reference / "styles", tmp_path):
        assert path.read_text() == (_bundled_folder() / path.name).read_text(), path.name
