"""TensorBoard logging of the NPST3 loss terms during SB3 training.

``LossTermsCallback`` (name it in a zoo config: ``callback: npst3_gym.sb3.callbacks.LossTermsCallback``)
accumulates each env's ``info`` over an episode and, when it ends, records:

- ``npst3/<term>``: the episode's mean of each unweighted loss term (content, style, velocity,
  position, end_position; end_position is nonzero only at the last step, so its mean is 1/49 of it),
- ``npst3/weighted_<term>``: the episode sum of each weighted term (what the return is made of),
- ``npst3/episode_return``: the undiscounted return,
- ``npst3/end_error_mm`` and ``npst3/mean_position_error_mm``: content fidelity,
- ``npst3/tracking_error_mm``: the robots' mean tracking error.

SB3 averages the recorded values over the episodes between two log dumps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from npst3_gym.core.files import atomic_write
from npst3_gym.core.losses import TERMS, LossWeights
from npst3_gym.sb3.noise import HeldActionNoise, check_hold_steps


class LossTermsCallback(BaseCallback):
    """Per-episode means of the NPST3 loss terms, the return and the errors, for TensorBoard."""

    def __init__(self, verbose: int = 0) -> None:
        super().__init__(verbose)
        self._terms: list[list[np.ndarray]] = []
        self._returns: list[float] = []
        self._tracking: list[list[float]] = []
        self.episodes = 0

    def _on_training_start(self) -> None:
        count = self.training_env.num_envs
        self._terms = [[] for _ in range(count)]
        self._returns = [0.0] * count
        self._tracking = [[] for _ in range(count)]
        try:
            weights = self.training_env.get_attr("weights")[0]
        except (AttributeError, IndexError):  # not an NPST3 env underneath: the paper's weights
            weights = LossWeights()
        self._weights = (weights if isinstance(weights, LossWeights) else LossWeights()).as_array()

    def _on_step(self) -> bool:
        infos: list[dict[str, Any]] = self.locals.get("infos", [])
        dones = self.locals.get("dones", np.zeros(len(infos), dtype=bool))
        rewards = self.locals.get("rewards", np.zeros(len(infos)))
        for index, info in enumerate(infos):
            if "loss_terms" not in info:
                continue
            self._terms[index].append(np.array([info["loss_terms"][t] for t in TERMS]))
            self._returns[index] += float(rewards[index])
            if "tracking_error_mm" in info:
                self._tracking[index].append(float(info["tracking_error_mm"]))
            if dones[index]:
                self._record(index, info)
        return True

    def _record(self, index: int, info: dict[str, Any]) -> None:
        terms = np.stack(self._terms[index])
        for i, name in enumerate(TERMS):
            self.logger.record_mean(f"npst3/{name}", float(terms[:, i].mean()))
            self.logger.record_mean(f"npst3/weighted_{name}", float(self._weights[i] * terms[:, i].sum()))
        self.logger.record_mean("npst3/episode_return", self._returns[index])
        for key in ("end_error_mm", "mean_position_error_mm"):
            if key in info:
                self.logger.record_mean(f"npst3/{key}", float(info[key]))
        if self._tracking[index]:
            self.logger.record_mean("npst3/tracking_error_mm", float(np.mean(self._tracking[index])))
        self._terms[index], self._returns[index], self._tracking[index] = [], 0.0, []
        self.episodes += 1


#: What :class:`ResumeCheckpoints` writes in its folder.
RESUME_MODEL, RESUME_BUFFER, RESUME_STATE = "model.zip", "replay_buffer.pkl", "state.json"


class ResumeCheckpoints(BaseCallback):
    """Every ``every`` env steps, the model, its replay buffer and the step count, written atomically to ``folder``.

    What ``python -m npst3_gym.sb3.zoo train ... --resume RUN`` goes on from (a kill loses at most ``every``
    steps). Each write replaces the last: the replay buffer is pickled at its full ``buffer_size`` (about
    2.4 KB per transition with the NPST3 observation, so 480 MB for the CPU profile's 200,000).
    """

    def __init__(self, folder: str, every: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        if every <= 0:
            raise ValueError(f"every must be a positive number of env steps; got {every}")
        self.folder, self.every = folder, int(every)
        self._last = 0

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        # after the rollout's transitions are in the buffer (on_step comes before they are stored)
        if self.num_timesteps - self._last >= self.every:
            self.save()

    def save_if_new(self) -> None:
        """Write the checkpoint unless the last one is of the current step (the end of a run)."""
        if self.model is not None and (
            self.model.num_timesteps != self._last or not Path(self.folder, RESUME_STATE).is_file()
        ):
            self.save()

    def save(self) -> None:
        """Write the checkpoint now."""
        import json

        folder = Path(self.folder)
        folder.mkdir(parents=True, exist_ok=True)
        self._last = self.num_timesteps

        def replace(name: str, write: Any) -> None:
            atomic_write(folder / name, write)

        # The buffer first: a kill between the two leaves a model no newer than its buffer.
        if hasattr(self.model, "save_replay_buffer"):
            replace(RESUME_BUFFER, self.model.save_replay_buffer)
        replace(RESUME_MODEL, self.model.save)
        state = {"num_timesteps": int(self.num_timesteps)}
        replace(RESUME_STATE, lambda path: path.write_text(json.dumps(state) + "\n"))
        if self.verbose:
            print(f"resume checkpoint at {self.num_timesteps} steps in {folder}")


class RewardCriticSetup(BaseCallback):
    """Gives a reward critic (``NPST3Policy(reward_critic=True)``) the training env's style, encoder and loss
    weights before the first step; does nothing for other critics. Name it in a zoo config beside the others::

        callback:
        - npst3_gym.sb3.callbacks.LossTermsCallback
        - npst3_gym.sb3.callbacks.RewardCriticSetup
    """

    def _on_training_start(self) -> None:
        from npst3_gym.sb3.critics import configure_reward_critic

        configure_reward_critic(self.model, self.training_env)

    def _on_step(self) -> bool:
        return True


class HoldActionNoise(BaseCallback):
    """Holds the entry's Gaussian exploration noise (``noise_type: normal``, ``noise_std``) for ``hold_steps`` env
    steps before drawing the next (:class:`npst3_gym.sb3.noise.HeldActionNoise`); rl_zoo3 knows only per-step
    and Ornstein-Uhlenbeck noise, so the callback swaps the noise the zoo built before the first step::

        noise_type: normal
        noise_std: 0.1
        callback:
        - npst3_gym.sb3.callbacks.HoldActionNoise:
            hold_steps: 7
    """

    def __init__(self, hold_steps: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.hold_steps = check_hold_steps(hold_steps, "HoldActionNoise")

    def _on_training_start(self) -> None:
        from stable_baselines3.common.noise import NormalActionNoise, VectorizedActionNoise

        model: Any = self.model  # an off-policy model: it has action noise
        noise = getattr(model, "action_noise", None)
        envs = noise.n_envs if isinstance(noise, VectorizedActionNoise) else None
        base = noise.base_noise if isinstance(noise, VectorizedActionNoise) else noise
        if not isinstance(base, (NormalActionNoise, HeldActionNoise)):  # a resumed run holds a HeldActionNoise
            raise ValueError(
                "HoldActionNoise holds Gaussian exploration noise: give the entry noise_type: normal and a "
                f"noise_std > 0; the model's action noise is {noise!r}"
            )
        held = HeldActionNoise(base._mu, base._sigma, self.hold_steps)
        model.action_noise = held if envs is None else VectorizedActionNoise(held, envs)

    def _on_step(self) -> bool:
        return True
