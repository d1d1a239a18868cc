"""Kinematic statistics of motions and a small style classifier built on them.

Pure numpy. Derivatives are finite differences at the motion's rate (10 Hz by default), so
speed is in mm/s, acceleration in mm/s^2 and jerk in mm/s^3. The classifier never sees an
encoder or a loss: it is a nearest-centroid rule on standardised log features, so that it can
judge, independently of the reward, which style a motion looks like.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.motion import RATE_HZ

#: Names of the columns of :func:`window_features`.
FEATURE_NAMES: tuple[str, ...] = (
    "log_speed_median",
    "log_speed_p90",
    "log_acceleration_median",
    "log_jerk_median",
    "log_curvature_median",
    "log_extent",
    "log_vertical_share",
)
_EPS = 1e-6
#: Perceptual floors of the features of :data:`FEATURE_NAMES`, in their units (mm/s, mm/s, mm/s^2, mm/s^3, 1/mm, mm,
#: share): a value below its floor counts as the floor, so that a hand that has stopped (0.001 mm/s, or exactly 0 in
#: a padded recording) reads the same, and the features' logarithms measure what a viewer can see.
PERCEPTUAL_FLOORS: tuple[float, ...] = (1.0, 1.0, 10.0, 100.0, 1e-4, 1.0, 0.01)


@dataclass(frozen=True)
class MotionStats:
    """Kinematic summary of a motion (mm, s)."""

    speed_median: float
    speed_p90: float
    acceleration_median: float
    jerk_median: float
    extent_mm: float
    duration_s: float


def derivatives(motion_mm: ArrayLike, rate_hz: float = RATE_HZ) -> tuple[NDArray[np.float64], ...]:
    """Velocity (mm/s), acceleration (mm/s^2) and jerk (mm/s^3) by finite differences, each (..., N-k, 3)."""
    motion = np.asarray(motion_mm, dtype=np.float64)
    velocity = np.diff(motion, axis=-2) * rate_hz
    acceleration = np.diff(velocity, axis=-2) * rate_hz
    jerk = np.diff(acceleration, axis=-2) * rate_hz
    return velocity, acceleration, jerk


def motion_stats(motion_mm: ArrayLike, rate_hz: float = RATE_HZ) -> MotionStats:
    """Median speed, 90th-percentile speed, median |acceleration|, median |jerk| and extent of one motion.

    The extent is the median over consecutive 5-s windows of the largest per-axis range (mm),
    or the whole motion's when it is shorter than a window.
    """
    motion = np.asarray(motion_mm, dtype=np.float64)
    if motion.ndim != 2 or motion.shape[0] < 4 or motion.shape[1] != 3:
        raise ValueError(f"motion_mm must have shape (N >= 4, 3); got {motion.shape}")
    velocity, acceleration, jerk = derivatives(motion, rate_hz)
    speed = np.linalg.norm(velocity, axis=-1)
    window = round(5 * rate_hz)
    starts = range(0, max(motion.shape[0] - window + 1, 1), window)
    extent = float(np.median([np.ptp(motion[s : s + window], axis=0).max() for s in starts]))
    return MotionStats(
        speed_median=float(np.median(speed)),
        speed_p90=float(np.percentile(speed, 90)),
        acceleration_median=float(np.median(np.linalg.norm(acceleration, axis=-1))),
        jerk_median=float(np.median(np.linalg.norm(jerk, axis=-1))),
        extent_mm=extent,
        duration_s=(motion.shape[0] - 1) / rate_hz,
    )


def window_features(
    windows_mm: ArrayLike, rate_hz: float = RATE_HZ, floors: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Kinematic features of windows (K, T, 3) in mm → (K, 7), columns :data:`FEATURE_NAMES`.

    Speed, acceleration and jerk medians, the 90th-percentile speed, the median curvature
    |v x a| / |v|^3 (1/mm), the largest per-axis range (mm) and the vertical share of the path
    length, each as a logarithm of the value plus its floor: 1e-6 each by default, or ``floors`` (7,)
    (e.g. :data:`PERCEPTUAL_FLOORS`).
    """
    windows = np.asarray(windows_mm, dtype=np.float64)
    if windows.ndim == 2:
        windows = windows[None]
    if windows.ndim != 3 or windows.shape[-1] != 3 or windows.shape[1] < 4:
        raise ValueError(f"windows_mm must have shape (K, T >= 4, 3); got {np.shape(windows_mm)}")
    velocity, acceleration, jerk = derivatives(windows, rate_hz)
    speed = np.linalg.norm(velocity, axis=-1)
    v_mid, a_mid = velocity[:, 1:], acceleration
    curvature = np.linalg.norm(np.cross(v_mid, a_mid), axis=-1) / np.maximum(np.linalg.norm(v_mid, axis=-1) ** 3, _EPS)
    steps = np.abs(np.diff(windows, axis=1))
    vertical_share = steps[..., 2].sum(axis=1) / np.maximum(np.linalg.norm(steps, axis=-1).sum(axis=1), _EPS)
    columns = [
        np.median(speed, axis=1),
        np.percentile(speed, 90, axis=1),
        np.median(np.linalg.norm(acceleration, axis=-1), axis=1),
        np.median(np.linalg.norm(jerk, axis=-1), axis=1),
        np.median(curvature, axis=1),
        np.ptp(windows, axis=1).max(axis=-1),
        vertical_share,
    ]
    floor = np.full(len(FEATURE_NAMES), _EPS) if floors is None else np.asarray(floors, dtype=np.float64)
    if floor.shape != (len(FEATURE_NAMES),) or not np.all(floor > 0):
        raise ValueError(f"floors must be {len(FEATURE_NAMES)} positive numbers; got {floors!r}")
    return np.log(np.stack(columns, axis=1) + floor)


