"""The batched vector env of NPST3-Point-v0 and its Stable-Baselines3 adapter."""

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym
from npst3_gym.envs.vector import NPST3PointVectorEnv


def _make(mode, num_envs=3, **kwargs):
    return gym.make_vec("NPST3-Point-v0", num_envs=num_envs, vectorization_mode=mode, **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"action_mode": "residual", "time_feature": True},
        {"content": "smooth", "loss_options": {"gram": "channel", "padding": "last"}},
    ],
)
def test_batched_env_steps_as_single_envs_do_autoreset_included(kwargs):
    batched, single = _make("vector_entry_point", **kwargs), _make("sync", **kwargs)
    assert isinstance(batched.unwrapped, NPST3PointVectorEnv)
    assert batched.observation_space == single.observation_space and batched.action_space == single.action_space
    assert batched.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs_b, _ = batched.reset(seed=11)
    obs_s, _ = single.reset(seed=11)
    actions = np.random.default_rng(11).uniform(-1.5, 1.5, (2 * 49 + 3, 3, 3)).astype(np.float32)
    for step, action in enumerate(actions):
        for key in obs_s:
            np.testing.assert_array_equal(obs_b[key], obs_s[key], err_msg=f"step {step}, {key}")
        obs_b, rewards_b, terminated_b, truncated_b, info_b = batched.step(action)
        obs_s, rewards_s, terminated_s, truncated_s, info_s = single.step(action)
        np.testing.assert_allclose(rewards_b, rewards_s, rtol=1e-9, atol=1e-15)
        np.testing.assert_array_equal(terminated_b, terminated_s)
        np.testing.assert_array_equal(truncated_b, truncated_s)
        if "loss_terms" in info_s:
            for term, values in info_s["loss_terms"].items():
                np.testing.assert_allclose(info_b["loss_terms"][term], values, rtol=1e-9, atol=1e-15)
            np.testing.assert_allclose(info_b["mean_position_error_mm"], info_s["mean_position_error_mm"], rtol=1e-12)
    assert terminated_b.sum() == 0 and rewards_b.any()  # the autoreset step (49) and two of the next episode
    batched.close()
    single.close()


def test_reset_options_and_what_the_batched_env_refuses():
    envs = NPST3PointVectorEnv(num_envs=2)
    content = np.cumsum(np.full((50, 3), 2.0), axis=0) - 2.0
    obs, _ = envs.reset(options={"content": content, "start": [10.0, 0.0, 0.0]})
    np.testing.assert_array_equal(envs.content_mm, np.stack([content, content]))
    np.testing.assert_allclose(obs["generated"][:, 0], [[10 / 300, 0, 0]] * 2, rtol=1e-6)
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros((3, 3)))
    envs.set_options(action_mode="residual")
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 3)))
    for kwargs, message in (({"body": "panda"}, "point body"), ({"render_mode": "rgb_array"}, "renders nothing")):
        with pytest.raises(ValueError, match=message):
            NPST3PointVectorEnv(num_envs=2, **kwargs)


def test_sb3_adapter_resets_at_once_and_trains_td3():
    from stable_baselines3 import TD3
    from stable_baselines3.common.vec_env import VecMonitor

    from npst3_gym.sb3.vector import SB3VectorEnv

    venv = SB3VectorEnv(_make("vector_entry_point", num_envs=4))
    venv.seed(5)
    first = venv.reset()
    for _ in range(48):
        _, _, dones, infos = venv.step(np.full((4, 3), 0.1, dtype=np.float32))
        assert not dones.any() and set(infos[0]["loss_terms"]) == set(npst3_gym.core.losses.TERMS)
    obs, _, dones, infos = venv.step(np.full((4, 3), 0.1, dtype=np.float32))
    assert dones.all() and "terminal_observation" in infos[0] and not infos[0]["TimeLimit.truncated"]
    assert np.any(infos[0]["terminal_observation"]["generated"][49])  # the episode's last sample
    assert not np.any(obs["generated"][:, 1:]) and not np.array_equal(obs["content"], first["content"])
    model = TD3("MultiInputPolicy", VecMonitor(venv), learning_starts=8, batch_size=8, train_freq=1, seed=0)
    model.learn(total_timesteps=60)
    assert model.num_timesteps >= 60
    venv.close()


@pytest.mark.parametrize(
    "options", [{}, {"gram": "channel", "velocity": "signed"}, {"padding": "last"}, {"velocity": "distribution"}]
)
def test_streamed_window_terms_equal_the_whole_episode_loss(options, monkeypatch):
    from npst3_gym.core.content import linear_content
    from npst3_gym.core.losses import LossOptions, episode_terms
    from npst3_gym.encoder.loading import load_numpy_encoder
    from npst3_gym.envs.episodes import window_returns, window_terms
    from npst3_gym.motions.styles import load_style

    rng = np.random.default_rng(4)
    contents = np.stack([linear_content(rng) for _ in range(5)])
    generated = np.clip(contents + np.cumsum(rng.uniform(-4, 4, (5, 50, 3)), axis=1), -300, 300)
    generated[:, 0] = contents[:, 0]
    styles = np.stack([load_style(name) for name in ("happy", "sad", "happy", "calm", "sad")])  # grouped by style
    encoder, loss_options = load_numpy_encoder(None), LossOptions(**options)
    expected = episode_terms(generated, contents, styles, encoder.numpy_features, loss_options)
    terms = window_terms(generated, contents, styles, encoder, loss_options)
    np.testing.assert_allclose(terms, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(window_terms(generated[2], contents[2], styles[2], None, loss_options), expected[2])
    follow = window_returns(contents, contents, styles[0], None, loss_options)
    assert follow.shape == (5,) and np.all(follow < 0)
    monkeypatch.setattr("npst3_gym.envs.episodes.WINDOWS_PER_BATCH", 1)  # one window per stream: the same terms
    np.testing.assert_allclose(window_terms(generated, contents, styles, encoder, loss_options), terms, rtol=1e-12)
