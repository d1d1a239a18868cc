import numpy as np
import pytest

from npst3_gym.core.motion import ACTION_BOUND_MM
from npst3_gym.stylize import stylize


def _line(samples, step=(4.0, -3.0, 2.0)):
    return np.cumsum(np.vstack([np.zeros(3), np.tile(step, (samples - 1, 1))]), axis=0)


def test_a_12_s_content_becomes_a_continuous_12_s_motion():
    content = _line(120) + 500.0  # far from the origin: windows are moved to the motion frame and back
    out = stylize(content, "happy", iterations=6)
    assert out.shape == (120, 3)
    np.testing.assert_allclose(out[0], content[0])
    assert np.abs(np.diff(out, axis=0)).max() <= ACTION_BOUND_MM + 1e-9  # no jump at the joins (49, 98)
    assert np.abs(out - content).max() > 1.0  # it is stylized


def test_short_content_is_padded_and_trimmed_back():
    out = stylize(_line(20), "calm", iterations=5)
    assert out.shape == (20, 3)


def test_strength_blends_between_content_and_style():
    content = _line(50)
    full = stylize(content, "angry", iterations=3)
    np.testing.assert_allclose(stylize(content, "angry", strength=0.0, iterations=3), content)
    np.testing.assert_allclose(stylize(content, "angry", strength=0.5, iterations=3), (content + full) / 2)


def test_rate_is_resampled_to_10_hz():
    content = _line(101, step=(0.4, 0.3, 0.2))  # 1 s at 100 Hz
    assert stylize(content, "sad", rate_hz=100, iterations=3).shape == (11, 3)


@pytest.mark.parametrize(
    ("content", "kwargs", "message"),
    [
        (np.zeros((1, 3)), {}, "at least 2"),
        (np.array([[0, 0, 0], [np.nan, 0, 0]]), {}, "NaN"),
        (np.zeros((10, 3)), {"style": "joyful"}, "bundled style"),
        (np.zeros((10, 3)), {"method": "paint"}, "optimize"),
        (np.zeros((10, 3)), {"robot": "r2d2"}, "robot"),
        (np.zeros((10, 3)), {"strength": 1.5}, "strength"),
    ],
)
def test_bad_input(content, kwargs, message):
    with pytest.raises(ValueError, match=message):
        stylize(content, **{"style": "happy", **kwargs})


@pytest.mark.usefixtures("one_torch_thread")
def test_policy_method_runs_the_policy_in_closed_loop_continuously(untrained_policy):
    content = _line(120)
    out = stylize(content, "happy", method="policy", policy=untrained_policy)
    assert out.shape == (120, 3)
    np.testing.assert_allclose(out[0], content[0])
    assert np.abs(np.diff(out, axis=0)).max() <= ACTION_BOUND_MM + 1e-9
    assert np.abs(out - content).max() > 0.1  # an untrained actor's small actions still move it


@pytest.mark.usefixtures("one_torch_thread")
def test_policy_method_on_a_robot_returns_the_executed_path(untrained_policy):
    content = _line(50)
    point = stylize(content, "happy", method="policy", policy=untrained_policy)
    panda = stylize(content, "happy", method="policy", policy=untrained_policy, robot="panda")
    assert panda.shape == (50, 3)
    assert 0.0 < np.abs(panda - point).max() < 60.0  # the arm lags a little behind the kinematic point


def test_policy_method_without_bundled_policy_says_what_to_do(monkeypatch):
    from npst3_gym.sb3 import style_policy

    monkeypatch.setattr(
        style_policy, "bundled_policy_path", lambda style, robot="point", kind="refined", profile=None: None
    )
    with pytest.raises(FileNotFoundError, match="no bundled policy"):
        stylize(_line(10), "happy", method="policy")


def test_score_compares_with_following_the_content():
    from npst3_gym.stylize import score

    content = _line(50)
    stylized = stylize(content, "happy", iterations=8)
    numbers = score(stylized, content, "happy")
    assert numbers["episode_loss"] < numbers["follow_loss"]
    assert score(content, content, "happy")["end_error_mm"] == 0.0


def test_content_that_leaves_the_motion_frame_is_refused_with_the_scale_that_fits():
    content = np.vstack([_line(60), _line(50, step=(10.0, 0.0, 0.0)) + _line(60)[-1]])  # 420 mm in window 1
    with pytest.raises(ValueError, match=r"420 mm within window 1 .*more than RT.*scale it by 0\.714 or less") as error:
        stylize(content, "happy", iterations=1)
    assert "--content-scale 0.714" in str(error.value)
    assert stylize(content * 0.714, "happy", iterations=1).shape == content.shape
