"""The scores of the main job (``npst3-gym demo``): follow and a naive overlay, under the faithful reward."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.losses import TERMS, LossWeights, reward
from npst3_gym.envs.episodes import window_terms
from npst3_gym.motions.styles import list_styles, load_style
from npst3_gym.stylize.overlay import style_overlay


def demo_scores(
    content_mm: NDArray[np.float64], encoder: Any
) -> tuple[list[dict[str, float | str]], dict[str, NDArray[np.float64]]]:
    """For each synthetic bundled style, the episode sums of the weighted terms, the return and the end error (mm)
    of following ``content_mm`` (50, 3) and of :func:`~npst3_gym.stylize.overlay.style_overlay`; returns the rows
    and every motion by name (the content, each style, each scored motion), (50, 3) mm."""
    weights = LossWeights().as_array()
    rows: list[dict[str, float | str]] = []
    motions = {"content": content_mm}
    for name in list_styles("synthetic"):
        style = load_style(name)
        motions[f"style_{name}"] = style
        for label, generated in (("follow", content_mm), ("overlay", style_overlay(content_mm, style))):
            terms = window_terms(generated, content_mm, style, encoder)
            row: dict[str, float | str] = {"style": name, "motion": label}
            row.update({f"{term}_weighted": float(weights[i] * terms[:, i].sum()) for i, term in enumerate(TERMS)})
            row["return"] = float(reward(terms).sum())
            row["end_error_mm"] = float(np.linalg.norm(generated[-1] - content_mm[-1]))
            rows.append(row)
            motions[f"{label}_{name}"] = generated
    return rows, motions
