"""``npst3-gym train-style`` as a function: the trainer (:mod:`npst3_gym.learn.train_style`) with the style
classifier's recognition of the result, and the held-out gain of a trained policy."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike
from npst3_gym.learn import train_style as trainer
from npst3_gym.motions.style_window import StyleWindow
from npst3_gym.motions.styles import list_styles


def recognise_style(
    name: str, chosen: StyleWindow, motions: NDArray[np.float64], contents: NDArray[np.float64]
) -> tuple[float, float]:
    """The fraction of ``motions`` (stylized ``contents``, mm) the demo classifier recognises as ``name``, and the
    classifier's cross-validated accuracy: a bundled style is judged by its family's classifier, a new one is
    learned beside the synthetic four from its demo's windows (:meth:`StyleWindow.classifier_windows`)."""
    from npst3_gym.evaluation import demo_classifier, recognition_rate

    family = "paper" if name in list_styles("paper") else "synthetic"
    extra = None if name in list_styles() else {name: chosen.classifier_windows()}
    classifier, accuracy = demo_classifier(extra=extra, family=family)
    return recognition_rate(classifier, motions, contents, name), accuracy


def train_style(demo: PathLike, name: str, *, out: PathLike, **options: Any) -> Path:
    """Train a style policy for ``demo`` into ``out`` and judge its recognition; returns the actor file.

    ``options``: those of :func:`npst3_gym.learn.train_style.train_style` (window, method, minutes, steps, resume,
    force, ...), whose docstring gives them with their units."""
    return trainer.train_style(demo, name, out=out, recognise=recognise_style, **options)


def held_out_gain(
    policy: Any,
    style_mm: NDArray[np.float64],
    *,
    random: int = 20,
    robot: str = "point",
    planned: NDArray[np.float64] | None = None,
    profile: str | None = None,
) -> float:
    """The policy's gain over following the content on the held-out contents, on one body.

    ``policy``: what :func:`~npst3_gym.sb3.style_policy.load_policy` takes (an actor file, a train-style folder,
    an SB3 zip, a loaded StylePolicy). ``robot``: the body that runs follow, the policy and the optimiser's motion
    (``point``, the kinematic body, or ``panda``/``teo``, which track the commanded points); the gain is
    (policy − follow) / (optimise − follow) of the three mean returns on that body. ``planned``: the direct
    optimiser's motions (C, 50, 3) mm for ``held_out_contents(random=random)`` if already computed (a curve of
    checkpoints computes them once) under ``profile``, the loss profile of every return (default: the policy's own,
    its card's or its zoo run's ``env_kwargs``)."""
    import pandas as pd

    from npst3_gym.evaluation import evaluate_style, gain_table, held_out_contents

    source = policy if not isinstance(policy, (str, os.PathLike)) else str(policy)
    contents = held_out_contents(random=random)
    episodes = evaluate_style(
        "style", source, contents, style_mm=style_mm, robots=(robot,), planned=planned, profile=profile
    )
    return float(gain_table(pd.DataFrame([e.row() for e in episodes]))["gain"].iloc[0])


__all__ = ["held_out_gain", "recognise_style", "train_style"]
