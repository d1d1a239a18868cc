"""npst3-gym: Neural Policy Style Transfer with TD3 (NPST3) for Gymnasium and Stable-Baselines3.

Importing the package is cheap: it registers the env ids and re-exports a few names; torch,
pybullet and the readers are imported only by the modules that need them. The layers, from the
floor up (each imports only those below it; docs/README.md has the table):
``core`` → ``motions`` → ``encoder`` → ``envs`` → ``sb3`` → ``learn`` → ``stylize`` → ``evaluation`` → ``cli``.
"""

from typing import TYPE_CHECKING, Any

from gymnasium.envs.registration import register, registry

from npst3_gym._moved import install_aliases
from npst3_gym._version import __version__
from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RATE_HZ, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.names import ENV_BY_ROBOT, ENV_IDS, ROBOTS, STYLES

if TYPE_CHECKING:  # for type checkers and IDEs; at run time __getattr__ below imports it on first use
    from npst3_gym.sb3.style_policy import load_policy

_ENTRY_POINTS = {
    "NPST3-Point-v0": "npst3_gym.envs.core:NPST3PointEnv",
    "NPST3-Panda-v0": "npst3_gym.envs.core:NPST3PandaEnv",
    "NPST3-TEO-v0": "npst3_gym.envs.core:NPST3TeoEnv",
}
# gymnasium.make_vec(id, num_envs=N) makes these batched vector envs (strings: nothing is imported here).
_VECTOR_ENTRY_POINTS = {"NPST3-Point-v0": "npst3_gym.envs.vector:NPST3PointVectorEnv"}
for _env_id in ENV_IDS:
    if _env_id not in registry:  # importing twice (e.g. by rl_zoo3's --gym-packages) must not warn
        register(
            id=_env_id,
            entry_point=_ENTRY_POINTS[_env_id],
            vector_entry_point=_VECTOR_ENTRY_POINTS.get(_env_id),
            max_episode_steps=EPISODE_STEPS,
        )

install_aliases()


def __getattr__(name: str) -> Any:
    """``npst3_gym.load_policy`` is :func:`npst3_gym.sb3.style_policy.load_policy` itself (its real signature
    and ``StylePolicy`` return type), imported at first use (PEP 562) so that importing the package stays cheap."""
    if name == "load_policy":
        from npst3_gym.sb3.style_policy import load_policy

        globals()["load_policy"] = load_policy  # later lookups find it without this hook
        return load_policy
    raise AttributeError(f"module 'npst3_gym' has no attribute {name!r}")


__all__ = [
    "ACTION_BOUND_MM",
    "ENV_BY_ROBOT",
    "ENV_IDS",
    "EPISODE_STEPS",
    "RATE_HZ",
    "ROBOTS",
    "RT_MM",
    "STYLES",
    "WINDOW_SAMPLES",
    "__version__",
    "load_policy",
]
