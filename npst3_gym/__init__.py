"""npst3-gym: Neural Policy Style Transfer with TD3 (NPST3) for Gymnasium and Stable-Baselines3.

Importing the package is cheap: torch, pybullet and the readers are imported only by the
modules that need them (:mod:`npst3_gym.encoder`, the environments, ...).
"""

from gymnasium.envs.registration import register, registry

from npst3_gym.motion import ACTION_BOUND_MM, EPISODE_STEPS, RATE_HZ, RT_MM, WINDOW_SAMPLES

__version__ = "0.1.0"

#: The registered environment ids; ``gymnasium.make`` them after ``import npst3_gym``.
ENV_IDS: tuple[str, ...] = ("NPST3-Point-v0", "NPST3-Panda-v0", "NPST3-TEO-v0")

#: The env id of each body (``point``, ``panda``, ``teo``).
ENV_BY_ROBOT: dict[str, str] = {"point": "NPST3-Point-v0", "panda": "NPST3-Panda-v0", "teo": "NPST3-TEO-v0"}

_ENTRY_POINTS = {
    "NPST3-Point-v0": "npst3_gym.envs.core:NPST3PointEnv",
    "NPST3-Panda-v0": "npst3_gym.envs.core:NPST3PandaEnv",
    "NPST3-TEO-v0": "npst3_gym.envs.core:NPST3TeoEnv",
}
for _env_id, _entry_point in _ENTRY_POINTS.items():
    if _env_id not in registry:  # importing twice (e.g. by rl_zoo3's --gym-packages) must not warn
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=EPISODE_STEPS)


def load_policy(source: object, robot: str = "point", **kwargs: object) -> object:
    """A style policy by bundled style name or file; see :func:`npst3_gym.style_policy.load_policy`.

    Returns a :class:`~npst3_gym.style_policy.StylePolicy` (``predict(obs, deterministic=True)``).
    """
    from npst3_gym.style_policy import load_policy as _load_policy

    return _load_policy(source, robot, **kwargs)  # type: ignore[arg-type]


__all__ = [
    "ACTION_BOUND_MM",
    "ENV_BY_ROBOT",
    "ENV_IDS",
    "EPISODE_STEPS",
    "RATE_HZ",
    "RT_MM",
    "WINDOW_SAMPLES",
    "__version__",
    "load_policy",
]
