"""The naive stylization the demo compares with: the content plus the style window's own shape."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM, WINDOW_SAMPLES


def style_overlay(content_mm: NDArray[np.float64], style_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Content plus the style's deviation from its start-to-end line, each step clipped to +-AR, (50, 3) mm."""
    ramp = np.linspace(0.0, 1.0, WINDOW_SAMPLES)[:, None]
    deviation = style_mm - ramp * style_mm[-1]
    wanted = content_mm + deviation
    out = np.empty_like(wanted)
    out[0] = content_mm[0]
    for index in range(1, WINDOW_SAMPLES):
        step = np.clip(wanted[index] - out[index - 1], -ACTION_BOUND_MM, ACTION_BOUND_MM)
        out[index] = np.clip(out[index - 1] + step, -RT_MM, RT_MM)
    return out
