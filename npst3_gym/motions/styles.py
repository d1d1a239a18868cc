"""Style demonstrations: the bundled four, user recordings as 10-Hz windows, and the paper's four.

A demonstration is any motion: a file (CSV, the original's Vicon ``.log``, C3D, BVH) or an
(N, 3) array in mm. :func:`load_demo` turns it into consecutive 5-s windows at 10 Hz, each
starting at the origin; :func:`load_style` picks the one window a policy is trained on, from
a bundled name (:func:`list_styles`), a file or an array. :func:`paper_styles` rebuilds the
four styles of the NPST3 paper from the original logs exactly as the original code does.
"""

from __future__ import annotations

import json
import os
import warnings
from importlib import resources
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.files import PathLike
from npst3_gym.core.motion import (
    RATE_HZ,
    RT_MM,
    WINDOW_SAMPLES,
    ResampleMethod,
    fit_in_threshold,
    pad,
    resample,
    split_windows,
    validate_motion,
    validate_timestamps,
)
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER
from npst3_gym.motions.readers import LengthUnit, Recording, read_motion, read_vicon_log

#: The paper's styles: name → (file in the original's ``styles/`` folder, chosen window).
PAPER_STYLES: dict[str, tuple[str, int]] = {
    "happy": ("0-happy.log", 4),
    "calm": ("1-calm.log", 0),
    "sad": ("2-sad.log", 5),
    "angry": ("3-angry.log", 2),
}
#: Nominal rate of the original Vicon logs (Hz); the original keeps every 10th sample.
PAPER_LOG_RATE_HZ: float = 100.0

#: What names a style: a bundled name (``list_styles()``), a demo file (any format ``load_demo`` reads) or a
#: (50, 3) window in mm.
StyleSource: TypeAlias = PathLike | ArrayLike


def demo_motion(
    source: PathLike | ArrayLike | Recording,
    *,
    rate_hz: float | None = None,
    unit: LengthUnit | None = None,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    method: ResampleMethod = "lowpass",
) -> NDArray[np.float64]:
    """A demonstration as one (N, 3) motion in mm at 10 Hz.

    Args:
        source: a motion file (see :func:`npst3_gym.motions.readers.read_motion`), a Recording, or an
            (N, 3) array in mm.
        rate_hz: the rate of an array or of a CSV without a time column (Hz); an array
            without it is taken to be at 10 Hz already.
        unit: the unit of a CSV (default mm) or BVH (default cm) file.
        marker: the C3D marker label.
        joint: the BVH joint name.
        method: how to resample to 10 Hz (see :func:`npst3_gym.core.motion.resample`).
    """
    if isinstance(source, Recording):
        return source.resampled(RATE_HZ, method)
    if isinstance(source, (str, os.PathLike)):
        return read_motion(source, marker=marker, joint=joint, unit=unit, rate_hz=rate_hz).resampled(RATE_HZ, method)
    motion = validate_motion(source, name="demonstration", min_samples=2)
    if rate_hz is None or rate_hz == RATE_HZ:
        return motion
    return resample(motion, rate_hz=rate_hz, method=method)


def load_demo(
    source: PathLike | ArrayLike | Recording,
    *,
    stride: int | None = None,
    rate_hz: float | None = None,
    unit: LengthUnit | None = None,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    method: ResampleMethod = "lowpass",
) -> NDArray[np.float64]:
    """A demonstration cut into 5-s windows: (K, 50, 3) in mm at 10 Hz, each starting at zero.

    Windows are consecutive (``stride`` = 50 samples) unless ``stride`` says otherwise; a
    trailing part shorter than 5 s is dropped, as in the original. A demo shorter than 5 s is
    one window, padded by holding its last sample (:func:`hold_to_one_window`, with a warning).
    See :func:`demo_motion` for the other arguments.
    """
    motion = demo_motion(source, rate_hz=rate_hz, unit=unit, marker=marker, joint=joint, method=method)
    name = str(source) if isinstance(source, (str, os.PathLike)) else "the demonstration"
    return split_windows(hold_to_one_window(motion, name), stride=stride)


