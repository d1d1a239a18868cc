"""The layered layout keeps what users already hold working: old dotted paths and models saved before it."""

import importlib
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from processes import run

from npst3_gym._moved import MOVED, new_name

FIXTURES = Path(__file__).resolve().parent / "fixtures"

#: Pickled in SB3 zips, written in zoo configs and saved runs, shown in the README before the move.
HELD_PATHS = [
    ("npst3_gym.policies", "NPST3Policy"),
    ("npst3_gym.policies", "TwinConvExtractor"),
    ("npst3_gym.callbacks", "LossTermsCallback"),
    ("npst3_gym.wrappers", "EnvOptions"),
    ("npst3_gym.hyperparams.td3", "hyperparams"),
    ("npst3_gym.hyperparams.td3_paper", "hyperparams"),
    ("npst3_gym.encoder", "load_encoder"),
    ("npst3_gym.styles", "load_style"),
    ("npst3_gym.content", "smooth_content"),
    ("npst3_gym.losses", "episode_terms"),
    ("npst3_gym.stylize", "stylize"),
    ("npst3_gym.style_policy", "load_policy"),
    ("npst3_gym.online", "OnlineStylizer"),
    ("npst3_gym.evaluation", "held_out_contents"),
]


@pytest.mark.parametrize(("module", "name"), HELD_PATHS)
def test_dotted_paths_users_hold_still_import(module, name):
    assert hasattr(importlib.import_module(module), name)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_is_the_new_module_itself(old):
    assert importlib.import_module(old) is importlib.import_module(MOVED[old])


def test_submodules_of_a_moved_package_resolve_once():
    old = importlib.import_module("npst3_gym.hyperparams.td3")
    assert old is importlib.import_module("npst3_gym.sb3.hyperparams.td3")
    assert new_name("npst3_gym.hyperparams.td3_paper") == "npst3_gym.sb3.hyperparams.td3_paper"
    assert new_name("npst3_gym.envs.core") is None


def test_a_model_saved_by_the_flat_layout_loads_and_trains():
    """tests/fixtures/td3_point_flat_layout.zip pickles npst3_gym.policies.NPST3Policy and .TwinConvExtractor."""
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy, TwinConvExtractor

    env = gym.make("NPST3-Point-v0", style="happy", action_mode="residual", time_feature=True)
    model = TD3.load(FIXTURES / "td3_point_flat_layout.zip", env=env, device="cpu")
    assert type(model.policy) is NPST3Policy
    assert isinstance(model.policy.actor.features_extractor, TwinConvExtractor)
    before = [p.detach().clone() for p in model.policy.actor.parameters()]
    model.learn(total_timesteps=4, reset_num_timesteps=False)
    assert model._n_updates > 0
    assert any((a != b.detach()).any() for a, b in zip(before, model.policy.actor.parameters(), strict=True))
    env.close()


@pytest.mark.slow
def test_old_module_paths_run_with_python_m():
    result = run([sys.executable, "-m", "npst3_gym.zoo", "--help"], check=True)
    assert "npst3_gym.sb3.zoo" in result.stdout
