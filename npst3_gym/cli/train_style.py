"""The names of ``npst3-gym train-style`` at their old path, for scripts written before they moved to their layers:
the style window to :mod:`npst3_gym.motions.style_window`, the trainer to :mod:`npst3_gym.learn.train_style`, the
TD3 start helpers to :mod:`npst3_gym.sb3.policies`, recognition and the held-out gain to
:mod:`npst3_gym.evaluation.train_style`. Import them from there; the command's argument parsing is in
:mod:`npst3_gym.cli.main`."""

from __future__ import annotations

from npst3_gym.evaluation.train_style import held_out_gain, train_style
from npst3_gym.learn.train_style import METHODS, describe_budget
from npst3_gym.motions.style_window import StyleWindow, style_window

__all__ = ["METHODS", "StyleWindow", "describe_budget", "held_out_gain", "style_window", "train_style"]
