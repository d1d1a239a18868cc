"""3-D trajectory figures like the paper's Figs 3 and 4 (matplotlib, Agg: no display needed).

Positions are motion-frame mm. Each function returns a matplotlib Figure; :func:`save` writes a PNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

STYLE_COLOURS: dict[str, str] = {"angry": "tab:red", "happy": "tab:orange", "calm": "tab:green", "sad": "tab:blue"}


def _colour(style: str) -> str:
    """A style's colour; the paper's human styles share their emotion's."""
    return STYLE_COLOURS.get(style.removeprefix("paper-"), "tab:purple")


def _figure(panels: int, size: float = 3.6) -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    figure = plt.figure(figsize=(size * panels, size + 0.4), layout="constrained")
    return figure, [figure.add_subplot(1, panels, k + 1, projection="3d") for k in range(panels)]


def _axes_style(axes: Any, title: str, motions: list[NDArray[np.float64]]) -> None:
    stacked = np.vstack(motions)
    centre = (stacked.max(axis=0) + stacked.min(axis=0)) / 2
    half = max(float((stacked.max(axis=0) - stacked.min(axis=0)).max()) / 2, 10.0) * 1.05
    axes.set_xlim(centre[0] - half, centre[0] + half)
    axes.set_ylim(centre[1] - half, centre[1] + half)
    axes.set_zlim(centre[2] - half, centre[2] + half)
    axes.set_xlabel("x (mm)")
    axes.set_ylabel("y (mm)")
    axes.set_zlabel("z (mm)", labelpad=2)
    axes.set_box_aspect(None, zoom=0.86)  # room for the z label, which a 3-D axes box otherwise clips
    axes.set_title(title)


def plot_styles(styles: Mapping[str, NDArray[np.float64]]) -> Any:
    """Fig. 3: one 3-D panel per style window (name -> (50, 3) mm), start marked."""
    figure, axes = _figure(len(styles))
    for ax, (name, motion) in zip(axes, styles.items(), strict=True):
        colour = _colour(name)
        ax.plot(*motion.T, color=colour, lw=1.6)
        ax.scatter(*motion[0], color="black", s=12)
        _axes_style(ax, name, [motion])
    return figure


def plot_stylized(content: NDArray[np.float64], stylized: Mapping[str, NDArray[np.float64]], title: str = "") -> Any:
    """Fig. 4: the content (grey, dashed) against each stylized motion, one 3-D panel per style."""
    figure, axes = _figure(len(stylized))
    for ax, (name, motion) in zip(axes, stylized.items(), strict=True):
        ax.plot(*content.T, color="0.45", lw=1.2, ls="--", label="content")
        ax.plot(*motion.T, color=_colour(name), lw=1.6, label=name)
        ax.scatter(*content[0], color="black", s=12)
        _axes_style(ax, name, [content, motion])
        ax.legend(loc="upper left", fontsize=8)
    if title:
        figure.suptitle(title)
    return figure


def save(figure: Any, path: str | Path, dpi: int = 110) -> Path:
    """Write a figure as PNG (folders created) and close it; returns the path."""
    import matplotlib.pyplot as plt

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(target, dpi=dpi, bbox_inches="tight", pad_inches=0.25)
    plt.close(figure)
    return target
