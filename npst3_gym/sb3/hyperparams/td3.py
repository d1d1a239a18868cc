"""TD3 hyperparameters for rl_zoo3, one entry per env id (``--conf-file npst3_gym.sb3.hyperparams.td3``).

The top-level ``hyperparams/td3.yml`` is generated from this module (``python -m tools.hyperparams_yaml``).

``PAPER`` is the paper's Table 1 in SB3 terms (the paper network; ~4 updates/s on a 2-core CPU,
so for a GPU). ``CPU`` is the small ``cpu`` network with SB3-default-like settings and the env's
residual actions and time feature, which learn on a 2-core CPU (docs/training.md). ``REWARD_CRITIC``
(the CPU profile with the known step reward in the critic) is every env's default: the TD3 study's
winner on the Point env (research/results/td3.md); on the robots its afterstate is the commanded point.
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
#: (research/results/td3.md): the only configuration with which TD3 from scratch beat following on calm
#: within 10,000 steps; about a third of the CPU profile's updates per second.
LOSS_FEATURES: dict[str, Any] = {
    **CPU,
    "policy_kwargs": {"preset": "cpu", "afterstate_critic": True, "features_extractor_kwargs": {"loss_features": True}},
}


#: The callback that gives a reward critic its style (a zoo config names it beside the logging callback).
REWARD_CRITIC_SETUP = "npst3_gym.sb3.callbacks.RewardCriticSetup"

#: The CPU profile with the reward critic (``npst3_gym.sb3.critics.RewardCritic``: the known step reward plus a
#: learned afterstate value; research/results/td3.md): the first lever whose critic's action gradient is
#: informative; TD3 with it reached held-out gain 0.543 on happy and 0.692 on angry. ``RewardCriticSetup`` gives
#: the critic the training env's style.
REWARD_CRITIC: dict[str, Any] = {
    **CPU,
    "policy_kwargs": {"preset": "cpu", "reward_critic": True},
    "callback": [_LOGGING["callback"], REWARD_CRITIC_SETUP],
}

#: The default entry of each env id (``hyperparams/td3.yml``, and ``train-style --method td3``'s for the Point
#: body): the reward critic for every body. On the kinematic Point env its afterstate is the executed point; on
#: the robots it is the commanded point, which the arm misses by its tracking error (about 2 mm, at most ~5 mm):
#: the known reward is then that of the commanded point, and the learned part absorbs the difference
#: (docs/training.md, "The reward critic on the robots").
DEFAULTS: dict[str, dict[str, Any]] = {
    ENV_BY_ROBOT["point"]: REWARD_CRITIC,
    ENV_BY_ROBOT["panda"]: REWARD_CRITIC,
    ENV_BY_ROBOT["teo"]: REWARD_CRITIC,
}
hyperparams: dict[str, dict[str, Any]] = {env_id: dict(DEFAULTS[env_id]) for env_id in ENV_IDS}


def every_env(profile: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """A zoo config module's ``hyperparams``: ``profile`` for every env id."""
    return {env_id: dict(profile) for env_id in ENV_IDS}


#: The wrappers a lever adds after ``EnvOptions`` (as zoo configs name them): the flat Box observation that
#: TD3's ``n_steps`` needs (last), and the reward relative to following the content (the search space,
#: npst3_gym.sb3.search, and the TD3 study's levers, research/levers.py).
FLAT_OBSERVATION = "npst3_gym.envs.wrappers.FlatObservation"
RELATIVE_TO_FOLLOW = "npst3_gym.envs.wrappers.RelativeToFollow"
