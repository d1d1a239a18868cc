import json

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym
from npst3_gym.sb3.style_policy import StylePolicy, load_policy, save_policy

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_actor_file_round_trips_and_predicts_like_sb3(untrained_policy):
    policy = npst3_gym.load_policy(str(untrained_policy))
    assert isinstance(policy, StylePolicy)
    assert policy.env_options == {"action_mode": "residual", "time_feature": True, "profile": "faithful"}
    assert policy.style == "happy"
    env = gym.make("NPST3-Point-v0", **policy.env_options)
    obs, _ = env.reset(seed=3)
    action, state = policy.predict(obs, deterministic=True)
    assert action.shape == (3,) and state is None and np.all(np.abs(action) <= 1.0)
    batch = {key: np.stack([value, value]) for key, value in obs.items()}
    np.testing.assert_allclose(policy.predict(batch)[0], np.stack([action, action]), atol=1e-6)
    assert untrained_policy.stat().st_size < 2_000_000  # actor only: no critics, no optimiser states


def test_sb3_zip_with_zoo_options_or_given_action_mode(tmp_path, untrained_policy):
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    model = TD3(NPST3Policy, env, seed=1, device="cpu")
    model.save(tmp_path / "model.zip")
    obs, _ = env.reset(seed=0)
    loaded = load_policy(str(tmp_path / "model.zip"), action_mode="residual")
    np.testing.assert_allclose(loaded.act(obs), model.predict(obs, deterministic=True)[0], atol=1e-6)
    assert loaded.env_options == {"action_mode": "residual", "time_feature": True, "profile": "faithful"}
    assert load_policy(str(tmp_path / "model.zip")).action_mode == "absolute"  # no zoo config: the env default
    exported = save_policy(model, tmp_path / "exported", action_mode="residual", steps=0)
    np.testing.assert_allclose(load_policy(str(exported)).act(obs), loaded.act(obs), atol=1e-6)


def test_a_zip_trained_on_the_flat_layout_acts_on_the_envs_dict_observation(tmp_path):
    from stable_baselines3 import TD3

    from npst3_gym.envs.spaces import flatten_observation
    from npst3_gym.envs.wrappers import EnvOptions, FlatObservation
    from npst3_gym.sb3.policies import NPST3Policy

    env = FlatObservation(
        EnvOptions(gym.make("NPST3-Point-v0", style="sad"), action_mode="residual", time_feature=True)
    )
    model = TD3(NPST3Policy, env, buffer_size=10, seed=0, device="cpu")  # what an n-step trial saves
    model.save(tmp_path / "best_model.zip")
    policy = load_policy(tmp_path / "best_model.zip", action_mode="residual")
    assert policy.time_feature and policy.env_options == {
        "action_mode": "residual",
        "time_feature": True,
        "profile": "faithful",
    }
    obs, _ = policy.make_env(style="sad").reset(seed=3)
    expected = model.predict(flatten_observation(obs), deterministic=True)[0]
    np.testing.assert_allclose(policy.act(obs), expected, atol=1e-6)


def test_missing_observation_key_is_explained(untrained_policy):
    policy = load_policy(str(untrained_policy))
    env = gym.make("NPST3-Point-v0")  # no time feature
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="time_feature"):
        policy.act(obs)


def test_tampered_or_foreign_files_are_refused(tmp_path, untrained_policy):
    weights = tmp_path / "p.pt"
    weights.write_bytes(untrained_policy.read_bytes()[:-10] + b"0123456789")
    weights.with_suffix(".json").write_text(untrained_policy.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match="sha256"):
        load_policy(str(weights))
    card = json.loads(untrained_policy.with_suffix(".json").read_text())
    card["format"] = "something else"
    weights.write_bytes(untrained_policy.read_bytes())
    weights.with_suffix(".json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match="not an npst3-gym actor card"):
        load_policy(str(weights))
    weights.with_suffix(".json").unlink()
    with pytest.raises(FileNotFoundError, match="model card"):
        load_policy(str(weights))
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a loadable SB3 TD3 zip"):
        load_policy(str(tmp_path / "junk.zip"))


@pytest.mark.parametrize(
    ("source", "robot", "error", "message"),
    [
        ("joyful", "point", ValueError, "unknown style"),
        ("happy", "r2d2", ValueError, "robot"),
        ("missing/file.pt", "point", FileNotFoundError, "not found"),
    ],
)
def test_bad_sources(source, robot, error, message):
    with pytest.raises(error, match=message):
        load_policy(source, robot)


def test_loading_an_n_step_model_keeps_its_n_step_returns_without_a_false_warning(tmp_path):
    import warnings

    from stable_baselines3 import TD3
    from stable_baselines3.common.buffers import NStepReplayBuffer

    from npst3_gym.sb3.style_policy import load_td3

    TD3("MlpPolicy", "Pendulum-v1", n_steps=3, buffer_size=100, device="cpu").save(tmp_path / "model.zip")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = load_td3(tmp_path / "model.zip", device="cpu")
    assert model.n_steps == 3 and model.replay_buffer_class is NStepReplayBuffer
    assert model.replay_buffer_kwargs == {"n_steps": 3, "gamma": model.gamma}
