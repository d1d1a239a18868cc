"""The CPU profile (without the reward critic) for every env id
(``--conf-file npst3_gym.sb3.hyperparams.td3_cpu``); see td3.py (``CPU``)."""

from __future__ import annotations

from typing import Any

from npst3_gym.sb3.hyperparams.td3 import CPU, every_env

hyperparams: dict[str, dict[str, Any]] = every_env(CPU)
