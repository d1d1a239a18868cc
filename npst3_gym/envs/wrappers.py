"""Wrappers for using the NPST3 envs from configuration files.

``EnvOptions`` sets the env's ``action_mode`` and ``time_feature`` after construction. A zoo config
names it as an ``env_wrapper`` (``npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual,
time_feature: true}``) rather than passing ``env_kwargs``: rl_zoo3 2.9 gives a config's
``env_kwargs`` to the training env only, so its evaluation env would have another observation
space (training stops at the first evaluation), while an ``env_wrapper`` reaches the training and
evaluation envs and those of ``enjoy`` and ``record_video``.

``RelativeToFollow`` gives the reward minus what following the content would have earned at that step
(a TD3 critic then learns only how much an action beats following, not each content's baseline), and
``FlatObservation`` makes the observation one Box (for TD3's ``n_steps``).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from npst3_gym._moved import normalise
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


class RelativeToFollow(gym.Wrapper[Any, Any, Any, Any]):
    """The reward minus the reward of following the content exactly at the same step.

    The baseline depends only on the content and the step, both in the observation, so every Q value of a
    state moves by the same amount and the best policy is unchanged; what the critic must learn shrinks
    from each content's whole return (spread across contents far wider than between actions) to how much
    an action beats following. An episode's return is then its gain in return over following (> 0: better
    than following). ``info["reward"]`` keeps the env's own reward. In a zoo config it comes after
    ``EnvOptions``.
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        core = env.unwrapped
        if not isinstance(core, NPST3Env):
            raise ValueError(f"RelativeToFollow wraps NPST3 envs only; got {type(core).__name__}")
        self._core = core
        self._baseline = np.zeros(0)
        self._step = 0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._baseline = self._core.follow_rewards()
        self._step = 0
        return observation, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        info["reward"] = float(reward)
        relative = float(reward) - float(self._baseline[self._step])
        self._step += 1
        return observation, relative, terminated, truncated, info


def entry_items(
    entry: Sequence[str | Mapping[str, Any]] | str | Mapping[str, Any] | None,
) -> list[str | Mapping[str, Any]]:
    """An rl_zoo3 config's ``env_wrapper`` or ``callback`` entry (None, a dotted class name, a one-key mapping
    ``{dotted name: keyword arguments}``, or a list of them) as a list of its items, in order; a dotted name of
    the flat layout (``npst3_gym.wrappers.EnvOptions``) is given its new path, with a DeprecationWarning."""
    if entry is None:
        return []
    items = [entry] if isinstance(entry, (str, Mapping)) else list(entry)
    return [
        normalise(item) if isinstance(item, str) else {normalise(str(k)): v for k, v in item.items()} for item in items
    ]


def wrapper_entries(
    env_wrapper: Sequence[str | Mapping[str, Any]] | str | Mapping[str, Any] | None,
) -> list[tuple[str, dict[str, Any]]]:
    """An rl_zoo3 config's ``env_wrapper`` entry (a dotted class name, a one-key mapping ``{dotted name: keyword
    arguments}``, or a list of them) as (name, keyword arguments) pairs, in order."""
    items = entry_items(env_wrapper)
    pairs: list[tuple[Any, Any]] = [
        (item, {}) if isinstance(item, str) else next(iter(dict(item).items())) for item in items
    ]
    return [(str(name), dict(kwargs or {})) for name, kwargs in pairs]


def apply_wrappers(
    env: gym.Env[Any, Any], env_wrapper: Sequence[str | Mapping[str, Any]] | str | None
) -> gym.Env[Any, Any]:
    """Wrap ``env`` as an rl_zoo3 config's ``env_wrapper`` entry says: a dotted class name, a one-key mapping
    ``{dotted name: keyword arguments}``, or a list of them (applied in order)."""
    for name, kwargs in wrapper_entries(env_wrapper):
        module, _, attribute = name.rpartition(".")
        try:
            wrapper = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError, ValueError):
            raise ValueError(f"env_wrapper names {name!r}, which is not an importable class (module.Class)") from None
        env = wrapper(env, **kwargs)
    return env
