import numpy as np
import pytest

from npst3_gym.core.kinematics import (
    FEATURE_NAMES,
    StyleClassifier,
    cross_validated_accuracy,
    motion_stats,
    window_features,
)


def test_stats_of_a_circle():
    t = np.arange(0, 20, 0.1)
    radius, omega = 100.0, 2 * np.pi * 0.5
    circle = np.stack([radius * np.cos(omega * t), radius * np.sin(omega * t), np.zeros_like(t)], axis=1)
    stats = motion_stats(circle)
    assert stats.speed_median == pytest.approx(radius * omega, rel=0.02)
    assert stats.acceleration_median == pytest.approx(radius * omega**2, rel=0.05)
    assert stats.jerk_median == pytest.approx(radius * omega**3, rel=0.1)
    assert stats.extent_mm == pytest.approx(200, rel=0.01)


def test_classifier_separates_fast_from_slow():
    rng = np.random.default_rng(0)
    t = np.arange(50) / 10
    slow = [np.stack([50 * np.sin(0.3 * t + p), 40 * np.cos(0.2 * t), 0 * t], 1) for p in rng.uniform(0, 6, 10)]
    fast = [
        np.stack([80 * np.sin(3 * t + p), 60 * np.cos(2 * t), 10 * np.sin(5 * t)], 1) for p in rng.uniform(0, 6, 10)
    ]
    windows = np.stack(slow + fast)
    labels = np.array(["slow"] * 10 + ["fast"] * 10)
    assert window_features(windows).shape == (20, len(FEATURE_NAMES))
    model = StyleClassifier().fit(windows, labels)
    assert list(model.predict(windows[[0, 15]])) == ["slow", "fast"]
    assert cross_validated_accuracy(windows, labels, folds=5) == 1.0


def test_classifier_misuse():
    with pytest.raises(ValueError, match="fit"):
        StyleClassifier().predict(np.zeros((1, 50, 3)))
    with pytest.raises(ValueError, match="two styles"):
        StyleClassifier().fit(np.zeros((2, 50, 3)), ["a", "a"])


def test_perceptual_floors_read_a_stopped_hand_alike():
    from npst3_gym.core.kinematics import PERCEPTUAL_FLOORS

    t = np.arange(50) / 10
    moving = np.stack([100 * np.sin(t), 0 * t, 0 * t], 1)
    still, creeping = moving.copy(), moving.copy()
    still[25:] = still[24]  # stopped exactly, as a clip padded with its last sample
    creeping[25:] = still[24] + 0.001 * np.arange(25)[:, None]  # 0.01 mm/s
    raw = window_features(np.stack([still, creeping]))
    floored = window_features(np.stack([still, creeping]), floors=PERCEPTUAL_FLOORS)
    assert abs(raw[0, 0] - raw[1, 0]) > 5.0  # the median speed, log: 1e-6 against 0.01 mm/s
    assert abs(floored[0, 0] - floored[1, 0]) < 0.05
    with pytest.raises(ValueError, match="floors must be 7 positive"):
        window_features(moving, floors=[1.0, 2.0])
