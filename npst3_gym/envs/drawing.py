"""A tiny numpy rasteriser for the robot-free env: the content and generated paths in two views."""

from __future__ import annotations

import functools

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


def draw_legend(frame: NDArray[np.uint8], title: str) -> NDArray[np.uint8]:
    """The frame with a legend (content green, generated red) and a title in its top-left corner, drawn with
    Pillow (about 6 ms a 480 x 360 frame: :func:`annotate` pastes the same pixels, drawn once).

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


@functools.lru_cache(maxsize=16)
def _legend(title: str, width: int, height: int) -> tuple[NDArray[np.bool_], NDArray[np.uint8]] | None:
    """Where :func:`draw_legend` paints on a ``width`` x ``height`` frame and what, or None where what it paints
    depends on the frame below (text antialiased over the picture): found by drawing it on black and on white."""
    black = draw_legend(np.zeros((height, width, 3), dtype=np.uint8), title)
    white = draw_legend(np.full((height, width, 3), 255, dtype=np.uint8), title)
    painted = (black != 0).any(axis=2) | (white != 255).any(axis=2)
    if not painted.any() or not np.array_equal(black[painted], white[painted]):
        return None
    bottom, right = (int(extent.max()) + 1 for extent in np.nonzero(painted))  # the legend's corner
    mask, pixels = painted[:bottom, :right].copy(), black[:bottom, :right].copy()
    mask.setflags(write=False)
    pixels.setflags(write=False)
    return mask, pixels


def annotate(frame: NDArray[np.uint8], title: str) -> NDArray[np.uint8]:
    """The frame with a legend (content green, generated red) and a title in its top-left corner: the pixels of
    :func:`draw_legend`, drawn once per title and frame size and pasted (a new array; ``frame`` is kept).

    Frames narrower than 160 px are returned as they are (no room for text).
    """
    height, width = frame.shape[:2]
    if width < 160 or height < 80:
        return frame
    legend = _legend(title, width, height)
    if legend is None:
        return draw_legend(frame, title)
    mask, pixels = legend
    out = np.array(frame, dtype=np.uint8, order="C")
    corner = out[: mask.shape[0], : mask.shape[1]]
    corner[mask] = pixels[mask]
    return out
