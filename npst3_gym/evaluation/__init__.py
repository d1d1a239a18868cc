"""Objective evaluation: held-out metrics of policies against following the content and the optimiser
(:mod:`.metrics`), and studies of the loss itself (:mod:`.studies`). The public names of both are here."""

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
from npst3_gym.evaluation.studies import TRADEOFF_GRID, loss_tradeoff, velocity_variants

__all__ = [
    "HELD_OUT_SEED",
    "METHODS",
    "TRADEOFF_GRID",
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
    "loss_tradeoff",
    "recognition_rate",
    "reversal_rate",
    "run_evaluation",
    "velocity_variants",
    "write_evaluation",
]
