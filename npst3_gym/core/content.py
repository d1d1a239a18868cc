"""Content motions: the commanded trajectories that a style is transferred onto.

Pure numpy. Every generator returns a (50, 3) window in mm at 10 Hz that starts at the origin,
stays inside +-RT and never moves more than the action bound (+-AR per axis) in one step, so
that a generated motion can follow it exactly.

The seeds of every content set the project draws (training, validation, held-out evaluation) are
here too, so that they stay apart (tests/test_content.py checks it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM, WINDOW_SAMPLES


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
    drawn = [np.zeros(3), rng.uniform(-max_step_mm, max_step_mm, 3)]
    which = [1] * samples  # the drawn velocity each sample moves with
    which[0] = 0  # the first sample is the origin
    for index in range(1, samples):  # the draws in the original's order, so that a seed gives its content
        if rng.random() < change_probability:
            drawn.append(rng.uniform(-max_step_mm, max_step_mm, 3))
        which[index] = len(drawn) - 1
    velocities = np.asarray(drawn)[which]
    points = np.cumsum(velocities, axis=0)  # adds in sample order, as the original's loop does
    if np.max(np.abs(points)) > RT_MM:  # clipping changes the later samples: the original's loop
        points[0] = 0.0
        for index in range(1, samples):
            points[index] = np.clip(points[index - 1] + velocities[index], -RT_MM, RT_MM)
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


# ----------------------------------------------------------------------------- content sets and their seeds
#: Seed of the held-out contents every reported number is measured on (never used in training).
HELD_OUT_SEED: int = 20_261_213
#: Seed of the validation contents that pick the best policy while training (and the loss studies).
VALIDATION_SEED: int = 777
#: Seeds ``EVALUATION_ENV_SEED + k`` reset the env of episode k when trained zoo runs are evaluated.
EVALUATION_ENV_SEED: int = 10_000
#: A cloning run with seed s labels round r's contents from seed ``s + CLONING_ROUND_STRIDE * r``.
CLONING_ROUND_STRIDE: int = 1000
#: Refinement step k of a run with seed s draws its contents from ``REFINE_SEED_BASE + REFINE_RUN_STRIDE * s + k``.
REFINE_SEED_BASE: int = 10_000_000
REFINE_RUN_STRIDE: int = 1_000_000


def training_contents(count: int, seed: int) -> NDArray[np.float64]:
    """``count`` contents (count, 50, 3) mm: alternately the original's random linear motion and a smooth
    random motion, from ``seed`` (one of the seeds above, or :func:`cloning_seed` / :func:`refine_seed`)."""
    rng = np.random.default_rng(seed)
    return np.stack([linear_content(rng) if k % 2 == 0 else smooth_content(rng) for k in range(count)])


def cloning_seed(seed: int, round_index: int) -> int:
    """The content seed of DAgger round ``round_index`` (0 = the first labelling) of a cloning run."""
    return seed + CLONING_ROUND_STRIDE * round_index


def refine_seed(seed: int, step: int) -> int:
    """The content seed of refinement step ``step`` of a run with seed ``seed``: the same on every resume."""
    if not 0 <= step < REFINE_RUN_STRIDE:
        raise ValueError(f"refinement step must be in [0, {REFINE_RUN_STRIDE}); got {step}")
    return REFINE_SEED_BASE + REFINE_RUN_STRIDE * seed + step