class StyleClassifier:
    """Nearest-centroid classifier on kinematic features of 5-s windows.

    Features are scaled by their pooled within-style standard deviation, so that a feature
    that is steady within each style and differs between styles counts most.

    Args:
        floors: the features' floors (:func:`window_features`); None: 1e-6 each.
    """

    def __init__(self, floors: ArrayLike | None = None) -> None:
        self.floors = None if floors is None else np.asarray(floors, dtype=np.float64)
        self.labels: list[str] = []
        self._mean = np.zeros(len(FEATURE_NAMES))
        self._scale = np.ones(len(FEATURE_NAMES))
        self._centroids = np.zeros((0, len(FEATURE_NAMES)))

    def fit(self, windows_mm: ArrayLike, labels: ArrayLike) -> StyleClassifier:
        """Learn one centroid per label from windows (K, T, 3) in mm and their labels (K,)."""
        features = window_features(windows_mm, floors=self.floors)
        names = np.asarray(labels)
        if names.shape != (features.shape[0],):
            raise ValueError(f"labels must have one entry per window ({features.shape[0]}); got shape {names.shape}")
        self.labels = sorted(set(names.tolist()))
        if len(self.labels) < 2:
            raise ValueError("a classifier needs windows of at least two styles")
        self._mean = features.mean(axis=0)
        residuals = np.concatenate(
            [features[names == label] - features[names == label].mean(axis=0) for label in self.labels]
        )
        self._scale = np.sqrt(np.mean(residuals**2, axis=0)) + 1e-6
        scaled = (features - self._mean) / self._scale
        self._centroids = np.stack([scaled[names == label].mean(axis=0) for label in self.labels])
        return self

    def transform(self, windows_mm: ArrayLike) -> NDArray[np.float64]:
        """The standardised features (K, 7) of windows (K, T, 3) in mm: the space the centroids live in."""
        if not self.labels:
            raise ValueError("fit the classifier before using it")
        return (window_features(windows_mm, floors=self.floors) - self._mean) / self._scale

    def predict(self, windows_mm: ArrayLike) -> NDArray[np.str_]:
        """The label of the nearest centroid for each window."""
        scaled = self.transform(windows_mm)
        distance = np.linalg.norm(scaled[:, None, :] - self._centroids[None], axis=-1)
        return np.asarray(self.labels)[np.argmin(distance, axis=1)]


def cross_validated_accuracy(windows_mm: ArrayLike, labels: ArrayLike, folds: int = 5, seed: int = 0) -> float:
    """Accuracy of :class:`StyleClassifier` in stratified k-fold cross-validation.

    Folds take consecutive blocks of each style's windows (not a shuffle), so overlapping or
    neighbouring windows of a recording rarely sit on both sides of a split.
    """
    windows = np.asarray(windows_mm, dtype=np.float64)
    names = np.asarray(labels)
    fold_of = np.empty(names.shape[0], dtype=int)
    for label in set(names.tolist()):
        index = np.flatnonzero(names == label)
        if index.size < folds:
            raise ValueError(f"style {label!r} has {index.size} windows, fewer than the {folds} folds")
        offset = int(np.random.default_rng(seed).integers(folds))
        fold_of[index] = (np.arange(index.size) * folds // index.size + offset) % folds
    correct = 0
    for fold in range(folds):
        test = fold_of == fold
        model = StyleClassifier().fit(windows[~test], names[~test])
        correct += int(np.sum(model.predict(windows[test]) == names[test]))
    return correct / names.shape[0]
