"""Frames per second of the robot's rgb_array render (the demo's videos), before and after, in the same run.

Usage (from the project root):

    .venv/bin/python -m benchmarks.render_speed          # prints the figures and updates docs/performance.md

The frame is the demo's: Panda, 480 x 360, the 50-point content and a 20-point trail. *Before* is the
renderer as it was (kept here as the reference): a floor of 100 thin boxes, each its own body, the Panda's
visual meshes, and PyBullet's TINY renderer with a segmentation mask. *After* is what the demo's videos use
now (:func:`npst3_gym.stylize.playback.playback`'s ``render_quality="fast"``): the arm drawn with its
collision geometry, the floor drawn once per frame size (TINY) or as one body (EGL), the legend drawn once
and pasted, no segmentation mask,
``renderer="auto"`` (PyBullet's EGL plugin where the machine has a GPU OpenGL, TINY elsewhere). The rows
between show each part alone. The ways alternate, median of ``--repeats``; the TINY frames of before and
of after with ``render_quality="full"`` must be the same pixels.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy: its BLAS reads it once

import argparse
import platform
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from benchmarks.env_speed import _write_section, alternating_medians
from npst3_gym.envs.bodies.robot import PANDA_FINGERS_M, PANDA_HOME, Renderer, RenderQuality, RobotBody

ROOT = Path(__file__).resolve().parents[1]
HEADING = "## Robot frames (rgb_array render)"
WIDTH, HEIGHT = 480, 360
#: Issue 26: at least 3x the frames per second of before, in the same run.
TARGET_RATIO = 3.0


class BeforeBody(RobotBody):
    """The render as it was before issue 26: 100 floor bodies and TINY with a segmentation mask."""

    def _add_floor(self) -> None:
        p, client = self._p, self._client
        tile = 0.25
        links = range(-1, p.getNumJoints(self._robot, physicsClientId=client))
        floor_z = min(p.getAABB(self._robot, link, physicsClientId=client)[0][2] for link in links)
        shades = [
            p.createVisualShape(
                p.GEOM_BOX, halfExtents=[tile / 2, tile / 2, 0.002], rgbaColor=rgba, physicsClientId=client
            )
            for rgba in ([0.82, 0.82, 0.80, 1], [0.70, 0.70, 0.68, 1])
        ]
        for i in range(-4, 6):
            for j in range(-5, 5):
                centre = [self._base_m[0] + (i + 0.5) * tile, self._base_m[1] + (j + 0.5) * tile, floor_z - 0.002]
                self._floor.append(
                    p.createMultiBody(
                        baseMass=0,
                        baseVisualShapeIndex=shades[(i + j) % 2],
                        basePosition=centre,
                        physicsClientId=client,
                    )
                )

    def render(
        self, width: int, height: int, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]
    ) -> NDArray[np.uint8]:
        from npst3_gym.envs.drawing import draw_legend

        p, client = self._p, self._client
        if not self._floor:
            self._add_floor()
        self._place_markers(content_mm, generated_mm)
        distance, yaw, pitch = self.camera
        target = (1 - self.camera_aim) * self._base_m + self.camera_aim * np.asarray(self.home_ee_m)
        view = p.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch, 0.0, 2, physicsClientId=client)
        projection = p.computeProjectionMatrixFOV(45.0, width / height, 0.05, 10.0, physicsClientId=client)
        image = p.getCameraImage(width, height, view, projection, renderer=p.ER_TINY_RENDERER, physicsClientId=client)
        frame = np.asarray(image[2], dtype=np.uint8).reshape(height, width, 4)[..., :3].copy()
        return draw_legend(frame, self.name)  # the legend drawn each frame, as it was


def panda(cls: type[RobotBody], renderer: Renderer, render_quality: RenderQuality = "full") -> RobotBody:
    """The demo's Panda (:func:`panda_body`'s settings) as ``cls``."""
    return cls(
        "franka_panda/panda.urdf",
        "panda_grasptarget",
        PANDA_HOME,
        1.0,
        held_joints={9: PANDA_FINGERS_M, 10: PANDA_FINGERS_M},
        name="panda",
        camera=(1.6, 50.0, -22.0),
        renderer=renderer,
        render_quality=render_quality,
    )


def frames_per_second(
    body: RobotBody, frames: int, size: tuple[int, int] = (WIDTH, HEIGHT)
) -> tuple[float, NDArray[np.uint8]]:
    """Frames/s of ``frames`` renders of the demo's frame (``size``: width, height px), and the last frame."""
    content = np.zeros((50, 3))
    content[:, 0] = np.linspace(-150.0, 150.0, 50)
    content[:, 2] = 60.0 * np.sin(np.linspace(0.0, 2 * np.pi, 50))
    frame = body.render(*size, content, content[:20])  # the first frame draws the floor: not timed
    started = time.perf_counter()
    for _ in range(frames):
        frame = body.render(*size, content, content[:20])
    return frames / (time.perf_counter() - started), frame


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=10, help="frames per repeat")
    parser.add_argument("--repeats", type=int, default=3, help="alternating repeats (median reported)")
    parser.add_argument("--machine-note", default="", help="a sentence on the machine's load, for the report")
    parser.add_argument("--out", default=str(ROOT / "docs" / "performance.md"))
    args = parser.parse_args()
    load = os.getloadavg()[0]
    bodies = {
        "before: 100 floor bodies, full meshes, TINY": panda(BeforeBody, "tiny"),
        "floor and legend drawn once, full meshes, TINY": panda(RobotBody, "tiny", "full"),
        "floor and legend drawn once, fast meshes, TINY": panda(RobotBody, "tiny", "fast"),
        "after: fast meshes, auto (the demo's videos)": panda(RobotBody, "auto", "fast"),
        "(diagnostic) fast meshes, TINY, 320 × 240": panda(RobotBody, "tiny", "fast"),
    }
    egl = bodies["after: fast meshes, auto (the demo's videos)"]._hardware_gl
    if not egl:  # auto fell back to TINY: the same way twice
        bodies.pop("after: fast meshes, auto (the demo's videos)").close()
    sizes = {name: (320, 240) if "320" in name else (WIDTH, HEIGHT) for name in bodies}
    ways = {
        name: (lambda body=body, size=sizes[name]: frames_per_second(body, args.frames, size))
        for name, body in bodies.items()
    }
    rates, frames = alternating_medians(ways, args.repeats)
    for body in bodies.values():
        body.close()
    before, fast = rates[0], rates[2]
    after = rates[3] if egl else fast
    same = bool(np.array_equal(frames[0], frames[1]))
    names = list(bodies)
    rows = [
        f"| {name} | {rate:.1f} | {1000 / rate:.0f} | {rate / before:.2f}× |"
        for name, rate in zip(names, rates, strict=True)
    ]
    ratio = after / before
    print(
        f"before {before:.1f} frames/s, after {after:.1f} frames/s ({'EGL' if egl else 'TINY'}, fast meshes), "
        f"ratio {ratio:.2f}, before and after-full TINY frames identical: {same}, load average {load:.2f}"
    )
    lines = [
        HEADING,
        "",
        "Generated by `.venv/bin/python -m benchmarks.render_speed` (Panda, the demo's 480 × 360 frame with the",
        f"content and a trail, {args.frames} frames per repeat, median of {args.repeats} alternating repeats; do not",
        "edit by hand). Before: the floor as 100 bodies, the Panda's visual meshes (about 120,000 triangles) and",
        "TINY with a segmentation mask (kept in the benchmark as the reference). After: what the demo's videos use,",
        "`playback(render_quality='fast')`: the arm drawn with its collision geometry (about 3,400 triangles, the",
        "same silhouette in plain white), the floor drawn once per frame size and laid under each frame by depth",
        "(TINY; one body under EGL), the legend drawn once and pasted, no segmentation mask, `renderer='auto'` (EGL",
        "where a GPU OpenGL exists, TINY elsewhere). The rows between show each part alone.",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, OpenGL on a "
        f"GPU: {'yes (EGL)' if egl else 'no (auto draws with TINY)'}, load average {load:.1f} when it started."
        f"{' ' + args.machine_note if args.machine_note else ''}",
        "",
        "| render | frames/s | ms per frame | / before |",
        "| --- | ---: | ---: | ---: |",
        *rows,
        "",
        f"After / before: **{ratio:.2f}×**. Target (issue 26): ≥ {TARGET_RATIO:g}× in the same run: "
        f"{'met' if ratio >= TARGET_RATIO else 'not met'} here. The TINY frames of before and of the floor and legend"
        f" drawn once with the full meshes are {'the same pixels' if same else 'NOT the same pixels'}: drawing them"
        " once changes no pixel, only the time (the floor covers most of the frame's pixels, and Pillow's text is"
        " slow). The fast meshes change the picture (no dark joint caps, the URDF's white), not the physics: the arm"
        " moves the same (tests/test_render.py). TINY's time grows with the pixels (the 320 × 240 row); the videos"
        " keep 480 × 360, where the arm and its path are clear. `render_quality='full'` keeps the visual meshes.",
    ]
    section = "\n".join(lines) + "\n"
    _write_section(Path(args.out), HEADING, section)
    print(section)
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
