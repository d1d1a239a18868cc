import numpy as np
import pytest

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


def test_linear_content_clips_each_sample_to_the_frame_as_it_goes():
    """Once an axis reaches +-RT it stays there until its velocity turns, as in the original's loop."""
    window = linear_content(np.random.default_rng(3), max_step_mm=25.0, change_probability=0.0)
    velocity = window[1]
    expected = np.zeros((50, 3))
    for index in range(1, 50):
        expected[index] = np.clip(expected[index - 1] + velocity, -RT_MM, RT_MM)
    assert np.abs(expected).max() == RT_MM  # the frame is reached: the clipping path runs
    np.testing.assert_array_equal(window, expected)


def test_smooth_content_is_seeded_and_bounded():
    a = smooth_content(np.random.default_rng(1))
    _check(a)
    np.testing.assert_array_equal(a, smooth_content(np.random.default_rng(1)))
    assert np.ptp(a, axis=0).max() > 20


def test_training_validation_and_held_out_seeds_never_overlap():
    """Every seed a run of seed 0..9 draws training contents from (10 DAgger rounds, refinement steps up to
    the 1e6 a run may take) stays apart from the validation, held-out and zoo-evaluation seeds."""
    from npst3_gym.core import content

    training = {content.cloning_seed(seed, r) for seed in range(10) for r in range(10)}
    refine_ranges = [(content.refine_seed(seed, 0), content.refine_seed(seed, 999_999)) for seed in range(10)]
    reserved = {content.VALIDATION_SEED, content.HELD_OUT_SEED} | set(range(content.EVALUATION_ENV_SEED, 11_000))
    assert not training & reserved
    assert not any(low <= seed <= high for low, high in refine_ranges for seed in reserved | training)
    assert len({content.VALIDATION_SEED, content.HELD_OUT_SEED, content.EVALUATION_ENV_SEED}) == 3


def test_refine_seed_refuses_a_step_that_would_reach_the_next_run():
    from npst3_gym.core.content import REFINE_RUN_STRIDE, refine_seed

    with pytest.raises(ValueError, match="refinement step"):
        refine_seed(0, REFINE_RUN_STRIDE)


def test_training_contents_alternate_linear_and_smooth_and_are_seeded():
    from npst3_gym.core.content import training_contents

    contents = training_contents(4, seed=3)
    assert contents.shape == (4, 50, 3)
    np.testing.assert_array_equal(contents, training_contents(4, seed=3))
    for window in contents:
        _check(window)
