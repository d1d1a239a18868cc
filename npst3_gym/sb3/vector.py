"""A Gymnasium vector env as a Stable-Baselines3 ``VecEnv`` (SB3 2.x has no adapter of its own).

    from stable_baselines3 import TD3
    from stable_baselines3.common.vec_env import VecMonitor
    import gymnasium as gym
    from npst3_gym.sb3.vector import SB3VectorEnv

    envs = gym.make_vec("NPST3-Point-v0", num_envs=16, vectorization_mode="vector_entry_point")
    model = TD3("MultiInputPolicy", VecMonitor(SB3VectorEnv(envs)), train_freq=1, gradient_steps=1)

The adapter turns Gymnasium's next-step autoreset into SB3's same-step one: when a sub-env's
episode ends, its ``info`` gets ``terminal_observation`` and ``TimeLimit.truncated`` and the
returned observation is already the next episode's (the vector env is reset at once; for
sub-envs ending alone it passes ``options={"reset_mask": done}``, Gymnasium >= 1.1). Infos are
one dict per sub-env, as SB3 callbacks read them (``loss_terms`` as a dict of floats).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn


def _per_env(infos: dict[str, Any], index: int) -> dict[str, Any]:
    """Sub-env ``index``'s entries of a Gymnasium vector ``infos`` (``_key`` masks respected), as Python values."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        if mask is not None and not mask[index]:
            continue
        item = _per_env(value, index) if isinstance(value, dict) else value[index]
        out[key] = item.item() if isinstance(item, np.generic) else item
    return out


def _observation_of(observation: Any, index: int) -> Any:
    """Sub-env ``index``'s observation (a copy) of a batched Box or Dict observation."""
    if isinstance(observation, dict):
        return {key: value[index].copy() for key, value in observation.items()}
    return observation[index].copy()


class SB3VectorEnv(VecEnv):
    """A Gymnasium :class:`~gymnasium.vector.VectorEnv` with next-step autoreset, as an SB3 ``VecEnv``.

    Args:
        env: the vector env, e.g. ``gymnasium.make_vec("NPST3-Point-v0", num_envs=N)``.

    ``get_attr`` / ``set_attr`` / ``env_method`` reach the vector env itself (one object for all
    sub-envs): ``env_method("set_options", action_mode="residual")`` changes every sub-env.
    """

    def __init__(self, env: gym.vector.VectorEnv[Any, Any, Any]) -> None:
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if AutoresetMode(mode) != AutoresetMode.NEXT_STEP:
            raise ValueError(f"SB3VectorEnv needs a vector env with next-step autoreset; this one has {mode}")
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.metadata = env.metadata
        self._actions: np.ndarray = np.zeros(0)

    def reset(self) -> VecEnvObs:
        seeds: Any = None if all(seed is None for seed in self._seeds) else list(self._seeds)  # one per sub-env
        options = next((options for options in self._options if options), None)  # the vector env takes one set
        observation, infos = self.env.reset(seed=seeds, options=options)
        self.reset_infos = [_per_env(infos, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return observation

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        observation, rewards, terminated, truncated, infos = self.env.step(self._actions)
        done = np.logical_or(terminated, truncated)
        per_env = [_per_env(infos, i) for i in range(self.num_envs)]
        for i, info in enumerate(per_env):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if done.any():
            ended = [int(i) for i in np.flatnonzero(done)]
            for i in ended:
                per_env[i]["terminal_observation"] = _observation_of(observation, i)
            options = None if done.all() else {"reset_mask": done}
            fresh, reset_infos = self.env.reset(options=options)
            if isinstance(observation, dict):
                for key in observation:
                    observation[key][done] = fresh[key][done]
            else:
                observation[done] = fresh[done]
            for i in ended:
                self.reset_infos[i] = _per_env(reset_infos, i)
        return observation, np.asarray(rewards, dtype=np.float32), done, per_env

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)  # once: one env holds them all
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
