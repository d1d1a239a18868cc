import numpy as np
import pytest

from conftest import reference_style
from npst3_gym.motions.styles import PAPER_STYLES, demo_motion, load_demo, paper_styles


def test_paper_styles_equal_the_originals(reference):
    styles = paper_styles(reference / "styles")
    assert list(styles) == ["happy", "calm", "sad", "angry"]
    for name, window in styles.items():
        np.testing.assert_allclose(window, reference_style(reference, name), rtol=0, atol=1e-9)
    assert max(np.abs(w).max() for w in styles.values()) == pytest.approx(300.0)


def test_paper_style_windows_are_the_papers():
    assert {name: window for name, (_, window) in PAPER_STYLES.items()} == {"happy": 4, "calm": 0, "sad": 5, "angry": 2}


def test_load_demo_from_c3d(human_motion):
    windows = load_demo(human_motion / "cmu_mocap_c3d" / "85_12.c3d", marker="RFIN")
    assert windows.shape == (7, 50, 3)  # 37.5 s at 10 Hz
    np.testing.assert_array_equal(windows[:, 0], 0.0)


def test_load_demo_from_array_with_rate():
    t = np.arange(0, 12, 0.01)
    motion = np.stack([100 * np.sin(t), 100 * np.cos(t), 20 * t], axis=1)
    windows = load_demo(motion, rate_hz=100)
    assert windows.shape == (2, 50, 3)
    assert load_demo(motion[::10]).shape == (2, 50, 3)  # an array without a rate is at 10 Hz


def test_load_demo_stride():
    motion = np.cumsum(np.ones((100, 3)), axis=0)
    assert load_demo(motion, stride=10).shape == (6, 50, 3)


def test_a_demo_shorter_than_5_s_is_held_at_its_last_sample_with_a_warning():
    short = np.cumsum(np.ones((30, 3)), axis=0)
    with pytest.warns(UserWarning, match="lasts 3.0 s.*holding its last sample"):
        windows = load_demo(short)
    assert windows.shape == (1, 50, 3)
    np.testing.assert_allclose(windows[0, :30], short - short[0])
    np.testing.assert_allclose(windows[0, 30:], np.repeat(windows[0, 29:30], 20, axis=0))


def test_demo_motion_from_csv(tmp_path):
    path = tmp_path / "demo.csv"
    rows = "\n".join(f"{i / 10},{i},{2 * i},0" for i in range(60))
    path.write_text("time,x,y,z\n" + rows + "\n")
    np.testing.assert_allclose(demo_motion(path)[:, 1], 2 * np.arange(60))


def test_paper_styles_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="style folder"):
        paper_styles(tmp_path / "none")
