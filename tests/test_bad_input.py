"""Bad input to the newer surfaces (issue 24, parts 4 and 5): a one-line error that says what to change."""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym  # noqa: F401


# ----------------------------------------------------------------------------- policy cards
@pytest.fixture
def actor_copy(tmp_path, untrained_policy):
    """A copy of an actor file and its card in tmp_path; returns (the .pt, its card as a dict)."""
    shutil.copy(untrained_policy, tmp_path / "a.pt")
    shutil.copy(untrained_policy.with_suffix(".json"), tmp_path / "a.json")
    return tmp_path / "a.pt", json.loads((tmp_path / "a.json").read_text())


@pytest.mark.parametrize(
    "edit",
    [
        lambda card: card.update(style="sad"),
        lambda card: card.update(action_mode="absolute"),
        lambda card: card.pop("style_window_mm"),
        lambda card: card.update(time_feature=False),
    ],
    ids=["style", "action_mode", "no_style_window_mm", "time_feature"],
)
def test_an_edited_card_does_not_load_as_another_policy(actor_copy, edit):
    from npst3_gym.sb3.style_policy import load_policy, write_card

    weights, card = actor_copy
    card["style_window_mm"] = np.zeros((50, 3)).tolist()  # as train-style writes it
    write_card(weights.with_suffix(".json"), card)
    assert load_policy(weights).style_mm.shape == (50, 3)  # sealed by write_card: loads
    edited = json.loads(weights.with_suffix(".json").read_text())
    edit(edited)
    weights.with_suffix(".json").write_text(json.dumps(edited, indent=2))
    with pytest.raises(ValueError, match="changed after it was written"):
        load_policy(weights)


def test_a_card_without_its_checksum_is_refused(actor_copy):
    from npst3_gym.sb3.style_policy import load_policy

    weights, card = actor_copy
    del card["card_sha256"]
    weights.with_suffix(".json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match=r"lacks \['card_sha256'\]"):
        load_policy(weights)


@pytest.mark.parametrize(
    ("card", "message"),
    [
        ([1, 2, 3], "a model card is a JSON object; got a JSON list"),
        ({"policy_kwargs": [1]}, "policy_kwargs must be a JSON object"),
        ({"policy_kwargs": {"preset": "cpu", "bogus": 1}}, r"unknown policy_kwargs \['bogus'\]"),
        ({"policy_kwargs": {"preset": "cpu", "net_arch": "x"}}, "policy_kwargs do not make a policy"),
        ({"action_mode": "sideways"}, "action_mode must be one of"),
        ({"time_feature": "false"}, "time_feature must be true or false"),
    ],
)
def test_a_malformed_card_is_a_one_line_error_in_the_cli_too(actor_copy, capsys, card, message):
    from npst3_gym.cli import main
    from npst3_gym.sb3.style_policy import load_policy, seal_card

    weights, original = actor_copy
    text = json.dumps(card) if isinstance(card, list) else json.dumps(seal_card({**original, **card}))
    weights.with_suffix(".json").write_text(text)
    with pytest.raises(ValueError, match=message):
        load_policy(weights)
    out = weights.parent / "out"
    assert main(["stylize", "--method", "policy", "--policy", str(weights), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "a.json" in err


def test_the_bundled_cards_are_sealed():
    from npst3_gym.sb3.style_policy import POLICY_KINDS, _bundled_folder, card_checksum, list_policies

    for kind in POLICY_KINDS:
        for name in list_policies(kind):
            card = json.loads((_bundled_folder(kind) / f"{name}.json").read_text())
            assert card["card_sha256"] == card_checksum(card), name


@pytest.mark.parametrize("mode", ["x", "", "Residual", 1])
def test_an_unknown_action_mode_is_refused_for_every_source(untrained_policy, mode):
    from npst3_gym.sb3.style_policy import load_policy

    for source in ("happy", untrained_policy, load_policy(untrained_policy)):
        with pytest.raises(ValueError, match="action_mode must be one of"):
            load_policy(source, action_mode=mode)


def test_an_action_mode_against_the_card_is_refused(untrained_policy):
    from npst3_gym.sb3.style_policy import load_policy

    assert load_policy(untrained_policy, action_mode="residual").action_mode == "residual"  # its own: fine
    with pytest.raises(ValueError, match="trained with action_mode 'residual'"):
        load_policy(untrained_policy, action_mode="absolute")


# ----------------------------------------------------------------------------- envs
@pytest.mark.parametrize("env_id", ["NPST3-Point-v0", "NPST3-Panda-v0"])
def test_stepping_a_closed_env_says_it_is_closed(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    env.close()
    with pytest.raises(RuntimeError, match="this env is closed"):
        env.step(np.zeros(3, dtype=np.float32))


# ----------------------------------------------------------------------------- stylize and train-style arguments
@pytest.mark.parametrize("iterations", [1.5, 0, -3, True, "60", None])
def test_stylize_iterations_must_be_a_positive_whole_number(iterations):
    from npst3_gym.stylize import stylize

    with pytest.raises(ValueError, match="iterations must be a whole number >= 1"):
        stylize("line", "happy", iterations=iterations)


@pytest.mark.parametrize("value", ["-3", "0.5", "nan", "inf", "x"])
def test_max_shrink_below_one_is_refused(tmp_path, capsys, value):
    from npst3_gym.cli import main
    from npst3_gym.cli.train_style import style_window

    with pytest.raises(SystemExit) as refused:
        main(["train-style", "--demo", "happy", "--name", "x", "--out", str(tmp_path), "--max-shrink", value])
    assert refused.value.code == 2 and "--max-shrink: must be a number >= 1" in capsys.readouterr().err
    with pytest.raises(ValueError, match="max_shrink must be a number >= 1"):
        style_window("happy", max_shrink=float(value) if value != "x" else value)
