"""The CPU profile with the TD3 study's critic levers, for every env id
(``--conf-file npst3_gym.sb3.hyperparams.td3_loss_features``); see td3.py (``LOSS_FEATURES``)."""

from __future__ import annotations

from typing import Any

from npst3_gym.sb3.hyperparams.td3 import LOSS_FEATURES, every_env

hyperparams: dict[str, dict[str, Any]] = every_env(LOSS_FEATURES)
