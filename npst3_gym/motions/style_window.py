"""A demonstration's 5-s style window: the one picked by index, or the most typical one (``"auto"``).

A window that leaves +-RT is scaled down to fit, as the original does (the factor is recorded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike, sha256
from npst3_gym.core.motion import RT_MM, WINDOW_SAMPLES, fit_in_threshold, split_windows
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER
from npst3_gym.motions.styles import bundled_demo, demo_motion, hold_to_one_window, list_styles

#: The most a demo window may be shrunk to fit +-RT (the paper's four windows needed up to about 2).
MAX_SHRINK = 5.0


@dataclass(frozen=True)
class StyleWindow:
    """The chosen 5-s style window of a demonstration and where it came from."""

    window_mm: NDArray[np.float64]
    index: int
    windows: int
    shrink: float
    source: str
    sha256: str | None
    motion_mm: NDArray[np.float64]

    def classifier_windows(self) -> NDArray[np.float64]:
        """The demo's 5-s windows every 10 samples (closer for a short demo, so that there are about ten),
        scaled like the chosen one: what the recognition classifier learns this style from, as it learns
        the bundled demos'."""
        stride = int(np.clip((len(self.motion_mm) - WINDOW_SAMPLES) // 9, 1, 10))
        starts = range(0, len(self.motion_mm) - WINDOW_SAMPLES + 1, stride)
        return np.stack([self.motion_mm[s : s + WINDOW_SAMPLES] for s in starts]) / self.shrink


def style_window(
    demo: PathLike,
    window: int | str = "auto",
    *,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    max_shrink: float = MAX_SHRINK,
    rate_hz: float | None = None,
) -> StyleWindow:
    """The style window of a demo: a bundled style name or a motion file (CSV, Vicon log, C3D marker, BVH joint).

    ``window``: ``"auto"`` (the most typical window) or the index of a consecutive 5-s window. A window
    that leaves +-RT is divided by (its largest |value| / RT), as the original does, up to ``max_shrink``.
    ``rate_hz``: the sampling rate of a CSV demo without a time column (Hz).
    A demo shorter than 5 s is held at its last sample up to 5 s, with a warning (as the paper pads).
    Raises ValueError with what to change for a window out of range, one that
    barely moves or is more than ``max_shrink`` times too big, or a file that is not a motion.
    """
    from npst3_gym.motions.style_generator import default_window

    if isinstance(max_shrink, bool) or not isinstance(max_shrink, (int, float)) or not 1.0 <= max_shrink < math.inf:
        raise ValueError(f"max_shrink must be a number >= 1 (1: no shrinking); got {max_shrink!r}")
    name = str(demo)
    if isinstance(demo, str) and demo in list_styles():
        motion, metadata = bundled_demo(demo)
        digest = None
        auto = int(metadata.get("default_window", 0))
    else:
        path = Path(demo)
        if not path.is_file():
            raise FileNotFoundError(f"demo {name!r} is neither a bundled style {list_styles()} nor a file")
        motion = demo_motion(path, marker=marker, joint=joint, rate_hz=rate_hz)
        digest = sha256(path)
        auto = -1
    motion = hold_to_one_window(motion, name)
    windows = split_windows(motion)
    if window == "auto":
        index = auto if auto >= 0 else default_window(motion)
    else:
        index = int(window)
        if not 0 <= index < windows.shape[0]:
            raise ValueError(f"{name}: window {index} does not exist; this demo has windows 0..{windows.shape[0] - 1}")
    extent = float(np.max(np.ptp(windows[index], axis=0)))
    if extent < 1.0:
        raise ValueError(f"{name}: window {index} barely moves ({extent:.2f} mm); pick another window or demo")
    fitted, shrink = fit_in_threshold(windows[index][None], joint=True)
    if float(shrink) > max_shrink:
        raise ValueError(
            f"{name}: window {index} reaches {float(np.max(np.abs(windows[index]))):.0f} mm from its start, "
            f"{float(shrink):.1f} x the +-{RT_MM:g} mm motion frame; a style that large is mostly the body's travel "
            f"(a walk, a reach), not its manner. Pick another window or a marker/joint that moves less, or allow "
            f"shrinking it that much (max_shrink / --max-shrink {float(shrink):.0f})"
        )
    return StyleWindow(fitted[0], index, int(windows.shape[0]), float(shrink), name, digest, motion)


__all__ = ["MAX_SHRINK", "StyleWindow", "style_window"]
