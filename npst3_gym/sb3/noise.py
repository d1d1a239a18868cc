"""The exploration noise of a zoo TD3 entry, built as rl_zoo3 builds it (train-style's TD3 and the Optuna search)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.noise import ActionNoise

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


def check_hold_steps(hold_steps: Any, owner: str = "") -> int:
    """``hold_steps`` (env steps) as an int, or a ValueError naming ``owner`` when it is not a whole number >= 1."""
    if isinstance(hold_steps, bool) or not isinstance(hold_steps, (int, np.integer)) or hold_steps < 1:
        prefix = f"{owner}: " if owner else ""
        raise ValueError(f"{prefix}hold_steps must be a whole number of env steps >= 1; got {hold_steps!r}")
    return int(hold_steps)


class HeldActionNoise(ActionNoise):
    """Gaussian exploration noise drawn afresh every ``hold_steps`` steps and held in between; drawn afresh at
    each episode's start (SB3 calls :meth:`reset` when an episode ends).

    Per-step noise around the actor's action never improves on following calm or sad on the fidelity profile:
    their gain lies in steps coordinated over several samples, and a perturbation held over 3 to 16 steps
    improves on following in about half of the samples (research/chunk_noise.py). ``hold_steps`` 1 is SB3's
    ``NormalActionNoise``. Name it in a zoo config through :class:`npst3_gym.sb3.callbacks.HoldActionNoise`.
    """

    def __init__(self, mean: np.ndarray, sigma: np.ndarray, hold_steps: int) -> None:
        self.hold_steps = check_hold_steps(hold_steps)
        super().__init__()
        self._mu, self._sigma = np.asarray(mean, dtype=np.float64), np.asarray(sigma, dtype=np.float64)
        if self._mu.shape != self._sigma.shape or np.any(self._sigma < 0):
            raise ValueError("mean and sigma must have the same shape and sigma must be >= 0 (action units)")
        self.reset()

    def reset(self) -> None:
        """Restart the hold: the next call draws a new perturbation (SB3 calls it at an episode's end)."""
        self._steps = 0
        self._value = np.zeros_like(self._mu)

    def __call__(self) -> np.ndarray:
        if self._steps % self.hold_steps == 0:
            # NumPy's global generator, as SB3's NormalActionNoise: the model's seed makes a run repeatable
            self._value = np.random.normal(self._mu, self._sigma)  # noqa: NPY002
        self._steps += 1
        return self._value.astype(np.float32)

    def __repr__(self) -> str:
        return f"HeldActionNoise(mu={self._mu}, sigma={self._sigma}, hold_steps={self.hold_steps})"
