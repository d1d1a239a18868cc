from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml
from stable_baselines3 import TD3

import npst3_gym
from conftest import PROJECT
from npst3_gym.sb3.hyperparams import td3, td3_cpu, td3_loss_features, td3_paper, td3_reward_critic
from npst3_gym.sb3.policies import NPST3Policy, ScaledAdam, TwinConvExtractor


def _model(preset, learning_rate, policy_kwargs=None, settings=None, **env_kwargs):
    env = gym.make("NPST3-Point-v0", **env_kwargs)
    return TD3(
        NPST3Policy,
        env,
        learning_rate=learning_rate,
        policy_kwargs={"preset": preset, **(policy_kwargs or {})},
        **{"buffer_size": 100, "learning_starts": 0, "batch_size": 4, **(settings or {})},
        seed=0,
        device="cpu",
    )


def _convs(module):
    return [m for m in module.modules() if isinstance(m, torch.nn.Conv1d)]


def _linears(module):
    return [m for m in module.modules() if isinstance(m, torch.nn.Linear)]


def test_paper_preset_is_the_papers_network():
    policy = _model("paper", 1e-5).policy
    for extractor in (policy.actor.features_extractor, policy.critic.features_extractor):
        for key in ("content", "generated"):
            convs = _convs(extractor.branches[key])
            assert [c.out_channels for c in convs] == [256, 128, 128]
            assert [c.kernel_size for c in convs] == [(5,), (5,), (5,)]
            assert [c.padding for c in convs] == [(2,), (2,), (2,)]  # 'same'
            assert sum(isinstance(m, torch.nn.BatchNorm1d) for m in extractor.branches[key].modules()) == 3
        assert extractor.linear[0].out_features == 512
    assert [m.out_features for m in _linears(policy.actor.mu)] == [512, 400, 300, 3]
    assert isinstance(list(policy.actor.mu.modules())[-1], torch.nn.Tanh)
    for q in policy.critic.q_networks:
        layers = _linears(q)
        assert layers[0].in_features == 512 + 3  # the action joins after the FC 512
        assert [m.out_features for m in layers] == [512, 512, 400, 300, 1]
        assert layers[-1].weight.abs().max() <= 3e-3
    assert _linears(policy.actor.mu)[-1].weight.abs().max() <= 3e-3
    # the two learning rates: critic 1e-5, actor 1e-6
    assert policy.critic.optimizer.param_groups[0]["lr"] == pytest.approx(1e-5)
    assert isinstance(policy.actor.optimizer, ScaledAdam) and policy.actor.optimizer.lr_scale == pytest.approx(0.1)


def test_actor_step_uses_its_own_learning_rate():
    parameter = torch.nn.Parameter(torch.ones(1))
    optimizer = ScaledAdam([parameter], lr_scale=0.1, lr=1e-2)
    parameter.grad = torch.ones(1)
    optimizer.step()
    assert float(parameter.detach()) == pytest.approx(1 - 1e-3, rel=1e-4)  # Adam's first step moves by lr
    assert optimizer.param_groups[0]["lr"] == pytest.approx(1e-2)  # what SB3 sets is left as it was


def test_cpu_preset_is_small_and_reads_the_time_feature():
    model = _model("cpu", 1e-3, time_feature=True, action_mode="residual")
    policy = model.policy
    extractor = policy.actor.features_extractor
    convs = _convs(extractor.branches["content"])
    assert [(c.out_channels, c.kernel_size, c.stride) for c in convs] == [(32, (5,), (5,)), (32, (3,), (1,))]
    assert extractor.has_step and extractor.linear[0].in_features == 2 * 32 * 10 + 1
    trainable = sum(p.numel() for m in (policy.actor, policy.critic) for p in m.parameters())
    assert 0.6e6 < trainable < 0.9e6
    model.learn(60)
    action, _ = model.predict(model.env.reset(), deterministic=True)
    assert action.shape == (1, 3) and np.all(np.abs(action) <= 1)


def test_extractor_options_are_checked():
    space = gym.make("NPST3-Point-v0").observation_space
    assert TwinConvExtractor(space, normalization="layer").features_dim == 256
    with pytest.raises(ValueError, match="normalization"):
        TwinConvExtractor(space, normalization="group")
    with pytest.raises(ValueError, match="preset"):
        _model("gpu", 1e-3)


def test_saved_policy_reloads_with_its_preset(tmp_path):
    model = _model("cpu", 1e-3)
    model.save(tmp_path / "model.zip")
    loaded = TD3.load(tmp_path / "model.zip", device="cpu")
    assert loaded.policy.preset == "cpu"
    obs, _ = gym.make("NPST3-Point-v0").reset(seed=0)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])


