"""Hardening: no hangs, no leaks, clear errors (issue "Hardening and first-hour polish")."""

import gc

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym


def test_human_rendering_without_a_display_falls_back_at_once_with_a_warning(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.warns(UserWarning, match="render_mode='rgb_array'"):
        env = gym.make("NPST3-Panda-v0", render_mode="human")  # PyBullet's GUI would wait forever
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_a_dropped_robot_env_gives_its_simulator_back():
    import pybullet

    def alive() -> int:
        return sum(pybullet.getConnectionInfo(client)["isConnected"] for client in range(64))

    before = alive()
    for _ in range(3):
        gym.make("NPST3-TEO-v0").reset(seed=0)  # dropped without close()
    gc.collect()
    assert alive() == before


def test_reset_after_close_says_the_env_is_closed():
    env = gym.make("NPST3-TEO-v0")
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


@pytest.mark.parametrize("width", [-5, 0, 3.5, True, 10_000])
def test_render_sizes_are_checked(width):
    with pytest.raises(ValueError, match="render_width must be a whole number of pixels"):
        gym.make("NPST3-Point-v0", render_width=width)


@pytest.mark.parametrize(
    ("motion", "what"), [(np.ones((50, 3), bool), "booleans"), (np.ones((50, 3)) * (1 + 1j), "complex numbers")]
)
def test_motions_must_be_real_numbers(motion, what):
    from npst3_gym.core.motion import validate_motion

    with pytest.raises(ValueError, match=f"real numbers.*{what}"):
        validate_motion(motion)
    with pytest.raises(ValueError, match=f"real numbers.*{what}"):
        gym.make("NPST3-Point-v0", content=motion)


def test_cli_errors_are_one_line_with_exit_2(tmp_path, capsys):
    from npst3_gym.cli import main

    a_file = tmp_path / "file"
    a_file.write_text("x")
    cases = [
        ["stylize", "--content", "line", "--out", str(a_file), "--iterations", "1"],  # --out is a file
        ["stylize", "--content", "line", "--out", str(a_file / "below"), "--iterations", "1"],  # under a file
        ["stylize", "--content", "line", "--method", "optimize", "--policy", "happy", "--out", str(tmp_path)],
    ]
    for command in cases:
        assert main(command) == 2, command
        err = capsys.readouterr().err
        assert err.startswith("npst3-gym stylize: error:") and err.count("\n") == 1, err


def test_stylize_refuses_to_overwrite_results_without_force(tmp_path, capsys):
    from npst3_gym.cli import main

    command = ["stylize", "--content", "line", "--iterations", "2", "--out", str(tmp_path)]
    assert main(command) == 0
    assert main(command) == 2 and "--force" in capsys.readouterr().err
    assert main([*command, "--force"]) == 0


def test_version_and_the_encoder_trainers_help(capsys):
    from npst3_gym.cli import main

    with pytest.raises(SystemExit) as version:
        main(["--version"])
    assert version.value.code == 0 and npst3_gym.__version__ in capsys.readouterr().out
    with pytest.raises(SystemExit) as helped:
        main(["train-encoder", "--help"])
    assert helped.value.code == 0 and "--epochs" in capsys.readouterr().out


def test_evaluate_refuses_a_negative_count(capsys):
    from npst3_gym.cli import main

    with pytest.raises(SystemExit) as refused:
        main(["evaluate", "--random", "-1"])
    assert refused.value.code == 2 and "must be >= 0" in capsys.readouterr().err


def test_an_actor_card_missing_a_key_is_named(tmp_path, untrained_policy):
    import json
    import shutil

    from npst3_gym.sb3.style_policy import load_policy

    shutil.copy(untrained_policy, tmp_path / "a.pt")
    card = json.loads(untrained_policy.with_suffix(".json").read_text())
    del card["time_feature"]
    (tmp_path / "a.json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match=r"lacks \['time_feature'\]"):
        load_policy(tmp_path / "a.pt")
    (tmp_path / "a.json").write_text("{not json")
    with pytest.raises(ValueError, match="not a JSON model card"):
        load_policy(tmp_path / "a.pt")


@pytest.mark.parametrize(
    ("name", "payload"),
    [
        ("empty.csv", b""),
        ("noise.csv", bytes(range(256)) * 4),
        ("noise.log", bytes(range(255, -1, -1)) * 4),
        ("bad.bvh.gz", b"not gzip at all"),
        ("cut.bvh.gz", None),
    ],
)
def test_unreadable_motion_files_are_named_in_one_valueerror(tmp_path, name, payload):
    import gzip

    from npst3_gym.motions.readers import read_motion

    if payload is None:  # a gzip stream cut short
        payload = gzip.compress(b"HIERARCHY\\nROOT Hips\\n" * 200)[:60]
    path = tmp_path / name
    path.write_bytes(payload)
    with pytest.raises(ValueError, match=str(path)):
        read_motion(path)


def test_one_torch_thread_by_default_for_the_cli_and_zoo_training(monkeypatch):
    import torch

    from npst3_gym.cli import main
    from npst3_gym.sb3.zoo import _with_defaults

    assert "--num-threads" in _with_defaults(["--algo", "td3", "--env", "NPST3-Point-v0"], "train")
    assert _with_defaults(["--num-threads", "2"], "train").count("--num-threads") == 1
    monkeypatch.setattr(torch, "set_num_threads", lambda n: calls.append(n))
    calls: list[int] = []
    main(["--threads", "3", "stylize", "--style", "nope"])  # fails on the style after the threads are set
    assert calls == [3]


@pytest.mark.parametrize("text", ["", "   \n\n", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"])
def test_a_truncated_bvh_raises_instead_of_hanging(tmp_path, text):
    from npst3_gym.motions.readers import read_bvh

    path = tmp_path / "cut.bvh"
    path.write_text(text)
    with pytest.raises(ValueError, match="cannot be read as BVH"):
        read_bvh(path)


@pytest.mark.slow
def test_making_a_robot_env_prints_nothing():
    import sys

    from processes import run

    code = "import gymnasium as gym, npst3_gym; gym.make('NPST3-TEO-v0').reset(seed=0)"
    result = run([sys.executable, "-c", code], check=True)
    assert "pybullet build time" not in result.stdout + result.stderr


def test_a_random_weight_file_gets_a_short_message_that_names_it(tmp_path):
    from npst3_gym.encoder import load_encoder

    path = tmp_path / "random.pt"
    path.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ValueError) as error:
        load_encoder(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value) and "weights_only" not in str(error.value)
