"""The reward critic (``NPST3Policy(reward_critic=True)``): its known reward is the env's, it is saved with the model,
and it refuses what it cannot compute."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

import npst3_gym  # noqa: F401 - registers the envs
from npst3_gym.core.motion import RT_MM
from npst3_gym.core.stepping import commanded_point
from npst3_gym.envs.wrappers import EnvOptions, FlatObservation, RelativeToFollow
from npst3_gym.sb3.callbacks import RewardCriticSetup
from npst3_gym.sb3.critics import RewardCritic, afterstate, configure_reward_critic
from npst3_gym.sb3.policies import NPST3Policy

pytestmark = pytest.mark.usefixtures("one_torch_thread")  # small networks: more threads than free cores is slow


def _env(**kwargs):
    return EnvOptions(gym.make("NPST3-Point-v0", **kwargs), action_mode="residual", time_feature=True)


def _model(env, **kwargs):
    policy_kwargs = {"reward_critic": True, **kwargs.pop("policy_kwargs", {})}
    return TD3(NPST3Policy, env, policy_kwargs=policy_kwargs, buffer_size=200, batch_size=8, device="cpu", **kwargs)


def _style(seed: int) -> np.ndarray:
    """A style no bundled policy was made for: a random smooth 3-D path within +-150 mm."""
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0.0, 6.0, (50, 3)), axis=0).clip(-150, 150)


@pytest.mark.parametrize(
    ("env_kwargs", "flat"),
    [
        ({"style": "calm", "content": "smooth"}, False),
        (
            {"style": _style(1), "loss_options": {"velocity": "signed"}, "weights": {"style": 3.0, "velocity": 0.5}},
            True,
        ),
        ({"style": "sad", "content": "smooth", "profile": "fidelity"}, False),  # velocity="distribution"
    ],
)
def test_the_known_reward_is_the_envs_step_reward(env_kwargs, flat):
    env = _env(**env_kwargs)
    if flat:
        env = FlatObservation(env)
    model = _model(env)
    assert configure_reward_critic(model, env) and isinstance(model.critic, RewardCritic)
    known = model.critic.known_reward
    obs, _ = env.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(49):  # to the end of the window, where the end-position term joins
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        tensor, _ = model.policy.obs_to_tensor(obs)
        predicted = float(known(tensor, afterstate(tensor, torch.as_tensor(action)[None])))
        obs, reward, terminated, _, _ = env.step(action)
        assert predicted == pytest.approx(reward, rel=1e-4, abs=1e-7)  # float32 against the env's float64
    assert terminated


@pytest.mark.parametrize("env_id", ["NPST3-Panda-v0", "NPST3-TEO-v0"])
def test_on_a_robot_the_afterstate_is_the_commanded_point_and_the_known_reward_near_the_envs(env_id):
    """The robots' default (td3.yml): the afterstate writes in the point the action commands, exactly; the known
    reward is that point's, a tracking error (~2 mm) from the reward of the point the arm reached."""
    env = EnvOptions(gym.make(env_id, style="happy"), action_mode="residual", time_feature=True)
    model = _model(env)
    assert configure_reward_critic(model, env)
    core = env.unwrapped
    known, rewards, errors = model.critic.known_reward, [], []
    rng = np.random.default_rng(3)
    obs, _ = env.reset(seed=4)
    for n in range(1, 50):
        action = rng.normal(0.0, 0.3, 3).clip(-1, 1).astype(np.float32)
        commanded = commanded_point(action, core.generated_mm[n - 1], core.content_mm[n], "residual")
        tensor, _ = model.policy.obs_to_tensor(obs)
        after = afterstate(tensor, torch.as_tensor(action)[None])
        np.testing.assert_allclose(after["generated"][0, n].numpy() * RT_MM, commanded, atol=1e-3)  # float32, mm
        predicted = float(known(tensor, after))
        obs, reward, terminated, _, info = env.step(action)
        assert 0 < info["tracking_error_mm"] < 10
        rewards.append(reward)
        errors.append(predicted - reward)
    env.close()
    assert terminated
    # measured 0.09-0.11 of the rewards' spread (random actions, tracking error ~2 mm RMS)
    assert np.mean(np.abs(errors)) < 0.25 * np.std(rewards)
    assert np.corrcoef(np.array(rewards) + errors, rewards)[0, 1] > 0.95


