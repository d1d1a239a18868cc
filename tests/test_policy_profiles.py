"""A policy knows the loss profile it was trained on: bundled sets are picked by profile, and stylize scores a
policy on its own profile unless told otherwise."""

import json
import shutil

import pandas as pd
import pytest

import npst3_gym
from npst3_gym.cli import main
from npst3_gym.sb3 import style_policy


@pytest.fixture
def fidelity_policy(untrained_policy, tmp_path):
    """A copy of the untrained actor whose card says it was trained on the fidelity profile."""
    weights = tmp_path / "fidelity_happy.pt"
    shutil.copyfile(untrained_policy, weights)
    card = json.loads(untrained_policy.with_suffix(".json").read_text())
    style_policy.write_card(weights.with_suffix(".json"), {**card, "weights": weights.name, "profile": "fidelity"})
    return weights


def test_a_policy_file_is_scored_on_its_own_profile(fidelity_policy, tmp_path):
    assert npst3_gym.load_policy(fidelity_policy).profile == "fidelity"
    for extra, expected in (([], "fidelity"), (["--profile", "faithful"], "faithful")):
        out = tmp_path / f"out-{expected}"
        argv = ["stylize", "--method", "policy", "--policy", str(fidelity_policy), "--out", str(out), *extra]
        assert main(argv) == 0
        summary = pd.read_csv(out / "summary.csv")
        assert summary["profile"].tolist() == [expected]
        assert summary["policy"].tolist() == [str(fidelity_policy)]


def test_a_bundled_policy_is_scored_on_the_profile_of_its_set(tmp_path):
    out = tmp_path / "out"
    assert main(["stylize", "--method", "policy", "--style", "happy", "--kind", "td3", "--out", str(out)]) == 0
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["profile", "policy"]].values.tolist() == [["faithful", "bundled td3"]]


def test_a_missing_bundled_set_names_the_sets_there_are():
    with pytest.raises(FileNotFoundError, match="trained on the paper profile") as error:
        npst3_gym.load_policy("happy", kind="td3", profile="paper")
    assert "kind='refined' profile='faithful'" in str(error.value)
    with pytest.raises(ValueError, match="unknown loss profile"):
        npst3_gym.load_policy("happy", profile="joyful")


def test_a_file_bundled_into_another_profiles_set_is_refused(monkeypatch):
    faithful_file = style_policy.bundled_policy_path("happy")
    monkeypatch.setattr(style_policy, "bundled_policy_path", lambda *args, **kwargs: faithful_file)
    with pytest.raises(ValueError, match="trained on the faithful profile, but it is in the fidelity set"):
        npst3_gym.load_policy("happy", profile="fidelity")


def test_profile_picks_bundled_policies_only(fidelity_policy):
    for source in (fidelity_policy, fidelity_policy.parent, npst3_gym.load_policy(fidelity_policy)):
        with pytest.raises(ValueError, match="leave profile out"):
            npst3_gym.load_policy(source, profile="fidelity")


@pytest.mark.parametrize(
    "argv",
    [
        ["stylize", "--kind", "td3", "--iterations", "1"],  # optimize has no policy to pick
        ["stylize", "--method", "policy", "--kind", "td3", "--policy", "x.pt"],  # a file is not a bundled set
        ["stylize", "--method", "policy", "--style", "calm", "--kind", "td3"],  # no TD3 policy for calm
    ],
)
def test_a_kind_that_picks_nothing_is_a_one_line_error(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out" / "summary.csv").exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["online", "--style", "calm", "--kind", "td3"], "no bundled td3 policy for style 'calm'"),
        (["online", "--policy", "x.pt", "--profile", "fidelity"], "drop them with --policy FILE"),
    ],
)
def test_online_picks_a_bundled_set_or_says_why_not(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
