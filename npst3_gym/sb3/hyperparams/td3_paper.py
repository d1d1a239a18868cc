"""The paper's TD3 settings for every env id (``--conf-file npst3_gym.sb3.hyperparams.td3_paper``); see td3.py."""

from __future__ import annotations

from typing import Any

from npst3_gym.sb3.hyperparams.td3 import PAPER, every_env

hyperparams: dict[str, dict[str, Any]] = every_env(PAPER)
