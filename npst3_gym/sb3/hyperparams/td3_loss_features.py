"""The CPU profile with the TD3 study's critic levers, for every env id
(``--conf-file npst3_gym.sb3.hyperparams.td3_loss_features``); see td3.py (``LOSS_FEATURES``)."""

from __future__ import annotations

from typing import Any

from npst3_gym.core.names import ENV_IDS
from npst3_gym.sb3.hyperparams.td3 import LOSS_FEATURES

hyperparams: dict[str, dict[str, Any]] = {env_id: dict(LOSS_FEATURES) for env_id in ENV_IDS}
