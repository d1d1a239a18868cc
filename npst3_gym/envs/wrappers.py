"""Wrappers for using the NPST3 envs from configuration files.

``EnvOptions`` sets the env's ``action_mode`` and ``time_feature`` after construction. A zoo config
names it as an ``env_wrapper`` (``npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual,
time_feature: true}``) rather than passing ``env_kwargs``: rl_zoo3 2.9 gives a config's
``env_kwargs`` to the training env only, so its evaluation env would have another observation
space (training stops at the first evaluation), while an ``env_wrapper`` reaches the training and
evaluation envs and those of ``enjoy`` and ``record_video``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from npst3_gym.envs.core import NPST3Env
from npst3_gym.envs.spaces import flat_observation_space, flatten_observation


class EnvOptions(gym.Wrapper[Any, Any, Any, Any]):
    """Set ``action_mode`` and/or ``time_feature`` of the wrapped NPST3 env (None keeps the env's)."""

    def __init__(
        self, env: gym.Env[Any, Any], action_mode: str | None = None, time_feature: bool | None = None
    ) -> None:
        super().__init__(env)
        core = env.unwrapped
        if not isinstance(core, NPST3Env):
            raise ValueError(f"EnvOptions wraps NPST3 envs only; got {type(core).__name__}")
        core.set_options(action_mode=action_mode, time_feature=time_feature)


class FlatObservation(gym.ObservationWrapper[Any, Any, Any]):
    """The NPST3 observation as one flat Box (content, generated, then ``step`` with the time feature), for
    SB3 features that need a Box, e.g. TD3's ``n_steps`` returns (its n-step replay buffer refuses Dict
    observations). :class:`~npst3_gym.sb3.policies.TwinConvExtractor` reads both layouts, and an actor
    trained on either has the same weights. In a zoo config it comes after ``EnvOptions``."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        core = env.unwrapped
        if not isinstance(core, NPST3Env):
            raise ValueError(f"FlatObservation wraps NPST3 envs only; got {type(core).__name__}")
        self.observation_space = flat_observation_space(core.time_feature)

    def observation(self, observation: Any) -> Any:
        return flatten_observation(observation)