@pytest.mark.parametrize(
    ("path", "module"),
    [
        ("hyperparams/td3.yml", td3),
        ("hyperparams/td3_paper.yml", td3_paper),
        ("hyperparams/td3_loss_features.yml", td3_loss_features),
        ("hyperparams/td3_reward_critic.yml", td3_reward_critic),
        ("hyperparams/td3_cpu.yml", td3_cpu),
    ],
)
def test_yaml_configs_are_generated_from_the_modules(path, module):
    """hyperparams/*.yml are written by tools/hyperparams_yaml.py from the modules: the one source of the values."""
    from tools.hyperparams_yaml import render

    text = (PROJECT / path).read_text()
    assert text == render(Path(path).stem), f"{path} is out of date: run python -m tools.hyperparams_yaml"
    assert yaml.safe_load(text) == module.hyperparams
    assert set(module.hyperparams) == set(npst3_gym.ENV_IDS)


def test_paper_profile_is_table_1_in_sb3_terms():
    paper = td3.PAPER
    assert (paper["batch_size"], paper["gamma"], paper["tau"], paper["policy_delay"]) == (64, 0.99, 0.001, 2)
    assert paper["n_timesteps"] == 2500 * 49 and paper["learning_starts"] == 50 * 49
    assert paper["noise_std"] == pytest.approx(0.02 * 300 / 30) and paper["target_policy_noise"] == pytest.approx(
        0.002 * 300 / 30
    )
    assert td3.CPU["env_wrapper"] == [
        {"npst3_gym.envs.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}}
    ]


def test_td3_n_step_returns_with_the_flat_observation_and_the_same_actor_weights(tmp_path):
    """SB3's n-step replay buffer needs a Box: FlatObservation gives one; the actor file loads as the Dict policy."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import TD3
    from stable_baselines3.common.buffers import NStepReplayBuffer

    from npst3_gym.envs.spaces import flatten_observation
    from npst3_gym.envs.wrappers import FlatObservation
    from npst3_gym.sb3.policies import NPST3Policy
    from npst3_gym.sb3.style_policy import load_policy, save_policy

    env = FlatObservation(gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True))
    assert env.observation_space.shape == (301,)
    model = TD3(NPST3Policy, env, n_steps=5, learning_starts=10, batch_size=8, buffer_size=200, seed=0)
    assert isinstance(model.replay_buffer, NStepReplayBuffer)
    model.learn(60)
    path = save_policy(model, tmp_path / "flat", action_mode="residual")
    policy = load_policy(path)
    assert policy.time_feature
    dict_env = policy.make_env(style="happy")
    obs, _ = dict_env.reset(seed=1)
    flat_action = model.predict(flatten_observation(obs), deterministic=True)[0]
    np.testing.assert_allclose(policy.act(obs), flat_action, atol=1e-6)


def test_loss_features_are_the_encoders_frozen_and_the_actor_file_keeps_them(tmp_path):
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import TD3

    from npst3_gym.encoder import load_encoder
    from npst3_gym.sb3.policies import NPST3Policy
    from npst3_gym.sb3.style_policy import load_policy, save_policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    kwargs = {"preset": "cpu", "features_extractor_kwargs": {"loss_features": True}}
    model = TD3(NPST3Policy, env, learning_starts=10, batch_size=8, buffer_size=200, seed=0, policy_kwargs=kwargs)
    extractor = model.policy.actor.features_extractor
    assert extractor.loss_features and not any("encoder" in name for name, _ in extractor.named_parameters())
    before = extractor.encoder_weight.clone()
    model.learn(40)
    assert torch.equal(extractor.encoder_weight, before)  # frozen: a buffer, not a parameter
    obs, _ = env.reset(seed=2)
    motion = torch.as_tensor(obs["generated"])[None]
    expected = load_encoder(None).features(np.asarray(obs["generated"], dtype=np.float64) * 300.0) / 300.0
    np.testing.assert_allclose(extractor._encoder_features(motion)[0].numpy(), expected, atol=1e-6)
    policy = load_policy(save_policy(model, tmp_path / "lf", action_mode="residual"))
    np.testing.assert_allclose(policy.act(obs), model.predict(obs, deterministic=True)[0], atol=1e-6)


@pytest.mark.parametrize("flat", [False, True])
def test_the_afterstate_is_the_envs_next_generated_motion(flat):
    import gymnasium as gym
    import numpy as np
    import torch

    from npst3_gym.envs.spaces import flatten_observation
    from npst3_gym.sb3.critics import afterstate

    env = gym.make("NPST3-Point-v0", style="calm", action_mode="residual", time_feature=True)
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(48):
        action = rng.uniform(-1.2, 1.2, 3).astype(np.float32)  # beyond the box too: clipped alike
        given = flatten_observation(obs) if flat else obs
        tensor = torch.as_tensor(given)[None] if flat else {k: torch.as_tensor(v)[None] for k, v in given.items()}
        after = afterstate(tensor, torch.as_tensor(np.clip(action, -1, 1))[None])
        obs, *_ = env.step(action)
        if flat:
            np.testing.assert_allclose(after[0, 150:].numpy(), flatten_observation(obs)[150:], atol=1e-6)
        else:
            np.testing.assert_allclose(after["generated"][0].numpy(), obs["generated"], atol=1e-6)
            np.testing.assert_allclose(after["step"][0].numpy(), obs["step"], atol=1e-6)


def test_an_afterstate_critic_passes_the_action_gradient_through_the_next_point():
    import gymnasium as gym
    import torch
    from stable_baselines3 import TD3

    from npst3_gym.sb3.critics import AfterstateCritic
    from npst3_gym.sb3.policies import NPST3Policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    model = TD3(
        NPST3Policy,
        env,
        learning_starts=10,
        batch_size=8,
        buffer_size=200,
        seed=0,
        policy_kwargs={"afterstate_critic": True},
    )
    assert isinstance(model.critic, AfterstateCritic) and isinstance(model.critic_target, AfterstateCritic)
    model.learn(40)
    obs, _ = env.reset(seed=0)
    tensor, _ = model.policy.obs_to_tensor(obs)
    critic = model.critic
    action = torch.zeros(1, 3, requires_grad=True)
    features = critic.extract_features(tensor, critic.features_extractor)
    direct = torch.autograd.grad(critic.q_networks[0](torch.cat([features, action], 1)).sum(), action)[0]
    through = torch.autograd.grad(critic.q1_forward(tensor, action).sum(), action)[0]
    assert not torch.allclose(direct, through)  # the next point's features carry part of dQ/da
    with pytest.raises(ValueError, match="time feature"):
        TD3(NPST3Policy, gym.make("NPST3-Point-v0"), policy_kwargs={"afterstate_critic": True})


def _anchored(**kwargs):
    return _model(
        "cpu",
        1e-2,
        {"anchor_bound": 0.15, **kwargs},
        {"buffer_size": 200, "learning_starts": 10, "batch_size": 8},
        time_feature=True,
        action_mode="residual",
        style="calm",
    )


def test_an_anchored_actor_starts_as_its_init_policy_and_stays_within_its_bound(tmp_path):
    from npst3_gym.sb3.policies import AnchoredActor
    from npst3_gym.sb3.style_policy import load_policy, save_policy, start_from

    model = start_from(_anchored(), "calm")
    assert isinstance(model.policy.actor, AnchoredActor) and isinstance(model.policy.actor_target, AnchoredActor)
    anchor = load_policy("calm")
    env = model.get_env()
    observations = []
    obs = env.reset()
    for _ in range(20):
        observations.append({key: value[0] for key, value in obs.items()})
        obs = env.step(model.predict(obs, deterministic=True)[0])[0]
    start = np.array([model.predict(o, deterministic=True)[0] for o in observations])
    wanted = np.array([anchor.act(o) for o in observations])
    np.testing.assert_allclose(start, wanted, atol=1e-5)  # the actor starts exactly as its anchor
    model.learn(60)  # a learning rate of 1e-2: the correction runs to its bound within these updates
    moved = np.array([model.predict(o, deterministic=True)[0] for o in observations])
    deviation = np.abs(moved - wanted)
    assert deviation.max() > 0.05  # TD3 did move it ...
    assert deviation.max() <= 0.15 + 1e-5  # ... and never further than the bound
    # the frozen anchor is saved with the actor: the policy file acts as the trained model
    weights = save_policy(model, tmp_path / "calm", action_mode="residual", style="calm")
    reloaded = load_policy(weights)
    np.testing.assert_allclose([reloaded.act(o) for o in observations], moved, atol=1e-5)
    model.save(tmp_path / "model.zip")
    zipped = TD3.load(tmp_path / "model.zip", device="cpu")
    np.testing.assert_allclose([zipped.predict(o, deterministic=True)[0] for o in observations], moved, atol=1e-5)


def test_an_anchored_actor_without_an_init_policy_corrects_following_and_its_bound_is_checked():
    model = _anchored()
    obs = model.get_env().reset()
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], np.zeros((1, 3)))  # follow
    with pytest.raises(ValueError, match="anchor_bound must be in"):
        _anchored(anchor_bound=0.0)
