"""Execute a stylized motion on a simulated robot the way the paper did, and film it.

The paper stretched each 5-s, 50-point motion to 10 s and interpolated it to 500 points commanded
every 20 ms. :func:`playback` does that on the Panda or TEO body (PyBullet, DIRECT mode), records
the executed end-effector path, and optionally writes a video from the rgb_array renderer: MP4
when imageio with its ffmpeg plugin is installed, GIF (Pillow) otherwise or when the name ends in
``.gif``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.motion import RT_MM, validate_motion

if TYPE_CHECKING:
    from npst3_gym.envs.bodies.robot import RenderQuality

ROBOTS: tuple[str, ...] = ("panda", "teo")


@dataclass
class PlaybackResult:
    """What :func:`playback` commanded and what the robot did.

    Attributes:
        times_s: (P,) command times from the start (s).
        commanded_mm: (P, 3) the interpolated commanded points (motion frame, mm).
        executed_mm: (P, 3) the end effector after each command period (mm).
        tracking_error_mm: (P,) distance between the two.
        video: the video file written, or None.
    """

    times_s: NDArray[np.float64]
    commanded_mm: NDArray[np.float64]
    executed_mm: NDArray[np.float64]
    tracking_error_mm: NDArray[np.float64]
    video: Path | None = None


def interpolate(motion_mm: NDArray[np.float64], points: int) -> NDArray[np.float64]:
    """Linear interpolation of a motion (N, 3) to ``points`` samples over the same path (first and last kept)."""
    source = np.linspace(0.0, 1.0, len(motion_mm))
    target = np.linspace(0.0, 1.0, points)
    return np.stack([np.interp(target, source, motion_mm[:, axis]) for axis in range(3)], axis=1)


def playback(
    motion_mm: ArrayLike,
    robot: str = "panda",
    *,
    points: int = 500,
    period_s: float = 0.02,
    video: str | Path | None = None,
    fps: float = 12.5,
    width: int = 480,
    height: int = 360,
    render_quality: RenderQuality = "fast",
    progress: bool = False,
) -> PlaybackResult:
    """Play a motion (N >= 2, 3) in motion-frame mm on ``robot``: ``points`` commands every ``period_s``.

    With the defaults a 50-point, 5-s motion is stretched to 10 s (500 points x 20 ms). The arm
    settles at the motion's first point before the first command. ``video``: a ``.mp4``/``.gif``
    path for a film at ``fps`` frames per second of motion time (frames every 1/fps s). ``render_quality``:
    how the film draws the arm (``"fast"``: its collision geometry, about 3x the frames per second of ``"full"``,
    its visual meshes; docs/performance.md); the executed path is the same either way.
    """
    from tqdm.auto import tqdm

    from npst3_gym.envs.core import make_body

    if robot not in ROBOTS:
        raise ValueError(f"robot must be one of {list(ROBOTS)}; got {robot!r}")
    if not (isinstance(points, int) and points >= 2):
        raise ValueError(f"points must be an integer >= 2; got {points!r}")
    if not (isinstance(fps, (int, float)) and fps > 0):
        raise ValueError(f"fps must be a positive number; got {fps!r}")
    motion = validate_motion(motion_mm, name="motion_mm", min_samples=2, check_units=False)
    if float(np.max(np.abs(motion))) > RT_MM:
        raise ValueError(f"motion_mm leaves the +-{RT_MM:g} mm motion frame; scale it down first (fit_in_threshold)")
    commanded = interpolate(motion, points)
    body = make_body(robot, "rgb_array", render_quality=render_quality)
    frames: list[NDArray[np.uint8]] = []
    try:
        body.set_control_period(period_s)  # type: ignore[attr-defined]
        body.reset(commanded[0])
        frame_every = max(1, round(1.0 / (fps * period_s)))
        executed = np.empty_like(commanded)
        for index in tqdm(range(points), desc=f"playback on {robot}", unit="point", disable=not progress):
            executed[index] = body.execute(commanded[index])
            if video is not None and index % frame_every == 0:
                trail = executed[: index + 1 : max(1, points // len(motion))]
                frames.append(body.render(width, height, motion, trail))
    finally:
        body.close()
    written = write_video(frames, video, fps=fps) if video is not None else None
    errors = np.linalg.norm(executed - commanded, axis=1).astype(np.float64)
    times = np.arange(points, dtype=np.float64) * float(period_s)
    return PlaybackResult(times, commanded, executed, errors, written)


def write_video(frames: list[NDArray[np.uint8]], path: str | Path, *, fps: float) -> Path:
    """Write RGB frames (H, W, 3) as MP4 (imageio + ffmpeg) or GIF (Pillow); returns the file written.

    An ``.mp4`` path falls back to ``.gif`` beside it when no MP4 encoder is installed.
    """
    target = Path(path)
    if not frames:
        raise ValueError("no frames to write")
    if target.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"video must be a .mp4 or .gif file; got {target.name}")
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.suffix.lower() == ".mp4":
        try:
            import imageio.v2 as imageio
            import imageio_ffmpeg  # noqa: F401 - the MP4 encoder imageio needs

            with imageio.get_writer(target, fps=fps, codec="libx264", macro_block_size=8) as writer:
                for frame in frames:
                    writer.append_data(frame)  # type: ignore[attr-defined,unused-ignore]  # typed in newer imageio
            return target
        except ImportError:
            target = target.with_suffix(".gif")
    from PIL import Image

    images = [Image.fromarray(frame) for frame in frames]
    images[0].save(target, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    return target
