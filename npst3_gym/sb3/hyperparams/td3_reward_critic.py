"""The CPU profile with the reward critic, for every env id
(``--conf-file npst3_gym.sb3.hyperparams.td3_reward_critic``); see td3.py (``REWARD_CRITIC``)."""

from __future__ import annotations

from typing import Any

from npst3_gym.sb3.hyperparams.td3 import REWARD_CRITIC, every_env

hyperparams: dict[str, dict[str, Any]] = every_env(REWARD_CRITIC)
