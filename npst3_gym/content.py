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
