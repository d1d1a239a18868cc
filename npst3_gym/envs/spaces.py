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
