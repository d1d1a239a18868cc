"""Content motions: the commanded trajectories that a style is transferred onto.

Pure numpy. Every generator returns a (50, 3) window in mm at 10 Hz that starts at the origin,
stays inside +-RT and never moves more than the action bound (+-AR per axis) in one step, so
that a generated motion can follow it exactly.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from npst3_gym.motion import ACTION_BOUND_MM, RT_MM, WINDOW_SAMPLES


def linear_content(
    rng: np.random.Generator,
    *,
    samples: int = WINDOW_SAMPLES,
    change_probability: float = 0.02,
    max_step_mm: float = ACTION_BOUND_MM / 5,
) -> NDArray[np.float64]:
    """The original's random content: a piecewise-constant velocity.

    Each axis moves with a random per-step velocity drawn uniformly in +-``max_step_mm``
    (AR/5 = 6 mm per 0.1 s); with probability ``change_probability`` per step a new velocity
    is drawn. Positions are clipped to +-RT.
    """
    velocity = rng.uniform(-max_step_mm, max_step_mm, 3)
    points = np.zeros((samples, 3))
    for index in range(1, samples):
        if rng.random() < change_probability:
            velocity = rng.uniform(-max_step_mm, max_step_mm, 3)
        points[index] = np.clip(points[index - 1] + velocity, -RT_MM, RT_MM)
    return points


def smooth_content(
    rng: np.random.Generator, *, samples: int = WINDOW_SAMPLES, knots: int = 4, reach_mm: float = 0.5 * RT_MM
) -> NDArray[np.float64]:
    """A smooth random motion: a Catmull-Rom spline through ``knots`` random points after the origin.

    The knots lie in +-``reach_mm`` (default RT/2). The motion is slowed down, by scaling it
    about the origin, wherever one step would exceed the action bound.
    """
    if knots < 1:
        raise ValueError(f"knots must be >= 1; got {knots}")
    control = np.vstack([np.zeros(3), rng.uniform(-reach_mm, reach_mm, (knots, 3))])
    padded = np.vstack([control[:1], control, control[-1:]])  # repeat the ends: the spline ends at them
    position = np.linspace(0, knots, samples)
    segment = np.minimum(position.astype(int), knots - 1)
    u = (position - segment)[:, None]
    p0, p1, p2, p3 = (padded[segment + k] for k in range(4))
    points = 0.5 * (
        (2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2 + (-p0 + 3 * p1 - 3 * p2 + p3) * u**3
    )
    points -= points[0]
    largest_step = float(np.max(np.abs(np.diff(points, axis=0))))
    if largest_step > ACTION_BOUND_MM:
        points *= ACTION_BOUND_MM / largest_step
    return np.clip(points, -RT_MM, RT_MM)


#: Names of the bundled example contents (:func:`example_content`).
EXAMPLES: tuple[str, ...] = ("line", "sine", "circle")


def example_content(name: str, *, samples: int = WINDOW_SAMPLES) -> NDArray[np.float64]:
    """A bundled example content (samples, 3) in mm at 10 Hz, starting at the origin (5 s by default).

    ``line``: a straight line to (150, 150, 100) mm; ``sine``: 200 mm along x with a 60-mm
    one-period sine in z; ``circle``: one turn of radius 100 mm in the x-y plane.
    """
    if name not in EXAMPLES:
        raise ValueError(f"unknown example content {name!r}; choose one of {list(EXAMPLES)}")
    if samples < 2:
        raise ValueError(f"samples must be >= 2; got {samples}")
    u = np.linspace(0.0, 1.0, samples)[:, None]
    if name == "line":
        return u * np.array([150.0, 150.0, 100.0])
    if name == "sine":
        return np.hstack([200.0 * u, np.zeros_like(u), 60.0 * np.sin(2 * np.pi * u)])
    angle = 2 * np.pi * u[:, 0]
    return np.stack([100.0 * (np.cos(angle) - 1.0), 100.0 * np.sin(angle), np.zeros(samples)], axis=1)


def load_content(
    source: str, *, rate_hz: float | None = None, marker: str = "RFIN", joint: str = "Hand_R"
) -> NDArray[np.float64]:
    """A content motion (N, 3) in mm at 10 Hz starting at the origin, from an example name or a file.

    Args:
        source: a bundled example (:data:`EXAMPLES`) or a motion file (CSV with x, y, z columns in mm
            and a time column ``t`` in s, Vicon ``.log``, ``.c3d``, ``.bvh``).
        rate_hz: a CSV's sampling rate (Hz) when it has no time column.
        marker: the C3D marker; joint: the BVH joint.
    """
    from pathlib import Path

    from npst3_gym.readers import read_motion

    if source in EXAMPLES:
        return example_content(source)
    if not Path(source).is_file():
        raise FileNotFoundError(f"content {source!r} is neither a bundled example {list(EXAMPLES)} nor a file")
    recording = read_motion(source, marker=marker, joint=joint, rate_hz=rate_hz)
    motion = recording.resampled(10.0)
    return motion - motion[0]
