"""The exploration noise of a zoo TD3 entry, built as rl_zoo3 builds it (train-style's TD3 and the Optuna search)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: The exploration noises a zoo TD3 entry's ``noise_type`` names, as rl_zoo3 spells them: Gaussian noise drawn
#: afresh every step, or SB3's Ornstein-Uhlenbeck noise (its default theta 0.15 and dt 0.01: within a 49-step
#: episode a slow drift from 0, so successive actions are perturbed alike).
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def action_noise(noise_type: str, noise_std: float, n_actions: int = 3) -> Any:
    """SB3's action noise for a zoo entry's ``noise_type`` and ``noise_std`` (action units), built as rl_zoo3
    builds it (the std is the Ornstein-Uhlenbeck process's sigma)."""
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    mean, sigma = np.zeros(n_actions), noise_std * np.ones(n_actions)
    if noise_type == "normal":
        return NormalActionNoise(mean, sigma)
    if noise_type == "ornstein-uhlenbeck":
        return OrnsteinUhlenbeckActionNoise(mean, sigma)
    raise ValueError(f"noise_type must be one of {list(NOISE_TYPES)}; got {noise_type!r}")
