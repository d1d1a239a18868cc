"""Content motions from a name or a file: the bundled examples (:mod:`npst3_gym.core.content`) or any
recording the readers accept."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.content import EXAMPLES, example_content
from npst3_gym.core.motion import RATE_HZ
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER
from npst3_gym.motions.readers import read_motion


def load_content(
    source: str,
    *,
    rate_hz: float | None = None,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    scale: float = 1.0,
) -> NDArray[np.float64]:
    """A content motion (N, 3) in mm at 10 Hz starting at the origin, from an example name or a file.

    Args:
        source: a bundled example (:data:`EXAMPLES`) or a motion file (CSV with x, y, z columns in mm
            and a time column ``t`` in s, Vicon ``.log``, ``.c3d``, ``.bvh``).
        rate_hz: a CSV's sampling rate (Hz) when it has no time column.
        marker: the C3D marker; joint: the BVH joint.
        scale: a factor (> 0) on every position about the start: below 1 it fits a motion captured in a room
            (a walk's metres) into the robot's +-RT frame.
    """
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0.0 < scale < math.inf:
        raise ValueError(f"scale must be a number > 0 (1: as recorded); got {scale!r}")
    if source in EXAMPLES:
        return example_content(source) * scale
    if not Path(source).is_file():
        raise FileNotFoundError(f"content {source!r} is neither a bundled example {list(EXAMPLES)} nor a file")
    recording = read_motion(source, marker=marker, joint=joint, rate_hz=rate_hz)
    motion = recording.resampled(RATE_HZ)
    return (motion - motion[0]) * scale
