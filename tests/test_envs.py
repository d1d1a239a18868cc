import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import npst3_gym
from conftest import STYLE_FILES, reference_style
from npst3_gym.core.losses import TERMS
from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM
from npst3_gym.envs import NPST3Env

ROBOT_IDS = ["NPST3-Panda-v0", "NPST3-TEO-v0"]
# SB3 recommends flat observations; the (50, 3) motions are meant for the twin-conv extractor.
EXPECTED_WARNINGS = ("unconventional shape",)


def _rollout(env, seed, steps=49):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        out.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return out, rewards


def test_registered_ids():
    assert npst3_gym.ENV_IDS == ("NPST3-Point-v0", "NPST3-Panda-v0", "NPST3-TEO-v0")
    for env_id in npst3_gym.ENV_IDS:
        assert gym.spec(env_id).max_episode_steps == 49


@pytest.mark.parametrize("style", list(STYLE_FILES))
def test_point_env_reproduces_the_original_rewards(reference, test_line, style):
    env = gym.make(
        "NPST3-Point-v0",
        style=reference_style(reference, style),
        encoder=str(reference / "weights" / "autoencoder.h5"),
        content=test_line,
    )
    env.reset(seed=0)
    rewards, terms = [], []
    for action in np.diff(test_line, axis=0) / 30:
        _, reward, terminated, _, info = env.step(action)
        rewards.append(reward)
        terms.append([info["loss_terms"][t] for t in TERMS])
    expected = reference / "expected"
    np.testing.assert_allclose(rewards, np.load(expected / f"ep_{style}__follow_rewards.npy"), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(terms, np.load(expected / f"ep_{style}__follow_terms.npy"), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(info["generated_mm"], np.load(expected / f"ep_{style}__follow_generated_mm.npy"))
    assert terminated and len(rewards) == 49
    env.close()


@pytest.mark.parametrize("env_id", npst3_gym.ENV_IDS)
def test_gymnasium_and_sb3_checkers(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
        sb3_check_env(env)
    unexpected = [str(w.message) for w in caught if not any(text in str(w.message) for text in EXPECTED_WARNINGS)]
    assert not unexpected
    env.close()


@pytest.mark.parametrize("env_id", npst3_gym.ENV_IDS)
def test_same_seed_same_episode(env_id):
    first, second = gym.make(env_id), gym.make(env_id)
    obs_a, rewards_a = _rollout(first, seed=3, steps=10)
    obs_b, rewards_b = _rollout(second, seed=3, steps=10)
    np.testing.assert_array_equal(rewards_a, rewards_b)
    for a, b in zip(obs_a, obs_b, strict=True):
        np.testing.assert_array_equal(a["generated"], b["generated"])
        np.testing.assert_array_equal(a["content"], b["content"])
    _, rewards_c = _rollout(first, seed=4, steps=10)
    assert rewards_c != rewards_a
    first.close()
    second.close()


@pytest.mark.parametrize("env_id", npst3_gym.ENV_IDS)
def test_envs_pickle_and_close_twice(env_id):
    env = gym.make(env_id, style="calm", action_mode="residual", time_feature=True)
    clone = pickle.loads(pickle.dumps(env))
    _, rewards_a = _rollout(env, seed=1, steps=5)
    _, rewards_b = _rollout(clone, seed=1, steps=5)
    np.testing.assert_allclose(rewards_a, rewards_b)
    assert clone.unwrapped.action_mode == "residual" and "step" in clone.observation_space.spaces
    env.close()
    env.close()
    clone.close()


@pytest.mark.parametrize("padding", ["zeros", "last"])
@pytest.mark.parametrize("gram", ["time", "channel"])
@pytest.mark.parametrize("velocity", ["absolute", "signed", "distribution"])
def test_step_rewards_equal_the_whole_episode_loss(padding, gram, velocity):
    """The step-by-step reward (row-by-row updates for the original options) is the loss of the whole episode."""
    from npst3_gym.core.losses import LossOptions, episode_terms, reward

    options = LossOptions(padding=padding, gram=gram, velocity=velocity)
    env = NPST3Env(style="calm", loss_options=options, action_mode="residual")
    env.reset(seed=5)
    rewards, terms = [], []
    for action in np.random.default_rng(5).uniform(-1, 1, (49, 3)):
        _, step_reward, _, _, info = env.step(action)
        rewards.append(step_reward)
        terms.append([info["loss_terms"][t] for t in TERMS])
    generated, content = info["generated_mm"], env.content_mm
    expected = episode_terms(generated, content, env.style_mm, env.encoder.numpy_features, options)
    np.testing.assert_allclose(terms, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(rewards, reward(expected), rtol=1e-9)
    follow = episode_terms(content, content, env.style_mm, env.encoder.numpy_features, options)
    np.testing.assert_allclose(env.follow_rewards(), reward(follow), rtol=1e-9)


def test_observation_and_position_errors_are_those_of_the_motion_so_far():
    from npst3_gym.core.stepping import observation

    env = NPST3Env(content="smooth", time_feature=True)
    obs, _ = env.reset(seed=2)
    for n, action in enumerate(np.random.default_rng(2).uniform(-1, 1, (49, 3)), start=2):
        previous = obs
        obs, _, _, _, info = env.step(action)
        expected = observation(env.content_mm, info["generated_mm"], n, time_feature=True)
        for key in ("content", "generated", "step"):
            np.testing.assert_array_equal(obs[key], expected[key])
        errors = np.linalg.norm(info["generated_mm"] - env.content_mm[:n], axis=1)
        assert info["position_error_mm"] == pytest.approx(errors[-1], rel=1e-12)
        assert info["mean_position_error_mm"] == pytest.approx(errors.mean(), rel=1e-12)
    assert not np.array_equal(previous["generated"], obs["generated"])  # each step returns its own arrays


def test_observation_layout_content_one_step_ahead():
    content = np.cumsum(np.full((50, 3), 2.0), axis=0) - 2.0
    env = gym.make("NPST3-Point-v0", content=content, time_feature=True)
    obs, info = env.reset(seed=0)
    assert obs["content"].dtype == np.float32 and obs["content"].shape == (50, 3)
    assert np.count_nonzero(np.any(obs["content"] != 0, axis=1)) == 1  # content[1] known (content[0] is 0)
    np.testing.assert_allclose(obs["content"][1], content[1] / RT_MM, rtol=1e-6)
    assert obs["step"][0] == 0.0 and info["generated_mm"].shape == (1, 3)
    for step in range(1, 4):
        obs, _, _, _, info = env.step(np.array([0.5, 0.0, 0.0], dtype=np.float32))
        assert np.count_nonzero(np.any(obs["content"] != 0, axis=1)) == step + 1
        assert info["generated_mm"].shape == (step + 1, 3)
        assert obs["step"][0] == pytest.approx(step / 49)
    np.testing.assert_allclose(obs["generated"][3], [3 * 0.5 * ACTION_BOUND_MM / RT_MM, 0, 0], rtol=1e-6)
    assert not np.any(obs["generated"][4:])


def test_residual_zero_action_follows_the_content():
    content = np.cumsum(np.full((50, 3), 4.0), axis=0) - 4.0
    env = gym.make("NPST3-Point-v0", content=content, action_mode="residual")
    env.reset(seed=0)
    for _ in range(49):
        _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
    np.testing.assert_allclose(info["generated_mm"], content, atol=1e-9)
    assert terminated and info["loss_terms"]["content"] == 0.0 and info["loss_terms"]["end_position"] == 0.0


def test_residual_step_is_still_bounded():
    env = gym.make("NPST3-Point-v0", action_mode="residual")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.ones(3, dtype=np.float32))
    assert np.abs(np.diff(info["generated_mm"], axis=0)).max() <= ACTION_BOUND_MM + 1e-9


def test_content_sources():
    windows = [np.zeros((50, 3)), np.cumsum(np.ones((50, 3)), axis=0) - 1]
    env = gym.make("NPST3-Point-v0", content=windows)
    firsts = []
    for _ in range(3):
        env.reset()
        firsts.append(env.unwrapped.content_mm[-1, 0])
    assert firsts == [0.0, 49.0, 0.0]  # cycled per episode
    once = np.cumsum(np.full((50, 3), 3.0), axis=0) - 3
    env.reset(options={"content": once})
    np.testing.assert_array_equal(env.unwrapped.content_mm, once)
    smooth = gym.make("NPST3-Point-v0", content="smooth")
    smooth.reset(seed=2)
    assert np.ptp(smooth.unwrapped.content_mm) > 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"style": "joyful"}, r"\['angry', 'calm', 'happy', 'paper-angry'"),
        ({"style": np.full((50, 3), np.nan)}, "NaN"),
        ({"style": np.zeros((20, 3))}, "at least 50"),
        ({"content": np.zeros((50, 2))}, "shape"),
        ({"content": np.full((50, 3), np.nan)}, "NaN"),
        ({"content": np.full((50, 3), 400.0)}, "300"),
        ({"content": "zigzag"}, "'linear', 'smooth'"),
        ({"encoder": "missing/encoder.pt"}, "not found"),
        ({"action_mode": "relative"}, "'absolute', 'residual'"),
        ({"weights": {"jerk": 1.0}}, "valid names"),
        ({"loss_options": {"gram": "space"}}, "gram"),
        ({"render_mode": "video"}, "render_mode"),
        ({"body": "panda"}, "no robot"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
def test_bad_arguments_are_clear_errors(kwargs, message):
    with pytest.raises((ValueError, FileNotFoundError), match=message):
        gym.make("NPST3-Point-v0", **kwargs)


def test_bad_actions_and_call_order():
    env = NPST3Env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    _, _, _, _, info = env.step(np.array([5.0, -5.0, 0.0]))  # clipped to the box
    np.testing.assert_allclose(info["generated_mm"][1] - info["generated_mm"][0], [30.0, -30.0, 0.0])
    for _ in range(48):
        env.step(np.zeros(3))
    with pytest.raises(RuntimeError, match="over"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="reset option"):
        env.reset(options={"style": "sad"})


def test_unknown_body_lists_the_choices():
    with pytest.raises(ValueError, match="'point', 'panda', 'teo'"):
        NPST3Env(body="ur5")


@pytest.mark.parametrize("env_id", ROBOT_IDS)
def test_robots_track_a_straight_line(env_id):
    line = np.linspace(0.0, 1.0, 50)[:, None] * np.array([150.0, -120.0, 100.0])
    env = gym.make(env_id, content=line, action_mode="residual")
    env.reset(seed=0)
    errors = []
    for _ in range(49):
        _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
        errors.append(info["tracking_error_mm"])
    assert np.all(np.isfinite(errors))
    assert np.mean(errors) <= 5.0
    assert np.mean(np.linalg.norm(info["generated_mm"] - line, axis=1)) <= 5.0
    env.close()


@pytest.mark.parametrize("env_id", ROBOT_IDS)
def test_unreachable_targets_never_give_nan(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    for _ in range(49):
        obs, reward, _, _, info = env.step(np.ones(3, dtype=np.float32))  # to the +RT corner and beyond
    assert np.all(np.isfinite(obs["generated"])) and math.isfinite(reward)
    assert np.isfinite(info["tracking_error_mm"])
    env.close()


@pytest.mark.parametrize("env_id", npst3_gym.ENV_IDS)
def test_rgb_array_frames(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_width=160, render_height=120)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (120, 160, 3)
    assert frame.std() > 5  # not a blank image
    assert env.metadata["render_fps"] == 10
    env.close()


@pytest.mark.parametrize("env_id", ROBOT_IDS)
def test_robot_frames_have_a_legend_and_filming_leaves_the_motion_unchanged(env_id):
    """The floor is visual only and the legend is drawn on the image: a filmed episode moves as an unfilmed one."""
    from npst3_gym.envs.drawing import CONTENT_RGB, GENERATED_RGB

    actions = np.random.default_rng(0).uniform(-1, 1, (49, 3))
    motions = []
    for render_mode in ("rgb_array", None):
        env = gym.make(env_id, render_mode=render_mode, render_width=480, render_height=360)
        env.reset(seed=0)
        for action in actions:
            env.step(action)
            if render_mode:
                frame = env.render()
        motions.append(env.unwrapped.generated_mm)
        env.close()
    np.testing.assert_array_equal(motions[0], motions[1])
    corner = frame[:60, :120].reshape(-1, 3)
    for rgb in (CONTENT_RGB, GENERATED_RGB):
        assert (np.abs(corner.astype(int) - rgb).sum(axis=1) < 30).any(), f"no legend entry in {rgb}"


def test_bring_your_own_arm():
    env = NPST3Env(
        body={
            "urdf": "kuka_iiwa/model.urdf",
            "ee_link": "lbr_iiwa_link_7",
            "home": [0.0, 0.6, 0.0, -1.2, 0.0, 1.2, 0.0],
            "scale": 0.6,
            "name": "iiwa",
        }
    )
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.3, 0.0, 0.0], dtype=np.float32))
    assert math.isfinite(reward) and info["tracking_error_mm"] < 30
    env.close()
    with pytest.raises(ValueError, match="links are"):
        NPST3Env(body={"urdf": "kuka_iiwa/model.urdf", "ee_link": "hand", "home": [0.0] * 7})
    with pytest.raises(FileNotFoundError, match="URDF not found"):
        NPST3Env(body={"urdf": "nowhere/robot.urdf", "ee_link": 0, "home": [0.0]})


