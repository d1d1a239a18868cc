"""The bundled style policies: present, small, verified, and better than following the content."""

import json

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym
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