def test_the_actor_gets_the_exact_reward_gradient():
    env = _env(style="sad")
    model = _model(env)
    configure_reward_critic(model, env)
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        obs, *_ = env.step(np.zeros(3, np.float32))
    tensor, _ = model.policy.obs_to_tensor(obs)
    action = torch.zeros(1, 3, requires_grad=True)
    critic = model.critic
    known = torch.autograd.grad(critic.known_reward(tensor, afterstate(tensor, action)).sum(), action)[0]
    total = torch.autograd.grad(critic.q1_forward(tensor, action).sum(), action)[0]
    assert known.abs().sum() > 0 and not torch.allclose(known, total)  # the reward's part plus the learned part


def test_a_pessimistic_actor_climbs_the_minimum_of_the_critic_heads(tmp_path):
    env = _env(style="calm")
    model = _model(env, learning_starts=10, policy_kwargs={"n_critics": 3, "pessimistic_actor": True})
    model.learn(30, callback=RewardCriticSetup())  # the heads part ways as they learn
    obs, _ = env.reset(seed=3)
    tensor, _ = model.policy.obs_to_tensor(obs)
    actions = torch.linspace(-1, 1, 15).reshape(5, 3)
    tensor = {key: value.repeat(5, *[1] * (value.dim() - 1)) for key, value in tensor.items()}
    heads = torch.cat(model.critic(tensor, actions), dim=1)
    assert heads.shape == (5, 3) and not torch.allclose(heads[:, 0], heads[:, 1])
    torch.testing.assert_close(model.critic.q1_forward(tensor, actions)[:, 0], heads.min(dim=1).values)
    model.save(tmp_path / "model.zip")
    assert TD3.load(tmp_path / "model.zip", device="cpu").critic.pessimistic_actor
    stock = _model(env, policy_kwargs={"n_critics": 3})
    configure_reward_critic(stock, env)
    torch.testing.assert_close(stock.critic.q1_forward(tensor, actions), stock.critic(tensor, actions)[0])
    with pytest.raises(ValueError, match="reward_critic: true"):
        TD3(NPST3Policy, env, policy_kwargs={"pessimistic_actor": True})


def test_a_saved_reward_critic_keeps_its_style_and_an_unset_one_says_what_to_do(tmp_path):
    env = _env(style=_style(2))
    model = _model(env, learning_starts=20)
    model.learn(60, callback=RewardCriticSetup())  # the callback configures it from the training env
    model.save(tmp_path / "model.zip")
    loaded = TD3.load(tmp_path / "model.zip", device="cpu")
    obs, _ = env.reset(seed=1)
    tensor, _ = model.policy.obs_to_tensor(obs)
    action = torch.full((1, 3), 0.3)
    for critic, twin in ((model.critic, loaded.critic), (model.critic_target, loaded.critic_target)):
        torch.testing.assert_close(critic(tensor, action), twin(tensor, action))
    with pytest.raises(RuntimeError, match="RewardCriticSetup"):
        _model(_env()).critic(tensor, action)


def test_a_reward_critic_saved_before_the_distribution_term_loads_as_it_was_trained():
    env = _env(style="calm")
    model = _model(env)
    configure_reward_critic(model, env)
    old = {k: v for k, v in model.critic.state_dict().items() if "sorted" not in k and "distribution" not in k}
    fresh = _model(env).critic
    fresh.load_state_dict(old)  # strict: the buffers the first saved critics lack are not "missing"
    obs, _ = env.reset(seed=1)
    tensor, _ = model.policy.obs_to_tensor(obs)
    action = torch.full((1, 3), -0.4)
    torch.testing.assert_close(fresh(tensor, action), model.critic(tensor, action))


def test_what_the_reward_critic_cannot_compute_is_refused():
    with pytest.raises(ValueError, match="RelativeToFollow"):
        env = RelativeToFollow(_env())
        configure_reward_critic(_model(env), env)
    vec = make_vec_env(lambda: RelativeToFollow(_env()), n_envs=2)
    with pytest.raises(ValueError, match="RelativeToFollow"):
        configure_reward_critic(_model(vec), vec)
    env = _env(loss_options={"padding": "last"})
    with pytest.raises(ValueError, match="padding='zeros'"):
        configure_reward_critic(_model(env), env)
    mixed = DummyVecEnv([lambda: _env(style="calm"), lambda: _env(style="sad")])
    with pytest.raises(ValueError, match="one style"):
        configure_reward_critic(_model(mixed), mixed)
    with pytest.raises(ValueError, match="time feature"):
        _model(gym.make("NPST3-Point-v0"))
    plain = _env()
    assert not configure_reward_critic(TD3(NPST3Policy, plain, buffer_size=10, device="cpu"), plain)
