"""Motion conventions of NPST3: units, rate, windows, resampling, padding and validation.

Every motion in this package is a float64 array of shape (N, 3): x, y, z positions in
millimetres, sampled at :data:`RATE_HZ` unless a rate says otherwise. A *window* is
:data:`WINDOW_SAMPLES` consecutive samples (5 s at 10 Hz) that starts at the origin.

This module is pure numpy (scipy is imported lazily for the anti-alias filter).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Robot Threshold: the motion frame is bounded by +-RT_MM on each axis (mm).
RT_MM: float = 300.0
#: Sampling rate of every motion the method works with (Hz).
RATE_HZ: float = 10.0
#: Samples per window: 5 s at 10 Hz.
WINDOW_SAMPLES: int = 50
#: Steps per episode: a window of 50 samples is built by 49 steps from its first point.
EPISODE_STEPS: int = WINDOW_SAMPLES - 1
#: Bound of one step of the generated motion, per axis: 0.1 * RT (mm).
ACTION_BOUND_MM: float = 0.1 * RT_MM
#: Largest coordinate we accept as a position in mm (20 m); beyond it the unit is wrong.
MAX_PLAUSIBLE_MM: float = 20_000.0
#: A recording whose whole extent is below this many mm (but not zero) is almost surely in metres.
MIN_PLAUSIBLE_EXTENT_MM: float = 1.0

Padding = Literal["zeros", "last"]
ResampleMethod = Literal["lowpass", "decimate"]

PADDINGS: tuple[str, ...] = ("zeros", "last")
RESAMPLE_METHODS: tuple[str, ...] = ("lowpass", "decimate")


def validate_motion(
    motion: ArrayLike,
    *,
    name: str = "motion",
    min_samples: int = 1,
    length: int | None = None,
    check_units: bool = True,
) -> NDArray[np.float64]:
    """Check that ``motion`` is an (N, 3) array of finite positions in mm and return it as float64.

    Args:
        motion: positions in mm, shape (N, 3).
        name: what to call the argument in error messages.
        min_samples: the fewest samples accepted.
        length: if given, exactly this many samples are required.
        check_units: reject values that cannot be millimetres: coordinates beyond
            :data:`MAX_PLAUSIBLE_MM`, or a motion whose extent is nonzero but below
            :data:`MIN_PLAUSIBLE_EXTENT_MM` (metres passed as mm).

    Raises:
        ValueError: with a message that names the problem and the fix.
    """
    kind = np.asarray(motion).dtype.kind if not isinstance(motion, (str, bytes)) else "U"
    if kind in "bcUSMm":  # np.asarray would take booleans as 0/1 mm and drop imaginary parts
        what = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes", "M": "dates", "m": "durations"}
        raise ValueError(f"{name} must be a numeric array of real numbers (mm); got {what.get(kind, kind)}")
    try:
        array = np.asarray(motion, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(
            f"{name} must be a numeric array of shape (N, 3) in mm; got {type(motion).__name__}"
        ) from error
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(
            f"{name} must have shape (N, 3) (rows of x, y, z in mm); got shape {array.shape}. Pass one point per row."
        )
    if length is not None and array.shape[0] != length:
        raise ValueError(f"{name} must have exactly {length} samples; got {array.shape[0]}")
    if array.shape[0] < min_samples:
        raise ValueError(f"{name} has {array.shape[0]} samples; at least {min_samples} are needed")
    bad = ~np.isfinite(array)
    if bad.any():
        rows = np.unique(np.nonzero(bad)[0])
        shown = ", ".join(str(r) for r in rows[:5]) + (", ..." if rows.size > 5 else "")
        raise ValueError(
            f"{name} contains NaN or infinite values in {rows.size} row(s) (rows {shown}); "
            "remove or interpolate those samples first"
        )
    if check_units and array.size:
        largest = float(np.max(np.abs(array)))
        if largest > MAX_PLAUSIBLE_MM:
            raise ValueError(
                f"{name} has a coordinate of {largest:.4g}, which is more than {MAX_PLAUSIBLE_MM:.0f} mm: "
                "positions must be in millimetres (convert from micrometres or other units first)"
            )
        extent = float(np.max(np.ptp(array, axis=0)))
        if 0.0 < extent < MIN_PLAUSIBLE_EXTENT_MM:
            raise ValueError(
                f"{name} spans only {extent:.3g} mm: it looks like metres. Multiply by 1000 to get mm "
                "(or pass check_units=False if the motion really is that small)"
            )
    return array


def validate_timestamps(timestamps_s: ArrayLike, n_samples: int, *, name: str = "timestamps_s") -> NDArray[np.float64]:
    """Check that timestamps (s) are finite, one per sample and strictly increasing."""
    times = np.asarray(timestamps_s, dtype=np.float64)
    if times.ndim != 1 or times.shape[0] != n_samples:
        raise ValueError(f"{name} must be a 1-D array with one time per sample ({n_samples}); got shape {times.shape}")
    if not np.all(np.isfinite(times)):
        raise ValueError(f"{name} contains NaN or infinite values")
    steps = np.diff(times)
    if np.any(steps <= 0):
        first = int(np.argmax(steps <= 0))
        raise ValueError(
            f"{name} must be strictly increasing; sample {first + 1} is at {times[first + 1]:.6g} s, "
            f"not after sample {first} at {times[first]:.6g} s. Sort the samples or drop duplicates"
        )
    return times


def _check_rate(rate_hz: float, name: str = "rate_hz") -> float:
    rate = float(rate_hz)
    if not np.isfinite(rate) or rate <= 0:
        raise ValueError(f"{name} must be a positive number of Hz; got {rate_hz!r}")
    return rate


def resample(
    motion_mm: ArrayLike,
    *,
    rate_hz: float | None = None,
    timestamps_s: ArrayLike | None = None,
    target_hz: float = RATE_HZ,
    method: ResampleMethod = "lowpass",
) -> NDArray[np.float64]:
    """Resample a motion to ``target_hz`` (default 10 Hz).

    Give either the sampling ``rate_hz`` of a uniformly sampled motion or one timestamp (s)
    per sample.

    Args:
        motion_mm: (N, 3) positions in mm.
        rate_hz: sampling rate of ``motion_mm`` (Hz).
        timestamps_s: alternatively, strictly increasing sample times (s).
        target_hz: output rate (Hz).
        method: ``"lowpass"`` (default) low-passes with a zero-phase 4th-order Butterworth at
            0.8 x the target Nyquist frequency before decimating, then samples the result
            linearly at ``t0 + k / target_hz``; this works for any input rate and for
            timestamps. ``"decimate"`` keeps every k-th sample, as the original code does,
            and needs ``rate_hz`` to be an integer multiple of ``target_hz``.

    Returns:
        (M, 3) positions in mm at ``target_hz``, the first sample at the first input time.
    """
    motion = validate_motion(motion_mm, name="motion_mm", min_samples=1)
    target = _check_rate(target_hz, "target_hz")
    if method not in RESAMPLE_METHODS:
        raise ValueError(f"method must be one of {RESAMPLE_METHODS}; got {method!r}")
    if (rate_hz is None) == (timestamps_s is None):
        raise ValueError("give exactly one of rate_hz (uniform sampling) or timestamps_s (one time per sample)")

    if method == "decimate":
        if rate_hz is None:
            raise ValueError('method="decimate" needs rate_hz; with timestamps use method="lowpass"')
        rate = _check_rate(rate_hz)
        ratio = rate / target
        step = round(ratio)
        if step < 1 or abs(ratio - step) > 1e-9 * max(ratio, 1.0):
            raise ValueError(
                f'method="decimate" keeps every k-th sample, so rate_hz ({rate:g}) must be an integer multiple '
                f'of target_hz ({target:g}); use method="lowpass" for other rates'
            )
        return motion[::step].copy()

    if timestamps_s is not None:
        times = validate_timestamps(timestamps_s, motion.shape[0])
        rate = (motion.shape[0] - 1) / (times[-1] - times[0]) if motion.shape[0] > 1 else target
    else:
        rate = _check_rate(rate_hz)  # type: ignore[arg-type]
        times = np.arange(motion.shape[0]) / rate
    if motion.shape[0] == 1:
        return motion.copy()

    filtered = motion
    if rate > target * 1.0001:
        filtered = _lowpass(motion, times, rate, cutoff_hz=0.8 * target / 2.0)
    n_out = int(np.floor((times[-1] - times[0]) * target + 1e-9)) + 1
    out_times = times[0] + np.arange(n_out) / target
    return np.stack([np.interp(out_times, times, filtered[:, axis]) for axis in range(3)], axis=1)


def _lowpass(
    motion: NDArray[np.float64], times: NDArray[np.float64], rate_hz: float, cutoff_hz: float
) -> NDArray[np.float64]:
    from scipy import signal

    # A non-uniform recording is first put on a uniform grid at its mean rate, so the filter is well defined.
    uniform_times = times[0] + np.arange(motion.shape[0]) / rate_hz
    uniform_times = uniform_times[uniform_times <= times[-1] + 1e-12]
    uniform = np.stack([np.interp(uniform_times, times, motion[:, axis]) for axis in range(3)], axis=1)
    sos = signal.butter(4, cutoff_hz, btype="low", fs=rate_hz, output="sos")
    # sosfiltfilt needs a few samples more than its padding; very short motions are left unfiltered.
    pad = 3 * (2 * sos.shape[0] + 1)
    if uniform.shape[0] <= pad:
        filtered = uniform
    else:
        # Filter the deviation from the first sample so the edges do not ring from a DC offset.
        filtered = signal.sosfiltfilt(sos, uniform - uniform[0], axis=0) + uniform[0]
    return np.stack([np.interp(times, uniform_times, filtered[:, axis]) for axis in range(3)], axis=1)


def zero_start(motion_mm: ArrayLike) -> NDArray[np.float64]:
    """Return ``motion_mm`` shifted so that its first sample is at the origin (mm)."""
    motion = validate_motion(motion_mm, name="motion_mm", min_samples=1, check_units=False)
    return motion - motion[0]


def pad(motion_mm: ArrayLike, length: int = WINDOW_SAMPLES, mode: Padding = "zeros") -> NDArray[np.float64]:
    """Pad a motion at its end to ``length`` samples.

    ``mode="zeros"`` appends zeros, as the original code does (the default, used by the
    reward); ``mode="last"`` repeats the last sample, as the paper's text describes.
    A motion already ``length`` long is returned as a copy; a longer one is an error.
    """
    motion = validate_motion(motion_mm, name="motion_mm", min_samples=0, check_units=False)
    if mode not in PADDINGS:
        raise ValueError(f"padding mode must be one of {PADDINGS}; got {mode!r}")
    if motion.shape[0] > length:
        raise ValueError(f"motion_mm has {motion.shape[0]} samples, more than the padded length {length}")
    if mode == "last" and motion.shape[0] == 0:
        raise ValueError('cannot pad an empty motion with its last value; use mode="zeros"')
    out = np.zeros((length, 3)) if mode == "zeros" else np.repeat(motion[-1:], length, axis=0)
    out[: motion.shape[0]] = motion
    return out


def split_windows(
    motion_mm: ArrayLike,
    *,
    window: int = WINDOW_SAMPLES,
    stride: int | None = None,
    start_at_zero: bool = True,
    keep_partial: bool = False,
    padding: Padding = "last",
) -> NDArray[np.float64]:
    """Cut a 10-Hz motion into windows of ``window`` samples.

    Args:
        motion_mm: (N, 3) positions in mm at 10 Hz.
        window: samples per window (50 = 5 s).
        stride: samples between window starts; default ``window`` (consecutive windows,
            as the paper and the original code cut them).
        start_at_zero: subtract each window's first point, as the original does.
        keep_partial: keep a trailing window shorter than ``window``, padded with ``padding``;
            by default it is dropped, as in the original.
        padding: how a kept partial window is padded (``"last"`` or ``"zeros"``).

    Returns:
        (K, window, 3) windows in mm; K may be 0 when the motion is shorter than a window.
    """
    motion = validate_motion(motion_mm, name="motion_mm", min_samples=1)
    if window < 2:
        raise ValueError(f"window must be at least 2 samples; got {window}")
    step = window if stride is None else int(stride)
    if step < 1:
        raise ValueError(f"stride must be a positive number of samples; got {stride}")
    starts = list(range(0, motion.shape[0] - window + 1, step))
    windows = [motion[s : s + window] for s in starts]
    next_start = starts[-1] + step if starts else 0
    if keep_partial and next_start < motion.shape[0] and (not starts or starts[-1] + window < motion.shape[0]):
        windows.append(pad(motion[next_start:], window, padding))
    if not windows:
        return np.zeros((0, window, 3))
    out = np.stack(windows)
    if start_at_zero:
        out = out - out[:, :1, :]
    return out


def fit_in_threshold(
    windows_mm: ArrayLike, rt_mm: float = RT_MM, *, joint: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Scale windows down so that they fit in +-``rt_mm``, as the original does.

    A window whose largest |value| exceeds ``rt_mm`` is divided by (largest / rt_mm); one already
    inside is left as it is. With ``joint=True`` one factor is used for all windows (the paper's
    four styles share one); with ``joint=False`` each window gets its own (the encoder's training
    windows).

    Args:
        windows_mm: (K, T, 3) windows in mm.
        rt_mm: the bound (mm).
        joint: one factor for all windows, or one per window.

    Returns:
        The scaled windows and the factors, shape () if joint else (K,).
    """
    windows = np.asarray(windows_mm, dtype=np.float64)
    if windows.ndim != 3 or windows.shape[-1] != 3:
        raise ValueError(f"windows_mm must have shape (K, T, 3); got {windows.shape}")
    axes = None if joint else (1, 2)
    largest = np.max(np.abs(windows), axis=axes) if windows.size else np.zeros(() if joint else windows.shape[0])
    factors = np.maximum(np.asarray(largest, dtype=np.float64) / rt_mm, 1.0)
    scale = factors if joint else factors[:, None, None]
    return windows / scale, factors
