"""The critic probe measures how a TD3 critic orders actions against the replayed returns."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import TD3

import npst3_gym  # noqa: F401
from npst3_gym.core.content import VALIDATION_SEED, training_contents
from npst3_gym.sb3.policies import NPST3Policy
from research.critic_probe import critic_probe

pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module")
def model():
    env = gym.make("NPST3-Point-v0", style="happy", action_mode="residual", time_feature=True)
    trained = TD3(NPST3Policy, env, learning_starts=20, batch_size=16, buffer_size=500, seed=0)
    return trained.learn(120)


def test_the_probe_scores_each_state_and_a_reversed_critic_scores_the_complement(model, monkeypatch):
    contents = training_contents(2, VALIDATION_SEED)
    result = critic_probe(model, "happy", contents=contents, states_per_content=2, random_candidates=3)
    assert len(result.table) == 4 and result.table["sign_agreement"].between(0, 1).all()
    assert (result.table["return_spread"] > 0).all()  # the candidates' replayed returns differ
    original = model.critic.q1_forward
    monkeypatch.setattr(model.critic, "q1_forward", lambda obs, action: -original(obs, action))
    reversed_ = critic_probe(model, "happy", contents=contents, states_per_content=2, random_candidates=3)
    np.testing.assert_allclose(result.table["sign_agreement"] + reversed_.table["sign_agreement"], 1.0)
    np.testing.assert_allclose(result.table["rank_correlation"], -reversed_.table["rank_correlation"])
    np.testing.assert_allclose(result.table["gradient_cosine"], -reversed_.table["gradient_cosine"], atol=1e-6)
    assert result.table["gradient_cosine"].between(-1, 1).all()
