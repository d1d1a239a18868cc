"""Objective evaluation: held-out metrics of policies against following the content and the optimiser
(:mod:`.metrics`; the public names are here). The studies of the loss itself live beside the product, in
``research/studies.py``."""

from npst3_gym.core.content import HELD_OUT_SEED
from npst3_gym.evaluation.metrics import (
    METHODS,
    Episode,
    EvaluationResult,
    compare_policies,
    confusion,
    demo_classifier,
    demo_windows,
    deviation,
    evaluate_style,
    gain_table,
    held_out_contents,
    recognition_rate,
    reversal_rate,
    run_evaluation,
    write_evaluation,
)

__all__ = [
    "HELD_OUT_SEED",
    "METHODS",
    "Episode",
    "EvaluationResult",
    "compare_policies",
    "confusion",
    "demo_classifier",
    "demo_windows",
    "deviation",
    "evaluate_style",
    "gain_table",
    "held_out_contents",
    "recognition_rate",
    "reversal_rate",
    "run_evaluation",
    "write_evaluation",
]
