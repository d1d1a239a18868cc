import numpy as np
import pytest

from npst3_gym.core import motion
from npst3_gym.core.motion import fit_in_threshold, pad, resample, split_windows, validate_motion, zero_start


def test_constants_are_the_papers():
    assert motion.RT_MM == 300.0
    assert motion.RATE_HZ == 10.0
    assert motion.WINDOW_SAMPLES == 50
    assert motion.EPISODE_STEPS == 49
    assert motion.ACTION_BOUND_MM == 30.0


def test_decimate_keeps_every_kth_sample_like_the_original():
    data = np.random.default_rng(0).normal(size=(1200, 3)) * 100
    np.testing.assert_array_equal(resample(data, rate_hz=120, method="decimate"), data[::12])


def test_decimate_refuses_non_integer_ratio():
    with pytest.raises(ValueError, match="integer multiple"):
        resample(np.zeros((100, 3)), rate_hz=25, method="decimate")


def test_lowpass_removes_content_above_the_new_nyquist():
    t = np.arange(0, 20, 1 / 120)
    slow = 50 * np.sin(2 * np.pi * 0.5 * t)
    fast = 20 * np.cos(2 * np.pi * 30 * t)  # 30 Hz aliases onto a 20-mm offset at 10 Hz
    data = np.stack([slow + fast, slow, np.zeros_like(t)], axis=1)
    out = resample(data, rate_hz=120)
    plain = resample(data, rate_hz=120, method="decimate")
    expected = 50 * np.sin(2 * np.pi * 0.5 * np.arange(out.shape[0]) / 10)
    interior = slice(10, -10)
    assert np.max(np.abs(out[interior, 0] - expected[interior])) < 2.0
    assert np.max(np.abs(plain[interior, 0] - expected[interior])) > 15.0  # aliased without the filter


def test_resample_any_rate_and_timestamps_agree():
    t = np.arange(0, 10, 1 / 33.0)
    data = np.stack([100 * np.sin(t), 50 * np.cos(t), 10 * t], axis=1)
    by_rate = resample(data, rate_hz=33.0)
    by_times = resample(data, timestamps_s=t)
    assert by_rate.shape == (100, 3)
    np.testing.assert_allclose(by_rate, by_times, atol=1e-6)
    np.testing.assert_allclose(by_rate[:, 2], 10 * np.arange(100) / 10, atol=0.5)


def test_resample_upsamples_by_interpolation():
    data = np.stack([np.arange(6) * 10.0] * 3, axis=1)  # 5 Hz
    np.testing.assert_allclose(resample(data, rate_hz=5)[:, 0], np.arange(11) * 5.0)


@pytest.mark.parametrize(
    ("array", "message"),
    [
        (np.zeros((10, 2)), "shape"),
        (np.zeros(30), "shape"),
        (np.array([[0, 0, 0], [np.nan, 1, 1], [2, 2, 2]]), "NaN"),
        (np.array([[0, 0, 0], [np.inf, 1, 1]]), "NaN or infinite"),
        (np.array([[0, 0, 0], [0.2, 0.1, 0.3]]), "looks like metres"),
        (np.array([[0, 0, 0], [5e6, 0, 0]]), "millimetres"),
        ([["a", "b", "c"]], "numeric"),
    ],
)
def test_validation_errors_say_what_to_fix(array, message):
    with pytest.raises(ValueError, match=message):
        validate_motion(array)


def test_validation_needs_enough_samples():
    with pytest.raises(ValueError, match="at least 2"):
        validate_motion(np.zeros((1, 3)), min_samples=2)


def test_resample_rejects_non_increasing_timestamps():
    with pytest.raises(ValueError, match="strictly increasing"):
        resample(np.zeros((3, 3)), timestamps_s=[0.0, 0.2, 0.1])


def test_resample_needs_exactly_one_timing():
    with pytest.raises(ValueError, match="exactly one"):
        resample(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="positive"):
        resample(np.zeros((3, 3)), rate_hz=-1)


def test_split_windows_consecutive_each_from_zero():
    data = np.cumsum(np.ones((130, 3)), axis=0)
    windows = split_windows(data)
    assert windows.shape == (2, 50, 3)
    np.testing.assert_array_equal(windows[:, 0], 0.0)
    np.testing.assert_array_equal(windows[1, -1], data[99] - data[50])


def test_split_windows_stride_and_partial():
    data = np.cumsum(np.ones((120, 3)), axis=0)
    assert split_windows(data, stride=10).shape == (8, 50, 3)
    kept = split_windows(data, keep_partial=True, padding="last")
    assert kept.shape == (3, 50, 3)
    np.testing.assert_array_equal(kept[2, 20:], kept[2, 19:20].repeat(30, axis=0))
    assert split_windows(data[:30]).shape == (0, 50, 3)


def test_pad_zeros_by_default_or_last_value():
    part = np.ones((20, 3))
    zeros = pad(part)
    assert zeros.shape == (50, 3) and np.all(zeros[20:] == 0) and np.all(zeros[:20] == 1)
    np.testing.assert_array_equal(pad(part, mode="last"), np.ones((50, 3)))
    with pytest.raises(ValueError, match="padding mode"):
        pad(part, mode="mean")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="more than"):
        pad(np.ones((60, 3)))


def test_zero_start():
    np.testing.assert_array_equal(zero_start([[5, 5, 5], [6, 7, 8]]), [[0, 0, 0], [1, 2, 3]])


def test_fit_in_threshold_joint_and_per_window():
    windows = np.zeros((2, 50, 3))
    windows[0, 1, 0] = 600.0
    windows[1, 1, 1] = 150.0
    joint, factor = fit_in_threshold(windows)
    assert float(factor) == 2.0 and joint[1, 1, 1] == 75.0
    each, factors = fit_in_threshold(windows, joint=False)
    np.testing.assert_array_equal(factors, [2.0, 1.0])
    assert each[0, 1, 0] == 300.0 and each[1, 1, 1] == 150.0
