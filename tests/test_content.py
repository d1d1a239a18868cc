import numpy as np

from npst3_gym.core.content import linear_content, smooth_content
from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM


def _check(window):
    assert window.shape == (50, 3)
    assert np.all(window[0] == 0)
    assert np.abs(window).max() <= RT_MM
    assert np.abs(np.diff(window, axis=0)).max() <= ACTION_BOUND_MM + 1e-9


def test_linear_content_is_the_originals_piecewise_constant_velocity():
    window = linear_content(np.random.default_rng(0))
    _check(window)
    steps = np.diff(window, axis=0)
    assert np.abs(steps).max() <= ACTION_BOUND_MM / 5 + 1e-9
    changes = np.any(np.abs(np.diff(steps, axis=0)) > 1e-9, axis=1).sum()
    assert changes <= 5  # velocity changes with probability 0.02 per step


def test_smooth_content_is_seeded_and_bounded():
    a = smooth_content(np.random.default_rng(1))
    _check(a)
    np.testing.assert_array_equal(a, smooth_content(np.random.default_rng(1)))
    assert np.ptp(a, axis=0).max() > 20
