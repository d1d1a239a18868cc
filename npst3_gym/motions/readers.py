"""Readers of motion files: CSV, the original's Vicon ``.log``, C3D (one marker) and BVH (one joint).

Each reader returns a :class:`Recording`: positions in mm in the file's own frame (z up; BVH
files, which are y up, are turned z up unless asked not to), with a sampling rate or one
timestamp per sample. Turning a recording into 10-Hz windows is :mod:`npst3_gym.core.motion`'s job.

Heavy readers (pandas, ezc3d, bvhio) are imported only when their format is read.
"""

from __future__ import annotations

import csv
import gzip
import shutil
import tempfile
import warnings
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike
from npst3_gym.core.motion import RATE_HZ, ResampleMethod, resample, validate_motion, validate_timestamps
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER

LengthUnit = Literal["mm", "cm", "m", "in"]

#: Millimetres per unit of each accepted length unit.
MM_PER_UNIT: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}
#: File formats :func:`read_motion` recognises, by suffix.
FORMATS: dict[str, str] = {".csv": "csv", ".txt": "csv", ".log": "vicon", ".c3d": "c3d", ".bvh": "bvh"}
#: Largest share of missing marker samples that is filled by interpolation.
MAX_GAP_FRACTION: float = 0.2


@dataclass(frozen=True)
class Recording:
    """A motion read from a file: positions in mm with their timing.

    Attributes:
        positions_mm: (N, 3) positions in mm.
        rate_hz: sampling rate (Hz) of a uniformly sampled recording, else None.
        timestamps_s: (N,) sample times (s) when the file gives them, else None.
        source: where the recording came from (a path, with the marker or joint).
    """

    positions_mm: NDArray[np.float64]
    rate_hz: float | None = None
    timestamps_s: NDArray[np.float64] | None = None
    source: str = ""

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample (s)."""
        if self.timestamps_s is not None:
            return float(self.timestamps_s[-1] - self.timestamps_s[0])
        assert self.rate_hz is not None
        return (self.positions_mm.shape[0] - 1) / self.rate_hz

    def resampled(self, target_hz: float = RATE_HZ, method: ResampleMethod = "lowpass") -> NDArray[np.float64]:
        """Positions (mm) resampled to ``target_hz`` (see :func:`npst3_gym.core.motion.resample`)."""
        if self.rate_hz is not None:
            return resample(self.positions_mm, rate_hz=self.rate_hz, target_hz=target_hz, method=method)
        return resample(self.positions_mm, timestamps_s=self.timestamps_s, target_hz=target_hz, method=method)


def _unit_factor(unit: str) -> float:
    if unit not in MM_PER_UNIT:
        raise ValueError(f"unit must be one of {sorted(MM_PER_UNIT)}; got {unit!r}")
    return MM_PER_UNIT[unit]


def _existing(path: PathLike) -> Path:
    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"motion file not found: {file} (check the path; globs are expanded by the caller)")
    return file


def _finish(
    positions: NDArray[np.float64],
    source: str,
    *,
    rate_hz: float | None = None,
    timestamps_s: NDArray[np.float64] | None = None,
) -> Recording:
    positions = validate_motion(positions, name=f"positions read from {source}", min_samples=2)
    if timestamps_s is not None:
        timestamps_s = validate_timestamps(timestamps_s, positions.shape[0], name=f"timestamps in {source}")
    return Recording(positions, rate_hz=rate_hz, timestamps_s=timestamps_s, source=source)


def read_csv(
    path: PathLike,
    *,
    unit: LengthUnit = "mm",
    rate_hz: float | None = None,
    time_column: str | None = None,
) -> Recording:
    """Read a CSV of positions: columns ``x, y, z`` (any case), or exactly three unnamed columns.

    Args:
        path: the CSV file.
        unit: the unit of the x, y, z columns (converted to mm).
        rate_hz: the sampling rate, when there is no time column (Hz).
        time_column: the name of a column of times in seconds; by default a column named
            ``t``, ``time``, ``time_s`` or ``timestamp`` is used if present.

    Raises:
        ValueError: when the columns are not x, y, z, a value is not numeric, or neither a
            rate nor a time column tells the timing.
    """
    import pandas as pd

    file = _existing(path)
    factor = _unit_factor(unit)
    # Whether the first row is a header is read from the row itself: pandas renames repeated names
    # (``1.5,1.5,2`` -> ``1.5``, ``1.5.1``, ``2``), which made a headerless first row look like a bad header.
    first = pd.read_csv(file, header=None, nrows=1, dtype=str, sep=None, engine="python")
    first_row = [str(value).strip() for value in first.iloc[0]] if len(first) else []
    if first_row and all(is_number(value) for value in first_row):  # no header: three unnamed columns
        if len(first_row) != 3:
            raise ValueError(
                f"{file}: a CSV without a header needs exactly three columns x, y, z; its first row has "
                f"{len(first_row)} numbers (add a header line such as t,x,y,z to name the columns)"
            )
        table = pd.read_csv(file, header=None, sep=None, engine="python")
        columns: dict[str, Any] = {}
        xyz = table
    else:
        table = pd.read_csv(file, sep=None, engine="python") if file.suffix == ".txt" else pd.read_csv(file)
        columns = {str(c).strip().lower(): c for c in table.columns}
        if not all(axis in columns for axis in "xyz"):
            raise ValueError(
                f"{file}: expected columns named x, y, z (and optionally t), or exactly three unnamed "
                f"columns; found columns {list(table.columns)}"
            )
        xyz = table[[columns["x"], columns["y"], columns["z"]]]
    try:
        positions = xyz.to_numpy(dtype=np.float64) * factor
    except (TypeError, ValueError) as error:
        raise ValueError(f"{file}: the x, y, z columns must hold numbers only ({error})") from error

    times = None
    chosen = time_column
    if chosen is None:
        chosen = next((columns[name] for name in ("t", "time", "time_s", "timestamp") if name in columns), None)
    elif chosen not in table.columns:
        raise ValueError(f"{file}: time_column {time_column!r} is not one of the columns {list(table.columns)}")
    if chosen is not None:
        times = table[chosen].to_numpy(dtype=np.float64)
    if times is None and rate_hz is None:
        raise ValueError(f"{file}: give rate_hz (the sampling rate) or add a time column in seconds named t")
    return _finish(
        positions,
        str(file),
        rate_hz=None if times is not None else float(rate_hz),  # type: ignore[arg-type]
        timestamps_s=times,
    )


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a number (a CSV field: a value rather than a column name)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_vicon_log(path: PathLike) -> Recording:
    """Read the original NPST3 Vicon ``.log`` text format (positions in metres, about 100 Hz).

    The first line is a header (``name ts x y z roll pitch yaw err delay``); each further line
    holds a name token, seconds, nanoseconds, then x y z in metres.

    The recording keeps the file's timestamps, and ``rate_hz`` is the nominal rate rounded
    from them, so that the original's every-10th-sample decimation stays available.
    """
    file = _existing(path)
    rows: list[list[float]] = []
    with file.open() as lines:
        header = lines.readline()
        if not header.split() or header.split()[0] != "name":
            raise ValueError(f"{file}: not a Vicon log; the first line should start with 'name ts x y z'")
        for number, line in enumerate(lines, start=2):
            fields = line.split()
            if not fields:
                continue
            if len(fields) < 6:
                raise ValueError(
                    f"{file}:{number}: expected a name, seconds, nanoseconds and x y z; got {line.strip()!r}"
                )
            try:
                rows.append([float(v) for v in fields[1:6]])
            except ValueError as error:
                raise ValueError(f"{file}:{number}: {error}") from error
    if len(rows) < 2:
        raise ValueError(f"{file}: fewer than two samples")
    data = np.asarray(rows)
    times = data[:, 0] - data[0, 0] + (data[:, 1] - data[0, 1]) * 1e-9
    positions = data[:, 2:5] * 1000.0
    nominal = float(np.round((len(times) - 1) / (times[-1] - times[0]))) if times[-1] > times[0] else None
    recording = _finish(positions, str(file), timestamps_s=times)
    return Recording(recording.positions_mm, rate_hz=nominal, timestamps_s=recording.timestamps_s, source=str(file))


def _fill_gaps(positions: NDArray[np.float64], source: str) -> NDArray[np.float64]:
    missing = ~np.all(np.isfinite(positions), axis=1)
    if not missing.any():
        return positions
    fraction = float(missing.mean())
    if fraction > MAX_GAP_FRACTION or missing.all():
        raise ValueError(
            f"{source}: {fraction:.0%} of the samples are missing (occluded marker); at most "
            f"{MAX_GAP_FRACTION:.0%} are filled by interpolation. Choose another marker or trim the file"
        )
    index = np.arange(positions.shape[0])
    filled = positions.copy()
    for axis in range(3):
        filled[missing, axis] = np.interp(index[missing], index[~missing], positions[~missing, axis])
    return filled


def c3d_labels(path: PathLike) -> list[str]:
    """The point labels of a C3D file, with subject prefixes (``Male:``) removed."""
    import ezc3d

    c3d = ezc3d.c3d(str(_existing(path)))
    return [label.split(":")[-1] for label in _c3d_label_list(c3d)]


def _c3d_label_list(c3d: object) -> list[str]:
    point = c3d["parameters"]["POINT"]  # type: ignore[index]
    labels: list[str] = list(point["LABELS"]["value"])
    more = 2
    while f"LABELS{more}" in point:
        labels += list(point[f"LABELS{more}"]["value"])
        more += 1
    return [label.strip() for label in labels]


def _c3d_unit(c3d: Any, file: Path) -> str:
    """The file's ``POINT:UNITS``; a file without a value (ezc3d writes none by default) is read as mm, the
    C3D convention, with a warning that says so."""
    entry = c3d["parameters"]["POINT"].get("UNITS", {}).get("value", [])
    text = str(entry[0]).strip().lower() if len(entry) else ""
    if not text:
        warnings.warn(
            f"{file}: no POINT:UNITS value; reading the points as mm (the C3D convention). If they are in m or "
            "cm, set POINT:UNITS in the file or scale the motion",
            UserWarning,
            stacklevel=3,
        )
        return "mm"
    return text


def read_c3d(path: PathLike, marker: str = DEFAULT_MARKER) -> Recording:
    """Read one marker's trajectory from a C3D file (with ezc3d).

    Args:
        path: the C3D file.
        marker: the marker label; a subject prefix in the file (``Male:RFIN``) is ignored.

    Occluded samples (NaN) are filled by linear interpolation when they are at most
    :data:`MAX_GAP_FRACTION` of the trial. The file's ``POINT:UNITS`` gives the unit; a file without a
    ``POINT:UNITS`` value (ezc3d writes none by default) is read as mm, with a UserWarning.
    """
    import ezc3d

    file = _existing(path)
    try:
        c3d = ezc3d.c3d(str(file))
    except Exception as error:  # ezc3d raises bare RuntimeErrors for broken files
        raise ValueError(f"{file}: cannot be read as C3D ({error})") from error
    frames, expected = int(c3d["data"]["points"].shape[2]), _c3d_header_frames(file)
    if expected is not None and frames < expected:
        raise ValueError(
            f"{file}: truncated C3D: its header announces {expected} frames, the file holds {frames}; "
            "copy or download it again"
        )
    labels = [label.split(":")[-1] for label in _c3d_label_list(c3d)]
    if marker not in labels:
        raise ValueError(f"{file}: no marker {marker!r}; the file has {', '.join(labels)}")
    points = c3d["data"]["points"]  # (4, markers, frames)
    positions = np.asarray(points[:3, labels.index(marker), :], dtype=np.float64).T
    unit = _c3d_unit(c3d, file)
    positions = _fill_gaps(positions * _unit_factor(unit), f"{file} marker {marker}")
    rate = float(c3d["parameters"]["POINT"]["RATE"]["value"][0])
    return _finish(positions, f"{file}#{marker}", rate_hz=rate)


def _c3d_header_frames(file: Path) -> int | None:
    """The frame count a C3D header announces (words 4-5: first and last frame), or None where the header
    cannot say (big-endian files, or more frames than its 16-bit field holds). ezc3d reads what is there."""
    import struct

    header = file.read_bytes()[:512]
    if len(header) < 512 or header[1] != 0x50:  # byte 2 is 0x50 in every C3D file
        return None
    first, last = struct.unpack("<HH", header[6:10])
    return last - first + 1 if 0 < first <= last < 65535 else None


def _bvh_parse_line(file: Any, line_number: int) -> tuple[int, list[str], tuple[Any, int, int, str]]:
    """bvhio's ``parseLine`` (the next non-blank line's tokens), raising at the end of the file instead of
    reading empty lines forever."""
    tokens: list[str] = []
    line = ""
    while not tokens:
        line_number += 1
        line = file.readline()
        if line == "":
            raise SyntaxError(f"the file ends early (line {line_number})")
        tokens = line.strip().split()
    return line_number, tokens, (file, line_number, len(line) - len(line.lstrip()) + len(tokens[0]), line)


def read_bvh(path: PathLike, joint: str = DEFAULT_JOINT, *, unit: LengthUnit = "cm", z_up: bool = True) -> Recording:
    """Read one joint's world position from a BVH file by forward kinematics (with bvhio).

    Args:
        path: the BVH file; ``.bvh.gz`` is decompressed on the fly.
        joint: the joint's name in the hierarchy.
        unit: the length unit of the file's offsets (BVH does not declare one; centimetres
            are the common choice, and the Bandai-Namco data use them).
        z_up: turn the BVH's y-up frame into the z-up frame used by marker data
            (x stays, y becomes -z, z becomes y).
    """
    return read_bvh_joints(path, (joint,), unit=unit, z_up=z_up)[joint]


def read_bvh_joints(
    path: PathLike, joints: Sequence[str], *, unit: LengthUnit = "cm", z_up: bool = True
) -> dict[str, Recording]:
    """Read several joints' world positions from one BVH file in one pass (arguments as :func:`read_bvh`).

    Returns:
        joint name -> its :class:`Recording` (mm), in the order of ``joints``.
    """
    with warnings.catch_warnings():
        # bvhio imports PyGLM under its old name; the warning is bvhio's business, not the user's.
        warnings.filterwarnings("ignore", message="Importing PyGLM", category=PendingDeprecationWarning)
        import bvhio
        import bvhio.lib.Parser

    bvhio.lib.Parser.parseLine = _bvh_parse_line  # bvhio's own loops forever at the end of a truncated file

    file = _existing(path)
    factor = _unit_factor(unit)
    with tempfile.TemporaryDirectory() as scratch:
        plain = file
        if file.suffix == ".gz":
            plain = Path(scratch) / file.stem
            with gzip.open(file, "rb") as packed, plain.open("wb") as unpacked:
                shutil.copyfileobj(packed, unpacked)
        try:
            root = bvhio.readAsHierarchy(str(plain))
        except Exception as error:  # bvhio raises a mix of errors for malformed files
            raise ValueError(f"{file}: cannot be read as BVH ({error})") from error
        frame_time = _bvh_frame_time(plain)
    targets = []
    for joint in joints:
        found = root.filter(joint)
        if not found:
            names = [j.Name for j, _, _ in root.layout()]
            raise ValueError(f"{file}: no joint {joint!r}; the hierarchy has {', '.join(names)}")
        targets.append(found[0])
    frames = len(root.Keyframes)
    positions = np.empty((len(joints), frames, 3))
    for frame in range(frames):
        root.loadPose(frame)
        for k, target in enumerate(targets):
            positions[k, frame] = tuple(target.PositionWorld)
    positions *= factor
    if z_up:
        positions = np.stack([positions[..., 0], -positions[..., 2], positions[..., 1]], axis=-1)
    return {joint: _finish(positions[k], f"{file}#{joint}", rate_hz=1.0 / frame_time) for k, joint in enumerate(joints)}


def _bvh_frame_time(path: Path) -> float:
    with path.open() as lines:
        for line in lines:
            if line.strip().lower().startswith("frame time:"):
                value = float(line.split(":", 1)[1])
                if value <= 0:
                    raise ValueError(f"{path}: Frame Time must be positive; got {value}")
                return value
    raise ValueError(f"{path}: no 'Frame Time:' line in the MOTION section")


def read_motion(
    path: PathLike,
    *,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    unit: LengthUnit | None = None,
    rate_hz: float | None = None,
) -> Recording:
    """Read a motion file of any supported format, chosen by its suffix.

    ``.csv``/``.txt`` → :func:`read_csv` (``unit`` default mm, needs a time column or
    ``rate_hz``); ``.log`` → :func:`read_vicon_log`; ``.c3d`` → :func:`read_c3d` (``marker``);
    ``.bvh`` or ``.bvh.gz`` → :func:`read_bvh` (``joint``, ``unit`` default cm).
    """
    file = Path(path)
    suffix = Path(file.stem).suffix if file.suffix == ".gz" else file.suffix
    kind = FORMATS.get(suffix.lower())
    if kind is None:
        raise ValueError(
            f"{file}: unknown motion format {suffix!r}; supported suffixes are {sorted(FORMATS)} (+ .bvh.gz)"
        )
    if not file.is_file():
        raise FileNotFoundError(f"motion file not found: {file}")
    try:
        if kind == "csv":
            return read_csv(file, unit=unit or "mm", rate_hz=rate_hz)
        if kind == "vicon":
            return read_vicon_log(file)
        if kind == "c3d":
            return read_c3d(file, marker=marker)
        return read_bvh(file, joint=joint, unit=unit or "cm")
    except (UnicodeDecodeError, EOFError, OSError, zlib.error, csv.Error) as error:  # junk, a truncated or bad .gz
        detail = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(f"{file}: not a readable {kind} motion file ({type(error).__name__}: {detail})") from error
    except ValueError as error:
        if str(file) in str(error):
            raise
        raise ValueError(f"{file}: {error}") from error
