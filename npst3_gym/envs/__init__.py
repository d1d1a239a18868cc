"""The NPST3 Gymnasium environments (one env core, several bodies)."""

from npst3_gym.envs.core import NPST3Env, NPST3PandaEnv, NPST3PointEnv, NPST3TeoEnv

__all__ = ["NPST3Env", "NPST3PandaEnv", "NPST3PointEnv", "NPST3TeoEnv"]
