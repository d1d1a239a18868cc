"""The layered layout keeps what users already hold working, deprecated: old dotted paths and models saved before it
import and load with a DeprecationWarning that names the new path and the version that removes them."""

import importlib
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from processes import run

from npst3_gym._moved import MOVED, REMOVAL, new_name, normalise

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


def _fresh_import(module: str):
    """Import an old path as a first import does (the alias is dropped from sys.modules first), warning."""
    for name in [name for name in sys.modules if name == module or name.startswith(module + ".")]:
        if new_name(name) is not None:
            del sys.modules[name]
    with pytest.warns(DeprecationWarning, match=f"removed in npst3-gym {REMOVAL}") as caught:
        imported = importlib.import_module(module)
    return imported, " ".join(str(w.message) for w in caught)


@pytest.mark.parametrize(("module", "name"), HELD_PATHS)
def test_dotted_paths_users_hold_still_import(module, name):
    if new_name(module) is None:  # a package that kept its path (npst3_gym.encoder, npst3_gym.stylize)
        assert hasattr(importlib.import_module(module), name)
        return
    imported, messages = _fresh_import(module)
    assert hasattr(imported, name) and new_name(module) in messages


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_is_the_new_module_itself(old):
    assert _fresh_import(old)[0] is importlib.import_module(MOVED[old])


def test_dotted_names_are_normalised_with_a_warning():
    from npst3_gym.envs.wrappers import entry_items, wrapper_entries

    with pytest.warns(DeprecationWarning, match="use npst3_gym.envs.wrappers.EnvOptions"):
        assert normalise("npst3_gym.wrappers.EnvOptions") == "npst3_gym.envs.wrappers.EnvOptions"
    assert normalise("npst3_gym.envs.wrappers.EnvOptions") == "npst3_gym.envs.wrappers.EnvOptions"
    with pytest.warns(DeprecationWarning):
        entries = wrapper_entries([{"npst3_gym.wrappers.EnvOptions": {"time_feature": True}}])
    assert entries == [("npst3_gym.envs.wrappers.EnvOptions", {"time_feature": True})]
    with pytest.warns(DeprecationWarning):
        assert entry_items("npst3_gym.callbacks.LossTermsCallback") == ["npst3_gym.sb3.callbacks.LossTermsCallback"]


def test_submodules_of_a_moved_package_resolve_once():
    old = _fresh_import("npst3_gym.hyperparams.td3")[0]
    assert old is importlib.import_module("npst3_gym.sb3.hyperparams.td3")
    assert new_name("npst3_gym.hyperparams.td3_paper") == "npst3_gym.sb3.hyperparams.td3_paper"
    assert new_name("npst3_gym.envs.core") is None


def test_a_model_saved_by_the_flat_layout_loads_and_trains():
    """tests/fixtures/td3_point_flat_layout.zip pickles npst3_gym.policies.NPST3Policy and .TwinConvExtractor."""
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy, TwinConvExtractor

    for name in ("npst3_gym.policies",):
        sys.modules.pop(name, None)
    env = gym.make("NPST3-Point-v0", style="happy", action_mode="residual", time_feature=True)
    with pytest.warns(DeprecationWarning, match="npst3_gym.policies is the flat layout's path"):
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


@pytest.mark.slow
def test_the_flat_layout_fixture_can_be_regenerated(tmp_path):
    """tests/fixtures/make_flat_layout_zip.py still writes a zip that stores the old class paths."""
    import zipfile

    out = tmp_path / "flat.zip"
    run([sys.executable, str(FIXTURES / "make_flat_layout_zip.py"), str(out)], check=True)
    data = zipfile.ZipFile(out).read("data").decode()
    import base64
    import json

    pickled = b"".join(
        base64.b64decode(value[":serialized:"])
        for value in json.loads(data).values()
        if isinstance(value, dict) and ":serialized:" in value
    )
    assert b"npst3_gym.policies" in pickled and b"npst3_gym.sb3.policies" not in pickled
