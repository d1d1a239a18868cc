"""The robot-free body: the next generated point is the commanded one clipped to +-RT (the original's env)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.motion import RT_MM
from npst3_gym.envs.bodies.base import Body


class PointBody(Body):
    """A point that goes exactly where it is told, inside the +-RT cube."""

    name = "point"
    tracks = False

    def reset(self, start_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.clip(np.asarray(start_mm, dtype=np.float64), -RT_MM, RT_MM)

    def execute(self, target_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.minimum(np.maximum(np.asarray(target_mm, dtype=np.float64), -RT_MM), RT_MM)  # np.clip, cheaper
