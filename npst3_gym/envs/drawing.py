"""A tiny numpy rasteriser for the robot-free env: the content and generated paths in two views."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.motion import RT_MM

CONTENT_RGB = (40, 160, 60)
GENERATED_RGB = (220, 60, 40)
BACKGROUND_RGB = (250, 250, 250)
FRAME_RGB = (180, 180, 180)


def _draw_polyline(image: NDArray[np.uint8], points_px: NDArray[np.float64], rgb: tuple[int, int, int]) -> None:
    if len(points_px) == 0:
        return
    if len(points_px) == 1:
        dense = points_px
    else:
        steps = np.linspace(0.0, 1.0, 12)[:, None, None]
        dense = (points_px[:-1][None] * (1 - steps) + points_px[1:][None] * steps).reshape(-1, 2)
    height, width = image.shape[:2]
    for dx in (-1, 0, 1):  # 3-pixel-wide strokes
        for dy in (-1, 0, 1):
            cols = np.clip(np.round(dense[:, 0]).astype(int) + dx, 0, width - 1)
            rows = np.clip(np.round(dense[:, 1]).astype(int) + dy, 0, height - 1)
            image[rows, cols] = rgb


def draw_paths(
    width: int, height: int, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]
) -> NDArray[np.uint8]:
    """An RGB frame: left, the top view (x up the page, y to the left); right, the front view (y, z).

    Each panel shows the +-RT square; the content path is green, the generated path red.
    """
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = BACKGROUND_RGB
    panel = width // 2
    margin = 8
    size = min(panel, height) - 2 * margin

    def to_px(a: NDArray[np.float64], b: NDArray[np.float64], left: int) -> NDArray[np.float64]:
        # a to the right, b up the page, +-RT fills the square
        col = left + margin + (a / RT_MM + 1) / 2 * size
        row = margin + (1 - (b / RT_MM + 1) / 2) * size
        return np.stack([col, row], axis=1)

    for left in (0, panel):
        corners = np.array([[-RT_MM, -RT_MM], [RT_MM, -RT_MM], [RT_MM, RT_MM], [-RT_MM, RT_MM], [-RT_MM, -RT_MM]])
        _draw_polyline(image, to_px(corners[:, 0], corners[:, 1], left), FRAME_RGB)
    for path, rgb in ((np.asarray(content_mm), CONTENT_RGB), (np.asarray(generated_mm), GENERATED_RGB)):
        if path.size == 0:
            continue
        _draw_polyline(image, to_px(-path[:, 1], path[:, 0], 0), rgb)  # top view: y to the left, x up
        _draw_polyline(image, to_px(-path[:, 1], path[:, 2], panel), rgb)  # front view seen from the robot's front
    return image


def annotate(frame: NDArray[np.uint8], title: str) -> NDArray[np.uint8]:
    """The frame with a legend (content green, generated red) and a title in its top-left corner.

    Frames narrower than 160 px are returned as they are (no room for text).
    """
    height, width = frame.shape[:2]
    if width < 160 or height < 80:
        return frame
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(10, height // 28)
    try:
        from PIL import ImageFont

        font: object = ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow < 10.1: one small bitmap font
        font = None
    rows = [(title, (40, 40, 40)), ("content", CONTENT_RGB), ("generated", GENERATED_RGB)]
    box_width = 16 + size * 6
    draw.rectangle([2, 2, box_width, 10 + len(rows) * (size + 4)], fill=(255, 255, 255), outline=FRAME_RGB)
    for index, (text, rgb) in enumerate(rows):
        y = 6 + index * (size + 4)
        if index:
            draw.ellipse([8, y + 2, 8 + size - 4, y + size - 2], fill=rgb)
        draw.text((8 + (size if index else 0), y), text, fill=rgb if index else (40, 40, 40), font=font)  # type: ignore[arg-type]
    return np.asarray(image, dtype=np.uint8).copy()