def hold_to_one_window(motion_mm: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    """A demonstration (N, 3) in mm at 10 Hz that lasts less than one 5-s window, held at its last sample up to
    5 s as the paper pads (a UserWarning says so); a longer one is returned as given.

    The hold reads as stillness, so a short demo's style is diluted: a demo of 5 s or more transfers better.
    """
    if motion_mm.shape[0] >= WINDOW_SAMPLES:
        return motion_mm
    warnings.warn(
        f"{name}: the demonstration lasts {motion_mm.shape[0] / RATE_HZ:.1f} s, less than one 5-s style window; "
        f"it is padded to 5 s by holding its last sample, as the paper pads. The hold reads as stillness: a demo "
        f"of 5 s or more ({WINDOW_SAMPLES} samples at {RATE_HZ:g} Hz) carries its manner better",
        UserWarning,
        stacklevel=3,
    )
    return pad(motion_mm, WINDOW_SAMPLES, "last")


def paper_styles(directory: PathLike, *, rt_mm: float = RT_MM) -> dict[str, NDArray[np.float64]]:
    """The NPST3 paper's four styles rebuilt from the original Vicon logs.

    As the original code: every 10th sample of each log (100 → 10 Hz), metres → mm,
    consecutive 50-sample windows each minus its own first point, the windows happy 4, calm 0,
    sad 5 and angry 2, then all four divided by one joint factor so that they fit in +-RT
    (max |value| / RT; sad sets it).

    Args:
        directory: the folder holding ``0-happy.log``, ``1-calm.log``, ``2-sad.log`` and ``3-angry.log``.

    Returns:
        name → (50, 3) window in mm, in the order happy, calm, sad, angry.
    """
    folder = Path(directory)
    if not folder.is_dir():
        raise FileNotFoundError(f"style folder not found: {folder} (it should hold the original's *.log styles)")
    chosen = []
    for name, (file_name, window) in PAPER_STYLES.items():
        recording = read_vicon_log(folder / file_name)
        motion = resample(recording.positions_mm, rate_hz=PAPER_LOG_RATE_HZ, method="decimate")
        windows = split_windows(motion)
        if window >= windows.shape[0]:
            raise ValueError(
                f"{folder / file_name} has {windows.shape[0]} windows; the paper's {name} style is window {window}"
            )
        chosen.append(windows[window])
    scaled, _ = fit_in_threshold(np.stack(chosen), rt_mm, joint=True)
    return dict(zip(PAPER_STYLES, scaled, strict=True))


def _bundled_folder() -> Path:
    return Path(str(resources.files("npst3_gym.style_demos")))


#: The families of bundled styles: the four synthetic demos, and the paper's four human ones (``paper-<style>``).
FAMILIES: tuple[str, ...] = ("synthetic", "paper")


def list_styles(family: str | None = None) -> list[str]:
    """Names of the bundled style demonstrations (see ``style_demos/README.md``): all of them, or one
    family's (``"synthetic"``: angry, calm, happy, sad; ``"paper"``: the paper's human paper-angry, ...)."""
    if family is not None and family not in FAMILIES:
        raise ValueError(f"family must be one of {list(FAMILIES)} or None; got {family!r}")
    names = sorted(path.stem for path in _bundled_folder().glob("*.json"))
    if family is None:
        return names
    return [name for name in names if name.startswith("paper-") == (family == "paper")]


def bundled_demo(name: str) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """A bundled demonstration: its whole (N, 3) motion in mm at 10 Hz and its metadata."""
    known = list_styles()
    if name not in known:
        raise ValueError(f"unknown style {name!r}; the bundled styles are {known} (or pass a demo file or an array)")
    folder = _bundled_folder()
    metadata = json.loads((folder / f"{name}.json").read_text())
    motion = _read_bundled_csv(folder / f"{name}.csv").resampled(RATE_HZ)
    return motion, metadata


#: The header of the bundled demos' CSV files: time (s), then x, y, z (mm).
_BUNDLED_CSV_HEADER = "t,x,y,z"


def _read_bundled_csv(path: Path) -> Recording:
    """A bundled demo CSV read with numpy, not pandas: the same numbers as :func:`read_motion` gives
    (tests/test_torch_free.py checks it on every bundled demo), so that an env with a bundled style
    starts without importing pandas. A file without the bundled header goes to :func:`read_motion`."""
    with path.open() as lines:
        header = lines.readline().strip()
    if header != _BUNDLED_CSV_HEADER:
        return read_motion(path)
    table = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64, ndmin=2)
    positions = validate_motion(table[:, 1:], name=f"positions read from {path}", min_samples=2)
    times = validate_timestamps(table[:, 0], positions.shape[0], name=f"timestamps in {path}")
    return Recording(positions, timestamps_s=times, source=str(path))


def load_style(
    style: StyleSource,
    window: int | None = None,
    *,
    fit: bool = True,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
) -> NDArray[np.float64]:
    """One style window: (50, 3) in mm at 10 Hz, starting at the origin.

    Args:
        style: a bundled name (``list_styles()``), a path to a demo file (any format
            :func:`load_demo` reads), a (50, 3) array in mm (returned as given, checked only),
            or a longer (N, 3) array in mm at 10 Hz.
        window: which consecutive 5-s window of the demo; default: the bundled demo's
            ``default_window``, or the first window of a file or array.
        fit: scale a window that leaves +-RT down to fit, as the original does.
        marker, joint: the C3D marker or BVH joint of a demo file.

    Raises:
        ValueError: an unknown name (the error lists the bundled ones), a window out of range,
            or a bad array.
    """
    if isinstance(style, str) and style in list_styles():
        motion, metadata = bundled_demo(style)
        windows = split_windows(motion)
        chosen = int(metadata.get("default_window", 0)) if window is None else window
    elif isinstance(style, (str, os.PathLike)):
        path = Path(style)
        if not path.is_file():
            raise ValueError(f"unknown style {str(style)!r}: not a bundled style {list_styles()} and no such file")
        windows = load_demo(path, marker=marker, joint=joint)
        chosen = 0 if window is None else window
    else:
        array = validate_motion(style, name="style", min_samples=WINDOW_SAMPLES)
        if array.shape[0] == WINDOW_SAMPLES and window in (None, 0):
            return array.copy()
        windows = load_demo(array)
        chosen = 0 if window is None else window
    if not 0 <= chosen < windows.shape[0]:
        raise ValueError(f"window {chosen} does not exist; this demo has windows 0..{windows.shape[0] - 1}")
    picked = windows[chosen]
    if fit:
        picked = fit_in_threshold(picked[None], joint=True)[0][0]
    return picked
