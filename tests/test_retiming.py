"""Re-timing a content to a style's speed (research.retiming, the study the benchmark dropped)."""

import numpy as np
import pytest

from npst3_gym.core.motion import ACTION_BOUND_MM
from research.retiming import RETIMING_FACTORS, retime, retime_to_style, retiming_factor


def _wave(samples: int = 50) -> np.ndarray:
    t = np.arange(samples) / 10.0
    return np.stack([80 * np.sin(1.3 * t), 40 * (1 - np.cos(0.9 * t)), 5 * t], axis=1)


def test_retime_at_speed_one_returns_the_motion() -> None:
    motion = _wave()
    np.testing.assert_allclose(retime(motion, 1.0), motion)


def test_a_faster_motion_covers_the_path_sooner_and_then_holds_its_end() -> None:
    motion = _wave()
    fast = retime(motion, 2.0)
    np.testing.assert_allclose(fast[:25], motion[::2][:25])
    np.testing.assert_allclose(fast[25:], np.repeat(motion[-1:], 25, axis=0))


def test_a_slower_motion_covers_part_of_the_path_between_the_samples() -> None:
    motion = _wave()
    slow = retime(motion, 0.5)
    np.testing.assert_allclose(slow[::2], motion[:25])
    np.testing.assert_allclose(slow[1], (motion[0] + motion[1]) / 2)


def test_a_batch_retimes_each_motion_at_its_own_speed() -> None:
    motions = np.stack([_wave(), _wave() * 2])
    both = retime(motions, np.array([2.0, 0.5]))
    np.testing.assert_allclose(both[0], retime(motions[0], 2.0))
    np.testing.assert_allclose(both[1], retime(motions[1], 0.5))


def test_the_factor_recovers_the_speed_a_style_was_played_at() -> None:
    content = _wave()
    for speed in (RETIMING_FACTORS[4], 1.0, RETIMING_FACTORS[18]):
        assert retiming_factor(content, retime(content, speed)) == pytest.approx(speed)


def test_the_factor_ignores_where_the_style_moves_only_how_fast() -> None:
    content = _wave()
    style = retime(content, RETIMING_FACTORS[18])[::-1] + 100.0  # played backwards, elsewhere
    assert retiming_factor(content, style) == pytest.approx(RETIMING_FACTORS[18])


def test_no_factor_makes_a_step_longer_than_the_action_bound() -> None:
    content = np.cumsum(np.full((50, 3), 0.8 * ACTION_BOUND_MM), axis=0)
    style = retime(content, 2.0) * 2.0  # steps far beyond the bound
    factor = retiming_factor(content, style)
    assert np.abs(np.diff(retime(content, factor), axis=0)).max() <= ACTION_BOUND_MM + 1e-9


def test_retime_to_style_keeps_the_start_and_the_shape() -> None:
    contents = np.stack([_wave(), _wave()[::-1].copy()])
    retimed = retime_to_style(contents, _wave())
    assert retimed.shape == contents.shape
    np.testing.assert_allclose(retimed[:, 0], contents[:, 0])


@pytest.mark.parametrize("factor", [0.0, -1.0, np.nan])
def test_a_speed_that_is_not_positive_is_refused(factor: float) -> None:
    with pytest.raises(ValueError, match="playback speed > 0"):
        retime(_wave(), factor)


def test_a_motion_of_the_wrong_shape_is_refused() -> None:
    with pytest.raises(ValueError, match=r"\(T, 3\)"):
        retime(np.zeros((50, 2)), 1.0)
    with pytest.raises(ValueError, match=r"\(50, 3\)"):
        retime_to_style(np.zeros((40, 3)), _wave())
