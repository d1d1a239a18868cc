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
