import numpy as np
import pytest

from npst3_gym.core.content import example_content
from npst3_gym.stylize.playback import interpolate, playback, write_video


def test_a_50_point_motion_becomes_500_commands_every_20_ms_and_a_video(tmp_path):
    motion = example_content("circle")
    result = playback(motion, "panda", video=tmp_path / "circle.mp4", fps=5, width=160, height=120)
    assert result.commanded_mm.shape == result.executed_mm.shape == (500, 3)
    np.testing.assert_allclose(np.diff(result.times_s), 0.02)
    np.testing.assert_allclose(result.commanded_mm[[0, -1]], motion[[0, -1]])
    assert result.tracking_error_mm.mean() < 10.0  # the arm follows the slowed-down path closely
    assert result.video is not None and result.video.is_file() and result.video.stat().st_size > 1000


def test_teo_plays_the_line_without_video():
    result = playback(example_content("line"), "teo")
    assert result.video is None and result.tracking_error_mm.mean() < 10.0


def test_gif_when_asked(tmp_path):
    frames = [np.full((8, 8, 3), value, dtype=np.uint8) for value in (0, 128, 255)]
    written = write_video(frames, tmp_path / "a.gif", fps=10)
    assert written.read_bytes()[:3] == b"GIF"


def test_interpolation_keeps_the_path():
    motion = np.array([[0.0, 0, 0], [10.0, 0, 0], [10.0, 10.0, 0]])
    points = interpolate(motion, 5)
    np.testing.assert_allclose(points, [[0, 0, 0], [5, 0, 0], [10, 0, 0], [10, 5, 0], [10, 10, 0]])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"robot": "r2d2"}, "robot"),
        ({"points": 1}, "points"),
        ({"motion_mm": np.full((5, 3), 400.0)}, "motion frame"),
        ({"motion_mm": np.zeros((1, 3))}, "at least 2"),
        ({"video": "film.avi"}, ".mp4 or .gif"),
    ],
)
def test_bad_input(kwargs, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    arguments = {"motion_mm": example_content("line")[:5], "robot": "panda", "points": 20, **kwargs}
    with pytest.raises(ValueError, match=message):
        playback(**arguments)
