"""The observation and action spaces of the NPST3 envs: one definition for the envs and for every
policy that must be rebuilt without an env (actor files, cloning, refinement)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from npst3_gym.core.motion import WINDOW_SAMPLES


def observation_space(time_feature: bool) -> spaces.Dict:
    """``content`` and ``generated`` (50, 3) in units of RT, and with the time feature ``step`` (1,) in [0, 1]."""
    box = spaces.Box(-1.0, 1.0, (WINDOW_SAMPLES, 3), np.float32)
    keys: dict[str, spaces.Space[Any]] = {"content": box, "generated": box}
    if time_feature:
        keys["step"] = spaces.Box(0.0, 1.0, (1,), np.float32)
    return spaces.Dict(keys)


def action_space() -> spaces.Box:
    """One end-effector step per axis in [-1, 1], in units of the action bound AR (30 mm)."""
    return spaces.Box(-1.0, 1.0, (3,), np.float32)


#: Length of the motion part of a flat observation: content (50 x 3) then generated (50 x 3).
FLAT_MOTION_SIZE: int = 2 * WINDOW_SAMPLES * 3


def flat_observation_space(time_feature: bool) -> spaces.Box:
    """The flat layout of :func:`observation_space`: content (150), generated (150) and with the time
    feature ``step`` (1), in that order, one Box (SB3's n-step replay buffer needs a Box)."""
    size = FLAT_MOTION_SIZE + int(time_feature)
    low = np.full(size, -1.0, np.float32)
    if time_feature:
        low[-1] = 0.0
    return spaces.Box(low, np.ones(size, np.float32), dtype=np.float32)


def flatten_observation(observation: dict[str, Any]) -> Any:
    """A Dict observation in the flat layout (float32)."""
    parts = [np.asarray(observation[key], np.float32).reshape(-1) for key in ("content", "generated")]
    if "step" in observation:
        parts.append(np.asarray(observation["step"], np.float32).reshape(-1))
    return np.concatenate(parts)
