"""TD3 hyperparameters for rl_zoo3, one entry per env id (``--conf-file npst3_gym.sb3.hyperparams.td3``).

The top-level ``hyperparams/td3.yml`` is generated from this module (``python -m tools.hyperparams_yaml``).

``PAPER`` is the paper's Table 1 in SB3 terms (the paper network; ~4 updates/s on a 2-core CPU,
so for a GPU). ``CPU`` is the small ``cpu`` network with SB3-default-like settings and the env's
residual actions and time feature, which learn on a 2-core CPU (docs/training.md); the robots'
default. ``REWARD_CRITIC`` (the CPU profile with the known step reward in the critic) is the Point
env's default: the TD3 study's winner (docs/results.md, "Stock TD3").
Actions are in units of AR = 30 mm, so the paper's action noise N(0, 0.02 RT = 6 mm) is 0.2 and
its target policy noise 0.002 RT = 0.6 mm is 0.02.
"""

from __future__ import annotations

from typing import Any

from npst3_gym.core.motion import EPISODE_STEPS
from npst3_gym.core.names import ENV_BY_ROBOT, ENV_IDS

#: Logged each episode by the callback and written by the Monitor at episode end. SB3's Monitor
#: wants a tuple, which YAML cannot write: rl_zoo3 evaluates this string.
_LOGGING: dict[str, Any] = {
    "callback": "npst3_gym.sb3.callbacks.LossTermsCallback",
    "monitor_kwargs": "dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))",
}

PAPER: dict[str, Any] = {
    "n_timesteps": 2500 * EPISODE_STEPS,  # 2500 episodes
    "policy": "npst3_gym.sb3.policies.NPST3Policy",
    "policy_kwargs": {"preset": "paper"},
    "learning_rate": 1.0e-5,  # the critic's; the preset gives the actor 0.1 x (1e-6)
    "buffer_size": 10_000,
    "batch_size": 64,
    "gamma": 0.99,
    "tau": 0.001,
    "policy_delay": 2,
    "learning_starts": 50 * EPISODE_STEPS,  # 50 random episodes
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_type": "normal",
    "noise_std": 0.2,
    "target_policy_noise": 0.02,
    "target_noise_clip": 0.5,
    **_LOGGING,
}

