"""Studies of the loss itself with the direct optimiser: what the faithful and the paper-text velocity
terms ask for, and what each refinement training loss trades (research/results/policies.md shows both)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.losses import LossOptions
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.envs.episodes import window_returns
from npst3_gym.evaluation.metrics import demo_classifier, recognition_rate, reversal_rate
from npst3_gym.motions.styles import load_style


def velocity_variants(
    contents: Mapping[str, NDArray[np.float64]],
    styles: Sequence[str],
    *,
    iterations: int = OPTIMIZE_ITERATIONS,
    encoder: Any = None,
    classifier: Any = None,
) -> Any:
    """Direct optimisation under the faithful (absolute per-axis) and the paper-text (signed) velocity term:
    per style and variant, the recognition rate, the reversal rate and the end-point error (pandas).
    ``classifier``: a fitted style classifier (default: :func:`demo_classifier`'s)."""
    import pandas as pd

    from npst3_gym.learn.optimize import optimize_windows

    if classifier is None:
        classifier, _ = demo_classifier()
    stacked = np.stack(list(contents.values()))
    rows = []
    for style in styles:
        for variant in ("absolute", "signed"):
            motions = optimize_windows(
                stacked,
                load_style(style),
                encoder=encoder,
                iterations=iterations,
                options=LossOptions(velocity=variant),
            ).generated_mm
            rows.append(
                {
                    "style": style,
                    "velocity term": "faithful (absolute)" if variant == "absolute" else "paper text (signed)",
                    "recognised": recognition_rate(classifier, motions, stacked, style),
                    "reversal_rate": reversal_rate(motions, stacked),
                    "end_error_mm": float(np.linalg.norm(motions[:, -1] - stacked[:, -1], axis=-1).mean()),
                }
            )
    return pd.DataFrame(rows)


#: The training losses :func:`loss_tradeoff` compares: (signed-velocity share, jerk weight) pairs.
TRADEOFF_GRID: tuple[tuple[float, float], ...] = (
    (0.0, 0.0),
    (0.0, 0.3),
    (0.0, 1.0),
    (0.0, 3.0),
    (0.0, 10.0),
    (0.25, 0.0),
    (0.25, 1.0),
    (0.5, 0.0),
    (1.0, 0.0),
)


def loss_tradeoff(
    contents_mm: NDArray[np.float64],
    styles: Sequence[str],
    grid: Sequence[tuple[float, float]] = TRADEOFF_GRID,
    *,
    iterations: int = 80,
    encoder: Any = None,
    classifier: Any = None,
) -> Any:
    """What each refinement training loss asks for: direct optimisation of windows (B, 50, 3) mm under the
    training loss of each (signed share, jerk weight) of ``grid`` (:func:`npst3_gym.learn.refine.training_losses`),
    judged on the faithful reward. Per style and pair (pandas): the gain over follow relative to the
    faithful optimum, the recognition rate, the reversal rate and the mean deviation jerk."""
    import pandas as pd
    import torch

    from npst3_gym.encoder import load_encoder
    from npst3_gym.learn.optimize import optimize_windows
    from npst3_gym.learn.refine import RefineSettings, deviation_jerk, training_losses

    if classifier is None:
        classifier, _ = demo_classifier()
    model = load_encoder(encoder)
    contents = np.asarray(contents_mm, dtype=np.float64)
    content_tensor = torch.as_tensor(contents, dtype=torch.float32)
    rows = []
    for style in styles:
        style_mm = load_style(style)
        style_tensor = torch.as_tensor(style_mm, dtype=torch.float32)[None]

        def mean_return(motions: NDArray[np.float64], style_mm: NDArray[np.float64] = style_mm) -> float:
            return float(window_returns(motions, contents, style_mm, model, LossOptions()).mean())

        follow = mean_return(contents)
        best = optimize_windows(contents, style_mm, encoder=model, iterations=iterations).generated_mm
        optimum = mean_return(best)
        for signed_share, jerk_weight in grid:
            settings = RefineSettings(signed_share=signed_share, jerk_weight=jerk_weight)
            if (signed_share, jerk_weight) == (0.0, 0.0):  # the faithful loss: its optimum is ``best``
                motions = best
            else:
                objective = training_losses(model, content_tensor, style_tensor, settings)
                motions = optimize_windows(
                    contents, style_mm, encoder=model, iterations=iterations, objective=objective
                ).generated_mm
            jerk = deviation_jerk(torch.as_tensor(motions), torch.as_tensor(contents))
            rows.append(
                {
                    "style": style,
                    "signed_share": signed_share,
                    "jerk_weight": jerk_weight,
                    "gain": (mean_return(motions) - follow) / (optimum - follow),
                    "recognised": recognition_rate(classifier, motions, contents, style),
                    "reversal_rate": reversal_rate(motions, contents),
                    "deviation_jerk": float(jerk.mean()),
                }
            )
    return pd.DataFrame(rows)
