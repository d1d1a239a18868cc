import numpy as np
import pytest

from npst3_gym.core.content import training_contents
from npst3_gym.core.stepping import commanded_point, observation
from npst3_gym.learn.cloning import Dataset, episode_observations, fit_actor, residual_actions

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _motions():
    contents = training_contents(2, seed=5)
    rng = np.random.default_rng(0)
    generated = contents + np.cumsum(rng.uniform(-3, 3, contents.shape), axis=1)
    generated[:, 0] = contents[:, 0]
    return contents, generated


def test_batched_observations_equal_the_envs():
    contents, generated = _motions()
    batched = episode_observations(contents, generated)
    for b, n in ((0, 1), (1, 17), (1, 49)):
        single = observation(contents[b], generated[b], n, True)
        for key, value in single.items():
            np.testing.assert_array_equal(batched[key][b * 49 + n - 1], value)


def test_residual_labels_reproduce_the_teachers_motion():
    contents, generated = _motions()
    actions = residual_actions(contents, generated).reshape(2, 49, 3)
    for b in range(2):
        point = generated[b, 0]
        for n in range(1, 50):
            point = commanded_point(actions[b, n - 1], point, contents[b, n], "residual")
            np.testing.assert_allclose(point, generated[b, n], atol=1e-4)


def test_fit_actor_lowers_the_regression_loss():
    import gymnasium as gym
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    model = TD3(NPST3Policy, env, seed=0, device="cpu")
    contents, generated = _motions()
    data = Dataset()
    data.add(episode_observations(contents, generated), residual_actions(contents, generated))
    losses = fit_actor(model.policy.actor, data, epochs=15, batch_size=32)
    assert losses[-1] < 0.5 * losses[0]
    assert not model.policy.actor.training