def test_body_workspace_options():
    env = gym.make("NPST3-TEO-v0", body_kwargs={"scale": 0.4})
    assert env.unwrapped.body.scale == 0.4
    env.close()
    with pytest.raises(ValueError, match="scale"):
        gym.make("NPST3-Panda-v0", body_kwargs={"scale": -1.0})


def test_vectorized_async_and_sb3_subproc():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    envs = gym.make_vec("NPST3-Point-v0", num_envs=2, vectorization_mode="async")
    obs, _ = envs.reset(seed=0)
    assert obs["content"].shape == (2, 50, 3)
    obs, rewards, _, _, _ = envs.step(envs.action_space.sample())
    assert rewards.shape == (2,)
    envs.close()
    # "module:id" makes the worker processes import npst3_gym (and so register the ids) themselves
    vec = make_vec_env("npst3_gym:NPST3-TEO-v0", n_envs=2, vec_env_cls=SubprocVecEnv)
    vec.reset()
    obs, rewards, _, _ = vec.step(np.zeros((2, 3), dtype=np.float32))
    assert obs["generated"].shape == (2, 50, 3) and rewards.shape == (2,)
    vec.close()


@pytest.mark.parametrize("env_id", npst3_gym.ENV_IDS)
def test_gymnasiums_checker_with_its_render_check_finishes_headless(env_id, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=False)
    env.close()
