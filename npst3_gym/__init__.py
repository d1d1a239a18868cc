"""npst3-gym: Neural Policy Style Transfer with TD3 (NPST3) for Gymnasium and Stable-Baselines3.

Importing the package is cheap: torch, pybullet and the readers are imported only by the
modules that need them (:mod:`npst3_gym.encoder`, the environments, ...).
"""

from npst3_gym.motion import ACTION_BOUND_MM, EPISODE_STEPS, RATE_HZ, RT_MM, WINDOW_SAMPLES

__version__ = "0.1.0"

__all__ = ["ACTION_BOUND_MM", "EPISODE_STEPS", "RATE_HZ", "RT_MM", "WINDOW_SAMPLES", "__version__"]
