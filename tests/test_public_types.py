"""The public sources are typed (issue 26): the root load_policy is the real function, the source aliases exist."""

import inspect
import sys

import pytest
from processes import run

import npst3_gym
from npst3_gym.sb3 import style_policy


def test_root_load_policy_is_the_real_function():
    assert npst3_gym.load_policy is style_policy.load_policy
    parameters = inspect.signature(npst3_gym.load_policy).parameters
    assert list(parameters) == ["source", "robot", "action_mode", "kind", "profile"]
    assert parameters["source"].annotation == "PolicySource" and parameters["kind"].annotation == "PolicyKind"


def test_the_source_aliases_and_literal_options():
    from typing import get_args

    from npst3_gym.core.stepping import ACTION_MODES, ActionMode
    from npst3_gym.encoder.loading import EncoderSource
    from npst3_gym.motions.styles import StyleSource

    assert set(get_args(ActionMode)) == set(ACTION_MODES)
    assert set(get_args(style_policy.PolicyKind)) == set(style_policy.POLICY_KINDS)
    assert StyleSource is not None and "NumpyEncoder" in EncoderSource and "StylePolicy" in style_policy.PolicySource


def test_a_missing_bundled_policy_points_at_train_style():
    with pytest.raises(FileNotFoundError, match="npst3-gym train-style") as error:
        npst3_gym.load_policy("paper-calm", kind="td3")
    assert "zoo_scripts" not in str(error.value)


@pytest.mark.slow
def test_load_policy_on_the_root_is_imported_only_when_used():
    code = (
        "import sys, npst3_gym; assert 'torch' not in sys.modules; "
        "assert 'load_policy' not in vars(npst3_gym); import inspect; print(inspect.signature(npst3_gym.load_policy))"
    )
    out = run([sys.executable, "-c", code], check=True).stdout
    assert "source: 'PolicySource'" in out and "kind: 'PolicyKind'" in out


def test_robot_and_stylize_method_are_literal_options():
    from typing import get_args

    from npst3_gym.core.names import ROBOTS, Robot
    from npst3_gym.stylize.offline import METHODS, Method, stylize

    assert get_args(Robot) == ROBOTS and get_args(Method) == METHODS
    parameters = inspect.signature(stylize).parameters
    assert parameters["style"].annotation == "StyleSource" and parameters["robot"].annotation == "Robot"
    assert parameters["policy"].annotation == "PolicySource | None"
    assert parameters["encoder"].annotation == "EncoderSource"
