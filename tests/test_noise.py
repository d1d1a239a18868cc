"""Exploration noise held over several env steps (npst3_gym.sb3.noise.HeldActionNoise, the HoldActionNoise callback)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise, VectorizedActionNoise
from stable_baselines3.common.utils import set_random_seed

import npst3_gym  # noqa: F401 - registers the envs
from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.envs.wrappers import apply_wrappers
from npst3_gym.sb3.callbacks import HoldActionNoise
from npst3_gym.sb3.noise import HeldActionNoise
from npst3_gym.sb3.policies import NPST3Policy

pytestmark = pytest.mark.usefixtures("one_torch_thread")

OPTIONS = {"npst3_gym.envs.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}}


def test_the_noise_is_held_for_hold_steps_and_redrawn_at_each_episode_start():
    set_random_seed(0)
    noise = HeldActionNoise(np.zeros(3), 0.1 * np.ones(3), hold_steps=3)
    draws = np.array([noise() for _ in range(7)])
    assert draws.dtype == np.float32 and draws.shape == (7, 3)
    assert np.array_equal(draws[0], draws[2]) and np.array_equal(draws[3], draws[5])
    assert not np.array_equal(draws[2], draws[3]) and not np.array_equal(draws[5], draws[6])
    noise.reset()  # an episode ended in the middle of a hold: the next episode starts with a fresh draw
    after = [noise() for _ in range(3)]
    assert not np.array_equal(after[0], draws[6]) and np.array_equal(after[0], after[2])


def test_one_step_holds_are_sb3s_normal_noise_and_the_std_is_kept():
    set_random_seed(1)
    held = HeldActionNoise(np.zeros(3), 0.1 * np.ones(3), hold_steps=1)()
    set_random_seed(1)
    normal = NormalActionNoise(np.zeros(3), 0.1 * np.ones(3))()
    assert np.allclose(held, normal)  # the model's seed makes both repeatable alike
    noise = HeldActionNoise(np.zeros(3), 0.1 * np.ones(3), hold_steps=4)
    assert np.std([noise() for _ in range(40_000)]) == pytest.approx(0.1, rel=0.05)


@pytest.mark.parametrize("hold_steps", [0, -2, 2.5, True, "7"])
def test_a_bad_hold_is_refused_in_one_line(hold_steps):
    with pytest.raises(ValueError, match="hold_steps must be a whole number"):
        HoldActionNoise(hold_steps)
    with pytest.raises(ValueError, match="hold_steps must be a whole number"):
        HeldActionNoise(np.zeros(3), np.ones(3), hold_steps)


class _Record(BaseCallback):
    """The perturbation each step adds (the env's action minus the actor's, both in action units)."""

    def __init__(self) -> None:
        super().__init__()
        self.noises: list[np.ndarray] = []

    def _on_step(self) -> bool:
        self.noises.append(np.array(self.model.action_noise._value))
        return True


def _model(noise, n_envs: int = 1) -> TD3:
    env = apply_wrappers(gym.make("NPST3-Point-v0", style="calm"), [OPTIONS])
    if n_envs > 1:
        from stable_baselines3.common.env_util import make_vec_env

        env = make_vec_env(lambda: apply_wrappers(gym.make("NPST3-Point-v0", style="calm"), [OPTIONS]), n_envs)
    return TD3(
        NPST3Policy, env, device="cpu", seed=0, action_noise=noise, learning_starts=1000, buffer_size=1000,
        policy_kwargs={"preset": "cpu"},
    )  # fmt: skip


def test_the_callback_holds_the_models_gaussian_noise_across_an_episode_in_training():
    model = _model(NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)))
    model.learning_starts = 0  # the actor acts (with the noise) from the first step
    model.train = lambda *args, **kwargs: None  # no gradient steps: only the exploration is under test
    record = _Record()
    model.learn(2 * WINDOW_SAMPLES, callback=CallbackList([HoldActionNoise(7), record]))
    assert isinstance(model.action_noise, HeldActionNoise) and np.allclose(model.action_noise._sigma, 0.1)
    noises = np.array(record.noises)
    episode = WINDOW_SAMPLES - 1  # env steps an episode
    changes = np.flatnonzero(np.any(np.diff(noises, axis=0) != 0, axis=1)) + 1
    assert set(changes) <= {k for k in range(len(noises)) if k % 7 == 0 or (k - episode) % 7 == 0}
    assert len(changes) >= len(noises) // 7 - 1


def test_the_callback_keeps_several_envs_apart_and_refuses_noise_it_cannot_hold():
    model = _model(NormalActionNoise(np.zeros(3), 0.2 * np.ones(3)), n_envs=2)
    model.learn(4, callback=HoldActionNoise(5))
    assert isinstance(model.action_noise, VectorizedActionNoise) and model.action_noise.n_envs == 2
    assert all(isinstance(n, HeldActionNoise) and np.allclose(n._sigma, 0.2) for n in model.action_noise.noises)
    for noise in (None, OrnsteinUhlenbeckActionNoise(np.zeros(3), 0.1 * np.ones(3))):
        with pytest.raises(ValueError, match="noise_type: normal"):
            _model(noise).learn(4, callback=HoldActionNoise(5))


@pytest.mark.slow
def test_the_callback_holds_the_noise_rl_zoo3_builds_from_a_zoo_config(tmp_path):
    import sys

    from processes import run

    (tmp_path / "held.yml").write_text(
        "NPST3-Point-v0:\n  n_timesteps: 100\n  policy: npst3_gym.sb3.policies.NPST3Policy\n"
        "  policy_kwargs: {preset: cpu}\n  learning_starts: 50\n  batch_size: 32\n"
        "  noise_type: normal\n  noise_std: 0.1\n"
        "  env_wrapper:\n  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}\n"
        "  callback:\n  - npst3_gym.sb3.callbacks.HoldActionNoise:\n      hold_steps: 7\n"
    )
    args = ["-m", "rl_zoo3.train", "--algo", "td3", "--env", "NPST3-Point-v0", "--gym-packages", "npst3_gym"]
    args += ["--conf-file", "held.yml", "-f", "logs", "--eval-freq", "-1", "--num-threads", "1"]
    result = run([sys.executable, *args], cwd=tmp_path)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    (saved,) = (tmp_path / "logs" / "td3").glob("NPST3-Point-v0_*/NPST3-Point-v0.zip")
    noise = TD3.load(saved, device="cpu").action_noise
    assert isinstance(noise, HeldActionNoise) and noise.hold_steps == 7 and np.allclose(noise._sigma, 0.1)
