"""The CPU profile (without the reward critic) for every env id
(``--conf-file npst3_gym.sb3.hyperparams.td3_cpu``); see td3.py (``CPU``)."""

from __future__ import annotations

from typing import Any

from npst3_gym.core.names import ENV_IDS
from npst3_gym.sb3.hyperparams.td3 import CPU

hyperparams: dict[str, dict[str, Any]] = {env_id: dict(CPU) for env_id in ENV_IDS}
