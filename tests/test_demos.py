"""Optimiser demonstrations in TD3's replay buffer (npst3_gym.learn.demos): the env's own transitions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import TD3
from stable_baselines3.common.buffers import DictReplayBuffer, NStepReplayBuffer

import npst3_gym  # noqa: F401 - registers the envs
from npst3_gym.core.content import training_contents
from npst3_gym.envs.wrappers import apply_wrappers
from npst3_gym.learn.demos import (
    DemoCallback,
    DemoDictReplayBuffer,
    DemoNStepReplayBuffer,
    Transitions,
    clone_actor,
    dagger_relabels,
    demo_buffer,
    optimiser_episodes,
    twin_env,
)
from npst3_gym.sb3.policies import NPST3Policy, follow_start

pytestmark = pytest.mark.usefixtures("one_torch_thread")  # tiny passes on a busy machine

OPTIONS = {"npst3_gym.envs.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}}
ITERATIONS = 4  # a few optimiser steps: the transitions are the env's whatever the optimiser found


def make_env(*extra: str, style: str = "calm") -> gym.Env:
    return apply_wrappers(gym.make("NPST3-Point-v0", style=style), [OPTIONS, *extra])


def make_model(env: gym.Env, **kwargs) -> TD3:
    settings = {"buffer_size": 2000, "batch_size": 32, "learning_starts": 0, **kwargs}
    return follow_start(TD3(NPST3Policy, env, device="cpu", seed=0, policy_kwargs={"preset": "cpu"}, **settings))


def replayed(env: gym.Env, content: np.ndarray, actions: np.ndarray) -> list[float]:
    env.reset(options={"content": content})
    return [float(env.step(action)[1]) for action in actions]


@pytest.mark.parametrize("wrappers", [(), ("npst3_gym.envs.wrappers.RelativeToFollow",)])
def test_optimised_episodes_are_stored_with_the_envs_own_transitions(wrappers):
    env = make_env(*wrappers)
    model = make_model(env)
    contents = training_contents(2, 3)
    data, stats = optimiser_episodes(twin_env(model.get_env()), model.replay_buffer, contents, iterations=ITERATIONS)
    buffer = model.replay_buffer
    assert buffer.size() == 2 * 49 == stats.transitions == len(data) and stats.episodes == 2
    assert stats.optimiser_s > 0 and buffer.dones[:98, 0].nonzero()[0].tolist() == [48, 97]
    check = make_env(*wrappers)  # a fresh env stepped with the stored actions gives the stored rewards
    for episode, content in enumerate(contents):
        rows = slice(49 * episode, 49 * (episode + 1))
        rewards = replayed(check, content, buffer.actions[rows, 0])
        np.testing.assert_allclose(buffer.rewards[rows, 0], rewards, rtol=1e-6, atol=1e-7)
        assert np.isclose(stats.returns[episode], sum(rewards), rtol=1e-6)
    first, _ = check.reset(options={"content": contents[1]})
    np.testing.assert_array_equal(buffer.observations["content"][49, 0], first["content"])
    np.testing.assert_array_equal(buffer.next_observations["generated"][0, 0], buffer.observations["generated"][1, 0])


def test_dagger_relabels_store_the_continuations_from_the_actors_states():
    env = make_env()
    model = make_model(env)
    contents = training_contents(2, 4)
    data, stats = dagger_relabels(
        twin_env(env), model.replay_buffer, model, contents, prefixes=(10, 40), iterations=ITERATIONS
    )
    assert stats.episodes == 4 and stats.transitions == model.replay_buffer.size() == 2 * ((50 - 10) + (50 - 40))
    # the follow-start actor followed the content: the first stored state (k = 10 samples) is the content's
    step = data.observations[0]["step"][0]
    assert np.isclose(step, 9 / 49)
    np.testing.assert_allclose(data.observations[0]["generated"][:10], data.observations[0]["content"][:10], atol=1e-6)
    assert model.replay_buffer.dones[: stats.transitions, 0].sum() == 4  # every continuation ends the episode


def test_the_demo_buffer_keeps_demos_apart_and_draws_their_share_of_each_batch():
    env = make_env()
    model = make_model(env)
    buffer = demo_buffer(model.replay_buffer, share=0.25, decay_updates=4, capacity=200)
    assert isinstance(buffer, DemoDictReplayBuffer) and buffer.buffer_size == 2000
    optimiser_episodes(twin_env(env), buffer, training_contents(1, 5), iterations=ITERATIONS)
    assert buffer.demo_size() == 49 and buffer.size() == 0
    only = buffer.sample(8)  # no own transitions yet: all from the demos
    assert only.actions.shape == (8, 3)
    obs = {k: v[None] for k, v in env.reset(seed=0)[0].items()}
    for _ in range(3):
        buffer.add(obs, obs, np.full((1, 3), 7.0, np.float32), np.zeros(1), np.zeros(1), [{}])
    shares = []
    for _ in range(5):
        batch = buffer.sample(16)
        shares.append(int((batch.actions[:, 0] != 7.0).sum()))
        assert set(batch.observations) == {"content", "generated", "step"}
    assert shares == [3, 2, 1, 0, 0]  # 0.25 x 16, decaying to 0 over 4 updates (the first draw above is one)
    with pytest.raises(ValueError, match="demo_share must be in"):
        demo_buffer(make_model(env).replay_buffer, share=1.5)
    with pytest.raises(ValueError, match="already holds transitions"):
        demo_buffer(buffer, share=0.5)


def test_demos_work_with_the_flat_observation_and_n_step_returns():
    env = make_env("npst3_gym.envs.wrappers.FlatObservation")
    model = make_model(env, n_steps=5)
    assert type(model.replay_buffer) is NStepReplayBuffer
    buffer = demo_buffer(model.replay_buffer, share=1.0)
    assert isinstance(buffer, DemoNStepReplayBuffer) and buffer.demos.n_steps == 5
    data, _ = optimiser_episodes(twin_env(model.get_env()), buffer, training_contents(1, 6), iterations=ITERATIONS)
    batch = buffer.sample(10)
    assert batch.observations.shape == (10, 301) and batch.discounts is not None
    assert data.observations[0].shape == (301,)
    losses = clone_actor(model, data, epochs=2, batch_size=16)
    assert len(losses) == 2 and np.isfinite(losses).all()
    actor, target = model.policy.actor.state_dict(), model.policy.actor_target.state_dict()
    assert all(torch.equal(actor[k], target[k]) for k in actor)


def test_the_callback_fills_clones_and_relabels_alongside_learning():
    env = make_env()
    model = make_model(env)
    callback = DemoCallback(
        2, clone_epochs=1, dagger_every=49, dagger_episodes=1, prefixes=(45,), demo_share=0.5, iterations=ITERATIONS
    )
    before = {k: v.clone() for k, v in model.policy.actor.state_dict().items()}
    model.learn(98, callback=callback)
    buffer = model.replay_buffer
    assert isinstance(buffer, DemoDictReplayBuffer) and buffer.size() == 98  # the actor's own transitions
    # 2 optimised episodes, then after each of the actor's 2 episodes a relabel of 5 steps (k = 45)
    assert callback.stats.episodes == 4 and buffer.demo_size() == 2 * 49 + 2 * 5 == callback.stats.transitions
    assert callback.clone_losses and any(
        not torch.equal(before[k], v) for k, v in model.policy.actor.state_dict().items()
    )


def test_the_warm_start_clones_again_after_each_dagger_round():
    env = make_env()
    model = make_model(env)
    callback = DemoCallback(1, clone_epochs=1, clone_rounds=2, dagger_episodes=1, prefixes=(46,), iterations=ITERATIONS)
    model.learn(1, callback=callback)
    # one optimised episode, then two rounds of one relabel of 4 steps (k = 46), all in the model's own buffer
    assert callback.stats.episodes == 3 and callback.stats.transitions == 49 + 2 * 4
    assert model.replay_buffer.size() == 49 + 2 * 4 + 1


def test_the_callback_and_the_twin_refuse_what_they_cannot_handle_in_one_line():
    from stable_baselines3.common.env_util import make_vec_env

    vector = make_vec_env(make_env, n_envs=2)
    with pytest.raises(ValueError, match="DummyVecEnv of one env"):
        twin_env(vector)

    class Odd(gym.Wrapper):
        pass

    with pytest.raises(ValueError, match=r"cannot rebuild the wrapper\(s\) \['Odd'\]"):
        twin_env(Odd(make_env()))
    for kwargs, message in [
        ({"episodes": -1}, "episodes must be"),
        ({"episodes": 0, "clone_epochs": 3}, "needs episodes"),
        ({"dagger_every": 0}, "dagger_every must be"),
        ({"clone_rounds": 2}, "needs clone_epochs"),
        ({"demo_share": 0.0}, "demo_share must be"),
    ]:
        with pytest.raises(ValueError, match=message):
            DemoCallback(**kwargs)
    env = make_env()
    with pytest.raises(ValueError, match="prefixes must be"):
        dagger_relabels(env, make_model(env).replay_buffer, None, training_contents(1, 0), prefixes=(49,))


def test_train_styles_td3_method_makes_a_configs_callbacks_but_its_own():
    from npst3_gym.learn.train_style import config_callbacks, td3_config_entry
    from research.levers import lever_config

    config = td3_config_entry(lever_config("demos-clone-dagger-share0.5-actor0.1"))
    (callback,) = config_callbacks(config["callback"])  # LossTermsCallback and RewardCriticSetup are its own
    assert isinstance(callback, DemoCallback) and callback.demo_share == 0.5 and callback.dagger_every == 500
    with pytest.raises(ValueError, match="not an importable class"):
        config_callbacks(["npst3_gym.learn.demos.NoSuchCallback"])


def test_the_buffer_classes_match_sb3s():
    assert issubclass(DemoDictReplayBuffer, DictReplayBuffer) and issubclass(DemoNStepReplayBuffer, NStepReplayBuffer)


@pytest.mark.slow
def test_the_callback_runs_from_a_zoo_config_under_rl_zoo3(tmp_path):
    import sys

    from processes import run
    from test_zoo import _scalars

    callback = "{episodes: 1, iterations: 3, dagger_every: 49, dagger_episodes: 1, prefixes: [45], demo_share: 0.5}"
    (tmp_path / "demos.yml").write_text(
        "NPST3-Point-v0:\n  n_timesteps: 250\n  policy: npst3_gym.sb3.policies.NPST3Policy\n"
        "  policy_kwargs: {preset: cpu, reward_critic: true}\n  learning_starts: 0\n  batch_size: 32\n"
        "  env_wrapper:\n  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}\n"
        "  callback:\n  - npst3_gym.sb3.callbacks.RewardCriticSetup\n"
        f"  - npst3_gym.learn.demos.DemoCallback: {callback}\n"
    )
    args = ["-m", "rl_zoo3.train", "--algo", "td3", "--env", "NPST3-Point-v0", "--gym-packages", "npst3_gym"]
    args += ["--conf-file", "demos.yml", "-tb", "tb", "-f", "logs", "--eval-freq", "-1", "--num-threads", "1"]
    result = run([sys.executable, *args], cwd=tmp_path)  # 250 env steps; run() kills the group at DEADLINE_S
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert {"demos/transitions", "demos/optimiser_s"} <= _scalars(tmp_path / "tb")  # logged at the 4th episode


def test_cloning_an_anchored_actor_fits_its_anchor_and_restarts_the_correction_at_zero():
    env = make_env()
    model = TD3(
        NPST3Policy,
        env,
        device="cpu",
        seed=0,
        buffer_size=2000,
        batch_size=32,
        learning_starts=0,
        policy_kwargs={"preset": "cpu", "anchor_bound": 0.1},
    )
    found, _ = optimiser_episodes(twin_env(model.get_env()), model.replay_buffer, training_contents(1, 6), iterations=2)
    # labels far outside the 0.1 bound around following: only the anchor can learn them
    wanted = np.array([0.6, -0.4, 0.3], dtype=np.float32)
    data = Transitions(found.observations, [wanted] * len(found))
    losses = clone_actor(model, data, epochs=30, batch_size=16)
    actor = model.policy.actor
    observations = {key: torch.as_tensor(np.stack([o[key] for o in data.observations])) for key in data.observations[0]}
    with torch.no_grad():
        acted, anchor = actor(observations), actor.anchor_action(observations)
    np.testing.assert_allclose(anchor.numpy(), np.tile(wanted, (len(data), 1)), atol=0.05)
    assert losses[-1] < losses[0]
    torch.testing.assert_close(acted, anchor)  # the correction restarted at zero: the actor acts as its anchor
    assert not any(p.requires_grad for p in actor.anchor_parameters())  # TD3 cannot move it afterwards
    target = model.policy.actor_target.state_dict()
    assert all(torch.equal(value, target[key]) for key, value in actor.state_dict().items())
