import numpy as np
import pytest

from npst3_gym.motion import ACTION_BOUND_MM
from npst3_gym.stylize import stylize


def _line(samples, step=(4.0, -3.0, 2.0)):
    return np.cumsum(np.vstack([np.zeros(3), np.tile(step, (samples - 1, 1))]), axis=0)


def test_a_12_s_content_becomes_a_continuous_12_s_motion():
    content = _line(120) + 500.0  # far from the origin: windows are moved to the motion frame and back
    out = stylize(content, "happy", iterations=15)
    assert out.shape == (120, 3)
    np.testing.assert_allclose(out[0], content[0])
    assert np.abs(np.diff(out, axis=0)).max() <= ACTION_BOUND_MM + 1e-9  # no jump at the joins (49, 98)
    assert np.abs(out - content).max() > 1.0  # it is stylized


def test_short_content_is_padded_and_trimmed_back():
    out = stylize(_line(20), "calm", iterations=5)
    assert out.shape == (20, 3)


def test_strength_blends_between_content_and_style():
    content = _line(50)
    full = stylize(content, "angry", iterations=10)
    np.testing.assert_allclose(stylize(content, "angry", strength=0.0, iterations=10), content)
    np.testing.assert_allclose(stylize(content, "angry", strength=0.5, iterations=10), (content + full) / 2)


def test_rate_is_resampled_to_10_hz():
    content = _line(101, step=(0.4, 0.3, 0.2))  # 1 s at 100 Hz
    assert stylize(content, "sad", rate_hz=100, iterations=3).shape == (11, 3)


@pytest.mark.parametrize(
    ("content", "kwargs", "message"),
    [
        (np.zeros((1, 3)), {}, "at least 2"),
        (np.array([[0, 0, 0], [np.nan, 0, 0]]), {}, "NaN"),
        (np.zeros((10, 3)), {"style": "joyful"}, "bundled style"),
        (np.zeros((10, 3)), {"method": "policy"}, "optimize"),
        (np.zeros((10, 3)), {"strength": 1.5}, "strength"),
    ],
)
def test_bad_input(content, kwargs, message):
    with pytest.raises(ValueError, match=message):
        stylize(content, **{"style": "happy", **kwargs})