CPU: dict[str, Any] = {
    "n_timesteps": 100_000,
    "policy": "npst3_gym.sb3.policies.NPST3Policy",
    "policy_kwargs": {"preset": "cpu"},
    "learning_rate": 1.0e-3,
    "buffer_size": 200_000,
    "batch_size": 256,
    "gamma": 0.99,
    "tau": 0.005,
    "policy_delay": 2,
    "learning_starts": 20 * EPISODE_STEPS,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_type": "normal",
    "noise_std": 0.1,
    "target_policy_noise": 0.2,
    "target_noise_clip": 0.5,
    # env options through a wrapper, not env_kwargs: see npst3_gym.envs.wrappers
    "env_wrapper": [{"npst3_gym.envs.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}}],
    **_LOGGING,
}

#: The CPU profile with the critic levers of the TD3 study: the afterstate critic and the loss features
#: (docs/results.md, "Stock TD3"): the only configuration with which TD3 from scratch beat following on calm
#: within 10,000 steps; about a third of the CPU profile's updates per second.
LOSS_FEATURES: dict[str, Any] = {
    **CPU,
    "policy_kwargs": {"preset": "cpu", "afterstate_critic": True, "features_extractor_kwargs": {"loss_features": True}},
}


#: The callback that gives a reward critic its style (a zoo config names it beside the logging callback).
REWARD_CRITIC_SETUP = "npst3_gym.sb3.callbacks.RewardCriticSetup"

#: The CPU profile with the reward critic (``npst3_gym.sb3.critics.RewardCritic``: the known step reward plus a
#: learned afterstate value; docs/results.md, "Stock TD3"): the first lever whose critic's action gradient is
#: informative; TD3 with it reached held-out gain 0.543 on happy and 0.692 on angry. ``RewardCriticSetup`` gives
#: the critic the training env's style.
REWARD_CRITIC: dict[str, Any] = {
    **CPU,
    "policy_kwargs": {"preset": "cpu", "reward_critic": True},
    "callback": [_LOGGING["callback"], REWARD_CRITIC_SETUP],
}

#: The default entry of each env id (``hyperparams/td3.yml``, and ``train-style --method td3``'s for the Point
#: body): the reward critic where its afterstate is exact, on the kinematic Point env; the CPU profile for the
#: robots, whose executed point misses the commanded one by their tracking error (the reward critic would
#: compute the reward of a point the arm did not reach).
DEFAULTS: dict[str, dict[str, Any]] = {
    ENV_BY_ROBOT["point"]: REWARD_CRITIC,
    ENV_BY_ROBOT["panda"]: CPU,
    ENV_BY_ROBOT["teo"]: CPU,
}
hyperparams: dict[str, dict[str, Any]] = {env_id: dict(DEFAULTS[env_id]) for env_id in ENV_IDS}


def every_env(profile: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """A zoo config module's ``hyperparams``: ``profile`` for every env id."""
    return {env_id: dict(profile) for env_id in ENV_IDS}


#: The wrappers a lever adds after ``EnvOptions`` (as zoo configs name them): the flat Box observation that
#: TD3's ``n_steps`` needs (last), and the reward relative to following the content.
FLAT_OBSERVATION = "npst3_gym.envs.wrappers.FlatObservation"
RELATIVE_TO_FOLLOW = "npst3_gym.envs.wrappers.RelativeToFollow"


def _wrappers(*extra: str) -> list[Any]:
    return [*CPU["env_wrapper"], *extra]


#: The levers of the TD3 study (``zoo_scripts/td3_levers.py``, docs/results.md): each changes the CPU profile
#: in one way (or combines the ones that won), at equal env steps.
LEVERS: dict[str, dict[str, Any]] = {
    "base": {},
    "relative": {"env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "n10": {"n_steps": 10, "env_wrapper": _wrappers(FLAT_OBSERVATION)},
    "n49": {"n_steps": 49, "env_wrapper": _wrappers(FLAT_OBSERVATION)},
    "relative-n10": {"n_steps": 10, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW, FLAT_OBSERVATION)},
    "relative-n49": {"n_steps": 49, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW, FLAT_OBSERVATION)},
    "relative-batch1024": {"batch_size": 1024, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-lr3e-4": {"learning_rate": 3.0e-4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-grad4": {"gradient_steps": 4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-tnoise0.05": {
        "target_policy_noise": 0.05,
        "target_noise_clip": 0.15,
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "relative-noise0.2": {"noise_std": 0.2, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-actor0.1": {
        "policy_kwargs": {"preset": "cpu", "actor_lr_scale": 0.1},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "relative-gamma0.9": {"gamma": 0.9, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    # four envs: four transitions (four contents' worth of data) per gradient update; compare at equal updates
    "relative-envs4": {"n_envs": 4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    # what the reward is computed from as inputs: the encoder's features (content difference, Gram) to both networks
    "loss-features": {"policy_kwargs": {"preset": "cpu", "features_extractor_kwargs": {"loss_features": True}}},
    "relative-loss-features": {
        "policy_kwargs": {"preset": "cpu", "features_extractor_kwargs": {"loss_features": True}},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    # the critic judges the afterstate (the point the action moves to is in its input): dQ/da through the stepping rule
    "afterstate": {"policy_kwargs": {"preset": "cpu", "afterstate_critic": True}},
    "afterstate-loss-features": {
        "policy_kwargs": {
            "preset": "cpu",
            "afterstate_critic": True,
            "features_extractor_kwargs": {"loss_features": True},
        }
    },
    # the critic computes the known step reward exactly and learns only the rest (npst3_gym.sb3.critics)
    "reward-critic": {"policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    "reward-critic-gamma0.9": {"gamma": 0.9, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # gamma 0: TD3's target is the step reward, the learned part fits r - r = 0, and the actor climbs the exact
    # step reward: it learns the one-step greedy policy (itself above following: docs/results.md)
    "reward-critic-gamma0": {"gamma": 0.0, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    "reward-critic-loss-features": {
        "policy_kwargs": {"preset": "cpu", "reward_critic": True, "features_extractor_kwargs": {"loss_features": True}}
    },
    # the actor at 1/10 of the critic's rate: smaller steps along the exact reward's gradient
    "reward-critic-actor0.1": {"policy_kwargs": {"preset": "cpu", "reward_critic": True, "actor_lr_scale": 0.1}},
    # four envs (the batched vector env): four transitions per gradient update, a quarter of the updates at equal steps
    "reward-critic-envs4": {"n_envs": 4, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # the same, the actor held still for the first 2,000 updates while the learned part of the critic settles
    "reward-critic-warmup": {"critic_warmup": 2000, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # TD3 as a polisher of the style's bundled (refined) actor: the critic learns it first, the actor moves slowly
    "polish": {
        "init_policy": "{style}",
        "critic_warmup": 2000,
        "policy_kwargs": {"preset": "cpu", "actor_lr_scale": 0.01},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "reward-critic-polish": {
        "init_policy": "{style}",
        "critic_warmup": 2000,
        "policy_kwargs": {"preset": "cpu", "actor_lr_scale": 0.01, "reward_critic": True},
    },
}


def lever_config(name: str, style: str | None = None) -> dict[str, Any]:
    """The CPU profile changed by one lever of :data:`LEVERS` (a full train-style TD3 config); ``style`` fills
    the polisher's ``init_policy`` (the style's bundled policy)."""
    if name not in LEVERS:
        raise ValueError(f"unknown lever {name!r}; choose one of {sorted(LEVERS)}")
    config = {**CPU, **LEVERS[name]}
    if config.get("init_policy") == "{style}":
        if style is None:
            raise ValueError(f"lever {name!r} starts from the style's bundled policy: give the style")
        config["init_policy"] = style
    return config
