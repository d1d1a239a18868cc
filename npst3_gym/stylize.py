"""Offline stylization of a content motion of any length (issue 6, in progress: the ``optimize`` method).

A motion longer than one window is cut into consecutive 5-s windows that share their boundary
sample: window k covers samples 49k .. 49k + 49, and its generated motion starts where the
previous window's ended, so the result has no jump at the joins (every step stays within the
action bound); the end-position constraint pulls each window's end back to the content. Each
window is moved to start at the origin for the loss (the motion frame is +-RT) and moved back.
A motion shorter than a window is padded with its last value and trimmed back.

``strength`` in [0, 1] blends the stylized motion's deviation from the content:
``content + strength * (stylized - content)`` (1 = the paper's loss weights, 0 = the content).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.motion import RATE_HZ, WINDOW_SAMPLES, pad, resample, validate_motion

METHODS: tuple[str, ...] = ("optimize",)


def stylize(
    content_mm: ArrayLike,
    style: Any = "happy",
    *,
    method: str = "optimize",
    rate_hz: float | None = None,
    strength: float = 1.0,
    encoder: Any = None,
    iterations: int = 60,
) -> NDArray[np.float64]:
    """Stylize a content motion (N, 3) in mm; returns the stylized motion (M, 3) in mm at 10 Hz.

    Args:
        content_mm: (N >= 2, 3) positions in mm, at 10 Hz unless ``rate_hz`` says otherwise
            (then it is resampled to 10 Hz first, and the result is at 10 Hz).
        style: a bundled style name, a demo file, or a (50, 3) window in mm (see ``load_style``).
        method: ``"optimize"``: direct optimisation of each window's steps (npst3_gym.optimize).
        rate_hz: the content's sampling rate (Hz), if not 10 Hz.
        strength: 0 (the content) .. 1 (full style).
        encoder: None (bundled), a path, or an Encoder.
        iterations: optimiser iterations per window.
    """
    from npst3_gym.optimize import optimize_windows
    from npst3_gym.styles import load_style

    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}; got {method!r} (policy stylization is not built yet)")
    if not (isinstance(strength, (int, float)) and 0.0 <= strength <= 1.0):
        raise ValueError(f"strength must be a number in [0, 1]; got {strength!r}")
    content = validate_motion(content_mm, name="content_mm", min_samples=2)
    if rate_hz is not None and rate_hz != RATE_HZ:
        content = resample(content, rate_hz=rate_hz)
    samples = content.shape[0]
    style_window = load_style(style)
    span = WINDOW_SAMPLES - 1
    windows = max(1, int(np.ceil((samples - 1) / span)))
    padded = pad(content, windows * span + 1, "last") if samples < windows * span + 1 else content
    out = np.empty_like(padded)
    out[0] = padded[0]
    for k in range(windows):
        window = padded[k * span : k * span + WINDOW_SAMPLES]
        origin = window[0]
        result = optimize_windows(
            window - origin, style_window, encoder=encoder, iterations=iterations, start_mm=out[k * span] - origin
        )
        out[k * span + 1 : k * span + WINDOW_SAMPLES] = result.generated_mm[0, 1:] + origin
    stylized = out[:samples]
    return content + float(strength) * (stylized - content)
