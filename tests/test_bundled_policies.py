"""The bundled style policies: present, small, verified, and better than following the content."""

import json

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym
from npst3_gym.core.losses import PROFILE_NAMES
from npst3_gym.envs.episode import follow_act, policy_act, run_episode
from npst3_gym.evaluation import held_out_contents
from npst3_gym.motions.styles import list_styles
from npst3_gym.sb3.style_policy import bundled_policy_path, list_policies

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_every_style_has_a_small_bundled_policy_with_a_model_card():
    assert sorted(list_policies()) == [f"{style}_point" for style in list_styles()]
    paths = [bundled_policy_path(style) for style in list_styles()]
    total = sum(p.stat().st_size + p.with_suffix(".json").stat().st_size for p in paths)
    assert total <= 20_000_000
    for path in paths:
        card = json.loads(path.with_suffix(".json").read_text())
        assert {"recipe", "seed", "evaluation", "sha256", "action_mode"} <= set(card)


@pytest.mark.parametrize("style", list_styles())
def test_bundled_policy_beats_following_the_content_on_held_out_motions(style):
    policy = npst3_gym.load_policy(style)
    env = gym.make("NPST3-Point-v0", style=style, **policy.env_options)
    contents = held_out_contents(random=2)
    chosen = [contents[name] for name in ("line", "sine", "linear_00", "smooth_01")]
    policy_return = np.mean([run_episode(env, policy_act(policy), content=c).episode_return for c in chosen])
    follow_return = np.mean([run_episode(env, follow_act(env), content=c).episode_return for c in chosen])
    assert policy_return > follow_return


@pytest.mark.parametrize(
    ("name", "profile"), [(name, profile) for profile in PROFILE_NAMES for name in list_policies("td3", profile)]
)
def test_a_bundled_td3_policy_is_stock_td3_at_the_bar_and_beats_following(name, profile):
    style = name.rsplit("_", 1)[0]
    policy = npst3_gym.load_policy(style, kind="td3", profile=profile)
    assert style in list_styles() and policy.card["method"] == "td3" and policy.profile == profile
    assert policy.card["evaluation"]["gain"] >= 0.5  # bundled only where TD3 reached the bar
    env = gym.make("NPST3-Point-v0", style=style, **policy.env_options)
    chosen = [held_out_contents(random=2)[name] for name in ("line", "circle", "linear_01", "smooth_00")]
    policy_return = np.mean([run_episode(env, policy_act(policy), content=c).episode_return for c in chosen])
    follow_return = np.mean([run_episode(env, follow_act(env), content=c).episode_return for c in chosen])
    assert policy_return > follow_return


def test_a_style_without_a_td3_policy_or_an_unknown_kind_is_refused_clearly():
    missing = sorted(set(list_styles()) - {name.rsplit("_", 1)[0] for name in list_policies("td3")})
    with pytest.raises(FileNotFoundError, match="no bundled td3 policy"):
        npst3_gym.load_policy(missing[0], kind="td3")
    with pytest.raises(ValueError, match="kind must be one of"):
        npst3_gym.load_policy("happy", kind="ppo")
