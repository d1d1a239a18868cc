"""What a body is: something that executes a commanded point and reports where the end effector went."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

from npst3_gym.envs.drawing import draw_paths


class Body(ABC):
    """Executes commanded points of the motion frame (mm, +-RT) and reports the executed ones.

    The environment owns the episode; a body only moves. Positions in and out are (3,) arrays
    in motion-frame mm.
    """

    #: Short name used in ids, logs and errors.
    name: str = "body"
    #: True for a body whose executed point can differ from the commanded one.
    tracks: bool = False

    @abstractmethod
    def reset(self, start_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Put the end effector at ``start_mm`` (as well as it can) and return where it is (mm)."""

    @abstractmethod
    def execute(self, target_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Move towards ``target_mm`` for one 0.1-s step and return the executed position (mm)."""

    def render(
        self, width: int, height: int, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]
    ) -> NDArray[np.uint8]:
        """An RGB frame (height, width, 3) of the body with the content path (and the motion so far)."""
        return draw_paths(width, height, content_mm, generated_mm)

    def close(self) -> None:  # noqa: B027 - most bodies hold nothing to release
        """Release simulator resources; safe to call twice."""
