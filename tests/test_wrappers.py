"""The env wrappers a zoo config names: the reward relative to following, and applying a config's env_wrapper."""

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym  # noqa: F401
from npst3_gym.core.content import training_contents
from npst3_gym.core.losses import episode_returns
from npst3_gym.encoder import load_encoder
from npst3_gym.envs.wrappers import EnvOptions, FlatObservation, RelativeToFollow, apply_wrappers
from npst3_gym.motions.styles import load_style


def _episode(env, actions, content):
    env.reset(options={"content": content})
    relative, raw = 0.0, 0.0
    for action in actions:
        _, reward, terminated, _, info = env.step(action)
        relative += reward
        raw += info["reward"]
    assert terminated
    return relative, raw


@pytest.mark.parametrize("style", ["calm", "happy"])
def test_relative_return_is_the_return_minus_following_the_content(style):
    content = training_contents(1, 123)[0]
    env = RelativeToFollow(gym.make("NPST3-Point-v0", style=style, action_mode="residual"))
    follow_relative, follow_raw = _episode(env, np.zeros((49, 3)), content)
    features = load_encoder(None).numpy_features
    assert follow_relative == pytest.approx(0.0, abs=1e-12)
    assert follow_raw == pytest.approx(float(episode_returns(content, content, load_style(style), features)), rel=1e-6)
    actions = np.random.default_rng(0).uniform(-0.5, 0.5, (49, 3))
    relative, raw = _episode(env, actions, content)
    assert raw != pytest.approx(follow_raw)
    assert relative == pytest.approx(raw - follow_raw, abs=1e-9)


def test_the_follow_baseline_is_a_function_of_the_content_only():
    """Why the best policy is unchanged: the baseline of a step depends on the content, not on the actions."""
    env = gym.make("NPST3-Point-v0", style="sad", action_mode="residual").unwrapped
    content = training_contents(1, 7)[0]
    env.reset(options={"content": content})
    before = env.follow_rewards()
    for _ in range(10):
        env.step(np.ones(3))
    np.testing.assert_array_equal(env.follow_rewards(), before)
    assert before.shape == (49,) and np.all(before <= 0)
    with pytest.raises(RuntimeError, match="reset"):
        gym.make("NPST3-Point-v0").unwrapped.follow_rewards()


def test_a_zoo_env_wrapper_entry_is_applied_in_order():
    spec = [
        {"npst3_gym.envs.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}},
        "npst3_gym.envs.wrappers.RelativeToFollow",
        "npst3_gym.envs.wrappers.FlatObservation",
    ]
    env = apply_wrappers(gym.make("NPST3-Point-v0"), spec)
    assert isinstance(env, FlatObservation) and isinstance(env.env, RelativeToFollow)
    assert isinstance(env.env.env, EnvOptions) and env.observation_space.shape == (301,)
    assert apply_wrappers(env, None) is env
    with pytest.raises(ValueError, match="not an importable class"):
        apply_wrappers(gym.make("NPST3-Point-v0"), ["npst3_gym.envs.wrappers.NoSuchWrapper"])


def test_relative_to_follow_refuses_other_envs():
    with pytest.raises(ValueError, match="NPST3 envs only"):
        RelativeToFollow(gym.make("Pendulum-v1"))
