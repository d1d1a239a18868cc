"""How one step of an NPST3 episode turns an action into a commanded point, and what a policy observes.

Pure numpy, shared by the environments (:mod:`npst3_gym.envs.core`) and the online stylizer
(:mod:`npst3_gym.stylize.online`), so that a policy sees exactly the same observation in both.
"""

from __future__ import annotations

from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RT_MM, WINDOW_SAMPLES

#: How an action becomes a commanded point: ``"absolute"`` (a step from the previous point) or ``"residual"``
#: (a correction of the content's own step); see :func:`commanded_point`.
ActionMode: TypeAlias = Literal["absolute", "residual"]
ACTION_MODES: tuple[ActionMode, ...] = ("absolute", "residual")


def commanded_point(
    action: ArrayLike, previous_mm: NDArray[np.float64], content_next_mm: NDArray[np.float64], action_mode: str
) -> NDArray[np.float64]:
    """The point (mm) to command after ``previous_mm`` for an action in [-1, 1]^3 (clipped to it).

    Works on one step (3,) or on a batch (B, 3) alike.

    ``absolute``: previous + a * AR. ``residual``: previous + clip(content_next - previous + a * AR, +-AR),
    so a zero action follows the content. The result is kept inside +-RT.
    """
    # np.minimum(np.maximum()) is np.clip without its Python-level dispatch, in place: this runs every env step
    step_mm = np.maximum(np.asarray(action, dtype=np.float64), -1.0)
    np.minimum(step_mm, 1.0, out=step_mm)
    step_mm *= ACTION_BOUND_MM
    if action_mode == "residual":
        step_mm = content_next_mm - previous_mm + step_mm
        np.maximum(step_mm, -ACTION_BOUND_MM, out=step_mm)
        np.minimum(step_mm, ACTION_BOUND_MM, out=step_mm)
    elif action_mode != "absolute":
        raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
    point_mm = previous_mm + step_mm
    np.maximum(point_mm, -RT_MM, out=point_mm)
    return np.minimum(point_mm, RT_MM, out=point_mm)


def observation(
    content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64], n: int, time_feature: bool
) -> dict[str, NDArray[np.float32]]:
    """The observation after ``n`` generated samples (float32, units of RT, zero beyond what is known).

    ``content`` holds content[0 : n + 1] (one sample ahead of the generated motion),
    ``generated`` holds generated[0 : n] (clipped to +-1); ``step`` = (n - 1) / 49 with the time feature.
    """
    known = min(n + 1, WINDOW_SAMPLES, len(content_mm))
    content = np.zeros((WINDOW_SAMPLES, 3), dtype=np.float32)
    content[:known] = content_mm[:known] / RT_MM
    generated = np.zeros((WINDOW_SAMPLES, 3), dtype=np.float32)
    generated[:n] = np.clip(generated_mm[:n] / RT_MM, -1.0, 1.0)
    obs = {"content": content, "generated": generated}
    if time_feature:
        obs["step"] = np.array([(n - 1) / EPISODE_STEPS], dtype=np.float32)
    return obs
